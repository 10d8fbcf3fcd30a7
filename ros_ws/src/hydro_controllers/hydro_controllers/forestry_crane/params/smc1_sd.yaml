# First-order SMC with state-dependent switching gain (smc1_sd) of the forestry crane boom, (A25).
# Seed 000: La Hera & Ortiz Morales, "Model-Based Development of Control Systems for Forestry
# Cranes", J. Control Sci. Eng. 2015; labels (A20-A23, A25): paper eqs. (28)-(35), (47)
# (docs/models/forestry_crane.md). The paper tuned offline and prints no gains; start values [A]
# (lam = 6 1/s, k = 5 1/s, delta = 0.1 rad/s^3). Values marked [tuned] were tuned in simulation with
# hydro_controllers.closed_loop on the default crane manoeuvre (0.4 rad lift/lower, 10 s), on
# the nominal plant and the 'perturbed' preset (telescope 70 %, outer boom moved, 130 kg logs;
# the controller keeps the nominal model), pressure noise seeds 0 and 1:
#   smc1_sd: same lam as smc1; k, delta with the least chattering whose RMSE stays within 10 %
#   of smc1's (the paper's claim: less chattering at similar tracking). phi only smooths sgn.
family: smc1_sd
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
  lam: 18.0     # 1/s, as smc1 [tuned; start 6]
  k: 15.0       # 1/s, gain of k|s| in (k|s| + delta) sgn s (A25) [tuned; start 5]
  delta: 0.1    # rad/s^3, small constant switching gain [start value]
  phi: 0.01     # rad/s^2, sgn smoothed as sat(s/phi) (numerical only)
limits:
  gu_min: 50.0          # rad/s^3, floor of gu (nominal gu: ~1500 raising, ~500 lowering)
  output_limit: 1.0     # valve command clip
