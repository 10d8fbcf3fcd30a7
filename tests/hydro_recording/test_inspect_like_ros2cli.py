"""hydro-inspect prints what the ROS 2 Jazzy command line prints.

``bag info``: the text of ``ros2 bag info``, pinned for small bags built here with the
project's recorder writer. Every expected line is derived by hand from rosbag2's code:
without ``--sort`` that of rosbag2 0.26.5 (branch ``jazzy``, last commit Oct 2024: J1-J5),
with ``--sort`` that of 0.26.6 and later (S1-S3); the rest is common (F1-F8).

* J1 rosbag2_py/src/rosbag2_py/format_bag_metadata.cpp (jazzy) ``format_topics_with_type`` /
  ``filter_service_event_topic``: ``topics[i]`` in the order of
  ``metadata.topics_with_message_count``, i.e. of metadata.yaml; no sorting anywhere.
* J2 rosbag2_storage_mcap/src/mcap_storage.cpp (jazzy) ``read_metadata``: for a bare .mcap
  the topics are the channels in the iteration order of mcap 1.3.0's
  ``McapReader::channels()``, a copy of a ``std::unordered_map<ChannelId, ChannelPtr>``
  filled in record order; with libstdc++ and fewer than 14 channels of ids 1..13 that is the
  ids descending (each key goes in front of the list when its bucket is empty).
* J3 ros2bag/ros2bag/verb/info.py (jazzy): ``-t`` prints ``topics_with_message_count`` names
  in that order, leaving out service event topics by its own test (no length check: a topic
  named ``/_service_event`` is left out, though format_bag_metadata lists it as a topic).
* J4 rosbag2_py/src/rosbag2_py/_info.cpp (jazzy) ``read_metadata_and_output_service_verbose``:
  ``format_bag_meta_data(metadata, true)`` (only_topic: the plain topic lines, nothing after
  them), then format_service_info.cpp: ``Service:           N``, ``Service information: ``,
  ``Service: S | Type: T | Request Count: R | Response Count: P | Serialization Format: cdr``
  (further ones indented by 21), then ``std::endl``. The services come from
  rosbag2_cpp/src/rosbag2_cpp/info.cpp ``read_service_info`` for each ``files`` entry, opened
  as ``<bag path>/<path>`` (for a bare .mcap: under the file itself, which fails with "No
  plugin detected that could open file ..."), in the order of its
  ``std::unordered_map<std::string, ...>``; requests (event types 0, 1) and responses (2, 3)
  counted once per (client gid, sequence number).
* J5 info.py: the warning line when both -t and -v are given, then the -v text.
* S1 info_sorting_method.cpp (0.26.6+; on branch rolling in the snapshot): sorted by name,
  type or count (ascending; std::sort of fewer than 17 entries is an insertion sort, ties keep
  the order of J1/J2).
* S2 _info.cpp (0.26.6+) ``print_output_topic_name_only``: the sorted names, service event
  topics left out by ``rosbag2_cpp::is_service_event_topic`` (F7).
* S3 _info.cpp (0.26.6+) ``print_output_verbose``: ``Size Contribution: S | `` before
  ``Serialization Format`` on each topic and service line (``compute_messages_size_
  contribution`` = the sum of the serialized lengths, CDR with its 4-byte header, per topic);
  services sorted by request + response count with ``--sort count``.
* F1 format_bag_metadata.cpp ``format_bag_meta_data``: a leading empty line; labels padded to
  19 columns (``indentation_spaces = 19``); ``ROS Distro:`` (``unknown`` when empty);
  ``Messages:`` = message_count minus the service event messages; ``Topic information:`` then
  ``Service:`` (count) and ``Service information:``.
* F2 same file, ``format_file_paths`` / ``format_topics_with_type``: the first item after the
  label, the others indented by 19 spaces; service event topics are not topics;
  ``Topic: N | Type: T | Count: C | Serialization Format: cdr``.
* F3 same file, ``format_service_with_type``: ``Service: S | Type: T | Event Count: C |
  Serialization Format: cdr``, further services indented by 21 (19 + 2); nothing after
  ``Service information: `` when there is no service.
* F4 same file, ``format_file_size``: divide by 1024 while >= 1024 (up to TiB), ``B``
  without decimals (``setprecision(0)``), else one decimal (``setprecision(1) << fixed``).
* F5 same file, ``format_duration`` / ``format_time_point``: whole seconds truncated
  (``duration_cast<seconds>``), ``.``, nanoseconds ``setw(9) setfill('0')``; date in local
  time (``localtime_r``) as ``%b %e %Y`` (day padded with a space) and ``%H:%M:%S``;
  ``End`` = start + duration.
* F6 info.py ``print(m)``: the text + a newline (so the output ends with
  ``Service information: `` + newline, or with the last service line + an empty line).
* F7 rosbag2_cpp/src/rosbag2_cpp/service_utils.cpp: a service event topic's name is longer
  than and ends with ``/_service_event``; its type contains ``/srv/`` and ends with ``_Event``.
* F8 rosbag2_storage/src/rosbag2_storage/metadata_io.cpp + rcutils filesystem.c
  ``rcutils_calculate_directory_size`` (max_depth 1): bag size = the sizes of the files
  directly in the bag directory (metadata.yaml included, subdirectories not).

``topic echo`` / ``bag echo``: rosidl_runtime_py (jazzy) convert.py ``message_to_yaml`` and
ros2topic (jazzy) verb/echo.py (the rules are listed in the tests below).
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import pytest
from rclpy.serialization import serialize_message

from hydro_recording.inspect_cli import main
from hydro_recording.recorder_node import Rosbag2McapWriter

T0 = 1_704_500_000_123_456_789          # 2024-01-06 00:13:20.123456789 UTC
GID_A = bytes(range(1, 17))
GID_B = bytes(range(101, 117))
BOTH = ("Warning! You have set both the '-t' and '-v' parameters. The '-t' parameter will be "
        'ignored.\n')
PAD = ' ' * 19


@pytest.fixture
def india_time(monkeypatch):
    """Local time UTC+5:30 (POSIX TZ, no tz database needed): ros2 bag info prints local time."""
    monkeypatch.setenv('TZ', 'IST-5:30')
    time.tzset()
    yield
    monkeypatch.undo()
    time.tzset()


def _event(event_type: int, gid: bytes, sequence: int, srv: str = 'SetBool') -> bytes:
    import std_srvs.srv
    e = getattr(std_srvs.srv, srv).Event()
    e.info.event_type = event_type
    e.info.client_gid = list(gid)
    e.info.sequence_number = sequence
    return bytes(serialize_message(e))


def _pad(path: Path, pad_to: int) -> None:
    have = sum(p.stat().st_size for p in path.iterdir() if p.is_file())
    assert have < pad_to
    (path / 'notes.txt').write_bytes(b'x' * (pad_to - have))


def crane_bag(path: Path, pad_to: int | None = 12345) -> Path:
    """Topics registered out of name order, one service, fixed times; the directory padded
    with a text file to ``pad_to`` bytes, and a subdirectory that must not count (F8)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import FluidPressure, JointState
    w = Rosbag2McapWriter(path)
    js = w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState',
                     offered_qos_profiles=[])
    st = w.add_topic('/crane/plant_status', 'diagnostic_msgs/msg/DiagnosticArray',
                     offered_qos_profiles=[])
    sv = w.add_topic('/crane/set_mode/_service_event', 'std_srvs/srv/SetBool_Event',
                     offered_qos_profiles=[])
    pr = w.add_topic('/crane/pressure/chamber_a', 'sensor_msgs/msg/FluidPressure',
                     offered_qos_profiles=[])
    ck = w.add_topic('/clock', 'rosgraph_msgs/msg/Clock', offered_qos_profiles=[])
    for k in range(3):
        m = JointState(name=['boom_lift'], position=[0.25 * k], velocity=[0.0], effort=[1e-05])
        m.header.stamp.sec = 10 + k
        w.write(js, T0 + k * 10_000_000, bytes(serialize_message(m)))
    status = DiagnosticArray(status=[DiagnosticStatus(
        level=b'\x01', name='plant', message='ok', values=[KeyValue(key='yes', value='1')])])
    w.write(st, T0 + 5, bytes(serialize_message(status)))
    for k, (event_type, gid, seq) in enumerate([(0, GID_A, 1), (1, GID_A, 1), (2, GID_A, 1),
                                                (3, GID_A, 1), (0, GID_B, 1)]):
        w.write(sv, T0 + 7 + k, _event(event_type, gid, seq))
    clock = Clock()
    clock.clock.sec = 5
    w.write(ck, T0 + 20, bytes(serialize_message(clock)))
    w.write(pr, T0 + 2_500_000_007,
            bytes(serialize_message(FluidPressure(fluid_pressure=101325.0, variance=0.0))))
    w.close()
    (path / 'sub').mkdir()
    (path / 'sub' / 'big.bin').write_bytes(b'\0' * 100_000)   # not counted (F8)
    if pad_to is not None:
        _pad(path, pad_to)
    return path


HEAD = '''
Files:             bag_0.mcap
Bag size:          12.1 KiB
Storage id:        mcap
ROS Distro:        jazzy
Duration:          2.500000007s
Start:             Jan  6 2024 05:43:20.123456789 (1704500000.123456789)
End:               Jan  6 2024 05:43:22.623456796 (1704500002.623456796)
Messages:          6
'''

# F1-F6, J1: 12345 B / 1024 = 12.06 -> '12.1 KiB' (F4); UTC+5:30; 6 messages = 11 - 5 service
# events; the topics in the order of metadata.yaml (the order they were registered in), which
# is not the order of their names; the service event topic listed as a service.
EXPECTED_INFO = HEAD + '''\
Topic information: Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | Count: 3 | Serialization Format: cdr
                   Topic: /crane/plant_status | Type: diagnostic_msgs/msg/DiagnosticArray | Count: 1 | Serialization Format: cdr
                   Topic: /crane/pressure/chamber_a | Type: sensor_msgs/msg/FluidPressure | Count: 1 | Serialization Format: cdr
                   Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 1 | Serialization Format: cdr
Service:           1
Service information: Service: /crane/set_mode | Type: std_srvs/srv/SetBool | Event Count: 5 | Serialization Format: cdr

'''  # noqa: E501

# S1: --sort name, the same lines sorted by topic name.
EXPECTED_INFO_BY_NAME = HEAD + '''\
Topic information: Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 1 | Serialization Format: cdr
                   Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | Count: 3 | Serialization Format: cdr
                   Topic: /crane/plant_status | Type: diagnostic_msgs/msg/DiagnosticArray | Count: 1 | Serialization Format: cdr
                   Topic: /crane/pressure/chamber_a | Type: sensor_msgs/msg/FluidPressure | Count: 1 | Serialization Format: cdr
Service:           1
Service information: Service: /crane/set_mode | Type: std_srvs/srv/SetBool | Event Count: 5 | Serialization Format: cdr

'''  # noqa: E501


def test_bag_info_is_the_jazzy_text(tmp_path, capsys, india_time):
    bag = crane_bag(tmp_path / 'bag')
    assert main(['bag', 'info', str(bag)]) == 0
    captured = capsys.readouterr()
    assert captured.out == EXPECTED_INFO
    assert captured.err == ''


def test_bag_info_sort_name_is_the_0_26_6_text(tmp_path, capsys, india_time):
    bag = crane_bag(tmp_path / 'bag')
    assert main(['bag', 'info', '--sort', 'name', str(bag)]) == 0
    captured = capsys.readouterr()
    assert captured.out == EXPECTED_INFO_BY_NAME
    assert captured.err == ''


def test_bag_info_topic_names_only(tmp_path, capsys):
    bag = crane_bag(tmp_path / 'bag')
    assert main(['bag', 'info', '-t', str(bag)]) == 0
    # J3: metadata.yaml's order, no service event topic, no empty line
    assert capsys.readouterr().out == ('/crane/joint_states\n/crane/plant_status\n'
                                       '/crane/pressure/chamber_a\n/clock\n')
    assert main(['bag', 'info', '-t', '--sort', 'name', str(bag)]) == 0
    # S2: sorted by name
    assert capsys.readouterr().out == ('/clock\n/crane/joint_states\n/crane/plant_status\n'
                                       '/crane/pressure/chamber_a\n')
    assert main(['bag', 'info', '--topic-name', '--sort', 'count', str(bag)]) == 0
    # counts 3, 1, 1, 1: ties keep the recording's order (plant_status, pressure, clock), as
    # std::sort of fewer than 17 entries (an insertion sort) does (S1)
    assert capsys.readouterr().out == ('/crane/plant_status\n/crane/pressure/chamber_a\n'
                                       '/clock\n/crane/joint_states\n')


# J4: the topic lines of the plain text (no sizes, nothing from the metadata after them), then
# format_service_info: requests (A, 1) sent and received, (B, 1) sent -> 2; responses (A, 1)
# -> 1; the same file end (std::endl after the last service line).
EXPECTED_VERBOSE = EXPECTED_INFO.split('Service:')[0] + '''\
Service:           1
Service information: Service: /crane/set_mode | Type: std_srvs/srv/SetBool | Request Count: 2 | Response Count: 1 | Serialization Format: cdr

'''  # noqa: E501

# S3 (-v --sort name), sizes are CDR lengths incl. the 4-byte header, derived by hand:
# Clock: 4 + int32 sec + uint32 nanosec = 12 B.
# JointState (name ['boom_lift'], one double each): header stamp 8 + frame_id (4 + 1 '\0') = 13,
#   name count @16 (aligned 4) -> 20, 'boom_lift' 4 + 10 -> 34, position count @36 -> 40,
#   double @40 -> 48, velocity count -> 52, double @56 -> 64, effort count -> 68, double @72
#   -> 80; + 4 = 84 B, 3 messages = 252 B.
# DiagnosticArray: header 13, status count @16 -> 20, byte level -> 21, name @24: 4 + 6 -> 34,
#   message @36: 4 + 3 -> 43, hardware_id @44: 4 + 1 -> 49, values count @52 -> 56, key 4 + 4
#   -> 64, value 4 + 2 -> 70; + 4 = 74 B.
# FluidPressure: header 13, two doubles @16 -> 32; + 4 = 36 B.
# SetBool_Event (no request, no response): info = uint8 + Time @4 (8) + char[16] @12 -> 28,
#   int64 sequence_number @32 -> 40, two sequence counts -> 48; + 4 = 52 B, 5 events = 260 B.
EXPECTED_VERBOSE_BY_NAME = HEAD + '''\
Topic information: Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 1 | Size Contribution: 12 B | Serialization Format: cdr
                   Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | Count: 3 | Size Contribution: 252 B | Serialization Format: cdr
                   Topic: /crane/plant_status | Type: diagnostic_msgs/msg/DiagnosticArray | Count: 1 | Size Contribution: 74 B | Serialization Format: cdr
                   Topic: /crane/pressure/chamber_a | Type: sensor_msgs/msg/FluidPressure | Count: 1 | Size Contribution: 36 B | Serialization Format: cdr
Service:           1
Service information: Service: /crane/set_mode | Type: std_srvs/srv/SetBool | Request Count: 2 | Response Count: 1 | Size Contribution: 260 B | Serialization Format: cdr

'''  # noqa: E501


def test_bag_info_verbose(tmp_path, capsys, india_time):
    bag = crane_bag(tmp_path / 'bag')
    assert main(['bag', 'info', '-v', str(bag)]) == 0
    assert capsys.readouterr().out == EXPECTED_VERBOSE
    # J5: both flags: the warning line, then the verbose text
    assert main(['bag', 'info', '-t', '--verbose', str(bag)]) == 0
    assert capsys.readouterr().out == BOTH + EXPECTED_VERBOSE


def test_bag_info_verbose_sorted(tmp_path, capsys, india_time):
    bag = crane_bag(tmp_path / 'bag')
    assert main(['bag', 'info', '-v', '--sort', 'name', str(bag)]) == 0
    assert capsys.readouterr().out == EXPECTED_VERBOSE_BY_NAME
    assert main(['bag', 'info', '-t', '-v', '--sort', 'name', str(bag)]) == 0
    assert capsys.readouterr().out == BOTH + EXPECTED_VERBOSE_BY_NAME


SERVICE_TAIL = 'Service:' + EXPECTED_INFO.split('\nService:', 1)[1]


def _topic_lines(text: str) -> list[str]:
    lines = text.split('Topic information: ')[1].split('Service:')[0].splitlines()
    return [line.strip() for line in lines]


def test_bag_info_sort_by_type_and_count(tmp_path, capsys, india_time):
    bag = crane_bag(tmp_path / 'bag')
    joints, status, pressure, clock = _topic_lines(EXPECTED_INFO)     # metadata.yaml's order
    for sort, order in (('type', [status, clock, pressure, joints]),
                        # counts 3, 1, 1, 1: ties keep the recording's order (S1)
                        ('count', [status, pressure, clock, joints])):
        assert main(['bag', 'info', '--sort', sort, str(bag)]) == 0
        out = capsys.readouterr().out
        assert out == HEAD + 'Topic information: ' + order[0] + '\n' + ''.join(
            PAD + line + '\n' for line in order[1:]) + SERVICE_TAIL, sort
    with pytest.raises(SystemExit) as info:
        main(['bag', 'info', '--sort', 'size', str(bag)])
    assert info.value.code == 2


def services_bag(path: Path, pad_to: int = 16384) -> Path:
    """Three services registered out of name order (valve/enable, home, reset) and a topic
    named just ``/_service_event`` of a service event type (F7: no service event topic, its
    name is not longer than the suffix; J3: info.py's -t leaves it out all the same)."""
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    w = Rosbag2McapWriter(path)
    js = w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState',
                     offered_qos_profiles=[])
    valve = w.add_topic('/crane/valve/enable/_service_event', 'std_srvs/srv/SetBool_Event',
                        offered_qos_profiles=[])
    home = w.add_topic('/crane/home/_service_event', 'std_srvs/srv/Trigger_Event',
                       offered_qos_profiles=[])
    odd = w.add_topic('/_service_event', 'std_srvs/srv/Trigger_Event', offered_qos_profiles=[])
    reset = w.add_topic('/crane/reset/_service_event', 'std_srvs/srv/SetBool_Event',
                        offered_qos_profiles=[])
    ck = w.add_topic('/clock', 'rosgraph_msgs/msg/Clock', offered_qos_profiles=[])
    w.write(js, T0, bytes(serialize_message(JointState(
        name=['boom_lift'], position=[0.0], velocity=[0.0], effort=[1e-05]))))
    t = T0
    for cid, srv, events in (
            (valve, 'SetBool', [(0, GID_A, 1), (0, GID_A, 2), (1, GID_B, 1), (2, GID_A, 1)]),
            (home, 'Trigger', [(0, GID_A, 1), (1, GID_A, 1), (2, GID_A, 1)]),
            (odd, 'Trigger', [(0, GID_A, 1)]),
            (reset, 'SetBool', [(0, GID_B, 7)])):
        for event_type, gid, seq in events:
            t += 1
            w.write(cid, t, _event(event_type, gid, seq, srv))
    w.write(ck, T0 + 1_000_000_000, bytes(serialize_message(Clock())))
    w.close()
    _pad(path, pad_to)
    return path


# 11 messages, 8 of them service events -> 3 (F1); 16384 B -> '16.0 KiB' (F4)
SERVICES_HEAD = '''
Files:             bag_0.mcap
Bag size:          16.0 KiB
Storage id:        mcap
ROS Distro:        jazzy
Duration:          1.000000000s
Start:             Jan  6 2024 05:43:20.123456789 (1704500000.123456789)
End:               Jan  6 2024 05:43:21.123456789 (1704500001.123456789)
Messages:          3
Topic information: Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | Count: 1 | Serialization Format: cdr
                   Topic: /_service_event | Type: std_srvs/srv/Trigger_Event | Count: 1 | Serialization Format: cdr
                   Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 1 | Serialization Format: cdr
'''  # noqa: E501

# J1: services in metadata.yaml's order, with their event counts (F3)
EXPECTED_SERVICES = SERVICES_HEAD + '''\
Service:           3
Service information: Service: /crane/valve/enable | Type: std_srvs/srv/SetBool | Event Count: 4 | Serialization Format: cdr
                     Service: /crane/home | Type: std_srvs/srv/Trigger | Event Count: 3 | Serialization Format: cdr
                     Service: /crane/reset | Type: std_srvs/srv/SetBool | Event Count: 1 | Serialization Format: cdr

'''  # noqa: E501

# J4: the channels (ids 1..6: joint_states, valve/enable, home, /_service_event, reset, clock)
# are listed by the storage as 6..1 (J2), so read_service_info puts reset, home, valve/enable
# into its std::unordered_map<std::string> in that order. libstdc++ (13 buckets, std::hash of
# the event topic name modulo 13): reset 9, home 2, valve/enable 9 -> [reset], home's bucket
# is empty: to the front -> [home, reset], valve/enable's bucket is reset's: in front of it
# -> [home, valve/enable, reset]. Requests / responses per (gid, sequence): valve/enable
# (A, 1), (A, 2), (B, 1) / (A, 1); home (A, 1) / (A, 1); reset (B, 7) / none.
EXPECTED_SERVICES_VERBOSE = SERVICES_HEAD + '''\
Service:           3
Service information: Service: /crane/home | Type: std_srvs/srv/Trigger | Request Count: 1 | Response Count: 1 | Serialization Format: cdr
                     Service: /crane/valve/enable | Type: std_srvs/srv/SetBool | Request Count: 3 | Response Count: 1 | Serialization Format: cdr
                     Service: /crane/reset | Type: std_srvs/srv/SetBool | Request Count: 1 | Response Count: 0 | Serialization Format: cdr

'''  # noqa: E501

# S1, S3 (-v --sort count): topic counts all 1, ties in metadata.yaml's order; services by
# request + response count: reset 1, home 2, valve/enable 4. Sizes (see EXPECTED_VERBOSE_*):
# JointState 84 B, Clock 12 B, an event without request or response 52 B (Trigger's too:
# the request and response sequences are empty) -> home 3 x 52, valve/enable 4 x 52.
EXPECTED_SERVICES_VERBOSE_BY_COUNT = SERVICES_HEAD.split('Topic information:')[0] + '''\
Topic information: Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | Count: 1 | Size Contribution: 84 B | Serialization Format: cdr
                   Topic: /_service_event | Type: std_srvs/srv/Trigger_Event | Count: 1 | Size Contribution: 52 B | Serialization Format: cdr
                   Topic: /clock | Type: rosgraph_msgs/msg/Clock | Count: 1 | Size Contribution: 12 B | Serialization Format: cdr
Service:           3
Service information: Service: /crane/reset | Type: std_srvs/srv/SetBool | Request Count: 1 | Response Count: 0 | Size Contribution: 52 B | Serialization Format: cdr
                     Service: /crane/home | Type: std_srvs/srv/Trigger | Request Count: 1 | Response Count: 1 | Size Contribution: 156 B | Serialization Format: cdr
                     Service: /crane/valve/enable | Type: std_srvs/srv/SetBool | Request Count: 3 | Response Count: 1 | Size Contribution: 208 B | Serialization Format: cdr

'''  # noqa: E501


def test_bag_info_services_in_rosbag2_order(tmp_path, capsys, india_time):
    bag = str(services_bag(tmp_path / 'bag'))
    assert main(['bag', 'info', bag]) == 0
    assert capsys.readouterr().out == EXPECTED_SERVICES
    assert main(['bag', 'info', '-v', bag]) == 0
    assert capsys.readouterr().out == EXPECTED_SERVICES_VERBOSE
    # J3: info.py's own test leaves /_service_event out; S2: rosbag2_cpp's keeps it
    assert main(['bag', 'info', '-t', bag]) == 0
    assert capsys.readouterr().out == '/crane/joint_states\n/clock\n'
    assert main(['bag', 'info', '-t', '--sort', 'name', bag]) == 0
    assert capsys.readouterr().out == '/_service_event\n/clock\n/crane/joint_states\n'
    assert main(['bag', 'info', '-v', '--sort', 'count', bag]) == 0
    assert capsys.readouterr().out == EXPECTED_SERVICES_VERBOSE_BY_COUNT
    # S1: --sort type: SetBool before Trigger, the two SetBool services in metadata order
    assert main(['bag', 'info', '--sort', 'type', bag]) == 0
    out = capsys.readouterr().out
    assert [line.split(' | ')[0].split('Service: ')[-1] for line in
            out.split('Service information: ')[1].strip().splitlines()] == \
        ['/crane/valve/enable', '/crane/reset', '/crane/home']


def test_libstdcxx_unordered_map_order():
    """The iteration orders J2 and J4 depend on, as GCC's libstdc++ gives them (the values
    were printed by a C++ program built with g++ 12: std::unordered_map filled in the given
    order, then iterated; std::hash<std::string> of the given strings)."""
    from hydro_recording.bag_info import (rosbag2_channel_order, std_string_hash,
                                               std_unordered_map_order)
    assert std_unordered_map_order([1, 2, 3, 4, 5]) == [5, 4, 3, 2, 1]
    assert std_unordered_map_order([6, 5, 4, 3, 2, 1]) == [1, 2, 3, 4, 5, 6]
    assert std_unordered_map_order([1, 14, 27, 2]) == [2, 27, 14, 1]       # 13 buckets
    assert std_unordered_map_order(range(1, 17)) == [16, 15, 14, *range(1, 14)]  # 29 at 14
    assert std_unordered_map_order([(k * 37) % 1000 for k in range(1, 41)]) == [
        295, 258, 221, 184, 147, 110, 481, 444, 407, 370, 333, 296, 259, 222, 480, 185, 443,
        148, 406, 111, 369, 74, 332, 37, 518, 555, 592, 629, 666, 703, 36, 740, 73, 777, 814,
        851, 888, 925, 962, 999]                                              # 59 at 30
    assert std_unordered_map_order([3, 1, 3, 2]) == [2, 1, 3]                 # no duplicates
    assert rosbag2_channel_order({1: 'a', 2: 'b', 3: 'c'}) == [3, 2, 1]
    assert [std_string_hash(s) for s in ('a', 'abcdefgh', 'abcdefghi',
                                         '/crane/set_mode/_service_event')] == [
        4993892634952068459, 8664279048047335611, 13036955925923793583, 10589643383588675459]
    topics = [f'/{c}/_service_event' for c in 'abcd']
    assert std_unordered_map_order(topics, std_string_hash) == topics[::-1]
    assert std_unordered_map_order(['/crane/reset/_service_event', '/crane/home/_service_event',
                                    '/crane/valve/enable/_service_event'], std_string_hash) == [
        '/crane/home/_service_event', '/crane/valve/enable/_service_event',
        '/crane/reset/_service_event']


def test_empty_bag_and_bag_without_topics(tmp_path, capsys, india_time):
    w = Rosbag2McapWriter(tmp_path / 'none')
    w.close()
    w = Rosbag2McapWriter(tmp_path / 'quiet')
    w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState', offered_qos_profiles=[])
    w.close()
    for name in ('none', 'quiet'):
        d = tmp_path / name
        size = sum(p.stat().st_size for p in d.iterdir())
        (d / 'pad').write_bytes(b'x' * (4096 - size))     # 4096 B = '4.0 KiB' (F4)
    # An empty recording has starting_time INT64_MAX = 9223372036.854775807 s (what rosbag2
    # writes), i.e. 2262-04-11 23:47:16 UTC = Apr 12 05:17:16 at UTC+5:30 (F5).
    head = ('\nFiles:             bag_0.mcap\n'.replace('bag_0', '{name}_0')
            + 'Bag size:          4.0 KiB\n'
              'Storage id:        mcap\n'
              'ROS Distro:        jazzy\n'
              'Duration:          0.000000000s\n'
              'Start:             Apr 12 2262 05:17:16.854775807 (9223372036.854775807)\n'
              'End:               Apr 12 2262 05:17:16.854775807 (9223372036.854775807)\n'
              'Messages:          0\n')
    assert main(['bag', 'info', str(tmp_path / 'none')]) == 0
    assert capsys.readouterr().out == head.format(name='none') + (
        'Topic information: \n'           # F2: no topic, the bare label
        'Service:           0\n'
        'Service information: \n')        # F3/F6
    assert main(['bag', 'info', str(tmp_path / 'quiet')]) == 0
    assert capsys.readouterr().out == head.format(name='quiet') + (
        'Topic information: Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | '
        'Count: 0 | Serialization Format: cdr\n'
        'Service:           0\n'
        'Service information: \n')


def test_bare_mcap_file(tmp_path, capsys, india_time, monkeypatch):
    """J2 (rosbag2_storage_mcap ``read_metadata``): a bare file is listed as it was given, its
    size is the file's, counts and times come from the MCAP statistics, and the topics are in
    the order of mcap's channel map: ids 1..5 (joint_states, plant_status, set_mode,
    pressure, clock, the order they were registered in) come out as 5..1."""
    bag = crane_bag(tmp_path / 'bag', pad_to=None)
    monkeypatch.chdir(tmp_path)
    size = (bag / 'bag_0.mcap').stat().st_size
    head = HEAD.replace('bag_0.mcap', 'bag/bag_0.mcap').replace(
        '12.1 KiB', f'{size / 1024:.1f} KiB')
    joints, status, pressure, clock = _topic_lines(EXPECTED_INFO)
    assert main(['bag', 'info', 'bag/bag_0.mcap']) == 0
    assert capsys.readouterr().out == head + 'Topic information: ' + clock + '\n' + ''.join(
        PAD + line + '\n' for line in (pressure, status, joints)) + SERVICE_TAIL
    assert main(['bag', 'info', '-t', 'bag/bag_0.mcap']) == 0
    assert capsys.readouterr().out == ('/clock\n/crane/pressure/chamber_a\n'
                                       '/crane/plant_status\n/crane/joint_states\n')
    # S1: sorted, the same text as for the directory but for Files and Bag size
    assert main(['bag', 'info', '--sort', 'name', 'bag/bag_0.mcap']) == 0
    assert capsys.readouterr().out == head + EXPECTED_INFO_BY_NAME[len(HEAD):]
    # S1: counts 1, 1, 1, 3 in the storage's order: ties keep it
    assert main(['bag', 'info', '-t', '--sort', 'count', 'bag/bag_0.mcap']) == 0
    assert capsys.readouterr().out == ('/clock\n/crane/pressure/chamber_a\n'
                                       '/crane/plant_status\n/crane/joint_states\n')


def test_bare_mcap_file_verbose(tmp_path, capsys, india_time, monkeypatch):
    """J4: rosbag2 0.26.5 opens each ``files`` entry of the file's own rosbag2 metadata record
    as ``<bag path>/<path>``, i.e. ``bag/bag_0.mcap/bag_0.mcap``, which is no file: the
    command fails before printing anything (J5: but the warning). With --sort hydro-inspect
    reads the file itself."""
    bag = crane_bag(tmp_path / 'bag', pad_to=None)
    monkeypatch.chdir(tmp_path)
    size = (bag / 'bag_0.mcap').stat().st_size
    for args, out in ((['-v'], ''), (['-v', '-t'], BOTH)):
        assert main(['bag', 'info', *args, 'bag/bag_0.mcap']) == 1
        captured = capsys.readouterr()
        assert captured.out == out
        assert captured.err.startswith('hydro-inspect: error: No plugin detected that could '
                                       'open file bag/bag_0.mcap/bag_0.mcap (')
        assert captured.err.count('\n') == 1
    assert main(['bag', 'info', '-v', '--sort', 'name', 'bag/bag_0.mcap']) == 0
    assert capsys.readouterr().out == EXPECTED_VERBOSE_BY_NAME.replace(
        'bag_0.mcap', 'bag/bag_0.mcap').replace('12.1 KiB', f'{size / 1024:.1f} KiB')


def test_verbose_with_a_listed_file_missing(tmp_path, capsys, india_time):
    """J4: a file of metadata.yaml's ``files`` that cannot be opened fails rosbag2 0.26.5's -v;
    with --sort (0.26.6+ text) hydro-inspect leaves it out."""
    import yaml
    bag = crane_bag(tmp_path / 'bag')
    meta_path = bag / 'metadata.yaml'
    meta = yaml.safe_load(meta_path.read_text())
    meta['rosbag2_bagfile_information']['files'].append(
        dict(meta['rosbag2_bagfile_information']['files'][0], path='bag_1.mcap'))
    meta_path.write_text(yaml.safe_dump(meta))
    assert main(['bag', 'info', '-v', str(bag)]) == 1
    captured = capsys.readouterr()
    assert captured.out == ''
    assert f'No plugin detected that could open file {bag}/bag_1.mcap (' in captured.err
    assert main(['bag', 'info', '-v', '--sort', 'name', str(bag)]) == 0
    assert 'Request Count: 2 | Response Count: 1 | Size Contribution: 260 B' in \
        capsys.readouterr().out


def test_bag_info_of_a_killed_recording(tmp_path, capsys):
    """The recorder flushed, then died: stdout is the ros2 bag info text (the values of
    metadata.yaml, as ros2 bag info shows them); the damage is reported on stderr only."""
    from sensor_msgs.msg import JointState
    w = Rosbag2McapWriter(tmp_path / 'cut')
    cid = w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState',
                      offered_qos_profiles=[])
    for k in range(4):
        w.write(cid, T0 + k, bytes(serialize_message(JointState(name=['a'], position=[k]))))
    w.flush()
    w._stream.close()
    assert main(['bag', 'info', str(tmp_path / 'cut')]) == 0
    captured = capsys.readouterr()
    assert 'Messages:          4\nTopic information: Topic: /crane/joint_states | ' \
           'Type: sensor_msgs/msg/JointState | Count: 4 | Serialization Format: cdr\n' \
           'Service:           0\nService information: \n' in captured.out
    assert captured.out.endswith('Service information: \n')
    assert 'State:' not in captured.out and 'Problem:' not in captured.out
    assert captured.err.startswith('hydro-inspect: warning: ')
    assert 'truncated after 4 readable messages' in captured.err


@pytest.mark.parametrize('size, text', [
    (0, '0 B'), (1023, '1023 B'), (1024, '1.0 KiB'), (1536, '1.5 KiB'), (12345, '12.1 KiB'),
    (1024 * 1024 - 1, '1024.0 KiB'), (1024 ** 2, '1.0 MiB'), (3 * 1024 ** 3 // 2, '1.5 GiB'),
    (5 * 1024 ** 4, '5.0 TiB'), (1024 ** 5, '1024.0 TiB')])
def test_file_sizes(size, text):
    from hydro_recording.bag_info import format_file_size
    assert format_file_size(size) == text     # F4


def test_time_formats(india_time):
    from hydro_recording.bag_info import format_seconds, format_time_point
    assert format_seconds(0) == '0.000000000'
    assert format_seconds(40_000_000) == '0.040000000'
    assert format_seconds(61_000_000_001) == '61.000000001'
    # %e pads the day with a space; %H:%M:%S with zeros (F5)
    assert format_time_point(1_700_000_000_000_000_000) == \
        'Nov 15 2023 03:43:20.000000000 (1700000000.000000000)'
    assert format_time_point(17_042_672_005) == 'Jan  1 1970 05:30:17.042672005 (17.042672005)'


# --------------------------------------------------------------------------------------------
# echo
# --------------------------------------------------------------------------------------------

def echo_bag(path: Path) -> Path:
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    w = Rosbag2McapWriter(path)
    st = w.add_topic('/crane/plant_status', 'diagnostic_msgs/msg/DiagnosticArray',
                     offered_qos_profiles=[])
    js = w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState',
                     offered_qos_profiles=[])
    wr = w.add_topic('/crane/joint_torque', 'geometry_msgs/msg/WrenchStamped',
                     offered_qos_profiles=[])
    tr = w.add_topic('/crane/command', 'trajectory_msgs/msg/JointTrajectory',
                     offered_qos_profiles=[])
    status = DiagnosticArray(status=[
        DiagnosticStatus(level=b'\x00', name='plant', message='running: "nominal"',
                         hardware_id='', values=[KeyValue(key='yes', value='1e3')]),
        DiagnosticStatus(level=b'\x02', name='valve', message='é', values=[])])
    status.header.stamp.sec = 7
    w.write(st, T0, bytes(serialize_message(status)))
    joints = JointState(name=['boom_lift', 'slew'], position=[0.25, -1e-05],
                        velocity=[math.nan, math.inf], effort=[float(k) for k in range(130)])
    w.write(js, T0 + 1, bytes(serialize_message(joints)))
    wrench = WrenchStamped()
    wrench.header.frame_id = 'boom'
    wrench.wrench.force.x = 1 / 3
    wrench.wrench.torque.z = -2.5e20
    w.write(wr, T0 + 2, bytes(serialize_message(wrench)))
    cmd = JointTrajectory(joint_names=['boom_lift'],
                          points=[JointTrajectoryPoint(positions=[0.5])])
    cmd.points[0].time_from_start.nanosec = 1000
    w.write(tr, T0 + 3, bytes(serialize_message(cmd)))
    w.close()
    return path


def test_echo_byte_fields_and_strings(tmp_path, capsys):
    """rosidl_runtime_py convert.py ``_convert_value``: a ``byte`` (rclpy: bytes of length 1)
    becomes the string of its characters, which PyYAML writes double-quoted with escapes
    (\\0, \\x02); strings are plain unless YAML needs quotes ('yes', '' and ': ' do, 1e3 and
    é do not: allow_unicode)."""
    bag = echo_bag(tmp_path / 'bag')
    assert main(['bag', 'echo', str(bag), '/crane/plant_status']) == 0
    assert capsys.readouterr().out == '''header:
  stamp:
    sec: 7
    nanosec: 0
  frame_id: ''
status:
- level: "\\0"
  name: plant
  message: 'running: "nominal"'
  hardware_id: ''
  values:
  - key: 'yes'
    value: 1e3
- level: "\\x02"
  name: valve
  message: é
  hardware_id: ''
  values: []
---
'''
    # ros2topic echo.py: a selected field that is not a message is printed with str()
    assert main(['bag', 'echo', str(bag), '/crane/plant_status', '--field',
                 'status[1].level']) == 0
    assert capsys.readouterr().out == "b'\\x02'\n---\n"


def test_echo_arrays_floats_and_truncation(tmp_path, capsys):
    """Sequences are YAML lists (array.array and numpy arrays alike); floats as PyYAML writes
    Python floats (repr, '.0' added before an exponent: 1.0e-05; .nan, .inf); sequences longer
    than --truncate-length (default 128, ros2topic echo.py DEFAULT_TRUNCATE_LENGTH) keep their
    first elements and end with '...'."""
    bag = echo_bag(tmp_path / 'bag')
    assert main(['bag', 'echo', str(bag), '/crane/joint_states']) == 0
    out = capsys.readouterr().out
    assert out.startswith('header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: \'\'\n'
                          'name:\n- boom_lift\n- slew\nposition:\n- 0.25\n- -1.0e-05\n'
                          'velocity:\n- .nan\n- .inf\neffort:\n- 0.0\n- 1.0\n')
    assert out.endswith('- 126.0\n- 127.0\n- \'...\'\n---\n') and '- 128.0' not in out
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--full-length']) == 0
    assert capsys.readouterr().out.endswith('- 128.0\n- 129.0\n---\n')
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '-l', '1']) == 0
    # every string in the sequence is cut too: 'boom_lift' -> 'b...'
    assert "name:\n- b...\n- '...'\nposition:\n- 0.25\n- '...'\n" in capsys.readouterr().out
    # str() of the rclpy value: an array.array for a float64[] sequence, a list for string[]
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--field', 'position']) == 0
    assert capsys.readouterr().out == "array('d', [0.25, -1e-05])\n---\n"
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--field', 'name']) == 0
    assert capsys.readouterr().out == "['boom_lift', 'slew']\n---\n"
    # --flow-style: default_flow_style=True, but message mappings stay in block style
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--flow-style', '-l', '2']) == 0
    assert capsys.readouterr().out == (
        "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\n"
        "name: [bo..., sl...]\nposition: [0.25, -1.0e-05]\nvelocity: [.nan, .inf]\n"
        "effort: [0.0, 1.0, '...']\n---\n")


def test_echo_nested_messages(tmp_path, capsys):
    bag = echo_bag(tmp_path / 'bag')
    assert main(['bag', 'echo', str(bag), '/crane/joint_torque']) == 0
    assert capsys.readouterr().out == '''header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: boom
wrench:
  force:
    x: 0.3333333333333333
    y: 0.0
    z: 0.0
  torque:
    x: 0.0
    y: 0.0
    z: -2.5e+20
---
'''
    assert main(['bag', 'echo', str(bag), '/crane/command']) == 0
    assert capsys.readouterr().out == '''header:
  stamp:
    sec: 0
    nanosec: 0
  frame_id: ''
joint_names:
- boom_lift
points:
- positions:
  - 0.5
  velocities: []
  accelerations: []
  effort: []
  time_from_start:
    sec: 0
    nanosec: 1000
---
'''
    assert main(['bag', 'echo', str(bag), '/crane/command', '--field', 'points[0]']) == 0
    assert capsys.readouterr().out.startswith('positions:\n- 0.5\nvelocities: []\n')


def test_topic_echo_formats_rclpy_messages_the_same_way():
    """topic echo formats the rclpy messages it receives with the same function."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from sensor_msgs.msg import Imu

    from hydro_recording.inspect_cli import format_message
    assert format_message(DiagnosticStatus(level=b'\x01', name='x')) == (
        'level: "\\x01"\nname: x\nmessage: \'\'\nhardware_id: \'\'\nvalues: []\n---')
    assert format_message(DiagnosticStatus(level=b'\x01'), 'level') == "b'\\x01'\n---"
    imu = Imu()
    imu.orientation_covariance[0] = -1.0
    # float64[9]: a numpy array in rclpy; YAML list of Python floats, str() is numpy's
    assert 'orientation_covariance:\n- -1.0\n- 0.0\n' in format_message(imu)
    assert format_message(imu, 'orientation_covariance') == \
        '[-1.  0.  0.  0.  0.  0.  0.  0.  0.]\n---'


SAMPLE_MSG = '''byte level
byte[] raw
uint8[] data
float64[3] v
string[] names
bool[] flags
builtin_interfaces/Time stamp
byte OK=0
'''


def test_bag_echo_of_a_type_without_python_package(tmp_path, capsys):
    """A type that is not installed is decoded with the bag's schema (rosbags) and converted
    to what rclpy would hold (rosidl_generator_py _msg.py.em: bytes for byte, list of bytes
    for byte[], array.array for uint8[], numpy for float64[3]); constants are not fields."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    import numpy as np
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(SAMPLE_MSG, 'hydro_test_msgs/msg/Sample'))
    Sample = store.types['hydro_test_msgs/msg/Sample']
    Time = store.types['builtin_interfaces/msg/Time']
    msg = Sample(level=1, raw=np.array([0, 65], dtype=np.uint8),
                 data=np.array([1, 2], dtype=np.uint8), v=np.array([0.0, 0.5, 0.0]),
                 names=['a'], flags=np.array([True]), stamp=Time(1, 2))
    w = Rosbag2McapWriter(tmp_path / 'bag')
    cid = w.add_topic('/sample', 'hydro_test_msgs/msg/Sample', offered_qos_profiles=[],
                      definition=SAMPLE_MSG + '\n' + '=' * 80 + '\nMSG: builtin_interfaces/Time\n'
                      'int32 sec\nuint32 nanosec\n')
    w.write(cid, T0, bytes(store.serialize_cdr(msg, msg.__msgtype__)))
    w.close()
    bag = str(tmp_path / 'bag')
    assert main(['bag', 'echo', bag, '/sample']) == 0
    assert capsys.readouterr().out == '''level: "\\x01"
raw:
- "\\0"
- A
data:
- 1
- 2
v:
- 0.0
- 0.5
- 0.0
names:
- a
flags:
- true
stamp:
  sec: 1
  nanosec: 2
---
'''
    for field, text in (('level', "b'\\x01'"), ('raw', "[b'\\x00', b'A']"),
                        ('data', "array('B', [1, 2])"), ('v', '[0.  0.5 0. ]'),
                        ('flags', '[True]')):
        assert main(['bag', 'echo', bag, '/sample', '--field', field]) == 0
        assert capsys.readouterr().out == text + '\n---\n', field
