"""A machine that no generic module knows, run through every generic tool: the plug-in shape.

The machine is ``test_cylinder`` (``tests/plugins/hydro_test_machine``): a mass on a vertical
single-acting hydraulic cylinder, a **test fixture, not a model from the literature** (its
equations are in the package docstring). It is registered only by the checked-in metadata
``tests/plugins/hydro_test_machine-0.1.dist-info/entry_points.txt`` -- a machine
(``hydro.machines``), its controller family ``p`` (``hydro.controller_families``) and its
identification model (``hydro.identification_models``) -- and is found only while
``tests/plugins`` is on the path: the tests here put it there (``sys.path`` for this process,
``PYTHONPATH`` for the node processes and ``hydro-identify``) and take it away again, so the
rest of the suite sees exactly the installed machines.

1. unit (no ROS): the plant adapter and the batch kernel agree, the Coulomb friction effect
   at its neutral value is the nominal model bit for bit, RK4 converges, the parameter file
   is checked field by field, and the registry lists the plug-in with the path and not
   without it;
2. graph: the plant, reference, controller (family ``p``) and recorder nodes run the machine
   closed loop in lockstep over real DDS and give the very samples of the in-process loop;
3. identification: ``hydro-identify fit`` recovers a valve gain 25 % off the nominal from a
   recording of the node graph, and ``hydro-identify diagnose`` names and sizes a Coulomb
   friction the nominal model lacks.
"""
from __future__ import annotations

import contextlib
import importlib
import importlib.util
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from hydro_msgs_py import plugins
from hydro_scenarios.runs import run_machine

ROOT = Path(__file__).resolve().parents[1]
PLUGINS = ROOT / 'tests' / 'plugins'
PACKAGE = 'hydro_test_machine'
MACHINE = 'test_cylinder'
RATE = 200.0
PERIOD = 1.0 / RATE
PY = sys.executable

# the "real" machine of the calibration: the valve passes 25 % more than the nominal file says
TRUE_VALVE_GAIN = 3.75e-8
NOMINAL_VALVE_GAIN = 3.0e-8
# the "real" machine of the diagnosis: seal friction the nominal model does not have
HIDDEN_COULOMB = 40.0
# a manoeuvre of moves of several sizes and speeds for the calibration record (15 s)
RICH_TRAJECTORY = {'type': 'cycloidal', 'start': 0.05, 't0': 0.5, 'segments': [
    [0.15, 2.0, 1.0], [-0.1, 1.2, 0.8], [0.15, 1.5, 1.0], [-0.2, 2.5, 1.0], [0.1, 1.0, 0.5],
    [-0.05, 0.8, 0.7]]}


# --- the plug-in on and off the path -----------------------------------------------------------

def _plugin_modules() -> list[str]:
    return [m for m in sys.modules if m == PACKAGE or m.startswith(PACKAGE + '.')]


@contextlib.contextmanager
def plugin_on_path():
    """tests/plugins on sys.path and in PYTHONPATH (inherited by child processes), the
    registry's cache cleared on the way in and out."""
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(PLUGINS))
        old = os.environ.get('PYTHONPATH', '')
        mp.setenv('PYTHONPATH', os.pathsep.join(filter(None, [str(PLUGINS), old])))
        plugins.clear_cache()
        try:
            yield
        finally:
            plugins.clear_cache()
    plugins.clear_cache()


@pytest.fixture
def plugin():
    with plugin_on_path():
        yield


@pytest.fixture(scope='module')
def plugin_graph():
    """The path for the whole module's graph and identification runs."""
    with plugin_on_path():
        yield


def mod(name: str):
    """A module of the plug-in package (call with the path set)."""
    return importlib.import_module(f'{PACKAGE}.{name}')


# --- 1. unit ---------------------------------------------------------------------------------

def test_registry_lists_the_plugin_with_the_path(plugin):
    assert MACHINE in plugins.machine_names()
    m = plugins.machine(MACHINE)
    assert m.interface == mod('interface').INTERFACE
    assert m.interface.namespace == '/test_cylinder' and m.interface.control_rate == RATE
    assert m.default_family == 'p'
    assert [e.name for e in m.effects_catalogue()] == ['coulomb_friction']
    assert m.packaged_params_file() == PLUGINS / PACKAGE / 'params' / 'test_cylinder.yaml'
    assert plugins.family_names(MACHINE) == ('p',)
    assert plugins.all_families()[MACHINE] == ('p',)
    fam = plugins.family(MACHINE, 'p')
    assert fam.packaged_params_file().is_file()
    assert MACHINE in plugins.identification_names()
    assert plugins.identification_model(MACHINE).name == MACHINE
    assert plugins.machine_for_namespace('/test_cylinder') == MACHINE
    # the generic controller registry builds its law from the packaged file
    from hydro_controllers.registry import make_controller
    ctrl = make_controller('p', machine=MACHINE, control_period=PERIOD)
    assert ctrl.family == 'p' and (ctrl.kp, ctrl.kv) == (40.0, 4.8)


def test_registry_without_the_path_does_not_know_the_plugin(monkeypatch):
    monkeypatch.setattr(sys, 'path', [p for p in sys.path
                                      if Path(p or '.').resolve() != PLUGINS.resolve()])
    env = [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep)
           if p and Path(p).resolve() != PLUGINS.resolve()]
    monkeypatch.setenv('PYTHONPATH', os.pathsep.join(env))
    for name in _plugin_modules():
        monkeypatch.delitem(sys.modules, name)
    plugins.clear_cache()
    try:
        assert importlib.util.find_spec(PACKAGE) is None
        assert MACHINE not in plugins.machine_names()
        assert MACHINE not in plugins.all_families()
        assert MACHINE not in plugins.identification_names()
        with pytest.raises(plugins.PluginError, match='unknown machine'):
            plugins.machine(MACHINE)
        with pytest.raises(plugins.PluginError):
            plugins.family(MACHINE, 'p')
        with pytest.raises(plugins.PluginError, match='unknown model'):
            plugins.identification_model(MACHINE)
    finally:
        plugins.clear_cache()


def test_plugin_descriptor_is_light():
    """Listing the machine and reading its interface imports neither numpy nor the model."""
    code = ('import json, sys; from hydro_msgs_py import plugins; '
            'm = plugins.machine("test_cylinder"); m.interface.joint_states; '
            'print(json.dumps(sorted(n for n in sys.modules if n.split(".")[0] in '
            '("numpy", "numba", "scipy", "hydro_plants", "rclpy") '
            'or n.startswith("hydro_test_machine."))))')
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        filter(None, [str(PLUGINS), os.environ.get('PYTHONPATH', '')])))
    proc = subprocess.run([PY, '-c', code], capture_output=True, text=True, env=env, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout) == [
        'hydro_test_machine.interface', 'hydro_test_machine.plugin']


def test_adapter_steps_as_the_batch_kernel(plugin):
    model = mod('model')
    adapter = plugins.machine(MACHINE).adapter_class()(
        params_file=None, preset=None, control_period=PERIOD, seed=3, load=None,
        sensor_noise=True)
    assert adapter.machine == MACHINE and adapter.interface.machine == MACHINE
    assert adapter.command_range == (-1.0, 1.0) and adapter.neutral == 0.0
    rng = np.random.default_rng(7)
    n = 600
    u = np.repeat(rng.uniform(-0.7, 0.7, n // 30), 30)
    x0 = np.array(list(adapter.true_state().values()))
    assert x0[0] == pytest.approx(0.05) and x0[1] == 0.0
    true, meas = [], []
    for k in range(n):
        true.append(list(adapter.true_state().values()))
        meas.append(adapter.measure(k * 5_000_000))
        adapter.step(k * PERIOD, [float(u[k])])
    true.append(list(adapter.true_state().values()))
    assert adapter.finite()
    states = model.simulate_batch(x0[None], u[None], np.zeros((1, n)),
                                  adapter.params.vector()[None], PERIOD,
                                  adapter.params.substeps)[0]
    np.testing.assert_allclose(np.array(true), states, rtol=1e-12, atol=0.0)
    assert np.ptp(states[:, 0]) > 0.05                       # it really moved
    # the sensors: a floored 10 um encoder, 2e4 Pa of pressure noise, no velocity
    x = np.array(true)[:-1, 0]
    y = np.array([m.position[0] for m in meas])
    assert np.all(y <= x + 1e-12) and np.all(x - y < 1e-5 + 1e-12)
    assert all(m.velocity == [] for m in meas)
    noise = np.array([m.pressures['chamber'] for m in meas]) - np.array(true)[:-1, 2]
    assert np.std(noise) == pytest.approx(2.0e4, rel=0.15)
    assert meas[0].effort[0] == pytest.approx(true[0][2] * 2.0e-4)
    # realtime stepping: an elapsed time of one period is the period's step
    a1, a2 = (plugins.machine(MACHINE).adapter_class()(None, None, PERIOD, 0) for _ in '12')
    for k in range(20):
        a1.step(k * PERIOD, [0.3])
        a2.step(k * PERIOD, [0.3], PERIOD)
    assert a1.true_state() == a2.true_state()


def test_coulomb_effect_at_neutral_is_the_nominal_model_bit_for_bit(plugin, tmp_path):
    model, params = mod('model'), mod('params')
    nominal = params.load_params()
    neutral = nominal.with_effects({'coulomb_friction': {'force': 0.0}})
    assert neutral.active_effects == {}
    np.testing.assert_array_equal(neutral.vector(), nominal.vector())
    rng = np.random.default_rng(1)
    u = np.repeat(rng.uniform(-0.6, 0.6, 10), 40)[None]
    x0 = model.rest_state(0.15, nominal.vector())[None]

    def run(p):
        return model.simulate_batch(x0, u, np.zeros_like(u), p.vector()[None], PERIOD,
                                    p.substeps)[0]
    base = run(nominal)
    assert np.array_equal(run(neutral), base)
    # the kernel's force with the effect at 0 N is the force without the term, exactly
    vec = nominal.vector()
    A, m, g, k, c = (vec[params.INDEX[n]] for n in ('piston_area', 'mass', 'gravity',
                                                     'spring_rate', 'viscous_friction'))
    for x, v, p, tau in rng.uniform([0.0, -0.3, 0.0, -50.0], [0.3, 0.3, 5e6, 50.0], (200, 4)):
        assert model.rod_force(x, v, p, tau, vec) == p * A - m * g - k * x - c * v + tau
    # switched on (the file's effects section), it is another model: while the rod moves at a
    # steady speed the chamber pressure carries the friction force too, F_c / A = 2e5 Pa
    path = tmp_path / 'friction.yaml'
    data = yaml.safe_load(params.PACKAGED_FILE.read_text())
    data['effects'] = {'coulomb_friction': {'force': HIDDEN_COULOMB}}
    path.write_text(yaml.safe_dump(data))
    rough = params.load_params(path)
    assert rough.active_effects == {'coulomb_friction': {'force': HIDDEN_COULOMB}}
    assert rough.vector()[params.INDEX['coulomb_friction.force']] == HIDDEN_COULOMB
    assert not np.array_equal(run(rough), base)
    for command in (0.4, -0.4):
        held = np.full((1, 100), command)
        excess = []
        for q in (nominal, rough):
            x, v, p = model.simulate_batch(x0, held, np.zeros_like(held), q.vector()[None],
                                           PERIOD, q.substeps)[0, -1]
            assert abs(v) > 0.05
            excess.append(p - (m * g + k * x + c * v) / A)
        assert excess[0] == pytest.approx(0.0, abs=2e3)
        assert excess[1] == pytest.approx(math.copysign(HIDDEN_COULOMB / A, command), rel=0.02)


def test_halving_the_step_changes_the_result_by_less_than_the_sensors_see(plugin):
    """RK4 with 8 steps per 5 ms period against 16 and 32, over 4 s of valve steps inside the
    stroke: 8 -> 16 moves the position by under 1 um (a tenth of an encoder count) and the
    pressure by under 1 kPa (a twentieth of the transducer noise); the differences shrink by
    more than 8 per halving (4th order: 16)."""
    model, params = mod('model'), mod('params')
    p = params.load_params().with_effects({'coulomb_friction': {'force': HIDDEN_COULOMB}})
    rng = np.random.default_rng(4)
    u = np.repeat(rng.uniform(-0.6, 0.6, 20), 40)[None]
    x0 = model.rest_state(0.15, p.vector())[None]
    res = {n: model.simulate_batch(x0, u, np.zeros_like(u), p.vector()[None], PERIOD, n)[0]
           for n in (8, 16, 32)}
    assert 0.0 < res[8][:, 0].min() and res[8][:, 0].max() < p.stroke
    d1 = np.abs(res[8] - res[16]).max(axis=0)
    d2 = np.abs(res[16] - res[32]).max(axis=0)
    assert d1[0] < 1e-6 and d1[1] < 1e-4 and d1[2] < 1e3, d1
    assert np.all(d1 > 8.0 * d2), (d1, d2)


def test_parameter_file_is_checked_field_by_field(plugin, tmp_path):
    params = mod('params')
    p = params.load_params()
    assert p.valve_gain == NOMINAL_VALVE_GAIN and p.substeps == 8
    assert p.encoder_resolution == 1e-5
    assert list(params.INDEX) == [s.name for s in params.SPECS] + ['coulomb_friction.force']
    assert params.load_params(preset='heavy').mass == 30.0
    # written and read back: the same set
    path = tmp_path / 'written.yaml'
    rough = p.replace(**{'valve_gain': TRUE_VALVE_GAIN, 'coulomb_friction.force': 25.0})
    path.write_text(yaml.safe_dump(rough.to_dict()))
    back = params.load_params(path)
    np.testing.assert_array_equal(back.vector(), rough.vector())
    assert back.active_effects == {'coulomb_friction': {'force': 25.0}}
    bad = yaml.safe_load(params.PACKAGED_FILE.read_text())
    bad.update({'valve_gian': 3e-8, 'mass': 'heavy', 'substeps': 2.5, 'stroke': -1.0,
                'effects': {'coulomb_friction': {'force': 1e4}, 'backlash': {}}})
    path.write_text(yaml.safe_dump(bad))
    with pytest.raises(ValueError) as err:
        params.load_params(path)
    msg = str(err.value)
    for part in ('valve_gian: unknown parameter', "mass: 'heavy' is not a number",
                 'substeps: 2.5 must be a whole number', 'stroke: -1 is outside',
                 'effects.coulomb_friction.force: 10000 is outside',
                 'effects.backlash: unknown effect'):
        assert part in msg, (part, msg)
    with pytest.raises(ValueError, match="preset 'light': unknown; known: heavy"):
        params.load_params(preset='light')
    with pytest.raises(ValueError, match='bulk_modulus: 0 is outside'):
        p.replace(bulk_modulus=0.0)
    fam = mod('controllers')
    with pytest.raises(ValueError) as err:
        fam.load_config('p', fam.P.packaged_params_file(),
                        {'gains': {'kp': -1.0, 'kd': 2.0, 'kv': 'fast'}})
    for part in ('gains.kp: -1 must be >= 0', 'gains.kd: unknown', "gains.kv: 'fast' is not"):
        assert part in str(err.value), (part, str(err.value))


# --- 2. graph --------------------------------------------------------------------------------

def run_args(**kw) -> SimpleNamespace:
    base = dict(mode='lockstep', rate=RATE, duration=6.0, seed=1, plant_params='', preset='',
                load='', watchdog_periods=10, trajectory='', domain_id=None)
    base.update(kw)
    return SimpleNamespace(**base)


def record(out: Path, family: str = 'p', **kw) -> dict:
    """One lockstep run of the node graph (recorder, plant, reference, controller); the plant
    summary."""
    s = run_machine(run_args(**kw), out, [{'family': family, 'id': family}], MACHINE,
                       quiet=True)
    assert s['finished'], s
    return s


def test_closed_loop_through_the_node_graph(plugin_graph, tmp_path):
    from hydro_controllers.registry import make_controller
    from hydro_controllers.trajectories import make_trajectory
    from hydro_recording.bag import open_recording
    from hydro_scenarios.run_report import load_run
    from hydro_scenarios.inprocess import run_lockstep
    s = record(tmp_path / 'run', duration=6.0, seed=1)
    n = 1200
    assert s['machine'] == MACHINE and s['mode'] == 'lockstep'
    assert s['periods'] == n and s['control_rate_hz'] == RATE
    assert s['supervisor']['missed_periods'] == 0 and s['late_commands'] == 0
    assert s['supervisor']['watchdog_trips'] == 0 and s['supervisor']['clamped'] == 0
    assert s['controllers']['p']['count'] == n                 # every period answered
    rec = open_recording(tmp_path / 'run' / 'bag')
    for topic in ('/clock', '/test_cylinder/joint_states', '/test_cylinder/pressure/chamber',
                  '/test_cylinder/command'):
        assert rec.topics[topic].count == n, topic
    assert rec.topics['/test_cylinder/reference'].count >= n
    assert '/test_cylinder/plant/status' in rec.topics
    assert rec.start_ns == 0 and rec.end_ns == (n - 1) * 5_000_000
    d = load_run(tmp_path / 'run' / 'bag', MACHINE)
    err = d.position - d.reference
    assert np.all(np.isfinite(err))
    assert np.sqrt(np.mean(err ** 2)) < 1.5e-3 and np.max(np.abs(err)) < 5e-3
    assert np.ptp(d.reference) == pytest.approx(0.15)          # the plug-in's manoeuvre
    # the very samples of the in-process lockstep loop of the same objects
    m = plugins.machine(MACHINE)
    adapter = m.adapter_class()(params_file=None, preset=None, control_period=PERIOD, seed=1)
    local = run_lockstep(adapter, make_controller('p', machine=MACHINE, control_period=PERIOD),
                         make_trajectory(m.trajectory), 6.0, RATE)
    assert np.array_equal(d.position, local['position'])
    assert np.array_equal(d.command, local['command'])
    assert np.array_equal(d.pressures['chamber'], local['pressure_chamber'])


# --- 3. identification -----------------------------------------------------------------------

def identify(*args) -> subprocess.CompletedProcess:
    return subprocess.run([PY, '-m', 'hydro_identification.identify_cli', *map(str, args)],
                          capture_output=True, text=True, timeout=300, env=dict(os.environ))


def param_file(path: Path, changes: dict | None = None, effects: dict | None = None) -> Path:
    data = yaml.safe_load((PLUGINS / PACKAGE / 'params' / 'test_cylinder.yaml').read_text())
    data.update(changes or {})
    if effects:
        data['effects'] = effects
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def test_fit_recovers_the_valve_gain(plugin_graph, tmp_path):
    """15 s of closed-loop tracking of moves of several sizes, recorded from the node graph of
    a cylinder whose valve passes 25 % more than the nominal file says; the output-error fit
    of the valve gain and the viscous friction from the nominal start (the last 30 % of the
    record held back for validation)."""
    truth = param_file(tmp_path / 'true.yaml', {'valve_gain': TRUE_VALVE_GAIN})
    record(tmp_path / 'run', plant_params=str(truth), duration=15.0, seed=2,
           trajectory=json.dumps(RICH_TRAJECTORY))
    nominal = plugins.machine(MACHINE).packaged_params_file()
    out = tmp_path / 'fit'
    proc = identify('fit', '--recording', tmp_path / 'run' / 'bag', '--model', MACHINE,
                    '--params', nominal, '--method', 'output-error', '--out', out,
                    '--popsize', 6, '--generations', 8)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    assert rep['model'] == MACHINE and rep['method'] == 'output-error'
    assert rep['input_delay_periods'] == 0
    assert set(rep['parameters']) == {'valve_gain', 'viscous_friction'}
    est = rep['parameters']['valve_gain']['value']
    assert est == pytest.approx(TRUE_VALVE_GAIN, rel=0.03), est
    assert rep['parameters']['viscous_friction']['value'] == pytest.approx(800.0, rel=0.1)
    cal = mod('params').load_params(out / 'params.yaml')
    assert cal.valve_gain == pytest.approx(est)
    val = rep['fit']['validation']
    for sig in ('position', 'chamber_pressure'):
        assert val['calibrated'][sig]['nrmse'] < val['nominal'][sig]['nrmse'], sig
    assert val['calibrated']['position']['fit_percent'] > 95


def test_diagnose_names_the_hidden_coulomb_friction(plugin_graph, tmp_path):
    """11 s of the plug-in's packaged identification experiment (periodic valve inputs, the
    controller node's ``excitation``) on a cylinder with 40 N of Coulomb friction, diagnosed
    against the nominal model that has none."""
    truth = param_file(tmp_path / 'true.yaml',
                       effects={'coulomb_friction': {'force': HIDDEN_COULOMB}})
    s = record(tmp_path / 'run', family='excitation', plant_params=str(truth), duration=11.0,
               seed=4)
    assert s['controllers']['excitation']['count'] == s['periods'] == 2200
    nominal = plugins.machine(MACHINE).packaged_params_file()
    out = tmp_path / 'diag'
    proc = identify('diagnose', '--recording', tmp_path / 'run' / 'bag', '--model', MACHINE,
                    '--params', nominal, '--out', out, '--max-effects', 2)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    assert rep['model'] == MACHINE and rep['mode'] == 'lockstep'
    ranking = rep['rounds'][0]['ranking']
    assert rep['missing_effects'], ranking
    first = rep['missing_effects'][0]
    assert first['name'] == 'coulomb_friction', [(c['name'], round(c['delta_bic']))
                                                 for c in ranking]
    assert first['location'] == plugins.machine(MACHINE).effects_catalogue()[0].location
    assert first['parameters']['force'] == pytest.approx(HIDDEN_COULOMB, rel=0.2)
    assert [m['name'] for m in rep['missing_effects']] == ['coulomb_friction']
    before, after = rep['gap_before'], rep['gap_after']
    assert after['chamber_pressure'] * 3.0 <= before['chamber_pressure'], (before, after)
    aug = mod('params').load_params(out / 'augmented_params.yaml')
    assert aug.active_effects['coulomb_friction']['force'] == pytest.approx(
        first['parameters']['force'])
    assert math.isfinite(rep['wall_time_s'])


def test_the_generic_scenario_runs_the_plugin_by_name(plugin, tmp_path, ros_env):
    """scenarios/machine_tracking.py knows no machine: the plug-in runs there by its name,
    with its own defaults (rate, family, trajectory), and the run report reads it."""
    import json
    import subprocess
    import sys
    env = dict(ros_env, PYTHONPATH=os.environ['PYTHONPATH'])
    listed = subprocess.run([sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'),
                             '--list'], capture_output=True, text=True, timeout=60, env=env)
    assert listed.returncode == 0 and 'test_cylinder:' in listed.stdout, listed.stderr
    out = tmp_path / 'run'
    proc = subprocess.run([sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'),
                           '--machine', 'test_cylinder', '--duration', '3', '--out', str(out)],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rep = json.loads((out / 'report.json').read_text())
    assert rep['machine'] == 'test_cylinder' and rep['scenario']['controller'] == 'p'
    assert rep['plant']['periods'] == 600 and rep['plant']['missed_periods'] == 0
    assert rep['metrics']['unit'] == 'm' and 0 < rep['metrics']['rmse'] < 5e-3
    assert rep['metrics']['pressure_oscillation_of'] == 'chamber'
