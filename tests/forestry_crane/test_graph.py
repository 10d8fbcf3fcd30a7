"""Integration tests: the crane node set as real processes over DDS on an isolated domain."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hydro_recording.bag import open_recording
from hydro_scenarios.run_report import load_run
from hydro_scenarios.forestry_crane import run_crane
from hydro_scenarios.orchestration import NodeSet, ScenarioError

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable


def crane_args(**kw):
    base = dict(duration=2.0, mode='lockstep', rate=1000.0, seed=0, preset='nominal',
                plant_params='', load='', trajectory='', watchdog_periods=10, domain_id=None)
    base.update(kw)
    return SimpleNamespace(**base)


def run_procs(pattern: str) -> list[int]:
    """PIDs of live processes whose command line contains ``pattern``."""
    out = subprocess.run(['pgrep', '-f', pattern], capture_output=True, text=True)
    return [int(p) for p in out.stdout.split() if int(p) != os.getpid()]


def wait_for(cond, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.1)
    raise AssertionError(f'timed out waiting for {what}')


def joint_positions(bag: Path) -> np.ndarray:
    rec = open_recording(bag)
    return np.array([m.position[0] for _, _, m in rec.messages('/crane/joint_states')])


def test_lockstep_recording_is_complete_and_deterministic(tmp_path):
    summaries = []
    for i in range(2):
        summaries.append(run_crane(crane_args(), tmp_path / f'run{i}',
                                   [{'family': 'pid', 'id': 'pid'}], quiet=True))
    s = summaries[0]
    assert s['finished'] and s['periods'] == 2000
    assert s['supervisor']['missed_periods'] == 0
    rec = open_recording(tmp_path / 'run0' / 'bag')
    for topic, published in s['published'].items():
        assert rec.topics[topic].count == published, topic
    assert rec.topics['/crane/command'].count == 2000
    a, b = joint_positions(tmp_path / 'run0' / 'bag'), joint_positions(tmp_path / 'run1' / 'bag')
    assert len(a) == 2000 and np.array_equal(a, b)
    assert np.ptp(a) > 0.05          # the boom moved: this is a closed loop, not a stand-still


def test_recording_reads_back_with_rosbags(tmp_path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    run_crane(crane_args(duration=1.0), tmp_path / 'run', [{'family': 'pid', 'id': 'pid'}],
              quiet=True)
    with AnyReader([tmp_path / 'run' / 'bag'],
                   default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == '/crane/pressure/chamber_a']
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
    assert len(msgs) == 1000
    assert all(0 < m.fluid_pressure < 25e6 for m in msgs)


def test_controller_swap_mid_run_leaves_no_gap(tmp_path):
    out = tmp_path / 'swap'
    summary = run_crane(crane_args(duration=6.0), out, [
        {'family': 'pid', 'id': 'pid'},
        {'family': 'smc1_sd', 'id': 'smc1_sd', 'activate_at': 2.5, 'warmup': 50,
         'start_delay_s': 0.01}], quiet=True)
    # the bar: no gap longer than one period (a late answer to the first stamp, when
    # both controllers start together, costs at most one)
    assert summary['supervisor']['missed_periods'] <= 1
    d = load_run(out / 'bag', 'forestry_crane')
    assert all(d.source), 'every period was answered by some controller'
    changes = [(t, a, b) for t, a, b in zip(d.t[1:], d.source[:-1], d.source[1:]) if a != b]
    assert len(changes) == 1
    t_swap, old, new = changes[0]
    assert (old, new) == ('pid', 'smc1_sd')
    # at activate_at, or later if the process joined later (then after its warm-up)
    assert 2.5 <= t_swap < 5.5
    assert [c['controller'] for c in d.claims] == ['pid', 'smc1_sd']
    # at the claimed time, or later when the claim (transient local) reached the controller
    # in charge late: then both answered and the plant took the first answer (no gap)
    assert d.claims[1]['t'] - 2e-3 <= t_swap < d.claims[1]['t'] + 1.0


def test_watchdog_puts_valve_neutral_after_controller_is_killed(tmp_path):
    out = tmp_path / 'wd'
    killed = {}

    def kill_controller(nodes, t):
        if t >= 1.0 and not killed:
            c = nodes.child('controller_pid')
            c.may_exit = True
            os.killpg(c.proc.pid, signal.SIGKILL)
            killed['at'] = t
    s = run_crane(crane_args(duration=4.0, watchdog_periods=25), out,
                  [{'family': 'pid', 'id': 'pid'}], quiet=True, on_progress=kill_controller)
    assert killed and s['finished'] and s['periods'] == 4000
    sup = s['supervisor']
    assert sup['watchdog_trips'] == 1
    trip = next(e for e in sup['events'] if e['event'] == 'watchdog_tripped')
    last_cmd = s['controllers']['pid']['last_stamp_s']
    # neutral exactly after the configured number of periods without a command
    assert trip['t'] == pytest.approx(last_cmd + 25e-3, abs=1.5e-3)
    d = load_run(out / 'bag', 'forestry_crane')
    after = d.t > trip['t'] + 0.01
    assert after.sum() > 1000
    pa = d.pressures['chamber_a'][after]
    # within the transducer's range: a chamber at its vapour floor (-91.3 kPa, reached when
    # the valve closes while the boom moves, as it may at the kill's instant) reads, with the
    # sensor noise, the range's end of -1 bar
    assert np.all(pa < 23.5e6) and np.all(pa >= -1e5)
    assert np.ptp(d.position[after]) < 0.01      # valve closed: the boom holds (slow creep only)
    rep = json.loads((out / 'plant_summary.json').read_text())
    assert rep['supervisor']['watchdog_trips'] == 1


def test_bad_commands_are_rejected_or_clamped_never_integrated(tmp_path):
    nodes = NodeSet(tmp_path / 'bad')
    try:
        nodes.start('plant', 'hydro_plants.plant_node', {
            'duration': 1.0, 'summary_path': str(tmp_path / 'bad' / 'summary.json'),
            'watchdog_periods': 1000}, namespace='/crane', ends_run=True)
        bad = nodes.start_cmd('bad', [PY, str(ROOT / 'tests' / 'helpers' / 'bad_controller.py')])
        nodes.wait(timeout=120)
        os.killpg(bad.proc.pid, signal.SIGINT)
        bad.proc.wait(timeout=20)
    finally:
        nodes.stop()
    sent = json.loads(bad.log.read_text().strip().splitlines()[-1])
    s = json.loads((tmp_path / 'bad' / 'summary.json').read_text())
    sup = s['supervisor']
    assert sent['total'] >= 1000
    assert sup['rejected_nonfinite'] == sent['nonfinite'] > 0
    assert sup['clamped'] == sent['out_of_range'] > 0
    assert s['malformed_commands'] == sent['malformed'] > 0
    assert sup['missed_periods'] >= sent['malformed']
    assert all(math.isfinite(v) for v in s['final_state'].values())
    assert any(e['event'] == 'rejected_nonfinite' for e in sup['events'])
    # exact counts per kind; each bad command logged as a warning, rate limited
    assert sup['event_counts']['rejected_nonfinite'] == sup['rejected_nonfinite']
    assert sup['event_counts']['clamped'] == sup['clamped']
    from hydro_plants.plant_node import WARN_EVERY, WARN_FIRST
    from hydro_plants.supervision import worth_logging
    log = (tmp_path / 'bad' / 'logs' / 'plant.log').read_text()
    for kind, what in (('rejected_nonfinite', 'rejected a non-finite command'),
                       ('clamped', 'clamped an out-of-range command')):
        expected = sum(worth_logging(n, WARN_FIRST, WARN_EVERY) for n in range(1, sup[kind] + 1))
        assert log.count(what) == expected, kind


def test_realtime_run_reports_deadlines_and_command_age(tmp_path):
    s = run_crane(crane_args(duration=2.0, mode='realtime'), tmp_path / 'rt',
                  [{'family': 'pid', 'id': 'pid'}], quiet=True)
    rt = s['realtime']
    # duration is wall-clock time in realtime: at most duration x rate ticks
    assert s['finished'] and 0 < s['periods'] <= 2000 and s['wall_s'] >= 2.0
    assert 'deadline_misses' in rt and rt['command_age_mean_s'] > 0
    assert rt['command_age_p99_s'] < 0.1
    assert open_recording(tmp_path / 'rt' / 'bag').topics['/crane/command'].count > 1000


NODE_LOGS = ('plant', 'reference', 'controller_pid')


def test_a_healthy_lockstep_run_misses_no_period_and_logs_cleanly(tmp_path):
    """Time starts only when the whole loop can answer period 0 (the controller's first
    control-law call is made before it attaches), so a healthy run has no late command and no
    period without a command even with a short lockstep timeout; and the nodes shut down
    without logging to a context that is gone."""
    from hydro_scenarios.runs import controller_params
    out = tmp_path / 'healthy'
    nodes = NodeSet(out)
    args = crane_args(duration=1.0)
    try:
        nodes.start('recorder', 'hydro_recording.recorder_node',
                    {'output': str(out / 'bag'), 'machine': 'forestry_crane'}, namespace='/crane')
        nodes.start('plant', 'hydro_plants.plant_node', {
            'duration': 1.0, 'summary_path': str(out / 'plant_summary.json'),
            'lockstep_timeout': 0.2, 'min_state_subscribers': 2, 'min_clock_subscribers': 2,
            'min_topic_subscribers': 1}, namespace='/crane', ends_run=True)
        nodes.start('reference', 'hydro_controllers.reference_node', {'min_subscribers': 2},
                    namespace='/crane')
        nodes.start('controller_pid', 'hydro_controllers.controller_node',
                    controller_params(args, 'smc1_sd', 'smc1_sd', machine='forestry_crane'),
                    namespace='/crane',
                    node_name='controller_smc1_sd')
        nodes.wait(timeout=120)
    finally:
        nodes.stop()
    s = json.loads((out / 'plant_summary.json').read_text())
    assert s['finished'] and s['periods'] == 1000
    assert s['late_commands'] == 0 and s['supervisor']['missed_periods'] == 0
    assert s['supervisor']['stale'] == 0 and s['supervisor']['event_counts'] == {}
    for name in NODE_LOGS:
        log = (out / 'logs' / f'{name}.log').read_text()
        assert 'Failed to publish log message' not in log, (name, log)
        assert 'Traceback' not in log, (name, log)
    assert all(c.returncode == 0 for c in nodes.children if c.name in NODE_LOGS), \
        [(c.name, c.returncode) for c in nodes.children]


def _scenario(out: Path, *extra) -> subprocess.Popen:
    return subprocess.Popen([PY, str(ROOT / 'scenarios' / 'crane_tracking.py'), '--controller',
                             'pid', '--out', str(out), *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_a_killed_node_fails_the_scenario_and_leaves_no_process(tmp_path):
    out = tmp_path / 'killed'
    proc = _scenario(out, '--duration', '60')
    try:
        wait_for(lambda: 'progress t=' in (out / 'logs' / 'plant.log').read_text()
                 if (out / 'logs' / 'plant.log').exists() else False, 90, 'plant progress')
        victims = run_procs(str(out / 'params' / 'reference.yaml'))
        assert victims
        for pid in victims:
            os.kill(pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1
    assert 'reference exited unexpectedly' in err
    wait_for(lambda: not run_procs(str(out)), 15, 'no process of the run left')


def test_ctrl_c_stops_every_node(tmp_path):
    out = tmp_path / 'sigint'
    proc = _scenario(out, '--duration', '60')
    try:
        wait_for(lambda: len(run_procs(str(out / 'params'))) >= 4, 60, 'all nodes started')
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGINT
    wait_for(lambda: not run_procs(str(out)), 15, 'no process of the run left')


def test_bad_plant_parameter_file_is_a_clear_error(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('model: forestry_crane\nhydraulics: {bulk_modulus: -1}\n')
    proc = _scenario(tmp_path / 'run', '--duration', '1', '--plant-params', str(bad))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert 'hydraulics.bulk_modulus' in err
    assert 'Traceback' not in err.split('plant failed')[0]
    wait_for(lambda: not run_procs(str(tmp_path / 'run')), 15, 'no process of the run left')


def test_occupied_run_folder_is_refused(tmp_path):
    (tmp_path / 'run').mkdir()
    (tmp_path / 'run' / 'keep.txt').write_text('precious')
    with pytest.raises(ScenarioError):
        from hydro_scenarios.runs import prepare_out
        prepare_out(tmp_path / 'run', 'x')
    assert (tmp_path / 'run' / 'keep.txt').read_text() == 'precious'


def test_realtime_swap_happens_at_the_run_time_asked(tmp_path):
    """In realtime the stamps are the wall clock; activate_at is run time (seconds from the
    plant's first measurement), which a controller joining later learns from the plant's
    status. Before, it counted from its own first stamp, so a controller that joined a few
    seconds into the run swapped that much late (here: after the end of the run)."""
    out = tmp_path / 'rtswap'
    # it joins 4 wall seconds after the start (1-3 s into the run) and may take 3-4 s to come
    # up on a loaded machine (a CI run: attached 6.1 s into the run); it must be warm a
    # takeover lead (1 s) before activate_at to claim it: 9 s leaves room
    run_crane(crane_args(duration=11.0, mode='realtime'), out, [
        {'family': 'pid', 'id': 'pid'},
        {'family': 'smc1_sd', 'id': 'smc1_sd', 'activate_at': 9.0, 'warmup': 50,
         'start_delay_s': 4.0}], quiet=True)
    d = load_run(out / 'bag', 'forestry_crane')
    firsts = [t for t, s in zip(d.t, d.source) if s == 'smc1_sd']
    assert firsts, 'the second controller never commanded'
    # the first answer at or after the claimed stamp (a tick is ~1 ms, late ones a few)
    assert 8.99 <= firsts[0] <= 9.05, firsts[0]
    claim = [c for c in d.claims if c['controller'] == 'smc1_sd']
    assert claim and abs(claim[0]['t'] - 9.0) < 2e-3
