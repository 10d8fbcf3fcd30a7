"""Golden trajectories of the nominal crane model, made with commit 9bc252f (before the effects
library): tests/forestry_crane/test_effects.py checks that neutral effects reproduce them. Not
to be re-run."""
import numpy as np
from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
p = load_crane_params()
rng = np.random.default_rng(7)
u = np.repeat(rng.uniform(-1, 1, 30), 100)          # 3 s of random valve steps
tau = np.zeros(3000)
tau[1000:1010] = 1.5e4
sets = [p, p.with_preset('perturbed'), p.replace(bulk_modulus=0.9e9, coulomb=800.0)]
m = ForestryCrane(sets)
a = m.simulate(u, x0=m.equilibrium(0.4), tau_ext=tau)[:, :, :4]
top = ForestryCrane(p).simulate(np.ones(1500), x0=ForestryCrane(p).equilibrium(1.0))[:, :, :4]
m1 = ForestryCrane(p)
m1.reset(0.2)
steps = []
for i in range(400):
    m1.step_one(0.6 * np.sin(i * 0.02), 300.0 * np.cos(i * 0.05), None if i % 3 else 1.7e-3)
    steps.append(m1.states[0, :4].copy())
np.savez_compressed('tests/data/crane_nominal_reference.npz', u=u, tau=tau, batch=a[:, ::10],
                    top=top[:, ::10], steps=np.array(steps))
print(a.shape, top.shape)
