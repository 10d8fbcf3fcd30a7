# SMCN: sliding-mode control on the nonlinear model of the pneumatic cylinder, eqs. (13)-(22).
# Seed 001: Ning & Bone, "Experimental comparison of position tracking control algorithms for
# pneumatic cylinder actuators", IEEE/ASME Trans. Mechatronics, Sect. IV-B and V-A (MODELS.md
# B4). The equivalent control solves U(u_eq, y, pa, pb) = U_hat of (22) by linear
# interpolation in a lookup table of the valve flow functions fa, fb, built offline from the
# nominal plant parameter file (5.8 kg, horizontal: M = 6.5 kg, Cvf = 78 N s/m). Gains as
# SMCL [S], tuned for 5.8 kg horizontal and then left alone.
family: smcn
machine: pneumatic_cylinder
nominal_model:
  params_file: null    # plant parameter file of the model terms (relative to this file);
                       # null = the packaged hydro_plants pneumatic_cylinder.yaml
  preset: horizontal_5.8kg   # the nominal condition the paper designed for [S]
table:                 # offline valve table fa(u, p), fb(u, p) (Sect. IV-B)
  command_points: 101  # grid over u in [-2.5, 2.5] V (0.05 V spacing) [A]
  pressure_points: 121 # grid over p in [0.8 patm, 1.1 ps] (~6 kPa spacing) [A]
gains:
  lam: 70.0            # 1/s [S]
  ks: 0.7              # V [S]
  phi: 4.0             # m/s^2 [S]
limits:
  command_limit: 2.5   # V [S]
