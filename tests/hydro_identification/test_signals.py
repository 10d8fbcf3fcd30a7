"""Topic maps, signal reading and resampling (no DDS): synthetic rosbag2/MCAP recordings
written with rosbags, with duplicated stamps, out-of-order messages, gaps, NaNs, missing
topics and fields, custom topic maps with unit conversion, and realtime-like jitter."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from hydro_identification.errors import (FieldNotFoundError, MapError, NotARecordingError,
                                         SignalDataError, SignalError,
                                         SignalTopicNotFoundError, TopicNotFoundError)
from hydro_identification.signals import (SignalSpec, TopicMap, default_map, load_signals,
                                          parse_field_path)
from hydro_msgs_py.interfaces import MachineInterface

STORE = get_typestore(Stores.ROS2_JAZZY)
T = STORE.types
T0 = 1_700_000_000_000_000_000      # log times (ns), wall clock
MS = 1_000_000


def _header(stamp_ns: int, frame: str = '') -> object:
    return T['std_msgs/msg/Header'](
        T['builtin_interfaces/msg/Time'](stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000),
        frame)


def joint_state(stamp_ns: int, pos: list[float], eff: list[float] | None = None) -> object:
    return T['sensor_msgs/msg/JointState'](
        _header(stamp_ns), [f'j{i}' for i in range(len(pos))], np.array(pos, dtype=float),
        np.array([], dtype=float), np.array(eff if eff is not None else [], dtype=float))


def fluid_pressure(stamp_ns: int, value: float) -> object:
    return T['sensor_msgs/msg/FluidPressure'](_header(stamp_ns), float(value), 0.0)


def wrench(stamp_ns: int, tz: float) -> object:
    V = T['geometry_msgs/msg/Vector3']
    return T['geometry_msgs/msg/WrenchStamped'](
        _header(stamp_ns), T['geometry_msgs/msg/Wrench'](V(0.0, 0.0, 0.0), V(0.0, 0.0, tz)))


def multi_array(values: list[float]) -> object:
    return T['std_msgs/msg/Float64MultiArray'](T['std_msgs/msg/MultiArrayLayout']([], 0),
                                               np.array(values, dtype=float))


def trajectory(stamp_ns: int, q: float) -> object:
    P = T['trajectory_msgs/msg/JointTrajectoryPoint']
    D = T['builtin_interfaces/msg/Duration']
    pt = P(np.array([q]), np.array([], dtype=float), np.array([], dtype=float),
           np.array([], dtype=float), D(0, 0))
    return T['trajectory_msgs/msg/JointTrajectory'](_header(stamp_ns), ['j0'], [pt])


def write_bag(path: Path, messages: list[tuple[str, int, object]]) -> Path:
    """A rosbag2 (v9, MCAP) directory with ``(topic, log_time_ns, msg)`` in that order."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {}
        for topic, log_ns, msg in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msg.__msgtype__, typestore=STORE)
            w.write(conns[topic], log_ns, bytes(STORE.serialize_cdr(msg, msg.__msgtype__)))
    return path


def crane_bag(path: Path, n: int = 100, *, position=None, pa=None, command=None,
              skip: set[str] = frozenset()) -> Path:
    """A recording like ours of the crane: sim-time header stamps k ms (k = 0..n-1), wall-clock
    log times; position k*0.01 rad, pressures, command stamped like the measurement."""
    position = position or (lambda k: 0.01 * k)
    pa = pa or (lambda k: 1e6 + 1e3 * k)
    command = command or (lambda k: 0.1 * np.sin(k / 10))
    msgs = []
    for k in range(n):
        s, lt = k * MS, T0 + k * MS
        msgs.append(('/crane/joint_states', lt + 1, joint_state(s, [position(k)], [100.0 * k])))
        msgs.append(('/crane/pressure/chamber_a', lt + 2, fluid_pressure(s, pa(k))))
        msgs.append(('/crane/pressure/chamber_b', lt + 3, fluid_pressure(s, 2e5 + k)))
        msgs.append(('/crane/pressure/supply', lt + 4, fluid_pressure(s, 2e7)))
        if '/crane/joint_torque' not in skip:
            msgs.append(('/crane/joint_torque', lt + 5, wrench(s, 10.0 * k)))
        msgs.append(('/crane/command', lt + 6, joint_state(s, [command(k)])))
    return write_bag(path, msgs)


# --------------------------------------------------------------------------------------------
# our recordings, default map
# --------------------------------------------------------------------------------------------

def test_default_map_of_the_crane():
    m = default_map('forestry_crane')
    assert list(m.signals) == ['position', 'velocity', 'force', 'chamber_a_pressure',
                               'chamber_b_pressure', 'supply_pressure', 'command', 'torque']
    got = {n: (s.topic, s.field) for n, s in m.signals.items()}
    assert got['position'] == ('/crane/joint_states', 'position[0]')
    assert got['force'] == ('/crane/joint_states', 'effort[0]')
    assert got['velocity'] == ('/crane/joint_states', 'velocity[0]')
    assert m.signals['velocity'].optional and m.signals['velocity'].unit == 'rad/s'
    assert got['chamber_a_pressure'] == ('/crane/pressure/chamber_a', 'fluid_pressure')
    assert got['supply_pressure'] == ('/crane/pressure/supply', 'fluid_pressure')
    assert got['command'] == ('/crane/command', 'position[0]')
    assert got['torque'] == ('/crane/joint_torque', 'wrench.torque.z')
    assert m.signals['command'].method == 'zoh' and m.signals['position'].method == 'linear'
    assert m.time_base == 'header'
    # the map round-trips through its YAML form
    again = TopicMap.from_dict(yaml.safe_load(yaml.safe_dump(m.to_dict())))
    assert again.signals == m.signals


def test_default_map_is_made_from_the_machine_interface():
    mi = MachineInterface(machine='two_link', namespace='/arm', joints=('lift', 'tilt'),
                          joint_units=('rad', 'm'), pressures=('p1', 'p2'),
                          commands=('v1', 'v2'), command_units=('1', '1'))
    m = default_map(mi)
    assert m.signals['position_tilt'].field == 'position[1]'
    assert m.signals['position_tilt'].unit == 'm'
    assert m.signals['force_lift'].field == 'effort[0]'
    assert m.signals['p2_pressure'].topic == '/arm/pressure/p2'
    # several channels: by the channel's name in the command's name list
    assert m.signals['command_v2'] == SignalSpec('command_v2', '/arm/command', 'position[v2]',
                                                 resample='zoh', unit='1')
    assert 'torque' not in m.signals
    with pytest.raises(MapError, match='unknown machine'):
        default_map('no_such_machine')


def test_our_recording_reads_with_no_map(tmp_path):
    bag = crane_bag(tmp_path / 'bag')
    ss = load_signals(bag)
    assert ss.names == ['position', 'force', 'chamber_a_pressure', 'chamber_b_pressure',
                        'supply_pressure', 'command', 'torque']
    pos = ss['position']
    assert pos.time_base == 'header'
    assert list(pos.stamp_ns[:3]) == [0, MS, 2 * MS]          # header stamps, not log times
    assert pos.value[5] == pytest.approx(0.05)
    assert (pos.n_raw, pos.duplicates, pos.out_of_order, pos.nonfinite, pos.gaps) == \
        (100, 0, 0, 0, [])
    assert pos.rate_hz == pytest.approx(1000.0)
    assert ss['torque'].value[3] == pytest.approx(30.0)
    assert ss['force'].value[4] == pytest.approx(400.0)
    u = ss.resample()
    assert u.period == pytest.approx(1e-3) and len(u) == 100
    assert u.t[-1] == pytest.approx(0.099)
    np.testing.assert_allclose(u['position'], 0.01 * np.arange(100), atol=1e-12)
    np.testing.assert_allclose(u['command'], 0.1 * np.sin(np.arange(100) / 10), atol=1e-15)
    assert u.methods['command'] == 'zoh' and u.methods['position'] == 'linear'
    q = u.quality['position']
    assert q['n_raw'] == 100 and q['rate_hz'] == pytest.approx(1000.0) and q['gaps'] == []
    json.dumps(u.summary())                                    # plain data for report.json
    # a bare .mcap file reads the same; what is not a recording says so
    bare = load_signals(next(bag.glob('*.mcap')))
    np.testing.assert_array_equal(bare['position'].value, pos.value)
    (tmp_path / 'notes.txt').write_text('hello')
    with pytest.raises(NotARecordingError):
        load_signals(tmp_path / 'notes.txt')
    with pytest.raises(MapError, match='not one of our recordings'):
        load_signals(foreign_bag(tmp_path / 'foreign'))


def test_optional_signal_skipped_when_absent_required_when_named(tmp_path):
    bag = crane_bag(tmp_path / 'bag', skip={'/crane/joint_torque'})
    ss = load_signals(bag)
    assert 'torque' not in ss and 'torque' in ss.skipped
    with pytest.raises(SignalTopicNotFoundError) as err:
        load_signals(bag, default_map('forestry_crane'), signals=['position', 'torque'])
    assert '/crane/joint_torque' in str(err.value) and "'torque'" in str(err.value)
    ss = load_signals(bag, default_map('forestry_crane'), signals=['command', 'position'])
    assert ss.names == ['command', 'position']


# --------------------------------------------------------------------------------------------
# cleaning: duplicates, out of order, gaps, NaN
# --------------------------------------------------------------------------------------------

def messy_bag(path: Path) -> Path:
    """One pressure topic at 1 kHz (stamps k ms, value = k) with: message 10 sent twice (the
    second copy with another value), messages 20 and 21 swapped, 30..34 missing (a gap from
    29 to 35 ms), NaN at 40 and inf at 41; a command topic at 1 kHz, clean."""
    order = list(range(60))
    order[20], order[21] = 21, 20
    msgs = []
    lt = T0
    for k in order:
        lt += MS
        v = float('nan') if k == 40 else float('inf') if k == 41 else float(k)
        if not 30 <= k < 35:
            msgs.append(('/m/p', lt, fluid_pressure(k * MS, v)))
        if k == 10:
            msgs.append(('/m/p', lt + 10, fluid_pressure(k * MS, 999.0)))
        msgs.append(('/m/u', lt + 20, joint_state(k * MS, [float(k)])))
    return write_bag(path, msgs)


def test_duplicates_out_of_order_gaps_and_nan_are_handled_and_counted(tmp_path):
    bag = messy_bag(tmp_path / 'bag')
    tmap = TopicMap.from_dict({'signals': {'pressure': {'topic': '/m/p',
                                                        'field': 'fluid_pressure'},
                                           'command': {'topic': '/m/u',
                                                       'field': 'position[0]'}}})
    ss = load_signals(bag, tmap)
    p = ss['pressure']
    assert p.n_raw == 56                        # 55 distinct + 1 duplicate
    assert p.duplicates == 1
    assert p.out_of_order == 1                  # 20 arrived after 21
    assert p.nonfinite == 2
    assert p.n == 53
    assert list(p.stamp_ns) == sorted(p.stamp_ns)
    assert p.value[list(p.stamp_ns).index(10 * MS)] == 10.0   # the first copy is kept
    assert p.gaps == [(29 * MS, 35 * MS), (39 * MS, 42 * MS)]  # missing 30-34; NaN 40, inf 41
    u = ss.resample()
    assert u.period == pytest.approx(1e-3) and len(u) == 60
    q = u.quality['pressure']
    assert (q['duplicates'], q['out_of_order'], q['nonfinite']) == (1, 1, 2)
    assert q['gaps'] == [[pytest.approx(0.029), pytest.approx(0.035)],
                         [pytest.approx(0.039), pytest.approx(0.042)]]
    # linear interpolation across the gaps restores the ramp (value = stamp in ms)
    np.testing.assert_allclose(u['pressure'], np.arange(60.0), atol=1e-9)
    early, late = u.split(0.5)                      # gaps on each part's own time
    assert early.quality['pressure']['gaps'] == [] and early.gap_mask().all()
    assert late.quality['pressure']['gaps'] == [[pytest.approx(-0.001), pytest.approx(0.005)],
                                                [pytest.approx(0.009), pytest.approx(0.012)]]
    seg = u.segment(0.032, 0.05)                    # a gap spanning the segment's start
    assert seg.quality['pressure']['gaps'] == [[pytest.approx(-0.003), pytest.approx(0.003)],
                                               [pytest.approx(0.007), pytest.approx(0.010)]]
    assert list(np.flatnonzero(~seg.gap_mask())) == [0, 1, 2, 8, 9]
    mask = u.gap_mask(['pressure'])
    assert not mask[30:35].any() and not mask[40:42].any()
    assert mask[:30].all() and mask[35:40].all() and mask[42:].all()
    assert u.gap_mask(['command']).all()


def test_all_nan_signal_is_a_clear_error(tmp_path):
    bag = write_bag(tmp_path / 'bag', [('/m/p', T0 + k * MS, fluid_pressure(k * MS, np.nan))
                                       for k in range(20)])
    m = {'signals': {'pa': {'topic': '/m/p', 'field': 'fluid_pressure'}}}
    with pytest.raises(SignalDataError, match=r"signal 'pa'.*all 20 values are NaN"):
        load_signals(bag, m)


def test_too_few_samples_is_a_clear_error(tmp_path):
    bag = write_bag(tmp_path / 'bag', [('/m/p', T0 + k * MS, fluid_pressure(k * MS, k))
                                       for k in range(5)])
    m = {'signals': {'pa': {'topic': '/m/p', 'field': 'fluid_pressure'}}}
    with pytest.raises(SignalDataError, match=r"signal 'pa'.*only 5 usable samples.*at least 10"):
        load_signals(bag, m)
    assert load_signals(bag, m, min_samples=5)['pa'].n == 5


# --------------------------------------------------------------------------------------------
# missing topics and fields, bad maps
# --------------------------------------------------------------------------------------------

def test_missing_topic_names_it_and_lists_the_recordings_topics(tmp_path):
    bag = crane_bag(tmp_path / 'bag', n=20)
    m = {'signals': {'position': {'topic': '/crane/joint_states', 'field': 'position[0]'},
                     'pa': {'topic': '/crane/pressure/a', 'field': 'fluid_pressure'}}}
    with pytest.raises(SignalTopicNotFoundError) as err:
        load_signals(bag, m)
    msg = str(err.value)
    assert "signal 'pa'" in msg and "'/crane/pressure/a'" in msg
    assert '/crane/pressure/chamber_a' in msg and '/crane/command' in msg
    assert isinstance(err.value, TopicNotFoundError) and isinstance(err.value, SignalError)


@pytest.mark.parametrize('field, expect', [
    ('positon[0]', r"'positon' is not a field of the message \(sensor_msgs/msg/JointState\); "
                   r"its fields are: header .*name .*position \(float64\[1\]\).*effort"),
    ('position[3]', r'index \[3\] is out of range: position has 1 element'),
    ('header.stamp.seconds', r"'seconds' is not a field of header.stamp "
                             r"\(builtin_interfaces/msg/Time\); its fields are: sec \(int\), "
                             r"nanosec \(int\)"),
    ('name[0]', r'it is a string, not a number'),
    ('position.x', r"'x' is not a field of position"),
])
def test_bad_field_path_names_the_path_and_the_types_fields(tmp_path, field, expect):
    bag = crane_bag(tmp_path / 'bag', n=20)
    m = {'signals': {'q': {'topic': '/crane/joint_states', 'field': field}}}
    with pytest.raises(FieldNotFoundError, match=expect) as err:
        load_signals(bag, m)
    msg = str(err.value)
    assert f"field {field!r}" in msg and 'sensor_msgs/msg/JointState' in msg
    assert '/crane/joint_states' in msg and 'position[0]' in msg      # numeric fields hint
    assert err.value.available == ['header', 'name', 'position', 'velocity', 'effort']


@pytest.mark.parametrize('data, expect', [
    ([1, 2], 'must be a mapping'),
    ({'signal': {}}, r'unknown key\(s\) signal'),
    ({'signals': {}}, 'non-empty mapping'),
    ({'signals': {'q': {'topic': '/a'}}}, r"signal 'q': missing 'field'"),
    ({'signals': {'q': {'field': 'x'}}}, r"signal 'q': missing 'topic'"),
    ({'signals': {'q': {'topic': 'a', 'field': 'x'}}}, 'starting with "/"'),
    ({'signals': {'q': {'topic': '/a', 'field': 'x[', 'scale': 2}}}, 'invalid field path'),
    ({'signals': {'q': {'topic': '/a', 'field': 'x', 'scale': 'bar'}}}, 'scale must be'),
    ({'signals': {'q': {'topic': '/a', 'field': 'x', 'gain': 2}}}, r"signal 'q': unknown key"),
    ({'signals': {'q': {'topic': '/a', 'field': 'x', 'resample': 'cubic'}}}, 'resample must'),
    ({'signals': {'q': {'topic': '/a', 'field': 'x'}}, 'time_base': 'wall'}, 'time_base must'),
    ({'signals': {'q': '/a'}}, r"signal 'q': must be a mapping"),
])
def test_bad_maps_are_clear_errors(data, expect):
    with pytest.raises(MapError, match=expect):
        TopicMap.from_dict(data, source='m.yaml')


def test_map_file_errors(tmp_path):
    with pytest.raises(MapError, match='cannot read topic map'):
        TopicMap.load(tmp_path / 'none.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('signals: [unclosed\n')
    with pytest.raises(MapError, match='not valid YAML'):
        TopicMap.load(bad)
    with pytest.raises(MapError, match="no signal\\(s\\) 'x'"):
        default_map('forestry_crane').select(['x'])


def test_field_paths_parse():
    assert parse_field_path('position[0]') == ('position', 0)
    assert parse_field_path('points[0].positions[-1]') == ('points', 0, 'positions', -1)
    assert parse_field_path('wrench.torque.z') == ('wrench', 'torque', 'z')
    for bad in ('', 'a..b', '0x', 'a[b c]', 'a[1b]', 'a[0'):
        with pytest.raises(ValueError):
            parse_field_path(bad)


# --------------------------------------------------------------------------------------------
# a foreign recording with its own map
# --------------------------------------------------------------------------------------------

def foreign_bag(path: Path) -> Path:
    """A "real machine" recording: pressures in bar at 500 Hz on /hyd/pa, the boom angle as
    data[1] of a Float64MultiArray (no header) at 1 kHz on /boom/sensors, the valve command
    in a JointTrajectory at 200 Hz, a torque in a WrenchStamped; header stamps are wall time
    (the log time plus 0.2 ms of transport)."""
    msgs = []
    for k in range(400):                          # 400 ms
        lt = T0 + k * MS
        msgs.append(('/boom/sensors', lt, multi_array([-1.0, 0.5 + 0.001 * k, 7.0])))
        if k % 2 == 0:
            msgs.append(('/hyd/pa', lt + 1, fluid_pressure(lt - 200_000, 50.0 + 0.1 * k)))
        if k % 5 == 0:
            msgs.append(('/valve/cmd', lt + 2, trajectory(lt - 200_000, 0.01 * (k // 5))))
            msgs.append(('/ft/boom', lt + 3, wrench(lt - 200_000, -3.0)))
    return write_bag(path, msgs)


def test_foreign_recording_with_scale_and_custom_topics(tmp_path):
    bag = foreign_bag(tmp_path / 'bag')
    mfile = tmp_path / 'map.yaml'
    mfile.write_text(
        'signals:\n'
        '  position: {topic: /boom/sensors, field: "data[1]"}\n'
        '  chamber_a_pressure: {topic: /hyd/pa, field: fluid_pressure, scale: 1.0e5, '
        'unit: Pa}\n'
        '  command: {topic: /valve/cmd, field: "points[0].positions[0]", scale: 1.0, '
        'offset: 0.0}\n'
        '  torque: {topic: /ft/boom, field: wrench.torque.z, scale: -1, offset: 2}\n'
        'time_base: header\n')
    tmap = TopicMap.load(mfile)
    assert tmap.signals['chamber_a_pressure'].scale == 1e5
    ss = load_signals(bag, tmap)
    pos, pa, cmd = ss['position'], ss['chamber_a_pressure'], ss['command']
    assert pos.time_base == 'log (no header)' and pa.time_base == 'header'
    assert pos.rate_hz == pytest.approx(1000) and pa.rate_hz == pytest.approx(500)
    assert cmd.rate_hz == pytest.approx(200)
    assert pa.value[0] == pytest.approx(50e5) and pa.value[1] == pytest.approx(50.2e5)
    np.testing.assert_allclose(ss['torque'].value, 5.0)        # -1 * -3 + 2
    # default grid: the command's period, from the latest start to the earliest end
    u = ss.resample()
    assert u.period == pytest.approx(5e-3)
    assert ss['command'].start_ns == T0 - 200_000               # starts before the position
    assert u.start_ns == T0                                     # (latest start)
    assert ss['command'].end_ns == T0 + 394_800_000             # ends first (earliest end)
    assert len(u) == 79 and u.t[-1] == pytest.approx(0.39)
    # linear: pressure at log time T0 + 5 m ms = stamp + 0.2 ms -> value at k = 5 m + 0.2
    k = 5 * np.arange(len(u)) + 0.2
    np.testing.assert_allclose(u['chamber_a_pressure'], (50.0 + 0.1 * k) * 1e5, rtol=1e-12)
    np.testing.assert_allclose(u['position'], 0.5 + 0.001 * 5 * np.arange(len(u)), atol=1e-12)
    np.testing.assert_allclose(u['command'], 0.01 * np.arange(len(u)))
    # a finer grid holds the command (ZOH) and interpolates the measurements
    f = ss.resample(period=1e-3, end=0.1)
    assert len(f) == 101
    # command m is stamped 5 m - 0.2 ms on this grid: held from grid point 5 m on
    np.testing.assert_allclose(f['command'][:12],
                               0.01 * np.array([0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2]))
    np.testing.assert_allclose(f['position'], 0.5 + 0.001 * np.arange(101), atol=1e-12)
    lin = ss.resample(period=1e-3, end=0.1, method='linear')
    assert lin.methods['command'] == 'linear'
    # everything on the log time base
    log = load_signals(bag, TopicMap.from_dict({**tmap.to_dict(), 'time_base': 'log'}))
    assert log['chamber_a_pressure'].start_ns == T0 + 1
    assert log['chamber_a_pressure'].time_base == 'log'


def test_header_stamps_all_zero_fall_back_to_log_time(tmp_path):
    bag = write_bag(tmp_path / 'bag', [('/p', T0 + k * MS, fluid_pressure(0, float(k)))
                                       for k in range(30)])
    ss = load_signals(bag, {'signals': {'p': {'topic': '/p', 'field': 'fluid_pressure'}}})
    assert ss['p'].time_base == 'log (header stamps all zero)'
    assert ss['p'].duplicates == 0 and ss['p'].n == 30


def test_signals_that_do_not_overlap_in_time(tmp_path):
    msgs = [('/a', T0 + k * MS, fluid_pressure(k * MS, 1.0)) for k in range(20)]
    msgs += [('/b', T0 + k * MS + 1, multi_array([1.0])) for k in range(20)]
    bag = write_bag(tmp_path / 'bag', msgs)
    ss = load_signals(bag, {'signals': {'a': {'topic': '/a', 'field': 'fluid_pressure'},
                                        'b': {'topic': '/b', 'field': 'data[0]'}}})
    with pytest.raises(SignalDataError, match='do not overlap in time.*time_base: log'):
        ss.resample()


# --------------------------------------------------------------------------------------------
# grids from realtime runs; segments and splits
# --------------------------------------------------------------------------------------------

def test_realtime_jitter_uniform_grid_and_command_alignment(tmp_path):
    """Stamps of a 1 kHz realtime loop jitter by up to +-0.3 ms and the command carries the
    stamp of the measurement it answers: the grid is uniform at 1 ms, the command at grid
    point k is the one answering measurement k, and the position is interpolated."""
    rng = np.random.default_rng(1)
    n = 500
    stamps = T0 + np.arange(n) * MS + rng.integers(-300_000, 300_000, n)
    stamps[0] = T0
    msgs = []
    for k in range(n):
        s = int(stamps[k])
        msgs.append(('/crane/joint_states', s + 50_000, joint_state(s, [0.002 * k], [0.0])))
        msgs.append(('/crane/command', s + 80_000, joint_state(s, [float(k)])))
    bag = write_bag(tmp_path / 'bag', msgs)
    ss = load_signals(bag, default_map('forestry_crane'), signals=['position', 'command'])
    assert ss['position'].period_ns != 1e6                      # median of jittered intervals
    u = ss.resample()
    assert u.period == 1e-3                                     # rounded: a 1 ms grid
    np.testing.assert_array_equal(u['command'], np.arange(len(u)))
    truth = np.interp(np.arange(len(u)) * 1e6, (stamps - T0).astype(float),
                      0.002 * np.arange(n))
    np.testing.assert_allclose(u['position'], truth, atol=1e-12)
    # the strict previous-sample hold lags by one where a command is stamped after its grid
    # point
    strict = ss.resample(zoh_tolerance=0.0)
    late = stamps[:len(u)] > T0 + np.arange(len(u)) * MS
    np.testing.assert_array_equal(strict['command'], np.arange(len(u)) - late)
    assert 0.3 < late.mean() < 0.7


def test_segment_and_split(tmp_path):
    bag = crane_bag(tmp_path / 'bag', n=101)
    u = load_signals(bag).resample()
    assert len(u) == 101
    seg = u.segment(0.02, 0.05)
    assert len(seg) == 31 and seg.t[0] == 0.0 and seg.offset == pytest.approx(0.02)
    assert seg.start_ns == 20 * MS
    np.testing.assert_allclose(seg['position'], 0.01 * np.arange(20, 51), atol=1e-12)
    est, val = u.split(0.7)
    assert (len(est), len(val)) == (71, 30)
    assert val.offset == pytest.approx(0.071) and val.start_ns == 71 * MS
    np.testing.assert_allclose(np.concatenate([est['command'], val['command']]), u['command'])
    assert est.as_array(['position', 'command']).shape == (71, 2)
    assert est.quality['position']['gaps'] == [] and est.summary()['samples'] == 71
    with pytest.raises(ValueError):
        u.split(1.0)
    with pytest.raises(SignalDataError):
        u.segment(0.5, 0.6)
    r = load_signals(bag).resample(start=0.01, end=0.02)
    assert len(r) == 11 and r.start_ns == 10 * MS


def test_a_field_indexed_by_name_follows_the_message_names():
    """``position[right_valve]``: the element at that name's place in the message's ``name``
    list, so commands of several controllers (each naming its own channels) are read right;
    a message without that name is a missing sample, not an error."""
    from dataclasses import dataclass, field

    from hydro_identification.signals import NameIndex, _extract, _FieldMissing

    @dataclass
    class Js:
        name: list = field(default_factory=list)
        position: list = field(default_factory=list)
    steps = parse_field_path('position[right_valve]')
    assert steps == ('position', 'right_valve') and isinstance(steps[1], NameIndex)
    assert _extract(Js(['left_valve', 'right_valve'], [0.1, -0.4]), steps) == -0.4
    assert _extract(Js(['right_valve'], [0.7]), steps) == 0.7
    with pytest.raises(_FieldMissing) as exc:
        _extract(Js(['left_valve'], [0.2]), steps)
    assert not exc.value.structural and 'right_valve' in str(exc.value)


def test_default_map_of_several_channels_and_torque_frames_is_by_name():
    mi = MachineInterface(machine='twin', namespace='/twin', joints=('left', 'right'),
                          joint_units=('m', 'm'), pressures=('a', 'b'),
                          commands=('left_valve', 'right_valve'), command_units=('1', '1'),
                          torque_frames=('left', 'right'))
    tm = default_map(mi)
    assert tm.signals['command_right_valve'].field == 'position[right_valve]'
    assert tm.signals['command_left_valve'].topic == '/twin/command'
    assert tm.signals['torque_right'].topic == '/twin/joint_torque/right'
    assert tm.signals['position_left'].field == 'position[0]'
