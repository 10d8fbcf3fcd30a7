# Controller family p of the twin (a test fixture): on each channel it commands, the test
# cylinder's proportional position feedback with velocity feed-forward,
# u = clip(kv v_ref + kp (x_ref - x), -output_limit, output_limit), on the joint that
# channel drives (drives: channel -> joint). Which channels a controller commands is the
# controller node's `channels` parameter (default: both).
family: p
machine: test_twin
gains:
  kp: 40.0          # 1/m
  kv: 4.8           # s/m
  output_limit: 1.0
drives:
  left_valve: left
  right_valve: right
