"""The Tables I-VI reproduction of seed 001: claim logic on the paper's own figures, and the
scenario's command line and report shape (a reduced matrix, in-process only)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from hydro_plants.paramfile import load_yaml, packaged_params
from hydro_scenarios.pneumatic_cylinder import experiment as pn

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / 'scenarios' / 'pneumatic_tables.py'
ROW_KEYS = {'trajectory', 'controller', 'payload_kg', 'orientation', 'paper_mean_mm',
            'sim_mean_mm', 'sim_std_mm'}


def paper_as_simulation(changes: dict | None = None) -> dict:
    """summarise()-shaped tables whose 'simulated' figures are the paper's own."""
    tables: dict = {}
    for case in pn.all_cases():
        tests = list(case.paper_tests)
        mean = (changes or {}).get((case.table, case.trajectory, case.controller), case.paper_mean)
        row = {'trajectory': case.trajectory, 'controller': case.controller,
               'payload_kg': case.payload, 'orientation': case.orientation,
               'paper_mean_mm': case.paper_mean, 'paper_tests_mm': tests,
               'sim_mean_mm': mean, 'sim_std_mm': 0.02, 'sim_tests_mm': tests,
               'ratio_sim_to_paper': mean / case.paper_mean,
               'sim_max_abs_error_mm': {'smcl': 0.7, 'smcn': 0.45}[case.controller],
               'sim_saturated_fraction': 0.2 if case.trajectory == 'sine_1.0Hz' else 0.0}
        if case.trajectory == 'cycloidal':
            row['sim_max_abs_sse_mm'] = 0.005
        tables.setdefault(case.table, []).append(row)
    return tables


def test_every_claim_holds_on_the_papers_own_figures():
    claims = pn.evaluate_claims(paper_as_simulation())
    assert len(claims) == 12
    assert [c['id'] for c in claims if not c['held']] == []
    assert sum(c['named_in_issue'] for c in claims) == 6
    avg = next(c for c in claims if c['id'] == 'overall_average')['sim_average_mm']
    assert avg['smcl'] == pytest.approx(0.51, abs=0.005)      # the paper's 70-test averages
    assert avg['smcn'] == pytest.approx(0.42, abs=0.005)


def test_claims_follow_the_figures_not_a_script():
    swapped = paper_as_simulation({('I', tr, 'smcn'): 1.0 for tr in pn.TRAJECTORIES})
    held = {c['id']: c['held'] for c in pn.evaluate_claims(swapped)}
    assert not held['smcn_better_nominal']
    heavy_equal = paper_as_simulation({('II', 'sine_0.5Hz', 'smcn'): 0.30,
                                         ('II', 'cycloidal', 'smcn'): 0.24})
    held = {c['id']: c['held'] for c in pn.evaluate_claims(heavy_equal)}
    assert not held['heavy_hurts_smcn_more'] and held['light_hurts_smcl_more']
    partial = {k: v for k, v in paper_as_simulation().items() if k in ('I', 'IV')}
    ids = {c['id'] for c in pn.evaluate_claims(partial)}
    assert 'smcn_better_nominal' in ids and 'heavy_hurts_smcn_more' not in ids


def test_scenario_writes_the_report_the_issue_asks_for(tmp_path):
    out = tmp_path / 'tables'
    proc = subprocess.run([sys.executable, str(SCRIPT), '--out', str(out), '--repetitions', '2',
                           '--tables', 'I,IV', '--no-graph', '--no-plots'],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rep = json.loads((out / 'report.json').read_text())
    assert set(rep['tables']) == {'I', 'IV'}
    assert len(rep['tables']['I']) == 8 and len(rep['tables']['IV']) == 4
    for row in rep['tables']['I'] + rep['tables']['IV']:
        assert ROW_KEYS <= set(row)
        assert row['sim_mean_mm'] > 0 and len(row['sim_tests_mm']) == 2
    assert rep['tables']['IV'][0]['orientation'] == 'vertical'
    assert rep['claims'] and all({'claim', 'held', 'reason'} <= set(c) for c in rep['claims'])
    assert all(isinstance(c['held'], bool) and c['reason'] for c in rep['claims'])
    md = (out / 'report.md').read_text()
    assert '## Table I:' in md and '## Table IV:' in md and '| paper mean |' in md
    assert (out / 'tables' / 'table_IV.md').read_text().startswith('## Table IV:')
    assert 'claims held' in proc.stdout


def test_scenario_runs_the_matrix_on_another_plant_file(tmp_path):
    """--plant-params: the rig is that file (here the packaged one with a Stribeck curve in
    the sliding friction); the controllers keep their nominal models. The run is the same
    matrix with other figures, and the report says which plant file it used."""
    data = load_yaml(packaged_params('pneumatic_cylinder'))
    data['friction']['stribeck_velocity'] = 0.01
    rig = tmp_path / 'stribeck_rig.yaml'
    rig.write_text(yaml.safe_dump(data))
    runs = {}
    for name, extra in (('packaged', []), ('stribeck', ['--plant-params', str(rig)])):
        out = tmp_path / name
        proc = subprocess.run([sys.executable, str(SCRIPT), '--out', str(out),
                               '--repetitions', '1', '--tables', 'I', '--no-graph',
                               '--no-plots', *extra], capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        runs[name] = json.loads((out / 'report.json').read_text())
    assert runs['packaged']['meta']['plant_params'] == 'packaged'
    assert runs['stribeck']['meta']['plant_params'] == str(rig)
    sine = {n: next(r['sim_mean_mm'] for r in rep['tables']['I']
                    if r['trajectory'] == 'sine_0.5Hz' and r['controller'] == 'smcl')
            for n, rep in runs.items()}
    assert sine['stribeck'] > 1.2 * sine['packaged'], sine     # friction held up at low speed
    bad = tmp_path / 'bad.yaml'
    data['friction']['stribeck_velocity'] = -1.0
    bad.write_text(yaml.safe_dump(data))
    for arg, message in ((bad, 'stribeck_velocity'), (tmp_path / 'missing.yaml', 'not a file')):
        proc = subprocess.run([sys.executable, str(SCRIPT), '--out', str(tmp_path / 'x'),
                               '--plant-params', str(arg)], capture_output=True, text=True,
                              timeout=60)
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr
        assert 'Traceback' not in proc.stderr
    assert not (tmp_path / 'x').exists()


def test_scenario_refuses_bad_arguments(tmp_path):
    for extra in (['--tables', 'VII'], ['--repetitions', '0']):
        proc = subprocess.run([sys.executable, str(SCRIPT), '--out', str(tmp_path / 'x'),
                               *extra], capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2 and 'error' in proc.stderr
    full = tmp_path / 'full'
    full.mkdir()
    (full / 'keep.txt').write_text('precious')
    proc = subprocess.run([sys.executable, str(SCRIPT), '--out', str(full)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and 'not empty' in proc.stderr
    assert (full / 'keep.txt').read_text() == 'precious'


def test_valve_command_chain_play_rounding_and_latency():
    """The rig's command chain of the packaged file: a 0.4 % play, 12-bit rounding, noise;
    the adapter holds the old command for the output latency."""
    from hydro_plants.pneumatic_cylinder.adapter import (PneumaticAdapter, command_chain_of_file,
                                                         rig_effects_on)
    from hydro_plants.pneumatic_cylinder.valve import CommandChainConstants, ValveCommandChain
    packaged = command_chain_of_file(None)
    assert packaged.hysteresis == 0.004 and packaged.dac_bits == 12
    assert packaged.electrical_noise_std > 0 and packaged.output_latency > 0
    # the packaged file is the nominal model: its plant runs without them; the Tables rig
    # and the graph case's plant file switch them on
    assert not rig_effects_on(None)
    assert not PneumaticAdapter(None, None, 2e-3, seed=0).chain.active
    assert pn.case_command_chain() == packaged
    case = pn.case_params_file_dict(pn.case_params(pn.Case('I', 'sine_0.5Hz', 'smcn')),
                                    packaged, pn.case_presliding_stiffness())
    assert case['rig_effects'] is True and case['valve_command'] == packaged.to_dict()
    play = ValveCommandChain(CommandChainConstants(hysteresis=0.004), 2.5)
    assert play.apply(0.005) == 0.0                       # inside the 0.02 V wide loop
    assert play.apply(0.11) == pytest.approx(0.10)        # dragged along at the half width
    assert play.apply(0.105) == pytest.approx(0.10)       # reversal: held
    assert play.apply(0.0) == pytest.approx(0.01)
    dac = ValveCommandChain(CommandChainConstants(dac_bits=12), 2.5)
    assert dac.apply(0.1234) == pytest.approx(round(0.1234 / (5 / 4096)) * 5 / 4096)
    assert dac.apply(9.0) == 2.5
    with pytest.raises(ValueError, match='valve_command.hysteresis'):
        CommandChainConstants.from_dict({'hysteresis': -1, 'bogus': 1})
    late = PneumaticAdapter(None, None, 2e-3, seed=0, command_chain=CommandChainConstants(
        output_latency=1e-3))
    prompt = PneumaticAdapter(None, None, 2e-3, seed=0, command_chain=CommandChainConstants())
    for a in (late, prompt):
        a.step(0.0, [2.5])
    # half the period at the old (holding) command: about half the pressure rise
    rise = [a.true_state()['chamber_a_pressure'] - prompt.model.equilibrium(0.0)[0, 2]
            for a in (late, prompt)]
    assert 0.3 * rise[1] < rise[0] < 0.7 * rise[1]


def test_presliding_deflects_the_payload_the_encoder_reads():
    """Pre-sliding: a stuck slide pushed by 60 N (below the 83 N break-away) reads
    60 N / sigma0 further on; off (0) it reads the rigid stick of eq. (6)."""
    from hydro_plants.pneumatic_cylinder.adapter import (PneumaticAdapter,
                                                         presliding_stiffness_of_file)
    from hydro_plants.pneumatic_cylinder.valve import CommandChainConstants
    sigma0 = presliding_stiffness_of_file(None)
    assert sigma0 == pytest.approx(83.0 / 20e-6, rel=0.01)     # 20 um at break-away
    assert pn.case_presliding_stiffness() == sigma0             # on in the Tables rig
    quiet = CommandChainConstants()
    soft = PneumaticAdapter(None, None, 2e-3, seed=0, load='constant:torque=60',
                            command_chain=quiet, sensor_noise=False,
                            presliding_stiffness=sigma0)
    rigid = PneumaticAdapter(None, None, 2e-3, seed=0, load='constant:torque=60',
                             command_chain=quiet, sensor_noise=False, presliding_stiffness=0.0)
    for i in range(50):
        for a in (soft, rigid):
            a.step(i * 2e-3, [0.0])
    assert soft.true_state()['position'] == rigid.true_state()['position'] == 0.0   # stuck
    assert rigid.measure(0).position[0] == 0.0
    assert soft.payload_offset(0.1) == pytest.approx(60.0 / sigma0, abs=1e-9)
    assert soft.measure(int(0.1e9)).position[0] == pytest.approx(1e-5)   # 14.5 um -> 1 count


def test_tracking_refuses_a_run_shorter_than_the_sine_ramp(tmp_path):
    """A sine run that ends before its evaluation window (the one-period start-up ramp) has
    no RMSE to report: a one-line error before any node starts, not a crash at the end."""
    proc = subprocess.run([sys.executable, str(SCRIPT.parent / 'pneumatic_tracking.py'),
                           '--controller', 'smcn', '--trajectory', 'sine_0.5Hz', '--duration',
                           '2', '--out', str(tmp_path / 'short')], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2 and 'evaluation window' in proc.stderr
    assert 'Traceback' not in proc.stderr and not (tmp_path / 'short').exists()
