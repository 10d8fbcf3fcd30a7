# Identification experiments of the pressure-coupling drive (Ahn, Ho & Do 2011, seed 003): an
# open-loop schedule on all three command channels (DCM voltage, pump P1, brake torque) with
# light safety feedback; hydro_controllers/pressure_coupling_drive/identification.py. The
# schedule below is the packaged one (60.9 s, repeated): DCM steps (tau, Ksv, dead-zone of
# eqs. (7), (14)), the steady-speed grid over displacement and pressure (the losses of
# eqs. (3)-(6): Tloss = Ti - T_meas, Qloss), a coast-down at beta = 0 (the friction of
# eq. (10)), the accumulator's charge and draw (V0, n of eq. (8)), a break-away from rest
# (the static friction Ts of eq. (10)).
family: identification
machine: pressure_coupling_drive
description: DCM steps, steady-speed grid, coast-down, accumulator phases and break-away

safety:
  speed_limit: 150.0        # rad/s: the brake rises as brake_gain (|w| - limit) above it
  brake_gain: 5.0           # N m per rad/s (also of a segment's speed hold)
  brake_max: 80.0           # N m
  pressure_low: 1.3e+07     # Pa: pump 'band' switches P1 on below 130 bar
  pressure_high: 1.75e+07   # Pa: and off above 175 bar
  pressure_min: 1.05e+07    # Pa: P1 forced on below 105 bar
  pressure_max: 1.9e+07     # Pa: P1 forced off above 190 bar
  torque_gain: 0.1          # V per N m s: integral action of a shaft-torque ramp
  voltage_limit: 3.4        # V: the voltage bound of that ramp

# segments: duration s, u (DCM voltage, V; u_end: a voltage ramp from u to u_end; torque,
# torque_end: a ramp of the measured shaft torque, N m, the voltage starting at u and found by
# integral action), brake (N m) or hold (rad/s, the brake holds the speed), pump (on, off,
# band)
schedule:
  # DCM steps with the speed held near 30 rad/s: inside the dead-zone, up, down, reversed
  - {duration: 1.2, u: 0.2, hold: 30.0, label: dcm_step}
  - {duration: 1.2, u: 0.8, hold: 30.0, label: dcm_step}
  - {duration: 1.2, u: 1.6, hold: 30.0, label: dcm_step}
  - {duration: 1.2, u: 0.5, hold: 30.0, label: dcm_step}
  - {duration: 1.2, u: 2.4, hold: 30.0, label: dcm_step}
  - {duration: 1.2, u: -0.2, hold: 30.0, label: dcm_step}
  - {duration: 1.2, u: -1.2, hold: 30.0, label: dcm_step}
  # steady-speed grid: three displacements by three speeds
  - {duration: 1.6, u: 1.2, hold: 50.0, label: grid}
  - {duration: 1.6, u: 1.2, hold: 90.0, label: grid}
  - {duration: 1.6, u: 1.2, hold: 130.0, label: grid}
  - {duration: 1.6, u: 2.2, hold: 50.0, label: grid}
  - {duration: 1.6, u: 2.2, hold: 90.0, label: grid}
  - {duration: 1.6, u: 2.2, hold: 130.0, label: grid}
  - {duration: 1.6, u: 3.2, hold: 50.0, label: grid}
  - {duration: 1.6, u: 3.2, hold: 90.0, label: grid}
  - {duration: 1.6, u: 3.2, hold: 130.0, label: grid}
  # coast-down at beta = 0
  - {duration: 9.0, u: 0.0, label: coast}
  # accumulator: P1 on with PM2 idle, then off while PM2 motors against the brake, then PM2
  # pumping back (regeneration)
  - {duration: 2.5, u: 0.0, pump: 'on', label: accumulator_charge}
  - {duration: 3.0, u: 2.8, hold: 80.0, pump: 'off', label: accumulator_draw}
  - {duration: 1.6, u: -1.5, pump: 'off', label: regeneration}
  # break-away: braked to rest, then the shaft torque ramped slowly from rest, both ways (Ts
  # of eq. (10))
  - {duration: 4.5, u: 0.0, brake: 80.0, label: stop}
  - {duration: 8.0, u: 0.25, torque: 0.0, torque_end: 5.0, label: break_away}
  - {duration: 1.5, u: 0.0, brake: 80.0, label: stop}
  - {duration: 8.0, u: -0.25, torque: 0.0, torque_end: -5.0, label: break_away}
