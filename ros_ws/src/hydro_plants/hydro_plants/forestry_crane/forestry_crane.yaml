# Forestry crane inner boom (lift cylinder with regenerative chamber B) -- plant parameters.
# Source: La Hera & Ortiz Morales, "Model-Based Development of Control Systems for Forestry
# Cranes", J. Control Sci. Eng. 2015, 256951 (seed 000); documented in
# docs/models/forestry_crane.md.
# The paper prints no plant numbers: every value below is [A] (assumed, mid-size forwarder
# crane) unless marked [S] (stated in the paper). Units are SI unless named.
model: forestry_crane

links:
  # Link masses and lengths from which th1..th4 of eq. (A2)-(A3) are computed [A]:
  # masses 250/280/180 kg, l2 = 2.8 m, l3 = 3 m give th1 = 6.8e3, th2 = 1.64e3, th3 = 0.99e3,
  # th4 = 2.77e3 (docs/models/forestry_crane.md, section 4.1).
  m2: 250.0          # kg, inner boom
  l2: 2.8            # m, inner boom length (lift joint to outer-boom joint)
  lc2: 1.408         # m, inner boom centre of mass from the lift joint
  m3: 280.0          # kg, outer boom with retracted telescope
  l3: 3.0            # m, outer boom length to the tip with the telescope retracted
  lc3: 1.607         # m, outer boom centre of mass
  m_tip: 180.0       # kg, rotator + grapple at the tip
  telescope_max: 2.0 # m, full telescope opening [A]
  telescope_mass: 90.0  # kg, part of m3 that moves out with the telescope [A]

configuration:
  # Nominal test configuration: outer boom folded at its minimum [S], telescope in, no logs.
  q3: -2.6           # rad, outer-boom joint angle
  telescope: 0.0     # fraction of telescope_max
  payload: 0.0       # kg of logs in the grapple

presets:
  # The paper's perturbed test (Sect. 5, Figs. 11-14) [S]: telescope 70 % of its maximum
  # opening, outer boom at 10 % of its range, 130 kg of logs. Outer-boom range [-2.6, -0.5] rad [A].
  nominal: {q3: -2.6, telescope: 0.0, payload: 0.0}
  perturbed: {q3: -2.39, telescope: 0.7, payload: 130.0}

gravity: 9.81        # m/s^2

cylinder:
  a: 0.40            # m, lift joint to cylinder rod attachment (A6) [A]
  b: 1.10            # m, lift joint to cylinder base attachment [A]
  phi0: 0.90         # rad, angle offset in (A6) [A]
  stroke: 0.57       # m, 0.57 m stroke over q in [-0.4, 1.2] rad [A]
  piston_area: 7.85e-3  # m^2, AA, bore 100 mm [A]
  annulus_area: 5.39e-3 # m^2, AB, rod 56 mm [A]
  dead_volume_a: 1.5e-3 # m^3, VA0, dead volume + hoses of chamber A [A]
  end_stop_stiffness: 2.0e9  # N/m, stiff contact at both stroke ends [A]
  end_stop_damping: 5.0e6    # N s/m, about half of critical for the boom inertia [A]

hydraulics:
  bulk_modulus: 1.2e9        # Pa, effective, oil + hoses [A]
  supply_pressure: 20.0e6    # Pa gauge, working pressure [A]
  tank_pressure: 0.0         # Pa gauge, tank = atmosphere [S]
  relief_pressure: 23.0e6    # Pa gauge, port relief on chamber A [A]
  relief_conductance: 1.0e-9 # m^3/(s Pa), relief valve flow gain above its setting [A]
  vapour_floor: -91.3e3      # Pa gauge (10 kPa absolute): no chamber goes below it [A]
  internal_leakage: 2.0e-13  # m^3/(s Pa), Cil [A]
  external_leakage: 1.0e-14  # m^3/(s Pa), Cel [A]
  chamber_b_capacitance: 1.8e-12  # m^3/Pa, CB = VB/beta, VB ~ 2.2 L [A]
  chamber_b_resistance: 7.0e7     # Pa s/m^3, RB, hose to tank, 0.05 MPa at 0.7 L/s [A]

valve:
  # Orifice law (A14)-(A15): Q = K+- u sqrt(dp); 60 L/min at 35 bar, 15 % asymmetry [A].
  flow_gain_extend: 5.3e-7   # m^3/(s sqrt(Pa)), K+ (u > 0, P -> A)
  flow_gain_retract: 4.5e-7  # m^3/(s sqrt(Pa)), K- (u < 0, A -> T)
  laminar_pressure: 1.0e4    # Pa, below it the orifice law turns laminar (keeps Q defined at dp = 0) [A]

friction:
  # (A4): Ff = Fc sgn q' + dFc + Fv q' + dFv |q'| while moving (zero at rest) [A].
  coulomb: 600.0             # N m, Fc
  coulomb_asymmetry: 100.0   # N m, dFc
  viscous: 3000.0            # N m s/rad, Fv
  viscous_asymmetry: 500.0   # N m s/rad, dFv
  smoothing_speed: 0.002     # rad/s, v_eps of sgn(v) ~ tanh(v / v_eps) [A]

sensors:
  encoder_counts_per_rev: 4000   # [S] 4000 pulses/rev -> 1.57 mrad
  pressure_noise_std: 2.0e4      # Pa, transducer noise (0.2 bar, 0.08 % of 250 bar) [A]
  pressure_range: [-1.0e5, 25.0e6]  # Pa, -1..250 bar (compound range, reads vacuum in B) [A]

initial:
  position: 0.0      # rad, the plant starts at rest at this angle, pressures in equilibrium

simulation:
  substeps: 10       # RK4 substeps per control period (0.1 ms at 1 kHz)

# effects:
#   Terms of the effects library (hydro_plants/effects.py) switched on in addition to the
#   nominal model above, each an extra amount on top of it; an effect not named (or at its
#   neutral value) is off and the model is exactly the nominal one. Names, parameter keys and
#   plausible ranges are validated when the file is loaded. The plant node and the in-process
#   models run with any set switched on, e.g. ("measured" data with hidden effects):
#
#   coulomb_friction:      {torque: 500.0}          # N m, extra Coulomb friction
#   viscous_friction:      {coefficient: 2500.0}    # N m s/rad, extra viscous friction
#   stribeck_friction:     {peak: 400.0, speed: 0.02}   # N m above Coulomb at rest; rad/s
#   friction_asymmetry:    {torque: 250.0}          # N m, more friction lifting, less lowering
#   valve_deadzone:        {width: 0.06}            # no flow for |u| < width (spool overlap)
#   valve_hysteresis:      {width: 0.04}            # full loop width (spool play +-0.02)
#   valve_saturation:      {limit: 0.8}             # largest spool opening (1 = none)
#   valve_asymmetry:       {ratio: -0.15}           # K- scaled by 1 + ratio (slower lowering)
#   internal_leakage:      {coefficient: 1.5e-12}   # m^3/(s Pa), extra A -> B
#   external_leakage:      {coefficient: 5.0e-13}   # m^3/(s Pa), extra A -> outside
#   transport_delay:       {delay: 0.02}            # s, dead time on the valve command
#   sensor_bias:           {offset: 0.01}           # rad, zero offset of the angle reading
#   backlash:              {gap: 0.006}             # rad, play joint -> angle sensor
#   structural_compliance: {compliance: 2.0e-7, damping_ratio: 0.05, inertia_share: 0.3}
#   payload_mass:          {mass: 150.0}            # kg, extra point mass at the tip
