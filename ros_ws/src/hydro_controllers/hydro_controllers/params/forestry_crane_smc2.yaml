family: smc2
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
  l1: 12.0
  l2: 12.0
  l3: 12.0
  alpha: 10.0
  beta: 5.0
limits:
  gu_min: 50.0
  output_limit: 1.0
