"""Golden trajectories of the nominal pneumatic cylinder model, made before its effects library
(branch pneu-ident, on top of commit 584ae79): tests/pneumatic_cylinder/test_pneumatic_effects.py
checks that neutral effects reproduce them bit for bit. Not to be re-run."""
import numpy as np
from hydro_plants.pneumatic_cylinder import PneumaticCylinder, load_pneumatic_params
p = load_pneumatic_params()
rng = np.random.default_rng(11)
u = np.repeat(rng.uniform(-0.4, 0.4, 40), 50)        # 4 s of random valve steps at 500 Hz
f = np.zeros(2000)
f[700:720] = 60.0
sets = [p, p.with_preset('vertical_10.8kg'),
        p.replace(static_friction=95.0, coulomb_friction=28.0, viscous_friction=110.0,
                  max_conductance=1.3e-8, underlap=0.045, spool_bandwidth=0.0)]
m = PneumaticCylinder(sets)
a = m.simulate(u, x0=m.equilibrium(-0.05), f_ext=f)
m1 = PneumaticCylinder(p)
m1.reset(0.1)
steps = []
for i in range(600):
    m1.step_one(0.3 * np.sin(i * 0.02), 20.0 * np.cos(i * 0.05), None if i % 3 else 3.1e-3)
    steps.append(m1.states[0].copy())
np.savez_compressed('tests/data/pneumatic_nominal_reference.npz', u=u, f=f, batch=a[:, ::5],
                    steps=np.array(steps))
print(a.shape, np.ptp(a[:, :, 0], axis=1))
