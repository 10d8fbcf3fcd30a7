# Controller family p of the test cylinder (a test fixture): proportional position feedback
# with velocity feed-forward, u = clip(kv v_ref + kp (x_ref - x), -output_limit, output_limit).
family: p
machine: test_cylinder
gains:
  kp: 40.0          # 1/m: a full valve opening per 25 mm of position error
  kv: 4.8           # s/m: 1 / rod speed per unit opening (about 0.21 m/s while moving,
                    # against the viscous force)
  output_limit: 1.0
