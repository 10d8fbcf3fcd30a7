# SMCL: sliding-mode control on the linearised model of the pneumatic cylinder, eqs. (8)-(12).
# Seed 001: Ning & Bone, "Experimental comparison of position tracking control algorithms for
# pneumatic cylinder actuators", IEEE/ASME Trans. Mechatronics 2007, Sect. IV-A and V-A (labels
# (B12)-(B14) of docs/models/pneumatic_cylinder.md). Every value is the paper's [S]: the linear
# model for the nominal 5.8 kg payload, and the gains tuned manually for 5.8 kg, horizontal
# motion, then left alone for every other payload and the vertical orientation. Velocity and
# acceleration by backward differences of the 0.01 mm encoder at the control rate (Sect. II).
family: smcl
machine: pneumatic_cylinder
linear_model:          # y''' = -d2 y'' - d1 y' + n0 u  (8)
  n0: 926.8            # m/(s^3 V) [S]
  d1: 405.8            # 1/s^2 [S]
  d2: 17.27            # 1/s [S]
gains:
  lam: 70.0            # 1/s, lambda of the surface (9) [S]
  ks: 0.7              # V, switching gain of (11) [S]
  phi: 4.0             # m/s^2, boundary layer of sat(S/phi) (11); leaves chatter on purpose
                       # (it dithers against stick-slip, Sect. V-A) [S]
limits:
  command_limit: 2.5   # V, the valve input range +-2.5 V [S]
