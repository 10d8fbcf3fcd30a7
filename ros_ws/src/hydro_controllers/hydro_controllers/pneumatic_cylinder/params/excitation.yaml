# Identification experiment for the pneumatic cylinder (seed 001 rig): periodic valve inputs
# (hydro_controllers.excitation.PeriodicExcitation) in V, with a weak proportional pull in V/m
# towards a centre that sweeps +-50 mm about mid-stroke, so the slide stays well inside its
# +-0.3 m stroke. Open-loop sines on the valve of an open-centre pneumatic cylinder make it
# stick and slip at every reversal (break-away, Coulomb and viscous friction all show) and
# cross the valve's underlap (|u| < 0.075 V) as well as its larger openings (flow capacity).
# The 700 L/min valve moves the 6.5 kg slide at up to ~0.6 m/s with these inputs.
family: excitation
centre: 0.0          # m
sweep: 0.05          # m
kp: 3.0              # V/m
offset: 0.0          # V
schedule:            # amplitude V, frequency Hz, duration s (repeats)
  - {amplitude: 0.15, frequency: 0.5, duration: 4.0}
  - {amplitude: 0.30, frequency: 1.0, duration: 4.0}
  - {amplitude: 0.08, frequency: 0.25, duration: 4.0}
