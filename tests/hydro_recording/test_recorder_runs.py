"""The recorder in scenario runs: lockstep recordings are in simulation time (what
`ros2 bag record --use-sim-time` gives, so `ros2 bag play` and Foxglove show the simulated
time line), realtime ones in wall-clock time; the recorder warns only about topics that
should have been there and logs nothing through a dead context."""
from __future__ import annotations

import time
from pathlib import Path
from types import SimpleNamespace

import yaml

from hydro_recording.bag import open_recording
from hydro_scenarios.forestry_crane import run_crane

def crane_args(**kw):
    base = dict(duration=2.0, mode='lockstep', rate=1000.0, seed=0, preset='nominal',
                plant_params='', load='', trajectory='', watchdog_periods=10, domain_id=None)
    base.update(kw)
    return SimpleNamespace(**base)


def bag_times(bag: Path) -> dict:
    """starting_time and duration (s) as metadata.yaml, rosbags and the MCAP file say."""
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    out = {'metadata': (info['starting_time']['nanoseconds_since_epoch'] / 1e9,
                        info['duration']['nanoseconds'] / 1e9)}
    mcap = next(bag.glob('*.mcap'))
    with Reader(bag) as reader:
        out['rosbags'] = (reader.start_time / 1e9, reader.duration / 1e9)
        logs = [t for _, t, _ in reader.messages()]
        out['rosbags messages'] = (min(logs) / 1e9, (max(logs) - min(logs)) / 1e9)
    with Reader(mcap) as reader:                      # the bare file: its summary
        out['rosbags mcap'] = (reader.start_time / 1e9, reader.duration / 1e9)
    with open(mcap, 'rb') as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        out['mcap summary'] = (stats.message_start_time / 1e9,
                               (stats.message_end_time - stats.message_start_time) / 1e9)
        logs = [m.log_time for _, _, m in reader.iter_messages()]
        out['mcap messages'] = (min(logs) / 1e9, (max(logs) - min(logs)) / 1e9)
    return out


def assert_clean_recorder_log(log: Path) -> str:
    text = log.read_text()
    assert 'Failed to publish log message' not in text, text
    assert 'never saw a publisher' not in text, text
    return text


def test_lockstep_run_is_recorded_in_simulation_time(tmp_path):
    out = tmp_path / 'ls'
    s = run_crane(crane_args(), out, [{'family': 'pid', 'id': 'pid'}], quiet=True)
    assert s['finished'] and s['periods'] == 2000
    for source, (start, duration) in bag_times(out / 'bag').items():
        assert 0.0 <= start < 0.01, (source, start)           # simulation time starts at 0
        assert 1.9 <= duration <= 2.1, (source, duration)     # not the run's wall time
    rec = open_recording(out / 'bag')
    # each message at the simulation time it was published in: a measurement of period k at
    # k (its stamp), the /clock at the time it carries, the command answering period k at k
    # unless it came after the plant had gone on without it (then later, never earlier)
    for topic in ('/crane/joint_states', '/crane/pressure/chamber_a', '/crane/joint_torque'):
        pairs = [(log, stamp) for log, stamp, _ in rec.messages(topic)]
        assert len(pairs) == 2000
        assert all(log == stamp for log, stamp in pairs), topic
    commands = [(log, stamp) for log, stamp, _ in rec.messages('/crane/command')]
    late = [(log, stamp) for log, stamp in commands if log != stamp]
    assert len(commands) == 2000 and all(log > stamp for log, stamp in late)
    assert len(late) <= s['supervisor']['missed_periods']
    clock = [(log, m.clock.sec * 10**9 + m.clock.nanosec) for log, _, m in rec.messages('/clock')]
    assert len(clock) == 2000 and all(log == t for log, t in clock)
    text = assert_clean_recorder_log(out / 'logs' / 'recorder.log')
    assert 'log times: simulation time' in text


def test_realtime_run_is_recorded_in_wall_time_without_expecting_a_clock(tmp_path):
    out = tmp_path / 'rt'
    before = time.time_ns()
    s = run_crane(crane_args(mode='realtime'), out, [{'family': 'pid', 'id': 'pid'}],
                  quiet=True)
    after = time.time_ns()
    assert s['finished']
    start, duration = bag_times(out / 'bag')['metadata']
    assert before / 1e9 < start < start + duration < after / 1e9    # within the run, wall
    assert '/clock' not in open_recording(out / 'bag').topics
    text = assert_clean_recorder_log(out / 'logs' / 'recorder.log')
    assert 'log times: wall clock' in text
