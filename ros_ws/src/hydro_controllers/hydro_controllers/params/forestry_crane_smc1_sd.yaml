family: smc1_sd
machine: forestry_crane
nominal_model:
  params_file: null
  preset: null
  friction_smoothing_speed: 0.02
  quasi_steady_chamber_b: true
estimator:
  acceleration_noise: 0.3
  bias_noise: 1.0
gains:
  lam: 10.0
  k: 20.0
  delta: 0.1
  phi: 0.01
limits:
  gu_min: 50.0
  output_limit: 1.0
