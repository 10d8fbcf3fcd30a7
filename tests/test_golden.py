"""The crane and the pneumatic cylinder keep every figure through the plug-in move: plant
adapters, the in-process lockstep loop of every controller family and the identification
models' conditioning and window simulations, recomputed through the plug-in registry, equal
the golden runs recorded before the move (tests/data/make_plugin_golden.py, commit 684c5d7)
to 1e-12."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hydro_controllers.registry import families, make_controller
from hydro_controllers.trajectories import default_trajectory
from hydro_identification.models import ident_model
from hydro_plants.machines import make_adapter
from hydro_scenarios.inprocess import run_lockstep

GOLDEN = np.load(Path(__file__).parent / 'data' / 'plugin_golden.npz')


def same(tag: str, value) -> None:
    ref = GOLDEN[tag]
    got = np.asarray(value)
    assert got.shape == ref.shape, tag
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12, err_msg=tag)


def adapter_run(machine, rate, preset, load, u_scale, n=1500):
    """As make_plugin_golden.py steps an adapter (the plant node's calls, every 7th period
    a realtime step of 1.3 periods)."""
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


@pytest.mark.parametrize('machine, rate, preset, load, scale', [
    ('forestry_crane', 1000.0, None, 'step:torque=-3000,start=0.5', 1.0),
    ('forestry_crane', 1000.0, 'perturbed', None, 0.6),
    ('pneumatic_cylinder', 500.0, 'horizontal_5.8kg', None, 2.0)])
def test_plant_adapters_are_unchanged(machine, rate, preset, load, scale):
    tag = f'adapter/{machine}/{preset}'
    u, rows, press, true = adapter_run(machine, rate, preset, load, scale)
    same(tag + '/u', u)
    same(tag + '/meas', rows)
    same(tag + '/pressures', press)
    same(tag + '/true', true)


@pytest.mark.parametrize('machine, rate', [('forestry_crane', 1000.0),
                                           ('pneumatic_cylinder', 500.0)])
def test_every_family_closes_the_loop_as_before(machine, rate):
    fams = families(machine)
    recorded = sorted({k.split('/')[2] for k in GOLDEN.files if k.startswith(f'loop/{machine}/')})
    assert sorted(fams) == recorded
    for fam in fams:
        a = make_adapter(machine, params_file=None, preset=None, control_period=1.0 / rate,
                         seed=5, load=None, sensor_noise=True)
        ctrl = make_controller(fam, machine=machine, control_period=1.0 / rate)
        run = run_lockstep(a, ctrl, default_trajectory(machine), 2.0, rate, diagnostics=True)
        keys = sorted(k.split('/', 3)[3] for k in GOLDEN.files
                      if k.startswith(f'loop/{machine}/{fam}/'))
        assert sorted(run) == keys, fam
        for key in keys:
            same(f'loop/{machine}/{fam}/{key}', run[key])


@pytest.mark.parametrize('machine, rate', [('forestry_crane', 1000.0),
                                           ('pneumatic_cylinder', 500.0)])
def test_identification_models_condition_and_simulate_as_before(machine, rate):
    model = ident_model(machine)
    params = model.load_params(None)
    u, rows, press, _ = adapter_run(machine, rate, None, None,
                                    1.0 if machine == 'forestry_crane' else 2.0, n=3000)
    names = sorted(make_adapter(machine, params_file=None, preset=None, control_period=1e-3,
                                seed=0).interface.pressures)
    values = {'position': rows[:, 0], 'command': u,
              'chamber_a_pressure': press[:, names.index('chamber_a')],
              'chamber_b_pressure': press[:, names.index('chamber_b')]}
    cond = model.condition(SimpleNamespace(period=1.0 / rate, values=values), params)
    keys = [k.split('/', 3)[3] for k in GOLDEN.files if k.startswith(f'ident/{machine}/cond/')]
    assert keys
    for key in keys:
        same(f'ident/{machine}/cond/{key}', cond[key])
    sim = model.simulator(params, cond, 1.0 / rate, 1.0, burn_in_s=0.1)
    names_oe = sorted(model.oe_defaults)
    nominal = np.array([model.param_value(params, n) for n in names_oe])
    out = sim.simulate(names_oe, np.vstack([nominal, nominal * 1.1]))
    keys = [k.split('/', 3)[3] for k in GOLDEN.files if k.startswith(f'ident/{machine}/sim/')]
    assert sorted(out) == sorted(keys)
    for key in keys:
        same(f'ident/{machine}/sim/{key}', out[key])
