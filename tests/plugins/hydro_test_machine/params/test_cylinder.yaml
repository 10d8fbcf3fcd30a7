# test_cylinder: a mass on a vertical single-acting hydraulic cylinder. A test fixture of the
# plug-in registry (round numbers, not a machine from the literature); the equations are in
# the docstring of tests/plugins/hydro_test_machine/__init__.py. SI units, pressures gauge.
machine: test_cylinder
mass: 20.0                      # kg, rod + piston + load
piston_area: 2.0e-4             # m^2
stroke: 0.3                     # m
dead_volume: 5.0e-5             # m^3, chamber + hose at x = 0
bulk_modulus: 1.0e9             # Pa, effective (oil and hose)
supply_pressure: 5.0e6          # Pa
valve_gain: 3.0e-8              # m^3/(s sqrt(Pa)), flow gain at full opening
laminar_pressure: 1.0e5         # Pa, laminar orifice flow below this pressure drop
gravity: 9.81                   # m/s^2, along -x
spring_rate: 2000.0             # N/m, return spring (free at x = 0)
viscous_friction: 800.0         # N s/m
friction_smoothing_speed: 5.0e-3  # m/s, v_eps of tanh(v / v_eps)
end_stop_stiffness: 1.0e7       # N/m
end_stop_damping: 1.0e4         # N s/m
initial_position: 0.05          # m, at rest
encoder_resolution: 1.0e-5      # m (10 um counts, floored)
pressure_noise_std: 2.0e4       # Pa
substeps: 8                     # RK4 steps per control period (200 Hz: 0.625 ms)
# effects (hydro_test_machine.effects), none in the nominal model, e.g.
# effects: {coulomb_friction: {force: 40.0}}
effects: {}
presets:
  heavy: {mass: 30.0}           # a heavier load on the rod
