"""Calibration of the crane from recordings made by the plant node (lockstep and realtime)."""
from __future__ import annotations

import json
import subprocess
import sys
from types import SimpleNamespace

import pytest
import yaml

from hydro_plants.forestry_crane import load_crane_params
from hydro_scenarios.forestry_crane import run_crane

PY = sys.executable

# The "real machine": the packaged nominal crane with these differences, which calibration
# must find. Sizes a real machine would have against its data sheet.
TRUE_CHANGES = {('hydraulics', 'bulk_modulus'): 1.05e9, ('valve', 'flow_gain_extend'): 5.6e-7,
                ('valve', 'flow_gain_retract'): 4.3e-7, ('friction', 'coulomb'): 700.0,
                ('friction', 'viscous'): 3300.0, ('configuration', 'payload'): 60.0}


def crane_args(**kw):
    base = dict(duration=40.0, mode='lockstep', rate=1000.0, seed=0, preset='', plant_params='',
                load='', trajectory='', watchdog_periods=10, domain_id=None)
    base.update(kw)
    return SimpleNamespace(**base)


@pytest.fixture(scope='module')
def truth(tmp_path_factory):
    d = tmp_path_factory.mktemp('truth')
    from hydro_plants.paramfile import load_yaml, packaged_params
    data = load_yaml(packaged_params('forestry_crane'))
    for (sec, key), v in TRUE_CHANGES.items():
        data[sec][key] = v
    path = d / 'true_crane.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope='module')
def recordings(truth, tmp_path_factory):
    d = tmp_path_factory.mktemp('rec')
    run_crane(crane_args(plant_params=str(truth)), d / 'excitation',
              [{'family': 'excitation', 'id': 'excitation'}], quiet=True)
    run_crane(crane_args(plant_params=str(truth), duration=10.0), d / 'tracking',
              [{'family': 'smc1', 'id': 'smc1'}], quiet=True)
    return d


def identify(*args) -> subprocess.CompletedProcess:
    return subprocess.run([PY, '-m', 'hydro_identification.identify_cli', *map(str, args)],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope='module')
def fitted(recordings, tmp_path_factory):
    out = tmp_path_factory.mktemp('fit') / 'fit'
    proc = identify('fit', '--recording', recordings / 'excitation' / 'bag', '--model',
                    'forestry_crane', '--out', out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_fit_recovers_the_true_parameters(fitted, truth):
    rep = json.loads((fitted / 'report.json').read_text())
    est = {k: v['value'] for k, v in rep['parameters'].items()}
    true = load_crane_params(truth)
    th1, th2, th3, th4 = true.theta
    m_true = th1 + 2 * th4 * __import__('math').cos(true.configuration.q3)
    well_excited = {'inertia_M': m_true, 'th2': th2, 'th3': th3, 'viscous': true.viscous,
                    'flow_gain_extend': true.flow_gain_extend,
                    'flow_gain_retract': true.flow_gain_retract,
                    'bulk_modulus': true.bulk_modulus,
                    'chamber_b_resistance': true.chamber_b_resistance}
    for name, value in well_excited.items():
        assert est[name] == pytest.approx(value, rel=0.05), name
    # Coulomb friction is 7 % of the gravity torque (~10 kN m): 15 %. Its direction-independent
    # part dFc is a constant torque while moving, which over the boom's angle range the gravity
    # terms can partly absorb: within 150 N m (1.5 % of the gravity torque).
    assert est['coulomb'] == pytest.approx(true.coulomb, rel=0.15)
    assert est['coulomb_asymmetry'] == pytest.approx(true.coulomb_asymmetry, abs=150.0)
    # what the data cannot tell is said, not invented
    flagged = ' '.join(rep['not_identifiable'])
    assert 'chamber_b_capacitance' in flagged
    assert rep['fit']['validation']['calibrated']['position']['fit_percent'] > 90


def test_fitted_file_starts_the_plant_node(fitted, tmp_path, ros_env):
    proc = subprocess.run([PY, '-m', 'hydro_plants.plant_node', '--ros-args', '-p',
                           'machine:=forestry_crane', '-p',
                           f'params_file:={fitted / "params.yaml"}', '-p', 'duration:=0.2',
                           '-p', 'min_state_subscribers:=0', '-p', 'lockstep_timeout:=0.001'],
                          capture_output=True, text=True, timeout=120, env=ros_env)
    assert proc.returncode == 0, proc.stderr
    assert 'finished 200 periods' in proc.stderr + proc.stdout


def test_validation_on_another_manoeuvre(fitted, recordings, tmp_path):
    out = tmp_path / 'val'
    proc = identify('validate', '--recording', recordings / 'tracking' / 'bag', '--model',
                    'forestry_crane', '--params', fitted / 'params.yaml', '--out', out)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    assert rep['fit']['position']['fit_percent'] >= 90
    assert rep['fit']['chamber_a_pressure']['fit_percent'] >= 90
    assert (out / 'validation.png').exists()


def test_realtime_recording_calibrates_the_same_way(truth, tmp_path):
    # 500 Hz: realtime with four Python processes on a shared 2-core machine keeps its
    # deadlines far better than at 1 kHz (the run's own report counts the misses)
    run_crane(crane_args(plant_params=str(truth), mode='realtime', duration=30.0, rate=500.0),
              tmp_path / 'rt', [{'family': 'excitation', 'id': 'excitation'}], quiet=True)
    out = tmp_path / 'fit'
    proc = identify('fit', '--recording', tmp_path / 'rt' / 'bag', '--model', 'forestry_crane',
                    '--out', out)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    true = load_crane_params(truth)
    est = {k: v['value'] for k, v in rep['parameters'].items()}
    # mechanics does not depend on command timing: as tight as lockstep
    assert est['th2'] == pytest.approx(true.theta[1], rel=0.05)
    assert est['viscous'] == pytest.approx(true.viscous, rel=0.05)
    assert est['flow_gain_extend'] == pytest.approx(true.flow_gain_extend, rel=0.15)
    # The paper's chamber A step (equation error, pA' differentiated, u the dependent variable,
    # seed 000 {44}) is biased at 500 Hz and by the realtime command-timing jitter: the bulk
    # modulus comes out 15-45 % high (also in lockstep at 500 Hz: +18 %). The remedy a user
    # applies: refine by output error (simulation error, no derivatives; the model's default
    # set: bulk modulus, valve gains, Coulomb and viscous friction), started from that
    # calibration. Runs gave beta +1.5 % (K+ -1.2 %, K- -0.4 %) and, with the machine loaded by
    # a parallel job (more late commands), -16 %: realtime command timing on a shared 2-core
    # machine sets the tolerance, 25 % on beta and 10 % on the gains (the paper step: +41 %).
    out2 = tmp_path / 'refined'
    proc = identify('fit', '--recording', tmp_path / 'rt' / 'bag', '--model', 'forestry_crane',
                    '--method', 'output-error', '--params', out / 'params.yaml', '--out', out2)
    assert proc.returncode == 0, proc.stderr
    ref = {k: v['value'] for k, v in json.loads((out2 / 'report.json').read_text())
           ['parameters'].items()}
    assert ref['bulk_modulus'] == pytest.approx(true.bulk_modulus, rel=0.25)
    assert ref['flow_gain_extend'] == pytest.approx(true.flow_gain_extend, rel=0.1)
    assert ref['flow_gain_retract'] == pytest.approx(true.flow_gain_retract, rel=0.1)


def test_user_errors_are_one_line(tmp_path, recordings):
    proc = identify('fit', '--recording', tmp_path, '--model', 'forestry_crane', '--out',
                    tmp_path / 'o1')
    assert proc.returncode == 2 and 'Traceback' not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if 'error:' in line]
    assert len(errors) == 1 and 'not a rosbag2 recording' in errors[0]
    bad_map = tmp_path / 'map.yaml'
    bad_map.write_text(yaml.safe_dump({'signals': {
        'position': {'topic': '/crane/joint_states', 'field': 'position[0]'},
        'chamber_a_pressure': {'topic': '/nope/pressure', 'field': 'fluid_pressure'},
        'chamber_b_pressure': {'topic': '/crane/pressure/chamber_b', 'field': 'fluid_pressure'},
        'command': {'topic': '/crane/command', 'field': 'position[0]'}}}))
    proc = identify('fit', '--recording', recordings / 'tracking' / 'bag', '--map', bad_map,
                    '--model', 'forestry_crane', '--out', tmp_path / 'o2')
    assert proc.returncode == 2 and '/nope/pressure' in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_non_exciting_data_names_the_parameters(truth, tmp_path):
    """A run that only lifts the boom and holds it cannot tell lowering friction or the
    retracting valve coefficient: the fit says so and which parameters, exit 3."""
    lift = '{"type": "minimum_jerk", "start": 0.0, "goal": 0.3, "duration": 3.0}'
    run_crane(crane_args(plant_params=str(truth), duration=15.0, trajectory=lift),
              tmp_path / 'lift', [{'family': 'smc1', 'id': 'smc1'}], quiet=True)
    proc = identify('fit', '--recording', tmp_path / 'lift' / 'bag', '--model',
                    'forestry_crane', '--out', tmp_path / 'o', '--validation-fraction', '0')
    assert proc.returncode == 3, proc.stderr
    assert 'cannot be identified' in proc.stderr
    assert 'dFc' in proc.stderr or 'K-' in proc.stderr
    assert 'Traceback' not in proc.stderr
