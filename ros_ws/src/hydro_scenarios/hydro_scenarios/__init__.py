"""hydro_scenarios: starting and supervising hydro node sets as OS processes (no launch files)."""
