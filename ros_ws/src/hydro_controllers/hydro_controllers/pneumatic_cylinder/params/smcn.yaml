# SMCN: sliding-mode control on the nonlinear model of the pneumatic cylinder, eqs. (13)-(22).
# Seed 001: Ning & Bone, "Experimental comparison of position tracking control algorithms for
# pneumatic cylinder actuators", IEEE/ASME Trans. Mechatronics 2007, Sect. IV-B and V-A (labels
# (B15)-(B19) of docs/models/pneumatic_cylinder.md). The equivalent control solves
# U(u_eq, y, pa, pb) = U_hat of (22) by linear interpolation in a lookup table of the valve flow
# functions fa, fb, built offline from the nominal plant parameter file (5.8 kg, horizontal:
# M = 6.5 kg, Cvf = 78 N s/m). Gains as SMCL [S], tuned for 5.8 kg horizontal and then left
# alone.
family: smcn
machine: pneumatic_cylinder
nominal_model:
  params_file: null    # plant parameter file of the model terms (relative to this file);
                       # null = the packaged hydro_plants pneumatic_cylinder.yaml
  preset: horizontal_5.8kg   # the nominal condition the paper designed for [S]
table:                 # offline valve table fa(u, p), fb(u, p) (Sect. IV-B)
  command_points: 101  # grid over u in [-2.5, 2.5] V (0.05 V spacing) [A]
  pressure_points: 121 # grid over p in [0.8 patm, 1.1 ps] (~6 kPa spacing) [A]
  # The rig's table came from valve functions FITTED to experiments (the paper's ref. [8]),
  # not from the valve itself, so it carries the identification's error. Emulated here: a
  # static flow test of the nominal valve (hydro_plants.pneumatic_cylinder.valve.
  # FlowIdentification) whose readings are off and scatter as a flow meter's do, then the
  # valve form (B8)-(B9) fitted to them (Cmax, underlap, critical ratio); the table is built
  # from the fitted constants. null = an exact table of the nominal valve.
  identification:
    command_step: 0.25     # V between the tested commands (21 points over +-2.5 V) [A]
    pressure_levels: 7     # chamber pressures tested, 1.3 atm .. 0.95 ps [A]
    flow_gain_error: 0.03  # systematic error of the flow readings: a 3 % of reading
                           # calibration error, the accuracy class of a laboratory mass flow
                           # meter [A]
    flow_noise_std: 0.02   # random scatter of one reading, relative (repeatability) [A]
    seed: 0                # the scatter's draw (one identification, fixed)
gains:
  lam: 70.0            # 1/s [S]
  ks: 0.7              # V [S]
  phi: 4.0             # m/s^2 [S]
limits:
  command_limit: 2.5   # V [S]
