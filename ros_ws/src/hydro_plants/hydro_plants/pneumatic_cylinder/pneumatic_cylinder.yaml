# Pneumatic rodless cylinder servo (Festo DGPL-25-600 + MPYE-5-1/8 open-centre valve) --
# plant parameters. Source: Ning & Bone, "Experimental comparison of position tracking control
# algorithms for pneumatic cylinder actuators", IEEE/ASME Trans. Mechatronics 12(5), 2007
# (seed 001); documented in docs/models/pneumatic_cylinder.md. Tags: [S] stated in the paper,
# [R] reconstructed (the paper's own valve functions, its ref. [8], were not available), [A]
# assumed, with the reason.
# Units SI; pressures ABSOLUTE (Pa) unless named gauge.
model: pneumatic_cylinder

configuration:
  payload: 5.8            # kg, nominal payload [S]
  orientation: horizontal # horizontal: F_l = 0; vertical: F_l = -M g (gravity towards -y) [S]

presets:
  # The paper's six test conditions (Tables I-VI) [S]
  nominal: {payload: 5.8, orientation: horizontal}
  horizontal_5.8kg: {payload: 5.8, orientation: horizontal}     # Table I
  horizontal_10.8kg: {payload: 10.8, orientation: horizontal}   # Table II
  horizontal_1.9kg: {payload: 1.9, orientation: horizontal}     # Table III
  vertical_5.8kg: {payload: 5.8, orientation: vertical}         # Table IV
  vertical_10.8kg: {payload: 10.8, orientation: vertical}       # Table V
  vertical_1.9kg: {payload: 1.9, orientation: vertical}         # Table VI

gravity: 9.81             # m/s^2

cylinder:
  bore: 0.025             # m, 25 mm bore -> Aa = Ab = 4.909e-4 m^2 (rodless) [S]
  stroke: 0.6             # m, 600 mm; y = 0 at mid-stroke, end stops at +-0.3 m [S]/[A origin]
  dead_length_a: 0.02     # m, dead volume of chamber A over the piston area: ya0 = 0.32 m [A]
  dead_length_b: 0.02     # m, the same for chamber B: yb0 = 0.32 m [A]
  carriage_mass: 0.7      # kg, slide table + piston: M = payload + 0.7 (6.5 kg nominal) [A]
  end_stop_stiffness: 1.0e7  # N/m, stroke-end contact (0.1 mm per kN) [A]
  end_stop_damping: 5.0e3    # N s/m, about half of critical for 2.6 kg on that contact [A]

gas:
  heat_ratio: 1.4         # K of eqs. (3)-(4) [S]
  gas_constant: 287.0     # J/(kg K) [S]
  temperature: 293.0      # K, air (and chamber) temperature [S]
  atmosphere: 101325.0    # Pa abs, exhaust pressure [S: standard atmosphere]
  supply_gauge: 0.65e6    # Pa gauge, "regulated to 0.65 MPa" [S]; read as gauge -> 0.751 MPa abs [A]
  pressure_floor: 1.0e3   # Pa abs, numerical floor of the chamber pressures [A]

valve:
  # ISO 6358 sonic-conductance form with an open-centre underlap, (B8)-(B9) of
  # docs/models/pneumatic_cylinder.md [R];
  # the paper's fitted functions (its ref. [8]) are not available. The values are chosen for a
  # ~700 L/min (ANR) valve like the MPYE-5-1/8 and give, through (B11), n0 = 889, d1 = 386,
  # d2 = 12.9 against the paper's 926.8 / 405.8 / 17.27 (null pressure 0.569 MPa abs) [A].
  command_range: 2.5      # V, |u| of a fully open spool (u = +-2.5 V -> 0..10 V) [S]
  max_conductance: 1.5e-8 # m^3/(s Pa), Cmax of each metering edge [A]
  underlap: 0.03          # xi0, open-centre underlap (fraction of spool stroke) [A]
  critical_ratio: 0.30    # b, critical pressure ratio [A]
  reference_density: 1.185    # kg/m^3, rho0 at ISO 8778 reference conditions [A]
  reference_temperature: 293.0  # K, T0 [A]
  laminar_ratio: 0.995    # above this pressure ratio phi falls linearly to 0 (finite slope) [A]
  # Spool dynamics: not in the paper's model ("the bandwidth of a proportional valve is usually
  # over 100 Hz (120 Hz for our valve)", Sect. III) but part of the rig: a first-order lag of
  # this bandwidth between u and the spool; 0 = none (the paper's model) [S: 120 Hz].
  spool_bandwidth: 120.0

# Effects of the paper's rig outside eqs. (1)-(7): the valve command chain (valve_command)
# and pre-sliding (friction.presliding_stiffness), applied by the plant adapter
# (hydro_plants.machines) when true. Off here: this file is the nominal model, the one the
# identification and diagnosis tools know and compare recordings with (switched on, their
# null case would find the effects "missing"). The Tables I-VI scenario's rig switches them on
# (hydro_scenarios.pneumatic), as does scenarios/pneumatic_tracking.py --rig-effects.
rig_effects: false

valve_command:
  # The rig between the controller's u and the spool, left out of eqs. (1)-(2) (the paper
  # neglects the spool, Sect. III). Read by the plant adapter (hydro_plants.machines) through
  # hydro_plants.pneumatic_cylinder.valve.ValveCommandChain when rig_effects is true; 0 = off.
  # Spool hysteresis, fraction of the full spool stroke, as a play element: the MPYE data
  # sheet's maximum, 0.4 % (proportional-solenoid hysteresis and spool friction) [A: data-sheet
  # maximum as the worst case; the rig's own valve was not characterised in the paper].
  hysteresis: 0.004
  # Resolution of the PC's analogue output over the valve's 0-10 V (u = +-2.5 V through the
  # preamp, Sect. II): 12 bits -> 1.2 mV of u [A: the usual converter of a PC I/O board of the
  # paper's time; the board is not named].
  dac_bits: 12
  # White electrical noise at the valve input (converter, preamp, cable pick-up), in V of u:
  # 1 mV (2 mV at the 0-10 V valve input, 0.02 % of its span) [A: a quiet laboratory set-up].
  electrical_noise_std: 1.0e-3
  # Sampling instant -> new command at the valve: reading the encoder counter and two A/D
  # channels, computing the law and writing the D/A on a Pentium PC in C (Sect. II); the old
  # command is held meanwhile [A: 0.1 ms, a few ISA-bus conversions and accesses].
  output_latency: 1.0e-4

friction:
  # Eq. (6) with Karnopp band; experimentally determined for 5.8 kg, horizontal [S]
  static: 83.0            # N, Fsf, stick-slip (break-away) force [S]
  coulomb: 34.0           # N, Fcf [S]
  viscous: 78.0           # N s/m, Cvf [S]
  stick_velocity: 1.0e-4  # m/s, Karnopp band: |y'| below counts as rest [A]
  # Stribeck velocity vs: 0 = eq. (6), the friction drops from static to Coulomb the instant
  # the slide breaks away; > 0: the sliding friction falls from the break-away level to the
  # Coulomb level with speed, Fc + (Fs - Fc) exp(-(v/vs)^2) (Stribeck curve). Not in the
  # paper's model; see README "Tables I-VI" for what it does to the tables.
  stribeck_velocity: 0.0
  # Pre-sliding: eq. (6) makes a stuck slide rigid, but the elastomer piston and band seals
  # of the rodless cylinder and the slide's guide deflect elastically under the friction
  # force before gross sliding (Dahl; LuGre's bristles). The encoder reads the payload,
  # displaced by (Fr - Cvf y') / sigma0 from the friction contact (hydro_plants.machines,
  # quasi-static). sigma0 = Fsf / 20 um: a break-away displacement of 20 um, two encoder
  # counts [A: elastomer-sealed cylinders show pre-sliding displacements of some 10 to 100 um,
  # hard rolling guides a few um; the paper gives none]. 0 = rigid stick.
  presliding_stiffness: 4.15e6   # N/m, sigma0
  # The paper found the linear slide's friction lower when vertical (Sect. V-B), enough to
  # outweigh gravity (its 0.5 Hz sine RMSE fell 18 % / 8 %), but gives no number: all three
  # terms are scaled by this factor in the vertical orientation, a moderate 20 % drop [A].
  vertical_scale: 0.8
  # Relative std of a per-run friction factor drawn from the plant's seed (the paper's
  # explanation of its test-to-test spread). 0 = the nominal friction every run; the Tables
  # I-VI scenario sets it (see scenarios/pneumatic_tables.py).
  test_to_test_std: 0.0

sensors:
  encoder_resolution: 1.0e-5   # m, 0.01 mm linear incremental encoder (quantised) [S]
  pressure_noise_std: 1.0e3    # Pa, Omega PX139-100D4V white noise (low-cost sensor) [A]
  pressure_range: [101325.0, 790801.0]  # Pa abs: 0-100 psi gauge [S: model 100D]

initial:
  position: 0.0           # m, mid-stroke

simulation:
  substeps: 10            # RK4 substeps per control period (0.2 ms at 500 Hz)
