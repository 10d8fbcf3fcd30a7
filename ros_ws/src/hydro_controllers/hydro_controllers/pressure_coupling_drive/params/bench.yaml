# The bench program of the pressure-coupling drive alone (channels pump, brake_torque): what
# the paper's bench PC did besides the speed control. Seed 003: Ahn, Ho & Do, FPM 2011,
# Sect. 4.1-4.2. A scenario runs one bench node and swaps speed controllers beside it (those
# with channels [dcm_voltage]).
family: bench
machine: pressure_coupling_drive
bench:                 # the bench PC's program for pump P1 and the brake (Sect. 4.1-4.2)
  pump:
    mode: hysteresis   # on/off on the MEASURED hp pressure; plant = -1 (the plant's own
                       # switch), on / off = forced
    initial: first_reading   # latch on if the first reading is below off_pressure [A]
    on_pressure: 1.25e+07    # Pa, P1 on at or below 125 bar [S]
    off_pressure: 1.5e+07    # Pa, P1 off at or above 150 bar [S]
  brake: []            # open-loop steps [{torque: N m, start: s, stop: s}]; none by default
                       # (the paper's robustness tests: 20 N m, and 50 N m from 35 s to 50 s
                       # on the multiple step, set by the scenario's overrides)
