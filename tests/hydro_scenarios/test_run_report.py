"""Run reports: joining the reference in realtime, settling in words, counters explained, the
plots a user reads; and the README's realtime example end to end for every machine."""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hydro_controllers import metrics
from hydro_recording.recorder_node import Rosbag2McapWriter
from hydro_scenarios.run_report import (join_reference, load_run, render_markdown,
                                             write_run_report)
from hydro_msgs_py import cdr
from hydro_msgs_py.interfaces import machine_interface

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable
NS = 1_000_000_000
T_WALL = 1_765_000_000 * NS       # a wall-clock epoch, as realtime stamps are


def _fake_run(run_dir: Path, realtime: bool, n: int = 2000, h_ns: int = 1_000_000,
              garbage_every: int = 0) -> None:
    """A crane run folder as the scenario leaves it: bag + plant_summary.json.

    realtime: measurement stamps on the wall clock with jitter; the reference answers the
    measurement stamped s with the trajectory at s + h stamped s + h (the reference node's
    realtime rule), so no reference stamp equals a measurement stamp. lockstep: all stamps
    k h from 0. ``garbage_every``: every so many periods also bytes that are no JointState on
    the command topic (a misbehaving publisher's, recorded as they came)."""
    mi = machine_interface('forestry_crane')
    rng = np.random.default_rng(1)
    w = Rosbag2McapWriter(run_dir / 'bag')
    tid = {t: w.add_topic(t, ty, offered_qos_profiles=[]) for t, ty in (
        (mi.joint_states, 'sensor_msgs/msg/JointState'),
        (mi.reference, 'trajectory_msgs/msg/JointTrajectory'),
        (mi.command, 'sensor_msgs/msg/JointState'),
        *((mi.pressure(p), 'sensor_msgs/msg/FluidPressure') for p in mi.pressures))}
    js = cdr.JointStateEncoder('', mi.joints)
    cmd = cdr.JointStateEncoder('pid', mi.commands)
    ref = cdr.JointTrajectoryEncoder(mi.joints, [0, h_ns])
    fp = {p: cdr.FluidPressureEncoder(p) for p in mi.pressures}

    def traj(t_s: float) -> float:      # lift 0.2 rad in 1 s, then rest
        return 0.2 * min(1.0, t_s)

    t0 = T_WALL if realtime else 0
    s = t0
    for k in range(n):
        if realtime:
            s = s + h_ns + int(rng.integers(-200_000, 400_000)) if k else t0
        else:
            s = k * h_ns
        t_s = (s - t0) / NS
        q = traj(t_s) + 1e-3 * math.sin(7 * t_s)         # 1 mrad error, known
        w.write(tid[mi.joint_states], s, js.encode(s, [q], [], [0.0]))
        for p in mi.pressures:
            w.write(tid[mi.pressure(p)], s, fp[p].encode(s, 30e5))
        w.write(tid[mi.command], s + 10, cmd.encode(s, [0.1 * math.sin(t_s)]))
        if garbage_every and k % garbage_every == 5:
            w.write(tid[mi.command], s + 20, b'\x00\x01\x00\x00\x05\x00\x00')
        rs = s + h_ns if realtime else s
        pts = [([traj((rs - t0) / NS)], [0.0], [0.0]), ([traj((rs - t0 + h_ns) / NS)], [0.0],
                                                        [0.0])]
        w.write(tid[mi.reference], rs, ref.encode(rs, pts))
    w.close()
    summary = {
        'machine': 'forestry_crane', 'mode': 'realtime' if realtime else 'lockstep',
        'periods': n, 'simulated_s': n * h_ns / NS, 'wall_s': 2.0, 'published': {},
        'supervisor': {'rejected_nonfinite': 0, 'clamped': 0, 'wrong_length': 0,
                       'missed_periods': 0, 'watchdog_trips': 0, 'events': []},
        'late_commands': 0,
        'realtime': ({'deadline_misses': 3, 'max_lateness_s': 0.0021,
                      'command_age_mean_s': 0.0004, 'command_age_p99_s': 0.0011,
                      'command_age_max_s': 0.002} if realtime else None)}
    (run_dir / 'plant_summary.json').write_text(json.dumps(summary))


@pytest.mark.parametrize('realtime', [False, True])
def test_report_on_realtime_and_lockstep_stamps(tmp_path, realtime):
    _fake_run(tmp_path, realtime)
    rep = write_run_report(tmp_path, {'title': 't', 'mode': 'x'}, 'forestry_crane')
    m = rep['metrics']
    # every measurement after the first has a reference; the error is the known 1 mrad sine
    assert m['samples_with_reference'] >= m['samples'] - 1
    assert m['reference_join'] == ('interpolated' if realtime else 'exact')
    assert m['rmse'] == pytest.approx(1e-3 / math.sqrt(2), rel=0.03)
    assert m['max_error'] == pytest.approx(1e-3, rel=0.02)
    assert m['settling']['verdict'] == 'never_left_band'
    assert m['settling']['settle_from_s'] == pytest.approx(1.0, abs=0.01)
    md = (tmp_path / 'report.md').read_text()
    assert 'nothing to settle' in md and 'what it counts' in md
    if realtime:
        assert 'deadline misses' in md and 'command age' in md and '3 of 2000' in md
    for f in ('tracking.png', 'error.png', 'command.png', 'pressures.png'):
        assert (tmp_path / f).stat().st_size > 1000


def test_undecodable_messages_are_skipped_and_counted(tmp_path):
    """A recording holding bytes that are no message of the topic's type (a rogue command
    publisher's, recorded as ros2 bag records them): the report and the identification's
    reader skip those and count them; everything else reads as without them."""
    from hydro_identification.signals import load_signals
    _fake_run(tmp_path / 'clean', False)
    _fake_run(tmp_path / 'bad', False, garbage_every=100)
    clean = write_run_report(tmp_path / 'clean', {'title': 't'}, 'forestry_crane', plots=False)
    bad = write_run_report(tmp_path / 'bad', {'title': 't'}, 'forestry_crane', plots=False)
    assert bad['recording']['undecodable'] == {'/crane/command': 20}
    assert clean['recording']['undecodable'] == {}
    assert bad['metrics'] == clean['metrics']
    sig = load_signals(tmp_path / 'bad' / 'bag')      # the machine found from the topics
    assert sig['command'].n_raw == 2020 and sig['command'].missing == 20
    assert sig['command'].n == 2000 and sig['position'].missing == 0


def test_join_reference_interpolates_and_leaves_gaps_unknown():
    rs = np.array([10, 20, 30, 40, 100, 110], dtype=np.int64)
    rp = np.array([1.0, 2.0, 3.0, 4.0, 10.0, 11.0])
    stamps = np.array([5, 15, 20, 35, 70, 105, 120], dtype=np.int64)
    ref, how = join_reference(stamps, rs, rp)
    assert how == 'interpolated'
    assert np.isnan(ref[0]) and np.isnan(ref[4]) and np.isnan(ref[6])  # outside, in a gap
    assert ref[1] == pytest.approx(1.5) and ref[2] == 2.0 and ref[3] == pytest.approx(3.5)
    assert ref[5] == pytest.approx(10.5)


def test_settling_verdicts():
    t = np.arange(0, 3, 0.001)
    r = np.minimum(t, 1.0)
    band = 0.02
    assert metrics.settling_after_motion(t, r, np.zeros_like(t), band)['verdict'] == \
        'never_left_band'
    e = np.where(t < 1.3, 0.05, 0.0)
    st = metrics.settling_after_motion(t, r, e, band)
    assert st['verdict'] == 'settled' and st['settling_time_s'] == pytest.approx(0.3, abs=2e-3)
    assert metrics.settling_after_motion(t, r, np.full_like(t, 0.05), band)['verdict'] == \
        'not_settled'
    assert metrics.settling_after_motion(t, np.sin(t), 0 * t, band)['verdict'] == \
        'reference_never_rests'


def test_report_without_any_reference_says_so(tmp_path):
    _fake_run(tmp_path, realtime=False, n=300)
    d = load_run(tmp_path / 'bag', 'forestry_crane')
    d.reference[:] = np.nan
    from hydro_scenarios.run_report import compute_metrics
    m = compute_metrics(d)
    assert m['rmse'] is None and 'not available' in m['note']
    md = render_markdown({'metrics': m, 'scenario': {'title': 'x'}, 'machine': 'forestry_crane',
                          'plant': {'periods': 1, 'simulated_s': 0.001, 'missed_periods': 0,
                                    'watchdog_trips': 0, 'rejected_nonfinite_commands': 0,
                                    'clamped_commands': 0, 'late_commands': 0, 'events': []},
                          'swaps': [], 'recording': {'messages': {}, 'published_by_plant': {}}})
    assert '| RMSE | n/a |' in md


@pytest.mark.parametrize('script,machine', [('crane_tracking.py', 'forestry_crane'),
                                            ('pneumatic_tracking.py', 'pneumatic_cylinder')])
def test_realtime_scenario_writes_the_full_report(tmp_path, ros_env, script, machine):
    """The README's realtime example: exit 0 and a report with RMSE, deadline misses and
    command age, for every machine."""
    out = tmp_path / 'rt'
    # the pneumatic sine's evaluation starts after its one-period ramp
    extra = ['--trajectory', 'sine_1.0Hz', '--duration', '2.5'] \
        if machine == 'pneumatic_cylinder' else ['--duration', '2']
    p = subprocess.run([PY, str(ROOT / 'scenarios' / script), '--mode', 'realtime',
                        '--out', str(out), *extra], env=ros_env,
                       capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, p.stderr[-3000:]
    rep = json.loads((out / 'report.json').read_text())
    m = rep['metrics']
    assert m['reference_join'] == 'interpolated'
    # a quiet machine joins nearly every sample; on a loaded one the reference node falls
    # behind in places and gaps of more than three periods stay unknown (0.73-0.84 seen)
    assert m['samples_with_reference'] > 0.5 * m['samples']
    assert math.isfinite(m['rmse']) and m['rmse'] > 0
    rt = rep['plant']['realtime']
    assert rt['command_age_mean_s'] > 0 and 'deadline_misses' in rt
    md = (out / 'report.md').read_text()
    assert '## Realtime' in md and 'command age' in md


def test_rare_events_are_reported_beside_a_flapping_watchdog(tmp_path):
    _fake_run(tmp_path, realtime=True, n=300)
    summary = json.loads((tmp_path / 'plant_summary.json').read_text())
    t0 = T_WALL / NS
    flaps = [{'t': t0 + 0.001 * k, 'event': 'watchdog_tripped' if k % 2 else
              'watchdog_recovered'} for k in range(200)]
    summary['supervisor']['events'] = sorted(
        flaps + [{'t': t0 + 0.1505, 'event': 'rejected_nonfinite', 'values': ['nan']}],
        key=lambda e: e['t'])
    (tmp_path / 'plant_summary.json').write_text(json.dumps(summary))
    rep = write_run_report(tmp_path, {'title': 't'}, 'forestry_crane', plots=False)
    events = rep['plant']['events']
    assert [e['event'] for e in events].count('rejected_nonfinite') == 1
    assert len(events) == 21          # 5 first + 5 last of each watchdog kind, and the NaN
    nan = next(e for e in events if e['event'] == 'rejected_nonfinite')
    assert nan['t'] == pytest.approx(0.1505, abs=1e-6)   # on the run's time line, not wall
    assert 'rejected_nonfinite' in (tmp_path / 'report.md').read_text()
