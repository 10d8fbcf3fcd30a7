# Traditional sliding-mode speed control of the pressure-coupling drive (the paper's SMC).
# Seed 003: Ahn, Ho & Do, FPM 2011, Sect. 3-4, eqs. (D14)-(D15) on the reduced plant (D9)-(D13):
#   s = e' + c1 e, e = w - w_d (rpm); u = (1/g')(-f - c1 e' + y_d'') - (eta/g') sat(s/Phi)
#   f = -(C/(J tau)) w - (1/tau + C/J) w', g' = m dp Ksv/(J tau), D' = 0 (nominal).
# sat(s/Phi) replaces sgn s (chattering), as the comparison of Sect. 4 uses it.
family: smc
machine: pressure_coupling_drive
nominal_model:
  params_file: null        # plant parameter file of f and g' (relative to this file); null = the
                           # packaged hydro_plants pressure_coupling_drive.yaml, whose J = 2.5
                           # kg m^2, C = 0.05 N m s/rad, tau = 0.3 s are the paper's nominal model
                           # [S] and Ksv = Dmax/3.4 V = 2.5746e-6 m^3/(rad V) (the paper's
                           # "55 cc/rad" read as 55 cc/rev, docs section 5), m = 1 [A]
  pressure_difference: 1.4e+07  # Pa, dp = 140 bar fixed, the paper's nominal value [S]
  measured_pressure: false # true: dp = measured hp - lp each period (not the paper's design)
  min_pressure_difference: 2.0e+06  # Pa, floor of a measured dp (keeps g' > 0)
filter:
  bandwidth: 60.0          # rad/s, critically damped state-variable filter giving w' [A: the
                           # 12-bit speed reading (1.5 rpm step) differentiated at 500 Hz is
                           # ~700 rpm/s; at 60 rad/s the noise of w' is a few rpm/s and the
                           # lag (33 ms) is a tenth of the DCM's tau; measured on the multiple
                           # step, 30 rad/s gave 1.7 x (SMC) and 2.2 x (AFSMC) the RMS error]
gains:
  c1: 3.75                 # 1/s, the paper's surface slope (the AFSMC's c1) [S]
  eta: 1500.0              # rpm/s^2 [A]: the bound of |D'| of (D13) with a 50 N m brake, with a
                           # margin of 1.5: brake 50/(J tau) = 637 rpm/s^2, dead-zone bp g' =
                           # 0.3 V * 459 = 138, losses and friction ~10 N m -> 127, dp 125..150
                           # bar vs 140 with u ~ 2 V -> 100; sum ~1000 rpm/s^2. Measured on the
                           # 0-300-600-900-600-300 rpm multiple step with 50 N m at 35-50 s:
                           # RMS error 8.2 rpm at eta = 1000, 5.0 at 1500 (the switching term,
                           # at most eta/g' = 3.3 V, must hold the brake); no brake 2.9 / 2.6
  phi: 50.0                # rpm/s, boundary layer, the AFSMC's Phi [S]; eta/(g' Phi) = 0.065 V
                           # per rpm/s inside it
limits:
  u_max: 10.0              # V, DCM command range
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
