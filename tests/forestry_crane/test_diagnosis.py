"""The diagnosis workflow finds effects hidden from the nominal model (issue 4).

"Measured" data come from the crane model with the effect switched on, excited by periodic
valve inputs (the four segments of the packaged schedule, 2.5 s each, so 10 s cover every
amplitude up to 0.8 and both directions) and read through the sensor model (4000-count
encoder, 0.2 bar pressure noise);
the nominal model never has the effect. The Diagnoser here is the very object that
``hydro-identify diagnose`` runs; one end-to-end case goes through the ROS graph and the CLI.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from hydro_controllers.excitation import DEFAULT_SCHEDULE, ExcitationSegment, PeriodicExcitation
from hydro_identification.diagnosis import Diagnoser
from hydro_identification.models import ident_model
from hydro_plants.effects import effects_for
from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
from hydro_plants.forestry_crane.sensors import CraneSensors

DURATION = 10.0
SCHEDULE = [ExcitationSegment(s.amplitude, s.frequency, DURATION / len(DEFAULT_SCHEDULE))
            for s in DEFAULT_SCHEDULE]
MODEL = ident_model('forestry_crane')
LIB = effects_for('forestry_crane')

# Size tolerance per effect (relative, of the hidden size), and why where it is loose.
TOLERANCE = {name: 0.3 for name in LIB}
TOLERANCE.update({
    'transport_delay': 0.15,           # resolved to the 1 ms sample
    'structural_compliance': 0.5,      # the compliance trades against its damping and share
    'internal_leakage': 0.5,           # a small flow: only the slow creep shows it
    'external_leakage': 0.5,
    'stribeck_friction': 0.5,          # peak trades against its speed
})


def nominal():
    return load_crane_params()


def measured(effects: dict | None = None, seed: int = 0, changes: dict | None = None,
             duration: float = DURATION):
    """(uniform-like record, true params) of an excitation run of the 'real' crane."""
    true = nominal()
    if effects:
        true = true.with_effects(effects)
    if changes:
        true = true.replace(**changes)
    m = ForestryCrane(true)
    m.reset(0.3)
    sens = CraneSensors.from_params(true, seed=seed)
    exc = PeriodicExcitation(SCHEDULE)
    n = int(duration * 1000)
    rec = {k: np.empty(n) for k in ('position', 'chamber_a_pressure', 'chamber_b_pressure',
                                    'command')}
    for k in range(n):
        q, pr = sens.measure(m.states[0], true.supply_pressure)
        u = exc.command(k * 1e-3, q)
        rec['position'][k], rec['command'][k] = q, u
        rec['chamber_a_pressure'][k] = pr['chamber_a']
        rec['chamber_b_pressure'][k] = pr['chamber_b']
        m.step_one(u)
    return SimpleNamespace(period=1e-3, t=np.arange(n) * 1e-3, values=rec), true


def diagnose(uni, max_effects: int = 1, params=None):
    params = params or nominal()
    cond = MODEL.condition(uni, params)
    sim = MODEL.simulator(params, cond, uni.period, 2.5, burn_in_s=0.5)
    meas = sim.measured({'position': cond['q'], 'chamber_a_pressure': cond['pa'],
                         'chamber_b_pressure': cond['pb']})
    dg = Diagnoser(sim, meas, cond['u'], cond['qd'])
    return dg.run(MODEL.candidates(params), max_effects=max_effects)


def worst_gap(g: dict) -> float:
    return max(g['position'], g['chamber_a_pressure'])


# On the crane, chamber B is vented to tank through its hose, so external leakage (chamber A
# to the outside) and internal leakage (A -> B -> tank) drain chamber A alike: they differ only
# by the few mbar the leak flow raises pB through the hose, against 0.2 bar transducer noise.
# Both are also base parameters of the model (its leakage coefficients), so a hidden leak is a
# re-calibration of a leakage (test_an_effect_that_is_a_base_parameter_change_...).
# Effects that are exactly a change of a base parameter (``same_as``: extra Coulomb torque on a
# model with a Coulomb term, ...) are diagnosed as that re-calibration: a wrong nominal value
# and the effect give the same data.
SAME_AS = {name for name, e in LIB.items() if e.same_as}


@pytest.mark.parametrize('name', sorted(set(LIB) - SAME_AS))
def test_each_hidden_effect_is_named_first_with_its_size(name):
    eff = LIB[name]
    size = eff.parameters[0]
    uni, _ = measured({name: {size.name: size.typical}})
    res = diagnose(uni)
    assert res['effects'], f'nothing found; ranking: {res["rounds"][0]["ranking"][:3]}'
    first = res['effects'][0]
    assert first.name == name, [(c['name'], round(c['delta_bic'])) for c in
                                res['rounds'][0]['ranking'][:4]]
    assert first.location == eff.location
    assert first.values[0] == pytest.approx(size.typical, rel=TOLERANCE[name])
    # the gap shrinks by at least a factor of two on the signal it showed most in (the one
    # whose gap shrank by the largest factor; a chamber B transducer shows in chamber B only)
    before, after = res['gap_before'], res['gap_after']
    k = max(before, key=lambda s: before[s] / max(after[s], 1e-12))
    assert after[k] <= 0.5 * before[k], (before, after)


@pytest.mark.parametrize('name', sorted(SAME_AS))
def test_an_effect_that_is_a_base_parameter_change_is_recalibrated_and_said_so(name):
    """The hidden effect is exactly a change of base parameters: no effect is named, the
    parameter is re-calibrated to the true machine's value, and the re-calibration says
    which effect it equals."""
    eff = LIB[name]
    size = eff.parameters[0]
    uni, true = measured({name: {size.name: size.typical}})
    res = diagnose(uni, max_effects=2)
    assert res['effects'] == [], [(c.name, c.values) for c in res['effects']]
    (base,) = eff.same_as
    nom = MODEL.param_value(nominal(), base)
    # the true machine's value of the base parameter: the effect's extra amount added (same
    # unit) or its ratio applied
    unit = MODEL.recalibration[base][0]
    want = nom + size.typical if size.unit == unit else nom * (1 + size.typical)
    fixed = res['fixed']
    if base in ('internal_leakage', 'external_leakage'):
        # the two leak paths drain chamber A alike here: the leak re-calibrated may be either
        other = ({'internal_leakage', 'external_leakage'} - {base}).pop()
        got = fixed.get(base, nom) + fixed.get(other, MODEL.param_value(nominal(), other)) \
            - MODEL.param_value(nominal(), other)
    else:
        got = fixed.get(base, nom)
    assert got == pytest.approx(want, rel=TOLERANCE[name]), res['rounds'][0]['ranking'][:4]
    rc = next(c for c in res['recalibrations'] if set(c.fields) & set(fixed))
    if rc.name == base:
        assert name in rc.equivalent
    assert res['gap_after']['position'] < 0.5 * res['gap_before']['position']


def _candidate(name, halves, cl=(1, 1, 1), k=1):
    from hydro_identification.diagnosis import Candidate
    return Candidate(name, 'effect', 'x', ['f'] * k, [(0, 1)] * k, [0.0] * k, ['1'] * k,
                     ['p'] * k, corr_lengths=list(cl), ssr_halves=halves)


def test_split_half_evidence_says_which_half_prefers_which():
    """The split-half check behind ``alternatives``: per half, BIC(other) - BIC(best) from the
    per-half SSR, each signal with n / 2 / correlation length samples."""
    from hydro_identification.diagnosis import half_evidence
    n = 20000                        # 10000 per half; pressure-like signals, white residuals
    best = _candidate('a', [[1.00, 2.0, 3.0], [1.00, 2.0, 3.0]])
    both = _candidate('b', [[1.01, 2.0, 3.0], [1.01, 2.0, 3.0]])      # worse on both halves
    flip = _candidate('c', [[1.01, 2.0, 3.0], [0.99, 2.0, 3.0]])      # worse, then better
    e_both, e_flip = half_evidence(best, both, n), half_evidence(best, flip, n)
    assert e_both[0] == pytest.approx(1e4 * math.log(1.01)) and e_both[0] == e_both[1] > 0
    assert e_flip[0] > 0 > e_flip[1]
    slow = _candidate('d', [[1.01, 2.0, 3.0], [1.01, 2.0, 3.0]], cl=(100, 1, 1))
    assert half_evidence(best, slow, n)[0] == pytest.approx(100 * math.log(1.01))
    extra = _candidate('e', [[0.999, 2.0, 3.0], [0.999, 2.0, 3.0]], k=2)   # one more parameter
    assert half_evidence(best, extra, n)[0] == pytest.approx(
        1e4 * math.log(0.999) + math.log(3e4))


def test_null_case_names_nothing():
    uni, _ = measured(None, seed=3)
    res = diagnose(uni, max_effects=2)
    assert res['effects'] == []


def test_two_hidden_effects_both_found_larger_first():
    """A dead-zone and extra Coulomb friction: the dead-zone named, the friction re-calibrated
    (the model has a Coulomb term: an extra torque is its re-calibration)."""
    uni, _ = measured({'valve_deadzone': {'width': 0.08}, 'coulomb_friction': {'torque': 600.0}})
    res = diagnose(uni, max_effects=3)
    names = [c.name for c in res['effects']]
    assert names == ['valve_deadzone'], names
    assert res['fixed']['coulomb'] == pytest.approx(600.0 + 600.0, rel=0.3)
    assert worst_gap(res['gap_after']) < 0.5 * worst_gap(res['gap_before'])


def deadzone_run(tmp_path, mode: str, rate: float, seed: int) -> None:
    """12 s excitation run of the plant node (graph over DDS, recorded to tmp_path/run) of
    a crane with a hidden 0.06 dead-zone."""
    from hydro_plants.paramfile import load_yaml, packaged_params
    from hydro_scenarios.forestry_crane import run_crane
    data = load_yaml(packaged_params('forestry_crane'))
    data['effects'] = {'valve_deadzone': {'width': 0.06}}
    true = tmp_path / 'true.yaml'
    true.write_text(yaml.safe_dump(data))
    args = SimpleNamespace(duration=12.0, mode=mode, rate=rate, seed=seed, preset='',
                           plant_params=str(true), load='', trajectory='', watchdog_periods=10,
                           domain_id=None)
    run_crane(args, tmp_path / 'run', [{'family': 'excitation', 'id': 'excitation'}],
              quiet=True)


@pytest.fixture(scope='module')
def deadzone_recording(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('deadzone')
    deadzone_run(tmp, 'lockstep', 1000.0, seed=1)
    return tmp / 'run' / 'bag'


def test_cli_on_a_recording_with_a_topic_map(tmp_path, deadzone_recording):
    """End to end: the plant node with a hidden dead-zone, recorded over ROS 2; the recording
    read through an explicit topic map; the report has the documented shape, says where it
    is after every round (progress per candidate on stderr) and its numbers are those of the
    parameter file it writes."""
    tmap = tmp_path / 'map.yaml'
    tmap.write_text(yaml.safe_dump({'signals': {
        'position': {'topic': '/crane/joint_states', 'field': 'position[0]'},
        'chamber_a_pressure': {'topic': '/crane/pressure/chamber_a', 'field': 'fluid_pressure'},
        'chamber_b_pressure': {'topic': '/crane/pressure/chamber_b', 'field': 'fluid_pressure'},
        'command': {'topic': '/crane/command', 'field': 'position[0]'}}}))
    out = tmp_path / 'diag'
    proc = subprocess.run([sys.executable, '-m', 'hydro_identification.identify_cli', 'diagnose',
                           '--recording', str(deadzone_recording), '--map', str(tmap),
                           '--model', 'forestry_crane', '--out', str(out), '--max-effects', '1'],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    assert set(rep) >= {'model', 'gap_before', 'gap_after', 'missing_effects', 'augmented_params'}
    first = rep['missing_effects'][0]
    assert first['name'] == 'valve_deadzone'
    assert first['location'] == LIB['valve_deadzone'].location
    assert first['parameters']['width'] == pytest.approx(0.06, rel=0.3)
    assert rep['gap_after']['position'] < 0.5 * rep['gap_before']['position']
    assert (out / 'augmented_params.yaml').exists()
    aug = load_crane_params(out / 'augmented_params.yaml')
    assert aug.effects['valve_deadzone']['width'] == first['parameters']['width']
    for r in rep['recalibrated']:            # the final values, as written to the file
        for name, value in r['parameters'].items():
            assert MODEL.param_value(aug, name) == pytest.approx(value, rel=1e-12)
    assert rep['complete'] is True
    # dimensionless sizes print without a stray unit
    assert ' 1 (' not in first['sentence'] and '(normalised command)' in first['sentence']
    assert '[1/' in proc.stderr and 'best so far' in proc.stderr     # progress in a round
    for png in ('measured_vs_simulated.png', 'residuals.png'):
        assert (out / png).exists()


def test_a_killed_diagnosis_leaves_the_report_of_its_finished_rounds(tmp_path,
                                                                      deadzone_recording):
    """The run is killed (SIGKILL: no clean-up of any kind) as soon as its second round has
    begun; the output folder holds the first round's report and parameter file, marked
    unfinished."""
    import signal
    out = tmp_path / 'diag'
    proc = subprocess.Popen([sys.executable, '-m', 'hydro_identification.identify_cli',
                             'diagnose', '--recording', str(deadzone_recording),
                             '--model', 'forestry_crane', '--out', str(out)],
                            stderr=subprocess.PIPE, text=True)
    lines = []
    try:
        for line in proc.stderr:
            lines.append(line)
            if 'round 2: testing' in line:      # printed after round 1's report is written
                break
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert any('best: valve_deadzone' in ln for ln in lines), ''.join(lines[-5:])
    rep = json.loads((out / 'report.json').read_text())
    assert rep['complete'] is False and len(rep['rounds']) == 1
    assert rep['missing_effects'][0]['name'] == 'valve_deadzone'
    assert 'Unfinished' in (out / 'report.md').read_text()
    aug = load_crane_params(out / 'augmented_params.yaml')
    assert aug.effects['valve_deadzone']['width'] == rep['missing_effects'][0]['parameters'][
        'width']


def test_cli_on_a_realtime_recording(tmp_path, realtime_envelope):
    """A realtime-mode run (wall-clock plant, latest command held; 500 Hz, which four Python
    processes on a shared 2-core machine keep far better than 1 kHz) of a crane with a hidden
    dead-zone, read through the default topics: the workflow knows the mode from the plant's
    status topic (command acts one tick later) and names the dead-zone first. The width's
    tolerance is the quiet machine's (35 %) widened by the run's own share of periods off
    their command (twice it: at 10 % off, 55 %); a run more than a quarter off is not judged
    (skipped with its figures)."""
    deadzone_run(tmp_path, 'realtime', 500.0, seed=2)
    timing = realtime_envelope(tmp_path / 'run')
    out = tmp_path / 'diag'
    proc = subprocess.run([sys.executable, '-m', 'hydro_identification.identify_cli', 'diagnose',
                           '--recording', str(tmp_path / 'run' / 'bag'),
                           '--model', 'forestry_crane', '--out', str(out), '--max-effects', '1'],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / 'report.json').read_text())
    assert rep['mode'] == 'realtime' and rep['input_delay_periods'] == 1
    first = rep['missing_effects'][0]
    assert first['name'] == 'valve_deadzone'
    # realtime command timing jitters by a period: the width is looser than in lockstep
    assert first['parameters']['width'] == pytest.approx(0.06, rel=timing.tolerance(0.35, 2.0)), \
        timing.text
    assert rep['gap_after']['position'] < 0.5 * rep['gap_before']['position']


@pytest.fixture(scope='module')
def long_record():
    """24 s with a hidden 0.06 dead-zone: 12 windows of 2 s, so a diagnosis screens (6
    windows, half the substeps) and fits only the leaders on every window."""
    return measured({'valve_deadzone': {'width': 0.06}}, seed=7, duration=24.0)


def _diagnoser(uni, **kw):
    params = nominal()
    cond = MODEL.condition(uni, params)
    sim = MODEL.simulator(params, cond, uni.period, 2.0, burn_in_s=0.5)
    meas = sim.measured({'position': cond['q'], 'chamber_a_pressure': cond['pa'],
                         'chamber_b_pressure': cond['pb']})
    return Diagnoser(sim, meas, cond['u'], cond['qd'], **kw), params


def test_screening_names_what_the_full_search_names(long_record):
    """The quick pass (a spread subset of the windows at half the substeps, only candidates
    within reach of the leader fitted on every window) gives the verdict of the search that
    fits every candidate on every window at the full substeps, sizes within 1 %."""
    uni, _ = long_record
    lines: list[str] = []
    quick, params = _diagnoser(uni, progress=lines.append)
    assert quick.screen is not quick.full and quick.screen.fine is not None
    assert quick.screen.sim.substeps * 2 == quick.full.sim.substeps
    assert any('screening at 5 of 10 substeps' in m for m in lines), lines[:3]
    slow, _ = _diagnoser(uni, screen_windows=0)
    assert slow.screen is slow.full
    a = quick.run(MODEL.candidates(params), max_effects=2)
    b = slow.run(MODEL.candidates(params), max_effects=2)
    assert [c.name for c in a['effects']] == [c.name for c in b['effects']] == \
        ['valve_deadzone']
    assert [c.name for c in a['recalibrations']] == [c.name for c in b['recalibrations']]
    assert a['effects'][0].values[0] == pytest.approx(b['effects'][0].values[0], rel=0.01)
    assert a['effects'][0].values[0] == pytest.approx(0.06, rel=0.05)


def test_a_coarse_screen_unstable_at_some_values_simulates_them_at_full_substeps(long_record):
    """Where the halved substeps cannot integrate a candidate (a stiff corner of its bounds:
    here chamber B's hose capacitance at half its nominal, the lower bound of its
    re-calibration), that candidate's rows are simulated at the full substeps; the other
    rows keep the coarse result."""
    uni, _ = long_record
    dg, params = _diagnoser(uni)
    view = dg.screen
    name = 'chamber_b_capacitance'
    c0 = MODEL.param_value(params, name)
    values = np.array([[c0], [0.5 * c0]])
    coarse = view.sim.simulate([name], values)
    assert all(np.all(np.isfinite(v[0])) for v in coarse.values())
    assert not all(np.all(np.isfinite(v[1])) for v in coarse.values())   # unstable at 5
    out = dg._simulate([name], values, view)
    fine = view.fine.sim.simulate([name], values[1:])
    assert all(np.all(np.isfinite(v)) for v in fine.values())             # stable at 10
    for k in out:
        np.testing.assert_array_equal(out[k][1], fine[k][0])
        np.testing.assert_array_equal(out[k][0], coarse[k][0])
