"""hydro_identification."""
