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


def default_fit(recordings, out, params=None):
    """The default fit (the paper's procedure and its output-error refinement) of the
    excitation record, from the nominal file ``params`` (default: the packaged one)."""
    extra = ('--params', params) if params else ()
    proc = identify('fit', '--recording', recordings / 'excitation' / 'bag', '--model',
                    'forestry_crane', '--out', out, *extra)
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.fixture(scope='module')
def fitted(recordings, tmp_path_factory):
    return default_fit(recordings, tmp_path_factory.mktemp('fit') / 'fit')


# A nominal file off the machine by 15-25 %: the valve's flow gains, the bulk modulus and the
# friction, the sizes by which a data sheet and a worn or another valve of the series differ.
OFF_FACTORS = {('valve', 'flow_gain_extend'): 1.2, ('valve', 'flow_gain_retract'): 0.8,
               ('hydraulics', 'bulk_modulus'): 1.2, ('friction', 'coulomb'): 0.8,
               ('friction', 'viscous'): 1.25}
# The calibrated model's fit % may be at most this far below the true parameters' on either
# part of the record (estimation, validation), for every signal.
FIT_MARGIN = 0.5


@pytest.fixture(scope='module')
def fitted_true(recordings, truth, tmp_path_factory):
    """The default fit from a nominal file that IS the machine: its report's nominal rows are
    the true parameters' fit on the same estimation and validation parts."""
    return default_fit(recordings, tmp_path_factory.mktemp('fit_true') / 'fit', truth)


@pytest.fixture(scope='module')
def fitted_off(recordings, truth, tmp_path_factory):
    d = tmp_path_factory.mktemp('fit_off')
    data = yaml.safe_load(truth.read_text())
    for (sec, key), f in OFF_FACTORS.items():
        data[sec][key] = float(data[sec][key]) * f
    nominal = d / 'off_nominal.yaml'
    nominal.write_text(yaml.safe_dump(data))
    return default_fit(recordings, d / 'fit', nominal)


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


@pytest.mark.parametrize('which', ['fitted_true', 'fitted', 'fitted_off'])
def test_calibrated_fit_is_as_good_as_the_true_parameters(which, fitted_true, request):
    """Whatever the nominal file (the machine itself, the packaged one 5-17 % off, one 15-25 %
    off), the calibrated model fits the estimation and the validation part within
    FIT_MARGIN points of the true parameters. The paper's steps alone fall short (their
    filtered derivatives bias the bulk modulus and the rigid-body constants: chamber A 1-2
    points below the truth); the refinement closes the gap."""
    true_fit = json.loads((fitted_true / 'report.json').read_text())['fit']
    rep = json.loads((request.getfixturevalue(which) / 'report.json').read_text())
    assert set(rep['fit']) == {'estimation', 'validation'}
    for part, f in rep['fit'].items():
        for sig, m in f['calibrated'].items():
            best = true_fit[part]['nominal'][sig]['fit_percent']
            assert m['fit_percent'] >= best - FIT_MARGIN, (which, part, sig, m, best)


def test_refinement_is_a_reported_step(fitted_true, truth):
    """The refinement's record: what it moved from which value of the paper's procedure, the
    simulation error and the fit % before and after on both parts; the paper's estimates stay
    beside the refined ones (to compare with the paper's tables)."""
    rep = json.loads((fitted_true / 'report.json').read_text())
    assert rep['method'] == 'paper' and rep['refinement'] == 'output-error'
    step = rep['steps']['output_error_refinement']
    assert step['accepted'] and step['cost_after'] < step['cost_before']
    # the chamber A step's parameters (its equation error holds the differentiated pA')
    moved = set(step['parameters'])
    assert {'bulk_modulus', 'flow_gain_extend', 'flow_gain_retract'} <= moved
    assert moved <= {'bulk_modulus', 'flow_gain_extend', 'flow_gain_retract',
                     'internal_leakage', 'external_leakage'}
    params = rep['parameters']
    for name in moved:
        assert params[name]['paper']['value'] == pytest.approx(step['parameters'][name]['paper'])
        assert params[name]['value'] == pytest.approx(step['parameters'][name]['refined'])
    assert 'paper' not in params['th2']          # what was not refined has no second value
    cal = load_crane_params(fitted_true / 'params.yaml')
    assert cal.bulk_modulus == pytest.approx(params['bulk_modulus']['value'])
    assert cal.flow_gain_extend == pytest.approx(params['flow_gain_extend']['value'])
    # the bias the refinement removes: the paper's bulk modulus is high, the refined one close
    true = load_crane_params(truth)
    assert params['bulk_modulus']['value'] == pytest.approx(true.bulk_modulus, rel=0.01)
    for part in ('estimation', 'validation'):
        assert set(step['fit_before'][part]) == set(step['fit_after'][part]) == {
            'position', 'chamber_a_pressure', 'chamber_b_pressure'}
        assert step['fit_before'][part]['chamber_a_pressure'] == pytest.approx(
            rep['fit'][part]['paper procedure']['chamber_a_pressure']['fit_percent'])
    md = (fitted_true / 'report.md').read_text()
    assert '## Output-error refinement of the procedure' in md
    assert '| bulk_modulus |' in md and 'paper procedure' in md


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


def test_realtime_recording_calibrates_the_same_way(truth, tmp_path, realtime_envelope):
    # 500 Hz: realtime with four Python processes on a shared 2-core machine keeps its
    # deadlines far better than at 1 kHz (the run's own report counts the misses). The
    # tolerances that depend on command timing are the quiet machine's widened by the run's
    # own share of periods off their command; a run more than a quarter off is not judged.
    run_crane(crane_args(plant_params=str(truth), mode='realtime', duration=30.0, rate=500.0),
              tmp_path / 'rt', [{'family': 'excitation', 'id': 'excitation'}], quiet=True)
    timing = realtime_envelope(tmp_path / 'rt')
    out = tmp_path / 'fit'
    proc = identify('fit', '--recording', tmp_path / 'rt' / 'bag', '--model', 'forestry_crane',
                    '--out', out)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    true = load_crane_params(truth)
    est = {k: v['value'] for k, v in rep['parameters'].items()}
    paper = {k: v.get('paper', v)['value'] for k, v in rep['parameters'].items()}
    # mechanics does not depend on command timing: as tight as lockstep
    assert paper['th2'] == pytest.approx(true.theta[1], rel=0.05)
    assert paper['viscous'] == pytest.approx(true.viscous, rel=0.05)
    assert paper['flow_gain_extend'] == pytest.approx(true.flow_gain_extend,
                                                      rel=timing.tolerance(0.15, 1.0))
    assert est['th2'] == pytest.approx(true.theta[1], rel=0.05)
    assert est['viscous'] == pytest.approx(true.viscous, rel=0.05)
    # The paper's chamber A step (equation error, pA' differentiated, u the dependent variable,
    # seed 000 {44}) is biased at 500 Hz and by the realtime command-timing jitter: the bulk
    # modulus comes out 15-45 % high (also in lockstep at 500 Hz: +18 %). The default fit's
    # last step, the output-error refinement (simulation error, no derivatives), started from
    # the paper's estimates, removes most of it. With the former two-stage remedy (a second
    # fit by global output error from the paper's file) runs gave beta +1.5 % (K+ -1.2 %, K-
    # -0.4 %) and, with the machine loaded by a parallel job (more late commands), -16 %:
    # realtime command timing on a shared 2-core machine sets the tolerance, 25 % on beta and
    # 10 % on the gains (the paper step alone: up to +45 %).
    assert rep['steps']['output_error_refinement']['accepted']
    assert est['bulk_modulus'] == pytest.approx(true.bulk_modulus,
                                                rel=timing.tolerance(0.25, 2.0)), timing.text
    assert est['flow_gain_extend'] == pytest.approx(true.flow_gain_extend,
                                                    rel=timing.tolerance(0.1, 1.0)), timing.text
    assert est['flow_gain_retract'] == pytest.approx(true.flow_gain_retract,
                                                     rel=timing.tolerance(0.1, 1.0)), timing.text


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
