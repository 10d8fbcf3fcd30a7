"""The pressure-coupling drive's controller families (seed 003, Ahn, Ho & Do 2011): the speed
laws PID, SMC and AFSMC (:mod:`.laws`) each with the bench program (:mod:`.bench`) for the
pump P1 and the brake, the bench program alone (``bench``), and the identification
experiments; their parameter files ``params/<family>.yaml``; registered in
``hydro.controller_families`` (:mod:`hydro_controllers.pressure_coupling_drive.families`)."""
