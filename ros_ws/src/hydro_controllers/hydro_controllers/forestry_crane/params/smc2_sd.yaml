# Second-order SMC with state-dependent gains (smc2_sd) of the forestry crane boom, (A29).
# Seed 000: La Hera & Ortiz Morales, "Model-Based Development of Control Systems for Forestry
# Cranes", J. Control Sci. Eng. 2015; labels (A26-A29): paper eqs. (37)-(40), (48)
# (docs/models/forestry_crane.md). The paper tuned offline and prints no gains; start values [A]
# (l = 5 1/s, alpha = 3, beta = 5). Values marked [tuned] were tuned in simulation with
# hydro_controllers.closed_loop on the default crane manoeuvre (0.4 rad lift/lower, 10 s), on
# the nominal plant and the 'perturbed' preset (telescope 70 %, outer boom moved, 130 kg logs;
# the controller keeps the nominal model), pressure noise seeds 0 and 1:
#   smc2_sd: same surface as smc2; among genuinely state-dependent gain sets (alpha1 or
#   beta1 > 0), the one with the least chattering whose RMSE stays within 10 % of smc2's.
#   alpha1 > 0 only added chattering (s is noise-dominated near the surface: alpha1 = 2, 5
#   gave +4 %, +18 %), so the pick keeps alpha1 = 0 and makes beta state-dependent. Without
#   the restriction the rule would pick alpha1 = beta1 = 0, i.e. smc2 with alpha = 0.5.
family: smc2_sd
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
  l1: 20.0      # 1/s, as smc2 [tuned]
  l2: 20.0
  l3: 20.0
  alpha0: 0.5   # constant part of alpha = alpha0 + alpha1 |s| (A29) [tuned]
  alpha1: 0.0   # per unit |s| [tuned: > 0 only added chattering]
  beta0: 1.0    # rad/s^4, constant part of beta = beta0 + beta1 |s| [as smc2]
  beta1: 2.0    # 1/s^2, per unit |s| [tuned]
limits:
  gu_min: 50.0          # rad/s^3, floor of gu (nominal gu: ~1500 raising, ~500 lowering)
  output_limit: 1.0     # valve command clip
  integral_limit: 0.005   # rad s, bound on Int e
  twisting_limit: 2000.0  # rad/s^3, bound on Int beta sgn s
