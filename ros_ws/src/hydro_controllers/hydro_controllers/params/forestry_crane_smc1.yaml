family: smc1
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
  k: 40.0
  phi: 1.0
limits:
  gu_min: 50.0
  output_limit: 1.0
