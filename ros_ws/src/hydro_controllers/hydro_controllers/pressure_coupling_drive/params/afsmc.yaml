# Adaptive fuzzy sliding-mode speed control (AFSMC) of the pressure-coupling drive.
# Seed 003: Ahn, Ho & Do, FPM 2011, Sect. 3.2-3.3 and 4, eqs. (D14), (D17)-(D24):
#   s = e' + c1 e, e = w - w_d (rpm); u = theta^T xi(w, T) - E_hat u_rfz(|s|/Phi) sgn s
#   theta' = -gamma1 s xi ; E_hat' = gamma2 |s| u_rfz if |s| >= s0, else 0
# No model term: the fuzzy system learns the equivalent control. T = measured shaft torque.
# Gains c1, gamma1, gamma2, Phi as printed [S]; the choices below [A] were measured on the
# model with its sensors (12-bit A/D, noise) on a 0-300-600-900-600-300 rpm multiple step.
family: afsmc
machine: pressure_coupling_drive
filter:
  bandwidth: 60.0          # rad/s, the speed-derivative filter (as smc.yaml) [A]
law:
  s_unit: rad/s^2          # the unit of s in the adaptation laws (D23)-(D24) [A]. The paper's
                           # Phi and s0 are in rpm/s; with s in rpm/s, gamma1 = 16 makes the
                           # theta loop a PI on e of 16 V/rpm (the PID's KP is 0.0045 V/rpm) and
                           # the loop limit-cycles: measured on the multiple step (s0 = 5, no
                           # bounds) E_hat 210 V after 60 s, the command jumping 2.2 V (std) from
                           # period to period. In SI (rad/s^2) the same printed gains act 9.55 x
                           # more slowly and the loop is quiet. Phi and s0 stay in rpm/s.
  reaching_sign: sat       # sgn s of (D20) replaced by sat(s/Phi) [A]: u_rfz(0) = 0.25, so with
                           # sgn the reaching term jumps by 0.5 E_hat at s = 0, a relay sampled
                           # at 2 ms behind the w' filter. Measured on the multiple step: the same
                           # tracking (RMS 2.33 rpm against 2.29) with the command's period-to-
                           # period change 0.83 V (std) against 0.21 V, and with s0 = 5 rpm/s the
                           # relay's |s| keeps E_hat growing (13 V at 60 s). sgn = as printed.
fuzzy:                     # (D17)-(D18): 5 Gaussians per input, 25 rules [A: centres over the
                           # paper's operating range, width = spacing]
  speed_centres: [0.0, 250.0, 500.0, 750.0, 1000.0]   # rpm
  speed_width: 250.0       # rpm, sig of mu(x) = exp(-((x - m)/sig)^2)
  torque_centres: [-150.0, -75.0, 0.0, 75.0, 150.0]   # N m
  torque_width: 75.0       # N m
  reaching_singletons: [0.25, 0.6, 0.8, 0.92, 1.0]    # (D21) alpha of Z, PS, PM, PNB, PB [S]
  theta0: {seed: 0, low: -1.0, high: 1.0}   # theta(0) uniform in [-1, 1] V [S], this draw
gains:
  c1: 3.75                 # 1/s [S]
  gamma1: 16.0             # (D23) [S], on s in law.s_unit
  gamma2: 0.2              # (D24) [S], on |s| in law.s_unit
  phi: 50.0                # rpm/s, normalisation of |s| in (D20)-(D21) [S]
  s0: 30.0                 # rpm/s, dead-zone of (D24) [A: "trial and error"; the noise of s on
                           # this sensor set is 7-10 rpm/s std at steady speed (measured), so
                           # s0 = 5 rpm/s let E_hat climb on noise alone (0.1 V/s, 7.1 V at 60 s
                           # of the multiple step against 4.0 V); 30 is 3 std: E_hat grows on
                           # transients only]
  e_hat0: 1.0              # V, E_hat(0) [A: the reaching term damps the theta loop from the
                           # start (that loop alone is not stable for c1 tau > 1); measured on
                           # the multiple step: RMS 2.29 rpm, 2.47 with E_hat(0) = 0]
  e_hat_max: 10.0          # V, projection bound of E_hat (the command range) [A]
  theta_max: 10.0          # V, projection bound of each theta_i (the command range) [A]
limits:
  u_max: 10.0              # V, DCM command range; theta does not adapt deeper into it [A]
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
