"""Reader tests (no DDS): our recordings, rosbags-written bags, bare MCAP files with custom
types, non-recordings, missing topics, truncated and corrupt files."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.typesys import Stores, get_typestore

from hydro_recording.bag import open_recording, scan_mcap
from hydro_recording.errors import (NotARecordingError, TopicNotFoundError,
                                         TruncatedRecordingError, TruncatedRecordingWarning)
from hydro_recording.recorder_node import Rosbag2McapWriter

STORE = get_typestore(Stores.ROS2_JAZZY)
T0 = 1_700_000_000_000_000_000          # ns


def joint_state(k: int) -> bytes:
    JS = STORE.types['sensor_msgs/msg/JointState']
    Header = STORE.types['std_msgs/msg/Header']
    Time = STORE.types['builtin_interfaces/msg/Time']
    msg = JS(Header(Time(100 + k, 5), 'base'), ['boom'], np.array([k * 0.01]),
             np.array([1.0]), np.array([-2.0]))
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__))


def fluid_pressure(k: int) -> bytes:
    FP = STORE.types['sensor_msgs/msg/FluidPressure']
    Header = STORE.types['std_msgs/msg/Header']
    Time = STORE.types['builtin_interfaces/msg/Time']
    msg = FP(Header(Time(100 + k, 5), ''), 1e5 + k, 0.0)
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__))


def float64(k: int) -> bytes:
    msg = STORE.types['std_msgs/msg/Float64'](float(k))
    return bytes(STORE.serialize_cdr(msg, msg.__msgtype__))


def make_recording(path: Path, periods: int = 100, flush_every: int = 0) -> Path:
    """A recording like the recorder's: JointState + FluidPressure + Float64 per period,
    1 ms apart; a chunk is finished every ``flush_every`` periods (0: one chunk)."""
    w = Rosbag2McapWriter(path)
    js = w.add_topic('/m/joint_states', 'sensor_msgs/msg/JointState', offered_qos_profiles=[])
    fp = w.add_topic('/m/pressure/a', 'sensor_msgs/msg/FluidPressure', offered_qos_profiles=[])
    f64 = w.add_topic('/m/value', 'std_msgs/msg/Float64', offered_qos_profiles=[])
    for k in range(periods):
        t = T0 + k * 1_000_000
        w.write(js, t, joint_state(k))
        w.write(fp, t + 10, fluid_pressure(k))
        w.write(f64, t + 20, float64(k))
        if flush_every and (k + 1) % flush_every == 0:
            w.flush()
    w.close()
    return path


def test_our_recording_topics_times_and_messages(tmp_path):
    rec = open_recording(make_recording(tmp_path / 'bag'))
    assert rec.complete and not rec.truncated and rec.problem is None
    assert rec.version == 9 and rec.ros_distro == 'jazzy' and rec.storage_identifier == 'mcap'
    assert list(rec.topics) == ['/m/joint_states', '/m/pressure/a', '/m/value']
    js = rec.topics['/m/joint_states']
    assert (js.type, js.count, js.serialization_format) == \
        ('sensor_msgs/msg/JointState', 100, 'cdr')
    assert js.type_description_hash == STORE.hash_rihs01('sensor_msgs/msg/JointState')
    assert rec.message_count == 300
    assert rec.start_ns == T0 and rec.end_ns == T0 + 99 * 1_000_000 + 20
    assert rec.duration_s == pytest.approx(0.099 + 20e-9)
    msgs = list(rec.messages('/m/joint_states'))
    assert [lt for lt, _, _ in msgs] == [T0 + k * 1_000_000 for k in range(100)]
    assert [hs for _, hs, _ in msgs] == [(100 + k) * 1_000_000_000 + 5 for k in range(100)]
    assert msgs[7].message.position[0] == pytest.approx(0.07)
    assert msgs[7].message.header.frame_id == 'base'
    values = list(rec.messages('/m/value'))
    assert [m.data for _, _, m in values] == [float(k) for k in range(100)]
    assert all(hs is None for _, hs, _ in values)          # Float64 has no header
    raw = list(rec.raw_messages())
    assert len(raw) == 300 and [r.log_time_ns for r in raw] == sorted(r.log_time_ns for r in raw)
    assert open_recording(rec.files[0]).topics['/m/value'].count == 100   # the bare file too


def test_a_bag_written_by_rosbags_reads(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    with Writer(tmp_path / 'ext', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection('/ext/js', 'sensor_msgs/msg/JointState', typestore=STORE)
        for k in range(20):
            w.write(conn, T0 + k, joint_state(k))
    rec = open_recording(tmp_path / 'ext')
    assert rec.complete and rec.topics['/ext/js'].count == 20 and rec.ros_distro == 'rosbags'
    assert [m.position[0] for _, _, m in rec.messages('/ext/js')] == \
        pytest.approx([k * 0.01 for k in range(20)])


def test_bare_mcap_with_a_custom_type_decodes_from_its_schema(tmp_path):
    from mcap.writer import Writer
    text = 'float64 value\nstring note\nmy_pkg/Inner inner\n' + '=' * 80 + \
        '\nMSG: my_pkg/Inner\nint32 count\n'
    path = tmp_path / 'custom.mcap'
    custom = get_typestore(Stores.EMPTY)
    from rosbags.typesys import get_types_from_msg
    custom.register(get_types_from_msg(text, 'my_pkg/msg/Sample'))
    Sample = custom.types['my_pkg/msg/Sample']
    Inner = custom.types['my_pkg/msg/Inner']
    with open(path, 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2', library='test')
        sid = w.register_schema('my_pkg/msg/Sample', 'ros2msg', text.encode())
        cid = w.register_channel('/custom', 'cdr', sid, {'offered_qos_profiles': ''})
        for k in range(5):
            data = custom.serialize_cdr(Sample(k / 2, f'n{k}', Inner(k)), 'my_pkg/msg/Sample')
            w.add_message(cid, T0 + k, bytes(data), T0 + k)
        w.finish()
    rec = open_recording(path)
    assert rec.version is None and rec.topics['/custom'].type == 'my_pkg/msg/Sample'
    got = [(m.value, m.note, m.inner.count) for _, _, m in rec.messages('/custom')]
    assert got == [(k / 2, f'n{k}', k) for k in range(5)]


def test_not_a_recording(tmp_path):
    text = tmp_path / 'notes.txt'
    text.write_text('hello')
    with pytest.raises(NotARecordingError, match='not an MCAP file'):
        open_recording(text)
    with pytest.raises(NotARecordingError, match='no metadata.yaml'):
        open_recording(tmp_path)
    with pytest.raises(NotARecordingError, match='does not exist'):
        open_recording(tmp_path / 'nothing')
    sq = tmp_path / 'sq'
    sq.mkdir()
    (sq / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'version': 5, 'storage_identifier': 'sqlite3', 'relative_file_paths': ['sq_0.db3']}}))
    with pytest.raises(NotARecordingError, match='sqlite3'):
        open_recording(sq)
    zipped = tmp_path / 'zipped'
    zipped.mkdir()
    (zipped / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'version': 9, 'storage_identifier': 'mcap', 'compression_mode': 'FILE',
        'compression_format': 'zstd', 'relative_file_paths': ['zipped_0.mcap.zstd']}}))
    with pytest.raises(NotARecordingError, match='decompress'):
        open_recording(zipped)


def test_missing_topic_names_what_is_there(tmp_path):
    rec = open_recording(make_recording(tmp_path / 'bag', periods=3))
    with pytest.raises(TopicNotFoundError) as info:
        next(rec.messages('/m/nope'))
    assert '/m/nope' in str(info.value) and '/m/joint_states' in str(info.value)
    assert info.value.available == list(rec.topics)


@pytest.mark.parametrize('cut', ['mid_chunk', 'at_flush', 'header_only', 'empty'])
def test_truncated_file_reads_up_to_the_damage(tmp_path, cut):
    src = make_recording(tmp_path / 'src', periods=100, flush_every=10)   # 10 chunks
    mcap = src / 'src_0.mcap'
    data = mcap.read_bytes()
    from mcap.reader import make_reader
    with open(mcap, 'rb') as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    if cut == 'mid_chunk':      # in the middle of chunk 5: chunks 0..4 are whole
        size, expect = chunks[5].chunk_start_offset + chunks[5].chunk_length // 2, 150
    elif cut == 'at_flush':     # just after chunk 3 and its message indexes
        size, expect = chunks[4].chunk_start_offset, 120
    elif cut == 'header_only':
        size, expect = chunks[0].chunk_start_offset, 0
    else:
        size, expect = 0, 0
    bag = tmp_path / 'cut'
    shutil.copytree(src, bag)
    (bag / 'src_0.mcap').write_bytes(data[:size])

    with pytest.warns(TruncatedRecordingWarning):
        rec = open_recording(bag)
    assert rec.truncated and not rec.complete
    assert f'truncated after {expect} readable messages' in rec.problem
    assert rec.message_count == expect
    js = list(rec.messages('/m/joint_states'))
    assert len(js) == expect // 3
    assert [m.position[0] for _, _, m in js] == pytest.approx([k * 0.01 for k in range(len(js))])
    with pytest.raises(TruncatedRecordingError) as info:
        list(rec.messages('/m/joint_states', strict=True))
    assert info.value.readable_messages == expect // 3
    with pytest.raises(TruncatedRecordingError):
        open_recording(bag, allow_truncated=False)


def test_corrupt_chunk_in_a_complete_file_is_reported_after_the_readable_part(tmp_path):
    src = make_recording(tmp_path / 'bag', periods=100, flush_every=10)
    mcap = src / 'bag_0.mcap'
    from mcap.reader import make_reader
    with open(mcap, 'rb') as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes,
                        key=lambda c: c.chunk_start_offset)
    data = bytearray(mcap.read_bytes())
    middle = chunks[6].chunk_start_offset + chunks[6].chunk_length - 20   # inside its records
    data[middle] ^= 0xFF
    mcap.write_bytes(bytes(data))
    rec = open_recording(src)                    # the summary is intact: opens as complete
    got = []
    with pytest.raises(TruncatedRecordingError, match='corrupt') as info:
        for item in rec.messages('/m/pressure/a'):
            got.append(item.message.fluid_pressure)
    assert got == [1e5 + k for k in range(60)]   # chunks 0..5
    assert info.value.readable_messages == 60


def test_counts_come_from_the_file_not_from_stale_metadata(tmp_path):
    bag = make_recording(tmp_path / 'bag', periods=10)
    meta_path = bag / 'metadata.yaml'
    meta = yaml.safe_load(meta_path.read_text())
    for t in meta['rosbag2_bagfile_information']['topics_with_message_count']:
        t['message_count'] = 1                   # as after a crash between two rewrites
    meta_path.write_text(yaml.safe_dump(meta))
    rec = open_recording(bag)
    assert {n: t.count for n, t in rec.topics.items()} == {
        '/m/joint_states': 10, '/m/pressure/a': 10, '/m/value': 10}
    assert scan_mcap(rec.files[0]).complete


def test_messages_serialized_by_rclpy_decode(tmp_path):
    """rclpy's serializer leaves bytes after the end of some messages (JointState,
    JointTrajectory), which rosbags alone refuses ("CDR message size mismatch"); ROS 2 readers
    ignore them, and so does ours."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    js = JointState(name=['boom'], position=[0.25], effort=[-3.0])
    js.header.stamp.sec, js.header.stamp.nanosec = 7, 500
    tr = JointTrajectory(joint_names=['boom'], points=[JointTrajectoryPoint(positions=[0.5])])
    tr.header.stamp.sec = 8
    raw_js, raw_tr = serialize_message(js), serialize_message(tr)
    with pytest.raises(Exception, match='size mismatch'):
        STORE.deserialize_cdr(raw_js, 'sensor_msgs/msg/JointState')   # why this test exists
    w = Rosbag2McapWriter(tmp_path / 'bag')
    a = w.add_topic('/j', 'sensor_msgs/msg/JointState', offered_qos_profiles=[])
    b = w.add_topic('/r', 'trajectory_msgs/msg/JointTrajectory', offered_qos_profiles=[])
    w.write(a, T0, raw_js)
    w.write(b, T0 + 1, raw_tr)
    w.close()
    rec = open_recording(tmp_path / 'bag')
    [(_, stamp, m)] = list(rec.messages('/j'))
    assert stamp == 7 * 10**9 + 500 and list(m.position) == [0.25] and list(m.effort) == [-3.0]
    [(_, stamp, t)] = list(rec.messages('/r'))
    assert stamp == 8 * 10**9 and list(t.points[0].positions) == [0.5]


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_indexed_reading_orders_overlapping_chunks_like_the_mcap_reader(tmp_path, compression):
    """The chunk reader (records walked without the mcap reader's per-message objects) gives
    the same messages in the same log-time order as ``mcap``'s own reader, also where chunks
    overlap in time and messages inside a chunk are out of order; chunks without a wanted
    topic are skipped, topics filter alike."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    path = tmp_path / 'overlap.mcap'
    rng = np.random.default_rng(3)
    with open(path, 'wb') as f:
        w = Writer(f, chunk_size=600, compression=getattr(CompressionType, compression.upper()))
        w.start('ros2', 'test')
        sid = w.register_schema('sensor_msgs/msg/FluidPressure', 'ros2msg', b'')
        cids = [w.register_channel(f'/t{i}', 'cdr', sid) for i in range(3)]
        # times jitter back and forth: consecutive chunks overlap, ties occur
        times = np.cumsum(rng.integers(-30, 60, size=400)) + 10_000
        for k, t in enumerate(times):
            w.add_message(cids[k % 3 if k < 300 else 0], int(t), fluid_pressure(k), int(t) + 1,
                          sequence=k)
        w.finish()
    rec = open_recording(path)
    assert rec.file_infos[0].indexed
    for topics in (None, ['/t1'], ['/t0', '/t2']):
        with open(path, 'rb') as f:
            ref = [(c.topic, m.log_time, m.publish_time, m.data)
                   for _, c, m in make_reader(f).iter_messages(topics=topics,
                                                               log_time_order=True)]
        got = [tuple(m) for m in rec.raw_messages(topics)]
        assert got == ref
        assert [m[1] for m in got] == sorted(m[1] for m in got)
    assert len(list(rec.raw_messages(['/t1']))) == 100
