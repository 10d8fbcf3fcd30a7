"""Golden runs recorded before a machine became a plug-in (made with commit 684c5d7, before
the move; not to be re-run): plant adapters stepped as the plant node steps them, closed loops
as the in-process lockstep loop runs them, and the identification models' conditioning and
window simulations, for the forestry crane and the pneumatic cylinder.
tests/test_golden.py recomputes each through the plug-in registry and checks every array
(equal to 1e-12). Run from the repository root: python tests/data/make_plugin_golden.py"""
from types import SimpleNamespace

import numpy as np

from hydro_controllers.registry import make_controller
from hydro_controllers.trajectories import default_trajectory
from hydro_identification.models import ident_model
from hydro_plants.machines import make_adapter
from hydro_scenarios.inprocess import run_lockstep

out = {}


def adapter_run(machine, rate, preset, load, u_scale, n=1500):
    a = make_adapter(machine, params_file=None, preset=preset, control_period=1.0 / rate,
                     seed=3, load=load, sensor_noise=True)
    rng = np.random.default_rng(11)
    u = np.repeat(rng.uniform(-u_scale, u_scale, n // 50), 50)
    rows, press, true = [], [], []
    for k in range(n):
        m = a.measure(k * int(1e9 / rate))
        rows.append([*m.position, *m.effort, *m.torque])
        press.append([m.pressures[p] for p in sorted(m.pressures)])
        true.append(list(a.true_state().values()))
        a.step(k / rate, [u[k]], None if k % 7 else 1.3 / rate)
    return u, np.array(rows), np.array(press), np.array(true)


for machine, rate, preset, load, scale in (
        ('forestry_crane', 1000.0, None, 'step:torque=-3000,start=0.5', 1.0),
        ('forestry_crane', 1000.0, 'perturbed', None, 0.6),
        ('pneumatic_cylinder', 500.0, 'horizontal_5.8kg', None, 2.0)):
    tag = f'adapter/{machine}/{preset}'
    u, rows, press, true = adapter_run(machine, rate, preset, load, scale)
    out[tag + '/u'], out[tag + '/meas'] = u, rows
    out[tag + '/pressures'], out[tag + '/true'] = press, true

for machine, rate, families in (('forestry_crane', 1000.0, ('pid', 'smc1', 'smc1_sd', 'smc2',
                                                             'smc2_sd')),
                                ('pneumatic_cylinder', 500.0, ('smcl', 'smcn'))):
    for fam in families:
        a = make_adapter(machine, params_file=None, preset=None, control_period=1.0 / rate,
                         seed=5, load=None, sensor_noise=True)
        ctrl = make_controller(fam, machine=machine, control_period=1.0 / rate)
        run = run_lockstep(a, ctrl, default_trajectory(machine), 2.0, rate, diagnostics=True)
        for key, v in run.items():
            out[f'loop/{machine}/{fam}/{key}'] = np.asarray(v)

for machine, rate in (('forestry_crane', 1000.0), ('pneumatic_cylinder', 500.0)):
    model = ident_model(machine)
    params = model.load_params(None)
    u, rows, press, true = adapter_run(machine, rate, None, None,
                                       1.0 if machine == 'forestry_crane' else 2.0, n=3000)
    names = sorted(make_adapter(machine, params_file=None, preset=None, control_period=1e-3,
                                seed=0).interface.pressures)
    values = {'position': rows[:, 0], 'command': u,
              'chamber_a_pressure': press[:, names.index('chamber_a')],
              'chamber_b_pressure': press[:, names.index('chamber_b')]}
    uni = SimpleNamespace(period=1.0 / rate, values=values)
    cond = model.condition(uni, params)
    for key, v in cond.items():
        out[f'ident/{machine}/cond/{key}'] = np.asarray(v)
    sim = model.simulator(params, cond, 1.0 / rate, 1.0, burn_in_s=0.1)
    names_oe = sorted(model.oe_defaults)
    nominal = np.array([model.param_value(params, n) for n in names_oe])
    vals = np.vstack([nominal, nominal * 1.1])
    for key, v in sim.simulate(names_oe, vals).items():
        out[f'ident/{machine}/sim/{key}'] = np.asarray(v)

np.savez_compressed('tests/data/plugin_golden.npz', **out)
print(len(out), 'arrays')
