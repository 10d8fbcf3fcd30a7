"""Recorder tests: the writer alone, and the recorder node as a real process over DDS.

Integration tests run the recorder (``python -m hydro_recording.recorder_node``) and a
counting publisher (``tests/helpers/publish_counted.py``) as separate processes on a domain
reserved for the test, discovery on localhost only, and compare what was published with what
the recording holds, read back with our reader, rosbags and the mcap library.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from hydro_recording.bag import open_recording
from hydro_recording.errors import OutputExistsError, TruncatedRecordingWarning
from hydro_recording.recorder_node import (BadParameter, Rosbag2McapWriter,
                                                SimTimeline, _string_list,
                                                message_definition, qos_to_dict,
                                                subscription_qos)

PY = sys.executable
HELPERS = Path(__file__).resolve().parents[1] / 'helpers'
PRESSURES = ['chamber_a', 'chamber_b', 'supply', 'p3', 'p4', 'p5', 'p6', 'p7']


def wait_for(cond, timeout: float, what: str) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f'timed out after {timeout} s waiting for {what}')


def start_recorder(out: Path, env: dict, children: list, log: Path, **params) -> subprocess.Popen:
    args = [PY, '-m', 'hydro_recording.recorder_node', '--ros-args',
            '-p', f'output:={out}']
    for key, value in params.items():
        args += ['-p', f'{key}:={value}']
    proc = subprocess.Popen(args, env=env, stdout=log.open('w'), stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    children.append(proc)
    return proc


def start_publisher(env: dict, children: list, *args: str) -> subprocess.Popen:
    proc = subprocess.Popen([PY, str(HELPERS / 'publish_counted.py'), *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL, start_new_session=True)
    children.append(proc)
    return proc


def published_counts(proc: subprocess.Popen, timeout: float) -> dict[str, int]:
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, f'publisher failed ({proc.returncode}): {out}\n{err}'
    last = json.loads(out.strip().splitlines()[-1])
    return last['published']


def stop(proc: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 15.0) -> int:
    proc.send_signal(sig)
    return proc.wait(timeout=timeout)


# --------------------------------------------------------------------------------------------
# the writer and helpers, no DDS
# --------------------------------------------------------------------------------------------

def test_writer_output_reads_back_with_rosbags_and_mcap(tmp_path):
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    JointState = store.types['sensor_msgs/msg/JointState']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    import numpy as np
    qos = [{'history': 'unknown', 'depth': 0, 'reliability': 'reliable',
            'durability': 'volatile', 'deadline': {'sec': 9223372036, 'nsec': 854775807},
            'lifespan': {'sec': 9223372036, 'nsec': 854775807}, 'liveliness': 'automatic',
            'liveliness_lease_duration': {'sec': 9223372036, 'nsec': 854775807},
            'avoid_ros_namespace_conventions': False}]
    w = Rosbag2McapWriter(tmp_path / 'bag')
    cid = w.add_topic('/js', 'sensor_msgs/msg/JointState', offered_qos_profiles=qos)
    for k in range(50):
        msg = JointState(Header(Time(k, 0), ''), ['j'], np.array([k * 0.5]), np.array([0.0]),
                         np.array([0.0]))
        w.write(cid, 1_000_000_000 + k * 1000, bytes(store.serialize_cdr(msg, msg.__msgtype__)))
        if k == 25:
            w.flush()
    w.close()

    meta = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())
    info = meta['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == 50 and info['ros_distro'] == 'jazzy'
    assert info['relative_file_paths'] == ['bag_0.mcap']
    tm = info['topics_with_message_count'][0]['topic_metadata']
    assert tm['type_description_hash'] == store.hash_rihs01('sensor_msgs/msg/JointState')
    assert tm['offered_qos_profiles'] == qos

    with AnyReader([tmp_path / 'bag'], default_typestore=store) as reader:
        got = [reader.deserialize(raw, c.msgtype).position[0]
               for c, _, raw in reader.messages()]
    assert got == [k * 0.5 for k in range(50)]
    from rosbags.rosbag2 import Reader
    for path in (tmp_path / 'bag', tmp_path / 'bag' / 'bag_0.mcap'):   # directory, bare file
        with Reader(path) as reader:
            assert reader.message_count == 50
            assert [c.msgcount for c in reader.connections] == [50]
            assert sum(1 for _ in reader.messages()) == 50
    with open(tmp_path / 'bag' / 'bag_0.mcap', 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert reader.get_header().profile == 'ros2'
        assert [s.encoding for s in summary.schemas.values()] == ['ros2msg']
        assert [c.message_encoding for c in summary.channels.values()] == ['cdr']
        ch = next(iter(summary.channels.values()))
        assert ch.metadata['topic_type_hash'].startswith('RIHS01_')
        assert yaml.safe_load(ch.metadata['offered_qos_profiles']) == qos
        assert summary.statistics.message_count == 50
        assert 'rosbag2' in {m.name for m in reader.iter_metadata()}


def test_writer_refuses_a_non_empty_output(tmp_path):
    (tmp_path / 'bag').mkdir()
    keep = tmp_path / 'bag' / 'keep.txt'
    keep.write_text('precious')
    with pytest.raises(OutputExistsError, match='not empty'):
        Rosbag2McapWriter(tmp_path / 'bag')
    assert keep.read_text() == 'precious' and sorted(os.listdir(tmp_path / 'bag')) == ['keep.txt']
    (tmp_path / 'empty').mkdir()
    Rosbag2McapWriter(tmp_path / 'empty').close()       # an empty directory is fine
    assert (tmp_path / 'empty' / 'metadata.yaml').is_file()


def test_message_definition_matches_the_jazzy_type_hash():
    text, encoding, rihs = message_definition('sensor_msgs/msg/JointState')
    assert encoding == 'ros2msg'
    assert text.startswith('std_msgs/Header header\n') and 'MSG: std_msgs/Header' in text
    # the hash the Jazzy publishers announce on the graph for JointState
    assert rihs == 'RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e'
    assert message_definition('no_such_pkg/msg/Nothing') == ('', '', '')


def test_qos_choice_and_serialisation():
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)
    rel = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    be = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    q = subscription_qos([rel])
    assert (q.reliability, q.history) == (ReliabilityPolicy.RELIABLE, HistoryPolicy.KEEP_ALL)
    assert subscription_qos([rel, be]).reliability == ReliabilityPolicy.BEST_EFFORT
    assert subscription_qos([latched]).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert subscription_qos([latched, rel]).durability == DurabilityPolicy.VOLATILE
    d = qos_to_dict(latched)
    assert (d['reliability'], d['durability'], d['history'], d['depth']) == \
        ('reliable', 'transient_local', 'keep_last', 1)
    assert d['deadline'] == {'sec': 0, 'nsec': 0}         # 'unspecified' (the default)
    from rclpy.duration import Duration
    latched.lifespan = Duration(nanoseconds=9223372036854775807)
    assert qos_to_dict(latched)['lifespan'] == {'sec': 9223372036, 'nsec': 854775807}


def test_topic_parameter_forms():
    assert _string_list(['/a', '/b']) == ['/a', '/b']
    assert _string_list("['/a', '/b']") == ['/a', '/b']
    assert _string_list('/a,/b') == ['/a', '/b']
    assert _string_list(b'') == [] and _string_list('') == [] and _string_list([]) == []
    for bad in (5, True, 2.5, [1, 2], '[1, 2]', '[/a', b'xy'):
        with pytest.raises(BadParameter, match='^bad parameter topics: '):
            _string_list(bad)


def test_writer_start_time_is_the_earliest_log_time_also_zero(tmp_path):
    """Simulation time starts at 0 and log times need not come in order: starting_time is
    the earliest log time written, duration the span (as rosbag2 computes them)."""
    w = Rosbag2McapWriter(tmp_path / 'bag')
    cid = w.add_topic('/t', 'std_msgs/msg/Empty', offered_qos_profiles=[])
    for t in (0, 1_000_000, 3_000_000, 2_000_000):
        w.write(cid, t, b'\x00\x01\x00\x00\x00')
    w.close()
    info = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert info['starting_time']['nanoseconds_since_epoch'] == 0
    assert info['duration']['nanoseconds'] == 3_000_000
    w2 = Rosbag2McapWriter(tmp_path / 'bag2')
    cid = w2.add_topic('/t', 'std_msgs/msg/Empty', offered_qos_profiles=[])
    for t in (5_000, 3_000, 9_000):
        w2.write(cid, t, b'\x00\x01\x00\x00\x00')
    assert (w2.first_ns, w2.last_ns) == (3_000, 9_000)
    w2.close()


def test_sim_timeline_logs_a_message_at_the_clock_published_before_it():
    """A message's log time is the simulation time of the latest /clock published at or
    before it, whatever order the clock and the message are taken in: a message taken before
    its period's /clock, a /clock held back (a sample being repaired), a backlog taken in one
    go, messages before the first /clock (time 0) and after the last one."""
    written = []
    tl = SimTimeline(lambda cid, log, data, pub, seq: written.append((data, log)))
    tl.hold(50, 2, 'claim', 0)                  # before any /clock: time 0, written at once
    assert written == [('claim', 0)]
    period = 1000                               # wall ns between periods
    # /clock k published at k * period + 0, messages of period k at k * period + 1..3
    clocks = [(k * period, k * 10) for k in range(6)]
    msgs = [(k * period + j, f'm{k}.{j}') for k in range(6) for j in (1, 2, 3)]
    # take order: clock 0; m0.* ; m1.* before clock 1; clocks 1-3 late (repaired) after
    # m2.* and m3.*; then the rest as a backlog: m4.*, clock 4, clock 5, m5.* (after the last)
    def take_clock(k):
        sent, sim = clocks[k]
        tl.push(sent, sim)
        tl.hold(sent, 1, f'c{k}', 0, log_ns=sim)
        tl.release()
    take_clock(0)
    for sent, name in msgs[0:3]:
        tl.hold(sent, 2, name, 0)
    for sent, name in msgs[3:12]:
        tl.hold(sent, 2, name, 0)
    for k in (1, 2, 3):
        take_clock(k)
    for sent, name in msgs[12:15]:
        tl.hold(sent, 2, name, 0)
    take_clock(4)
    take_clock(5)
    for sent, name in msgs[15:]:
        tl.hold(sent, 2, name, 0)
    assert tl.held == 3                          # after the last /clock: held, not guessed
    tl.release(float('inf'))                     # the end of the recording
    assert tl.held == 0
    log = dict(written)
    assert len(log) == 1 + 6 + 18
    for k in range(6):
        assert log[f'c{k}'] == 10 * k
        for j in (1, 2, 3):
            assert log[f'm{k}.{j}'] == 10 * k, (k, j)
    order = [name for name, _ in written]        # written in publication order
    assert order.index('m1.3') < order.index('c2') < order.index('m2.1')
    times = [t for _, t in written]
    assert times == sorted(times)


def test_sim_timeline_gives_up_waiting_for_a_stopped_clock():
    written = []
    tl = SimTimeline(lambda cid, log, data, pub, seq: written.append((data, log)),
                     hold_ns=1000)
    tl.push(100, 7)
    tl.hold(200, 1, 'late', 0)
    assert tl.release_stale(now_ns=1100) == 0 and tl.held == 1   # held 900 ns: still waits
    assert tl.release_stale(now_ns=1300) == 1 and written == [('late', 7)]


# --------------------------------------------------------------------------------------------
# the node, as processes over DDS
# --------------------------------------------------------------------------------------------

def test_recorder_holds_exactly_what_was_published(tmp_path, ros_env, children):
    """9 topics x 1000 periods at 1000 periods/s; the recorder starts first (topics appear
    later), SIGINT ends it cleanly."""
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    ns = '/t1'
    topics = [f'{ns}/joint_states'] + [f'{ns}/pressure/{p}' for p in PRESSURES]
    out = tmp_path / 'bag'
    log = tmp_path / 'recorder.log'
    rec = start_recorder(out, ros_env, children, log,
                         topics='"[' + ','.join(f"'{t}'" for t in topics) + ']"')
    # the recorder writes metadata.yaml before any topic is known
    wait_for(lambda: (out / 'metadata.yaml').is_file(), 20, 'metadata.yaml at start')
    pub = start_publisher(ros_env, children, '--namespace', ns, '--count', '1000',
                          '--rate', '1000', '--pressures', ','.join(PRESSURES))
    published = published_counts(pub, timeout=60)
    assert stop(rec, signal.SIGINT) == 0, log.read_text()
    assert sum(published.values()) == 9000

    text = log.read_text()
    assert f'recording to {out.resolve()}' in text

    info = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['message_count'] == 9000
    by_name = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(by_name) == set(topics)
    for name, entry in by_name.items():
        tm = entry['topic_metadata']
        assert entry['message_count'] == published[name]
        assert tm['serialization_format'] == 'cdr'
        assert tm['type_description_hash'].startswith('RIHS01_')
        assert tm['offered_qos_profiles'] and \
            tm['offered_qos_profiles'][0]['reliability'] == 'reliable'

    summary = json.loads((out / 'recorder_summary.json').read_text())
    assert summary['clean_exit'] and summary['message_count'] == 9000

    r = open_recording(out)
    assert r.complete and not r.truncated
    assert {n: t.count for n, t in r.topics.items()} == published
    positions = [m.position[0] for _, _, m in r.messages(f'{ns}/joint_states')]
    assert positions == pytest.approx([k * 1e-3 for k in range(1000)])

    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == f'{ns}/pressure/chamber_b']
        values = [reader.deserialize(raw, c.msgtype).fluid_pressure
                  for c, _, raw in reader.messages(conns)]
    assert values == [1e5 + k for k in range(1000)]
    with open(out / 'bag_0.mcap', 'rb') as f:
        n = sum(1 for _ in make_reader(f).iter_messages())
    assert n == 9000


def test_machine_parameter_records_the_machine_topics_and_sigterm_closes(tmp_path, ros_env,
                                                                         children):
    out = tmp_path / 'crane_bag'
    log = tmp_path / 'recorder.log'
    rec = start_recorder(out, ros_env, children, log, machine='forestry_crane')
    pub = start_publisher(ros_env, children, '--namespace', '/crane', '--count', '200',
                          '--rate', '400', '--pressures', 'chamber_a,chamber_b,supply')
    published = published_counts(pub, timeout=60)
    assert stop(rec, signal.SIGTERM) == 0, log.read_text()
    r = open_recording(out)
    assert r.complete
    assert {n: t.count for n, t in r.topics.items()} == published
    summary = json.loads((out / 'recorder_summary.json').read_text())
    # requested (machine), never published; /clock is lockstep's, expected with use_sim_time
    assert summary['absent_optional_topics'] == ['/clock']
    assert '/crane/command' in summary['missing_topics']
    assert '/clock' not in summary['missing_topics']


def test_sigkill_leaves_a_file_readable_up_to_the_last_flush(tmp_path, ros_env, children):
    from mcap.stream_reader import StreamReader
    out = tmp_path / 'killed'
    log = tmp_path / 'recorder.log'
    rec = start_recorder(out, ros_env, children, log, flush_period=0.2,
                         topics="\"['/k/joint_states','/k/pressure/chamber_a']\"")
    pub = start_publisher(ros_env, children, '--namespace', '/k', '--count', '0',
                          '--rate', '500')

    def flushed() -> int:
        try:
            meta = yaml.safe_load((out / 'metadata.yaml').read_text())
            return meta['rosbag2_bagfile_information']['message_count']
        except (OSError, yaml.YAMLError, KeyError, TypeError):
            return 0
    wait_for(lambda: flushed() >= 300, 30, 'the recorder to flush 300 messages')
    rec.kill()                                           # SIGKILL mid-stream
    rec.wait(timeout=10)
    pub.kill()                    # its messages can no longer be acknowledged: no wait
    pub.communicate(timeout=10)

    with pytest.warns(TruncatedRecordingWarning, match='truncated after'):
        r = open_recording(out)
    assert r.truncated and 'truncated after' in r.problem
    assert r.message_count >= 300
    js = list(r.messages('/k/joint_states'))
    assert len(js) == r.topics['/k/joint_states'].count > 0
    # decoded data is the publisher's: position = k * 1e-3, k = 0, 1, 2, ... without gaps
    assert [m.position[0] for _, _, m in js] == pytest.approx([k * 1e-3 for k in range(len(js))])
    assert all(stamp is not None and stamp > 0 for _, stamp, _ in js)
    # and the raw MCAP stream is readable with the mcap library up to the same point
    seen = 0
    with open(r.files[0], 'rb') as f:
        try:
            for record in StreamReader(f).records:
                seen += type(record).__name__ == 'Message'
        except Exception:  # noqa: BLE001 - the end of a truncated file
            pass
    assert seen == r.message_count


def test_existing_output_is_a_clear_error_and_untouched(tmp_path, ros_env, children):
    out = tmp_path / 'taken'
    out.mkdir()
    (out / 'data.bin').write_bytes(b'\x00' * 10)
    proc = subprocess.Popen([PY, '-m', 'hydro_recording.recorder_node', '--ros-args',
                             '-p', f'output:={out}', '-p', "topics:=['/a']"],
                            env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    children.append(proc)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert 'not empty' in err and 'Traceback' not in err
    assert sorted(os.listdir(out)) == ['data.bin']


@pytest.mark.parametrize('param, name', [
    ('machine:=nonexistent', 'machine'),
    ('flush_period:=abc', 'flush_period'),
    ('flush_period:=0.0', 'flush_period'),
    ('poll_period:=-1', 'poll_period'),
    ('compression:=foo', 'compression'),
    ('topics:=5', 'topics'),
    ('topics:=[1,2]', 'topics'),
    ('all:=maybe', 'all'),
    ('output:=5', 'output'),
    ('use_sim_time:=abc', 'use_sim_time'),
])
def test_a_bad_parameter_is_one_line_naming_it_and_exit_2(tmp_path, ros_env, children, param,
                                                          name):
    out = tmp_path / 'bag'
    args = [PY, '-m', 'hydro_recording.recorder_node', '--ros-args',
            '-p', f'output:={out}', '-p', param]
    if not param.startswith(('machine', 'topics')):
        args += ['-p', "topics:=['/a']"]
    proc = subprocess.Popen(args, env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    children.append(proc)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f'recorder: error: bad parameter {name}: '), err
    assert not out.exists()                      # nothing created


def test_integer_periods_are_accepted(tmp_path, ros_env, children):
    out = tmp_path / 'bag'
    log = tmp_path / 'recorder.log'
    rec = start_recorder(out, ros_env, children, log, flush_period=1, poll_period=1,
                         topics="\"['/a']\"")
    wait_for(lambda: 'recording to' in log.read_text(), 30, 'the recorder to start')
    assert stop(rec) == 0, log.read_text()


def test_only_expected_topics_are_warned_about(tmp_path, ros_env, children):
    """A topic asked for by name that never appears is warned about; the /clock of a machine
    only when recording in simulation time (a realtime run has no /clock)."""
    texts = {}
    for label, params in (('named', {'topics': "\"['/nobody/here']\""}),
                          ('machine', {'machine': 'pneumatic_cylinder'}),
                          ('machine_sim', {'machine': 'pneumatic_cylinder',
                                           'use_sim_time': 'true'})):
        out = tmp_path / label
        log = tmp_path / f'{label}.log'
        rec = start_recorder(out, ros_env, children, log, **params)
        wait_for(lambda: 'recording to' in log.read_text(), 30, 'the recorder to start')
        assert stop(rec) == 0, log.read_text()
        texts[label] = (log.read_text(), json.loads((out / 'recorder_summary.json').read_text()))
    text, summary = texts['named']
    assert 'never saw a publisher on: /nobody/here' in text
    assert summary['missing_topics'] == ['/nobody/here']
    text, summary = texts['machine']
    warning = next(line for line in text.splitlines() if 'never saw a publisher' in line)
    assert '/pneumatic/command' in warning and '/clock' not in warning
    assert summary['absent_optional_topics'] == ['/clock'] and summary['log_time'] == 'wall'
    text, summary = texts['machine_sim']
    warning = next(line for line in text.splitlines() if 'never saw a publisher' in line)
    assert '/clock' in warning and summary['log_time'] == 'simulation'


def test_close_after_the_context_is_gone_does_not_log_to_rosout(tmp_path, ros_env):
    """A recording closed after its context was shut down under the node (as rclpy's own
    signal handler does it, without finishing the logging) reports its counts on stderr, not
    through the node's rosout publisher ("Failed to publish log message to rosout")."""
    out = tmp_path / 'bag'
    script = (
        'import rclpy\n'
        'from hydro_recording.recorder_node import RecorderNode\n'
        f"rclpy.init(args=['rec', '--ros-args', '-p', 'output:={out}', '-p', "
        "\"topics:=['/a']\"])\n"
        'rec = RecorderNode()\n'
        'ctx = rclpy.get_default_context()\n'
        'with ctx.handle:\n'
        '    ctx.handle.shutdown()\n'
        'rec.close()\n'
        'rec.destroy()\n')
    proc = subprocess.run([PY, '-c', script], env=ros_env, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout + proc.stderr
    assert 'Failed to publish log message' not in text, text
    assert 'recorded 0 messages' in text and 'never saw a publisher on: /a' in text
    assert json.loads((out / 'recorder_summary.json').read_text())['clean_exit']


def test_parameter_services_answer_while_recording(tmp_path, ros_env, children):
    """`ros2 param list/get/dump` use these services: ListParameters and GetParameters on
    /<ns>/hydro_recorder answer (rclpy's own parameter client), a change is refused with the
    reason, and the recording is complete."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    ns = '/t4'
    out = tmp_path / 'bag'
    log = tmp_path / 'recorder.log'
    rec = subprocess.Popen(
        [PY, '-m', 'hydro_recording.recorder_node', '--ros-args', '-r', f'__ns:={ns}',
         '-p', f'output:={out}', '-p', f"topics:=['{ns}/joint_states']", '-p',
         'flush_period:=0.25'], env=ros_env, stdout=log.open('w'), stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL, start_new_session=True)
    children.append(rec)
    pub = start_publisher(ros_env, children, '--namespace', ns, '--count', '1500',
                          '--rate', '500', '--pressures', '')
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node('param_probe', context=ctx, start_parameter_services=False)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        client = AsyncParameterClient(node, f'{ns}/hydro_recorder')
        assert client.wait_for_services(timeout_sec=30), 'no parameter services'

        def call(future):
            executor.spin_until_future_complete(future, timeout_sec=20)
            assert future.done(), 'no answer'
            return future.result()
        names = set(call(client.list_parameters()).result.names)
        assert {'output', 'topics', 'machine', 'all', 'flush_period', 'poll_period',
                'compression', 'use_sim_time'} <= names
        values = call(client.get_parameters(['output', 'flush_period', 'use_sim_time'])).values
        assert values[0].string_value == str(out)
        assert values[1].double_value == 0.25 and values[2].bool_value is False
        result = call(client.set_parameters([Parameter('flush_period', value=2.0)])).results[0]
        assert not result.successful and 'restart' in result.reason
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
    published = published_counts(pub, timeout=60)
    assert stop(rec) == 0, log.read_text()
    r = open_recording(out)
    assert r.complete and r.topics[f'{ns}/joint_states'].count == \
        published[f'{ns}/joint_states'] == 1500
