"""hydro_controllers."""
