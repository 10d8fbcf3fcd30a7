# Hydraulic pressure-coupling drive (secondary unit PM2 on an HP accumulator line, on/off
# charging pump P1, flywheel with a hydraulic brake) -- plant parameters. Source: Ahn, Ho & Do,
# "Investigation of speed control of a pressure coupling energy saving hydraulic system",
# FPM 2011 (seed 003); documented in docs/models/pressure_coupling_drive.md. Tags: [S] stated
# in the paper, [A] assumed, with the reason. Units SI; pressures gauge (Pa); displacements in
# m^3/rad (55 cm^3/rev = 8.7535e-6 m^3/rad); speeds in rad/s (1 rpm = 0.10472 rad/s).
model: pressure_coupling_drive

secondary_unit:
  # Dmax of eqs. (1)-(2): the bench's 55 cm^3/rev [S]; the nominal model's "55 cc/rad" is
  # read as a unit slip (docs, section 5)
  max_displacement: 8.753521870054245e-06  # m^3/rad
  # Losses of eqs. (3)-(6): Qloss = Cs dp, Tloss = T0 + Cv |w| + Cf |Ti| [A: chosen so that
  # eta_v ~ 0.95, eta_hm ~ 0.9 at 140 bar, 1000 rpm, half displacement; the paper measures
  # its losses but prints no numbers]
  leakage: 1.5e-12          # m^3/(s Pa), Cs
  loss_torque: 2.0          # N m, T0
  loss_viscous: 0.02        # N m s/rad, Cv
  loss_torque_ratio: 0.03   # Cf

dcm:
  # eq. (7) reduced to first order, tau beta' + beta = (Ksv / Dmax) w_dz, |beta| <= 1
  time_constant: 0.3        # s, tau [S nominal model]
  gain: 2.5745652558983074e-06  # m^3/(rad V), Ksv = Dmax / 3.4 V, full stroke at 3.4 V [A]
  # dead-zone of eq. (14) at the DCM voltage input [A: the paper bounds it only]
  deadzone_positive: 0.3    # V, bp
  deadzone_negative: -0.3   # V, bn
  deadzone_slope: 1.0       # m
  command_range: 10.0       # V, commands beyond +-10 V are clipped [A]

flywheel:
  inertia: 2.5              # kg m^2, J of eq. (11) [S]
  # eq. (10): Tfr = [Tc + (Ts - Tc) exp(-|w|/a)] sgn(w) + C w
  coulomb: 1.0              # N m, Tc [A]
  static: 1.5               # N m, Ts [A]
  stribeck_speed: 0.05      # rad/s, a [A: the paper's "0.001-0.01 m/s" is a linear speed]
  viscous: 0.05             # N m s/rad, C [S nominal model]
  # sgn(w) -> tanh(w / w_eps) in every torque opposing the motion (friction, losses, brake)
  smoothing_speed: 0.01     # rad/s, w_eps (0.1 rpm) [A]

accumulator:
  # eq. (8): p V^n = p0 V0^n, gas pressure = HP line pressure ps
  gas_volume: 0.020         # m^3, V0 = 20 L [S]
  precharge: 1.2e+07        # Pa, p0 = 120 bar [S]
  polytropic_exponent: 1.4  # n (paper: 1..1.4) [A]
  # HP line stiffness once the accumulator has emptied (gas volume above V0): 1.5 GPa oil
  # over 1 L of line [A: not in the paper's model; keeps the pressure finite and falling]
  line_stiffness: 1.5e+12   # Pa/m^3

relief:
  pressure: 2.0e+07         # Pa, setting 200 bar [S]
  conductance: 2.0e-07      # m^3/(s Pa), 0.1 bar override at 2 L/s [A]

lp_line:
  pressure: 5.0e+05         # Pa, pr, held constant by the LP accumulator [A]

pump:
  # P1, constant displacement, on/off: on until ps reaches 150 bar, then off until ps falls
  # to 125 bar (Sect. 4.2) [S]; q1 = eta_v1 D1 n1
  displacement: 8.753521870054245e-06  # m^3/rad, D1 = 55 cm^3/rev [S]
  speed: 151.84364492350667  # rad/s, n1 = 1450 rpm [A]
  volumetric_efficiency: 0.95  # eta_v1 [A]
  off_pressure: 1.5e+07     # Pa, 150 bar [S]
  on_pressure: 1.25e+07     # Pa, 125 bar [S]

sensors:
  adc_bits: 12              # Advantech PCI-1711 A/D [S]; 0 = exact readings
  speed_range: 314.1592653589793  # rad/s, +-3000 rpm [A]
  torque_range: 200.0       # N m, +-200 N m [A]
  pressure_range: 2.5e+07   # Pa, 0..250 bar [A]
  flow_range: 2.0e-03       # m^3/s, +-120 L/min [A]
  speed_noise_std: 0.05     # rad/s [A]
  torque_noise_std: 0.2     # N m [A]
  pressure_noise_std: 2.0e+04  # Pa [A]
  flow_noise_std: 5.0e-06   # m^3/s [A]

initial:
  hp_pressure: 1.4e+07      # Pa, ps at reset [A: the nominal model's 140 bar]
  pump_on: 0                # P1 running at reset [A]

simulation:
  substeps: 8               # RK4 substeps per control period (0.25 ms at 500 Hz)

# Effects of the catalogue (hydro_plants/pressure_coupling_drive/effects.py) are switched on
# in an ``effects:`` section, e.g.
#   effects:
#     dcm_delay: {delay: 0.03}
#     sensor_bias: {torque: 0.5}
# none is on in the paper's model.
