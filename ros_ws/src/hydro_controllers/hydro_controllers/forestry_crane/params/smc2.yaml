# Second-order (super-twisting) SMC (smc2) of the forestry crane boom, (A26)-(A28).
# Seed 000: La Hera & Ortiz Morales, "Model-Based Development of Control Systems for Forestry
# Cranes", J. Control Sci. Eng. 2015; labels (A26-A28): paper eqs. (37)-(40)
# (docs/models/forestry_crane.md). The paper tuned offline and prints no gains; start values [A]
# (l1 = l2 = l3 = 5 1/s, alpha = 3, beta = 5). Values marked [tuned] were tuned in simulation with
# hydro_controllers.closed_loop on the default crane manoeuvre (0.4 rad lift/lower, 10 s), on
# the nominal plant and the 'perturbed' preset (telescope 70 %, outer boom moved, 130 kg logs;
# the controller keeps the nominal model), pressure noise seeds 0 and 1:
#   smc2: l1 = l2 = l3, alpha, beta minimising J = mean(RMSE[mrad] + 0.1 chattering[1/s]). The
#   equivalent-control part already imposes (d/dt + l)^3 error dynamics; larger alpha (10-30)
#   tracks slightly better but raises chattering and the pressure oscillation.
family: smc2
machine: forestry_crane
nominal_model:
  params_file: null     # plant parameter file of the model-based terms (relative to this file);
                        # null = the packaged hydro_plants forestry_crane.yaml (nominal)
  preset: null          # configuration preset of that file; null = as written (nominal)
  friction_smoothing_speed: 0.02  # rad/s, v_eps of the controller's friction signum (plant file:
                        # 0.002); wider so estimator noise near rest does not toggle Coulomb
  quasi_steady_chamber_b: true    # model terms with pB at its quasi-steady value (RB CB = 0.13 ms)
estimator:              # Kalman filter on [q, q', d] driven by the model acceleration (seed Sect. 4)
  acceleration_noise: 0.3   # rad/s^2, std of the model-acceleration input error per period [tuned]
  bias_noise: 1.0           # rad/s^2/sqrt(s), random walk of the unmodelled acceleration [tuned]
  initial_velocity_std: 0.02  # rad/s (controllers start with the boom at rest)
  initial_bias_std: 0.5     # rad/s^2
gains:
  l1: 20.0      # 1/s, roots of the integral surface (A26): c2, c1, c0 = 60, 1200, 8000 [tuned; start 5]
  l2: 20.0
  l3: 20.0
  alpha: 2.0    # rad^0.5/s^2 (s in rad/s^2), gain of |s|^(1/2) sgn s (A28) [tuned; start 3]
  beta: 1.0     # rad/s^4, gain of Int sgn s (A28) [tuned; start 5]
limits:
  gu_min: 50.0          # rad/s^3, floor of gu (nominal gu: ~1500 raising, ~500 lowering)
  output_limit: 1.0     # valve command clip
  integral_limit: 0.005   # rad s, bound on Int e (c0 * 0.005 = 40 rad/s^2 of s)
  twisting_limit: 2000.0  # rad/s^3, bound on beta Int sgn s
