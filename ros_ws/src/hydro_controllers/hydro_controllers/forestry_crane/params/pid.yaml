# PID on the boom lift angle of the forestry crane (baseline for the sliding-mode families).
# u = kp e + ki Int e + kd s/(1 + Tf s) e, e = q_d - q (rad), u = valve spool in [-1, 1].
# Seed 000 gives no PID; gains tuned in simulation (hydro_controllers.closed_loop, default
# manoeuvre, nominal and perturbed plant): best RMSE while the chamber-A pressure oscillation
# above 2 Hz stays moderate -- larger kp (20-40 1/rad) tracks better but rings the ~6 Hz
# hydraulic mode (pressure oscillation 1-2 MPa on the perturbed plant).
family: pid
machine: forestry_crane
gains:
  kp: 10.0                 # 1/rad, valve command per rad of error [tuned]
  ki: 40.0                 # 1/(rad s) [tuned]
  kd: 0.0                  # s/rad, derivative adds only encoder noise here [tuned]
  derivative_filter: 0.02  # s, Tf of the derivative low-pass (20 control periods)
  integral_limit: 0.05     # rad s, bound on Int e (anti-windup; ki * 0.05 = 2 > full command)
  output_limit: 1.0        # valve command clip
