# Identification experiment of the test cylinder (a test fixture): sines on the valve (u,
# normalised) around a slowly moving centre (m), with a weak position pull (1/m) keeping the
# rod inside its stroke (hydro_controllers.excitation.PeriodicExcitation).
centre: 0.15
sweep: 0.05
kp: 4.0
offset: 0.0
schedule:
  - {amplitude: 0.3, frequency: 0.6, duration: 3.0}
  - {amplitude: 0.6, frequency: 1.0, duration: 3.0}
  - {amplitude: 0.8, frequency: 0.4, duration: 3.0}
  - {amplitude: 0.4, frequency: 2.0, duration: 3.0}
