"""The forestry crane's controller families (seed 000): PID and the four sliding-mode laws,
their state estimator and their parameter files (``params/<family>.yaml``); registered in
``hydro.controller_families`` (:mod:`hydro_controllers.forestry_crane.families`)."""
