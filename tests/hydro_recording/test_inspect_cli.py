"""hydro-inspect tests: help and usage errors, bag info/echo on recordings, live topic
list/echo/hz/info against a helper publisher process on a reserved domain."""
from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from hydro_recording.inspect_cli import hz_statistics, main
from hydro_recording.recorder_node import Rosbag2McapWriter

PY = sys.executable
HELPERS = Path(__file__).resolve().parents[1] / 'helpers'
STORE = get_typestore(Stores.ROS2_JAZZY)


def cli(*args: str, env: dict | None = None, timeout: float = 30) -> subprocess.CompletedProcess:
    return subprocess.run([PY, '-m', 'hydro_recording.inspect_cli', *args], env=env,
                          capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL)


def small_recording(path: Path, n: int = 5, truncate: bool = False) -> Path:
    JS = STORE.types['sensor_msgs/msg/JointState']
    Header = STORE.types['std_msgs/msg/Header']
    Time = STORE.types['builtin_interfaces/msg/Time']
    w = Rosbag2McapWriter(path)
    cid = w.add_topic('/crane/joint_states', 'sensor_msgs/msg/JointState',
                      offered_qos_profiles=[])
    for k in range(n):
        msg = JS(Header(Time(10 + k, 0), ''), ['boom_lift'], np.array([0.25 * k]),
                 np.array([0.0]), np.array([0.0]))
        w.write(cid, 1_700_000_000_000_000_000 + k * 10_000_000,
                bytes(STORE.serialize_cdr(msg, msg.__msgtype__)))
    if truncate:
        w.flush()       # like a recorder killed after a flush: no summary, no footer
        w._stream.close()
    else:
        w.close()
    return path


def test_help_everywhere(capsys):
    for args in ([], ['topic'], ['topic', 'list'], ['topic', 'echo'], ['topic', 'hz'],
                 ['topic', 'info'], ['bag'], ['bag', 'info'], ['bag', 'echo']):
        with pytest.raises(SystemExit) as info:
            main([*args, '--help'])
        assert info.value.code == 0, args
        assert 'usage: hydro-inspect' in capsys.readouterr().out


def test_bag_info_help_says_which_rosbag2_prints_what(capsys):
    with pytest.raises(SystemExit) as info:
        main(['bag', 'info', '--help'])
    assert info.value.code == 0
    text = ' '.join(capsys.readouterr().out.split())
    assert "Without --sort: the text of rosbag2 0.26.5 (branch jazzy), topics and services in " \
           "the recording's order" in text
    assert 'With --sort: the text of rosbag2 0.26.6 and later.' in text
    assert 'as ros2 bag info of rosbag2 0.26.6 and later does' in text
    assert 'with --sort also the size contribution of each topic and service, as 0.26.6+ ' \
           'prints it' in text


@pytest.mark.parametrize('args', [[], ['topic'], ['frobnicate'], ['bag', 'info'],
                                  ['topic', 'echo', '/x', '--count', '0'],
                                  ['topic', 'hz', '/x', '--duration', '-1']])
def test_usage_errors_exit_2(args, capsys):
    with pytest.raises(SystemExit) as info:
        main(args)
    assert info.value.code == 2
    assert 'usage:' in capsys.readouterr().err


def test_bag_info_like_ros2_bag_info(tmp_path, capsys):
    bag = small_recording(tmp_path / 'bag')
    assert main(['bag', 'info', str(bag)]) == 0
    out = capsys.readouterr().out
    assert re.search(r'^Files:\s+bag_0\.mcap$', out, re.M)
    assert re.search(r'^Bag size:\s+\d', out, re.M)
    assert re.search(r'^Storage id:\s+mcap$', out, re.M)
    assert re.search(r'^Duration:\s+0\.040000000s$', out, re.M)
    assert re.search(r'^Start:\s+.*\(1700000000\.000000000\)$', out, re.M)
    assert re.search(r'^End:\s+.*\(1700000000\.040000000\)$', out, re.M)
    assert re.search(r'^Messages:\s+5$', out, re.M)
    assert 'Topic: /crane/joint_states | Type: sensor_msgs/msg/JointState | Count: 5 | ' \
           'Serialization Format: cdr\nService:           0\nService information: \n' in out
    assert 'State:' not in out and capsys.readouterr().err == ''
    assert main(['bag', 'info', str(bag), '--json']) == 0
    info = json.loads(capsys.readouterr().out)
    assert info['message_count'] == 5 and info['topics']['/crane/joint_states']['count'] == 5


def test_bag_info_and_echo_on_a_truncated_recording(tmp_path, capsys):
    bag = small_recording(tmp_path / 'cut', n=4, truncate=True)
    assert main(['bag', 'info', str(bag)]) == 0
    captured = capsys.readouterr()
    assert re.search(r'^Messages:\s+4$', captured.out, re.M)
    assert 'truncated after 4 readable messages' in captured.err
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--field', 'position']) == 0
    captured = capsys.readouterr()
    assert captured.out.split('---\n')[:4] == ["array('d', [0.0])\n", "array('d', [0.25])\n",
                                                "array('d', [0.5])\n", "array('d', [0.75])\n"]
    assert 'printed 4 messages' in captured.err


def test_bag_echo_prints_yaml_messages(tmp_path, capsys):
    bag = small_recording(tmp_path / 'bag')
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--count', '2']) == 0
    out = capsys.readouterr().out
    assert out.count('---') == 2
    assert 'header:\n  stamp:\n    sec: 10\n    nanosec: 0\n' in out
    assert 'name:\n- boom_lift\nposition:\n- 0.25\n' in out
    assert main(['bag', 'echo', str(bag), '/crane/joint_states', '--field', 'header.stamp.sec',
                 '--count', '1']) == 0
    assert capsys.readouterr().out == '10\n---\n'


def test_errors_are_one_line_without_traceback(tmp_path):
    text = tmp_path / 'notes.txt'
    text.write_text('not a bag')
    for args, what in ((['bag', 'info', str(text)], 'not an MCAP file'),
                       (['bag', 'info', str(tmp_path)], 'not a rosbag2 recording'),
                       (['bag', 'info', str(tmp_path / 'missing')], 'does not exist')):
        r = cli(*args)
        assert r.returncode == 1, args
        assert r.stderr.count('\n') == 1 and what in r.stderr and 'Traceback' not in r.stderr
        assert r.stderr.startswith('hydro-inspect: error: ')
    bag = small_recording(tmp_path / 'bag')
    r = cli('bag', 'echo', str(bag), '/no/such/topic')
    assert r.returncode == 1 and r.stderr.count('\n') == 1
    assert '/no/such/topic' in r.stderr and '/crane/joint_states' in r.stderr
    r = cli('bag', 'echo', str(bag), '/crane/joint_states', '--field', 'nope')
    assert r.returncode == 2 and "field 'nope'" in r.stderr and 'Traceback' not in r.stderr


def test_select_field_paths():
    from hydro_recording.inspect_cli import CliError, select_field
    msg = STORE.types['sensor_msgs/msg/JointState'](
        STORE.types['std_msgs/msg/Header'](STORE.types['builtin_interfaces/msg/Time'](3, 4), ''),
        ['a', 'b'], np.array([1.5, 2.5]), np.array([]), np.array([]))
    assert select_field(msg, 'header.stamp.nanosec') == 4
    assert select_field(msg, 'position[1]') == 2.5 and select_field(msg, 'name[-1]') == 'b'
    with pytest.raises(CliError) as info:
        select_field(msg, 'header.nope')
    assert info.value.code == 2 and 'stamp' in str(info.value)
    with pytest.raises(CliError) as info:
        select_field(msg, 'position[7]')
    assert info.value.code == 1
    with pytest.raises(CliError):
        select_field(msg, 'position..x')


def test_hz_statistics():
    s = hz_statistics([0.0, 0.1, 0.2, 0.35])
    assert s['rate'] == pytest.approx(1 / 0.11666666, rel=1e-6)
    assert (s['min'], s['max'], s['window']) == (pytest.approx(0.1), pytest.approx(0.15), 4)
    assert hz_statistics([1.0]) is None


def test_live_topic_list_echo_hz_info(tmp_path, ros_env, children):
    pub = subprocess.Popen([PY, str(HELPERS / 'publish_counted.py'), '--namespace', '/live',
                            '--count', '0', '--rate', '100', '--wait-subscribers', '0'],
                           env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, start_new_session=True)
    children.append(pub)
    try:
        # topic list: discovery takes a moment; each call listens --spin-time seconds
        end = time.monotonic() + 20
        while True:
            r = cli('topic', 'list', '-t', '--spin-time', '1.5', env=ros_env)
            assert r.returncode == 0, r.stderr
            if '/live/joint_states [sensor_msgs/msg/JointState]' in r.stdout:
                break
            assert time.monotonic() < end, f'topic never listed: {r.stdout}'
        assert '/live/pressure/chamber_a [sensor_msgs/msg/FluidPressure]' in r.stdout

        r = cli('topic', 'echo', '/live/joint_states', '--once', '--timeout', '15', env=ros_env)
        assert r.returncode == 0, r.stderr
        assert r.stdout.count('---') == 1 and 'name:\n- boom_lift\nposition:\n- ' in r.stdout

        # ros2 topic echo --field of a non-message value prints str() of the rclpy value
        r = cli('topic', 'echo', '/live/joint_states', '--once', '--field', 'name',
                env=ros_env)
        assert r.returncode == 0, r.stderr
        assert r.stdout == "['boom_lift']\n---\n"

        r = cli('topic', 'echo', '/live/joint_states', '--once', '--field', 'position[0]',
                env=ros_env)
        assert r.returncode == 0, r.stderr
        assert float(r.stdout.split('\n')[0]) >= 0 and r.stdout.endswith('---\n')

        r = cli('topic', 'echo', '/live/pressure/chamber_a', '--count', '3', '--field',
                'fluid_pressure', env=ros_env)
        assert r.returncode == 0, r.stderr
        values = [float(v) for v in r.stdout.split('---\n')[:3]]
        assert all(v >= 1e5 for v in values) and values == sorted(values)

        r = cli('topic', 'hz', '/live/joint_states', '--duration', '2', env=ros_env)
        assert r.returncode == 0, r.stderr
        rates = [float(x) for x in re.findall(r'average rate: ([0-9.]+)', r.stdout)]
        assert rates and 50 < rates[-1] < 150            # 100 Hz published
        assert re.search(r'min: [0-9.]+s max: [0-9.]+s std dev: [0-9.]+s window: \d+', r.stdout)

        r = cli('topic', 'info', '/live/joint_states', env=ros_env)
        assert r.returncode == 0, r.stderr
        assert 'Type: sensor_msgs/msg/JointState' in r.stdout
        assert 'Publisher count: 1' in r.stdout

        r = cli('topic', 'echo', '/live/missing', '--timeout', '1', env=ros_env)
        assert r.returncode == 1 and r.stderr.count('\n') == 1
        assert 'does not exist' in r.stderr and 'Traceback' not in r.stderr
    finally:
        pub.send_signal(signal.SIGINT)
        out, _ = pub.communicate(timeout=20)
    assert '"published"' in out
