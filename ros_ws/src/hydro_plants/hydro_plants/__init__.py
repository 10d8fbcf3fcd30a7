"""hydro_plants."""
