# PID speed control of the pressure-coupling drive, the paper's baseline.
# Seed 003: Ahn, Ho & Do, "Investigation of speed control of a pressure coupling energy saving
# hydraulic system", FPM 2011, Sect. 4: u = KP e + KI Int e + KD e', e = w_d - w in rpm, tuned
# by trial and error, one tuning for every reference. Gains [S] as printed.
family: pid
machine: pressure_coupling_drive
gains:
  kp: 0.0045               # V/rpm [S]
  ki: 0.0005               # V/(rpm s) [S]
  kd: 0.00009              # V s/rpm [S]
  derivative_filter: 0.02  # s, Tf of the derivative's first-order low-pass [A: the paper names
                           # no filter; unfiltered, the speed A/D step (1.5 rpm) at 500 Hz is a
                           # 0.07 V spike each step; 20 ms is 10 periods, well inside the
                           # DCM's 0.3 s lag]
limits:
  u_max: 10.0              # V, DCM command range; anti-windup: conditional integration [A]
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
