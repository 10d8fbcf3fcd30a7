"""Commands by channel name: several controllers on one machine, each commanding its channels.

The machine is ``test_twin`` (``tests/plugins/hydro_test_twin``): two independent copies of
the test cylinder (joints ``left``/``right``, command channels ``left_valve``/``right_valve``,
both torque frames), a **test fixture, not a model from the literature**, registered by the
checked-in ``tests/plugins/hydro_test_twin-0.1.dist-info`` and found only while
``tests/plugins`` is on the path (this module puts it there, for itself and, through
``PYTHONPATH``, for the node processes).

1. unit (no graph): the torque topics of one and of several torque frames, how a command's
   names are resolved, the plant's rule for a period only some channels answered, the twin's
   controller family, a controller node's unknown channel (one line, exit 2) and a law that
   gives another number of values than the node has channels;
2. graph (real processes over DDS, lockstep unless said): (a) plant, reference, one
   controller node per channel (and a third that takes over the left channel only) and the
   recorder: every period answered on both channels, both joints track, the recorded
   commands carry their channel names, the very samples of the in-process loop; (b) only the
   left controller: every period waits ``lockstep_timeout`` and is missed, the left joint
   tracks, the right one holds; (c, d) a publisher that answers every period with a command
   naming an unknown channel (or a channel twice, or with names and values of different
   lengths) -- rejected and counted -- then with a full command without names -- applied --
   and then a duplicate -- not applied; (e) realtime: one controller node per channel, the
   plant holding the latest value of each.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hydro_msgs_py import plugins
from hydro_msgs_py.interfaces import MachineInterface, machine_interface, topic_type
from hydro_plants.supervision import ChannelMerge, CommandChannels, CommandSupervisor
from hydro_recording.bag import open_recording
from hydro_scenarios.orchestration import NodeSet

ROOT = Path(__file__).resolve().parents[1]
PLUGINS = ROOT / 'tests' / 'plugins'
MACHINE = 'test_twin'
NAMESPACE = '/test_twin'
RATE = 200.0
PERIOD = 1.0 / RATE
PERIOD_NS = 5_000_000
PY = sys.executable
CHANNELS = ('left_valve', 'right_valve')


@contextlib.contextmanager
def plugin_on_path():
    """tests/plugins on sys.path and in PYTHONPATH (inherited by child processes), the
    registry's cache cleared on the way in and out."""
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(PLUGINS))
        old = os.environ.get('PYTHONPATH', '')
        mp.setenv('PYTHONPATH', os.pathsep.join(filter(None, [str(PLUGINS), old])))
        plugins.clear_cache()
        try:
            yield
        finally:
            plugins.clear_cache()
    plugins.clear_cache()


@pytest.fixture(scope='module')
def twin():
    with plugin_on_path():
        yield plugins.machine(MACHINE)


# --- 1. unit ---------------------------------------------------------------------------------

def test_one_torque_topic_per_torque_frame(twin):
    mi = twin.interface
    assert mi.torque_topics == ('/test_twin/joint_torque/left', '/test_twin/joint_torque/right')
    assert mi.torque_topic('right') == '/test_twin/joint_torque/right'
    assert mi.all_topics()[2:4] == list(mi.torque_topics)
    assert all(topic_type(mi, t) == 'geometry_msgs/msg/WrenchStamped' for t in mi.torque_topics)
    with pytest.raises(KeyError):
        topic_type(mi, '/test_twin/joint_torque')     # not a topic with two frames
    with pytest.raises(KeyError):
        mi.torque_topic('elbow')
    # one torque frame: exactly the topic of before
    crane = machine_interface('forestry_crane')
    assert crane.torque_topics == (crane.joint_torque,) == ('/crane/joint_torque',)
    assert crane.all_topics()[2] == '/crane/joint_torque'
    assert topic_type(crane, '/crane/joint_torque') == 'geometry_msgs/msg/WrenchStamped'
    bare = MachineInterface('m', '/m', ('j',), ('m',), ('p',), ('u',), ('1',))
    assert bare.torque_topics == () and '/m/joint_torque' not in bare.all_topics()
    # Measurement.torque has one value per torque frame
    a = twin.adapter_class()(params_file=None, preset=None, control_period=PERIOD, seed=0)
    m = a.measure(0)
    assert len(m.torque) == len(mi.torque_frames) == 2 and m.torque == m.effort


def test_command_names_are_resolved_or_rejected_with_a_reason():
    ch = CommandChannels(CHANNELS)
    assert ch.resolve([], 2) == (0, 1)                                 # ros2 topic pub
    assert ch.resolve(['left_valve', 'right_valve'], 2) == (0, 1)
    assert ch.resolve(['right_valve', 'left_valve'], 2) == (1, 0)      # any order
    assert ch.resolve(['right_valve'], 1) == (1,)                      # a subset
    for names, n, reason in (
            ([], 1, '1 values without channel names (expects 2: left_valve, right_valve)'),
            (['left_valve', 'bogus'], 2, "unknown channel 'bogus'"),
            (['left_valve', 'left_valve'], 2, "channel 'left_valve' named twice"),
            (['left_valve'], 2, '1 channel names for 2 values')):
        got = ch.resolve(names, n)
        assert isinstance(got, str) and got.startswith(reason), (names, got)


def test_a_period_only_some_channels_answered():
    """The rule: the answered channels are applied, the missing ones hold their last applied
    value, the period counts as missed (and partial); after watchdog_periods such periods the
    watchdog trips and every channel is neutral until a complete command returns."""
    sup = CommandSupervisor(2, -1.0, 1.0, 0.0, watchdog_periods=3, period=PERIOD,
                            channels=CHANNELS)
    merge = ChannelMerge(2)
    assert merge.command() is None and not merge.complete
    assert merge.add((0, 1), [0.2, 0.4]) == 0 and merge.complete
    assert merge.add((1,), [0.9]) == 1                        # a duplicate: not applied
    assert sup.command_for_period(0.0, merge.command()) == [0.2, 0.4]
    merge.reset()
    merge.add((0,), [0.5])                                    # the right one did not answer
    assert merge.command() == [0.5, None]
    assert sup.command_for_period(PERIOD, merge.command()) == [0.5, 0.4]
    assert sup.command_for_period(2 * PERIOD, [0.6, None]) == [0.6, 0.4]
    assert sup.command_for_period(3 * PERIOD, [None, 7.0]) == [0.0, 0.0]  # tripped: neutral
    r = sup.report
    assert (r.missed_periods, r.partial_periods, r.watchdog_trips, r.clamped) == (3, 3, 1, 1)
    assert sup.command_for_period(4 * PERIOD, [0.1, None]) == [0.0, 0.0]  # still neutral
    assert sup.command_for_period(5 * PERIOD, [0.1, -0.1]) == [0.1, -0.1]  # complete: back
    assert sup.command_for_period(6 * PERIOD, [math.nan, None]) == [0.1, -0.1]   # all held
    assert sup.command_for_period(7 * PERIOD, [None, None]) == [0.1, -0.1]       # nothing
    s = sup.summary()
    assert s['partial_periods'] == 5 and s['missed_periods'] == 6
    assert s['event_counts'] == {'partial_command': 5, 'clamped': 1, 'watchdog_tripped': 1,
                                 'watchdog_recovered': 1, 'rejected_nonfinite': 1}
    missing = [e['missing'] for e in s['events'] if e['event'] == 'partial_command']
    assert missing == [['right_valve'], ['right_valve'], ['left_valve'], ['right_valve'],
                       ['right_valve']]


def test_the_twin_family_commands_the_channels_it_is_given(twin):
    from hydro_controllers.registry import make_controller
    from hydro_msgs_py.domain import Measurement, Reference
    law = make_controller('p', machine=MACHINE, control_period=PERIOD)
    meas = Measurement(0, [0.10, 0.20], [], [0.0, 0.0], {})
    ref = Reference(0, [0.11, 0.19], [0.01, -0.02], [0.0, 0.0], [0.0, 0.0])
    both = law.update(0.0, meas, ref)
    assert both == pytest.approx([4.8 * 0.01 + 40 * 0.01, -4.8 * 0.02 - 40 * 0.01])
    law.use_channels(('right_valve',))
    assert law.update(0.0, meas, ref) == [both[1]]
    law.use_channels(('right_valve', 'left_valve'))
    assert law.update(0.0, meas, ref) == [both[1], both[0]]
    with pytest.raises(ValueError, match='unknown channel'):
        law.use_channels(('bogus',))
    fam = plugins.family(MACHINE, 'p')
    load = plugins.resolve(fam.load_config)
    with pytest.raises(ValueError) as err:
        load('p', fam.packaged_params_file(), {'drives': {'left_valve': 'elbow',
                                                          'spare': 'left'}})
    for part in ("drives.left_valve: 'elbow' is not a joint", 'drives.spare: unknown channel'):
        assert part in str(err.value), str(err.value)


def test_an_unknown_channel_is_a_one_line_error_and_exit_2(twin, ros_env):
    env = dict(ros_env, PYTHONPATH=os.environ['PYTHONPATH'])
    proc = subprocess.run([PY, '-m', 'hydro_controllers.controller_node', '--ros-args',
                           '-r', f'__ns:={NAMESPACE}', '-p', 'channels:=[left_valve, spare]'],
                          capture_output=True, text=True, timeout=60, env=env)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and 'Traceback' not in proc.stderr, proc.stderr
    assert lines[0].startswith("controller_node: bad parameter 'channels'")
    assert 'unknown: spare' in lines[0] and 'left_valve, right_valve' in lines[0]


def test_a_law_giving_another_number_of_values_is_a_start_up_error(twin, ros_env,
                                                                    monkeypatch):
    import rclpy
    from hydro_controllers import controller_node
    from hydro_msgs_py.node_params import StartupParameterError

    class Both:
        """A law that commands both channels, whatever it is told (no use_channels)."""
        family = 'p'

        def reset(self):
            pass

        def update(self, t, meas, ref):
            return [0.0, 0.0]
    monkeypatch.setattr(controller_node, '_controller_of', lambda *args: Both())
    rclpy.init(args=['controller', '--ros-args', '-r', f'__ns:={NAMESPACE}',
                     '-p', 'channels:=[left_valve]', '-p', 'parameter_services:=false'])
    try:
        with pytest.raises(StartupParameterError) as err:
            controller_node.ControllerNode()
    finally:
        rclpy.shutdown()
    assert str(err.value) == ("bad parameter 'channels': the control law of p gives 2 command "
                              'value(s), this node commands 1 channel(s) (left_valve)')


# --- 2. graph --------------------------------------------------------------------------------

def plant_params(out: Path, duration: float, **kw) -> dict:
    base = {'machine': MACHINE, 'duration': duration, 'seed': 1,
            'summary_path': str(out / 'plant_summary.json')}
    base.update(kw)
    return base


def controller(nodes: NodeSet, cid: str, channels: list[str], **kw) -> None:
    params = {'machine': MACHINE, 'family': 'p', 'controller_id': cid, 'channels': channels,
              'min_command_subscribers': 2}
    params.update(kw)
    nodes.start(f'controller_{cid}', 'hydro_controllers.controller_node', params,
                namespace=NAMESPACE, node_name=f'controller_{cid}')


def finish(nodes: NodeSet, out: Path) -> dict:
    try:
        nodes.wait(timeout=240)
        if any(c.name == 'recorder' for c in nodes.children):
            from hydro_scenarios.runs import stop_first
            stop_first(nodes.child('recorder'))
    finally:
        nodes.stop()
    return json.loads((out / 'plant_summary.json').read_text())


def stamp(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def test_two_controllers_one_per_channel_in_lockstep(twin, tmp_path):
    """(a) Both answer every period (no period missed), a third controller taking over the
    left channel at 1.5 s displaces only the left one, both joints track, and the samples are
    those of the in-process loop of one controller commanding both channels."""
    from hydro_controllers.registry import make_controller
    from hydro_controllers.trajectories import make_trajectory
    from hydro_scenarios.inprocess import run_lockstep
    out = tmp_path / 'a'
    nodes = NodeSet(out)
    nodes.start('recorder', 'hydro_recording.recorder_node',
                {'output': str(out / 'bag'), 'machine': MACHINE, 'use_sim_time': True},
                namespace=NAMESPACE)
    nodes.start('plant', 'hydro_plants.plant_node', plant_params(
        out, 3.0, min_state_subscribers=4, min_clock_subscribers=3, min_topic_subscribers=1),
        namespace=NAMESPACE, ends_run=True)
    nodes.start('reference', 'hydro_controllers.reference_node',
                {'machine': MACHINE, 'min_subscribers': 4}, namespace=NAMESPACE)
    controller(nodes, 'p_left', ['left_valve'])
    controller(nodes, 'p_right', ['right_valve'])
    controller(nodes, 'p_left2', ['left_valve'], activate_at=1.5, warmup_periods=50)
    s = finish(nodes, out)
    n = 600
    sup = s['supervisor']
    assert s['finished'] and s['periods'] == n, s['failure']
    assert sup['missed_periods'] == 0 and sup['partial_periods'] == 0
    assert sup['wrong_length'] == 0 and s['late_commands'] == 0
    ctl = s['controllers']
    assert ctl['p_right']['count'] == n                 # never displaced
    assert ctl['p_left']['first_stamp_s'] == 0.0 and ctl['p_left2']['last_stamp_s'] > 2.9
    rec = open_recording(out / 'bag')
    for topic in ('/test_twin/joint_states', '/test_twin/joint_torque/left',
                  '/test_twin/joint_torque/right', '/test_twin/pressure/left_chamber',
                  '/test_twin/pressure/right_chamber'):
        assert rec.topics[topic].count == n, topic
    assert '/test_twin/joint_torque' not in rec.topics
    # the recorded commands: each names its one channel; every stamp has both channels
    by_channel: dict[str, dict[int, tuple[str, float]]] = {c: {} for c in CHANNELS}
    for _, _, msg in rec.messages('/test_twin/command'):
        assert len(msg.name) == len(msg.position) == 1, msg
        by_channel[msg.name[0]].setdefault(stamp(msg), (msg.header.frame_id, msg.position[0]))
    stamps = [k * PERIOD_NS for k in range(n)]
    for c in CHANNELS:
        assert sorted(by_channel[c]) == stamps, c
    assert {by_channel['right_valve'][t][0] for t in stamps} == {'p_right'}
    # the left channel changes hands once (a claim heard late: both answer for a while, the
    # recording shows the first of each stamp), at the claimed 1.5 s or a little later
    left = [by_channel['left_valve'][t][0] for t in stamps]
    changes = [(k, a, b) for k, (a, b) in enumerate(zip(left, left[1:]), 1) if a != b]
    assert [(a, b) for _, a, b in changes] == [('p_left', 'p_left2')], changes
    assert 1.5 <= changes[0][0] * PERIOD < 2.5
    claims = {}
    for _, _, msg in rec.messages('/test_twin/controller/active'):
        st = msg.status[0]
        claims[st.name] = {kv.key: kv.value for kv in st.values}
    assert {k: v['channels'] for k, v in claims.items()} == {
        'p_left': 'left_valve', 'p_right': 'right_valve', 'p_left2': 'left_valve'}
    # both joints track
    pos = np.array([m.position for _, _, m in rec.messages('/test_twin/joint_states')])
    ref = {stamp(m): m.points[0].positions for _, _, m in rec.messages('/test_twin/reference')}
    want = np.array([ref[t] for t in stamps])
    err = pos - want
    assert np.all(np.ptp(want, axis=0) > 0.05)
    assert np.all(np.sqrt(np.mean(err ** 2, axis=0)) < 1.5e-3), err
    assert np.all(np.max(np.abs(err), axis=0) < 5e-3)
    # the very samples of the in-process loop (one law commanding both channels)
    adapter = twin.adapter_class()(params_file=None, preset=None, control_period=PERIOD,
                                   seed=1)
    local = run_lockstep(adapter, make_controller('p', machine=MACHINE, control_period=PERIOD),
                         make_trajectory(twin.trajectory), 3.0, RATE)
    assert np.array_equal(pos[:, 0], local['position_left'])
    assert np.array_equal(pos[:, 1], local['position_right'])
    for c in CHANNELS:
        assert np.array_equal([by_channel[c][t][1] for t in stamps], local[f'command_{c}'])
    # and of the in-process loop with one law per channel, as the two controller nodes ran
    two = run_lockstep(twin.adapter_class()(params_file=None, preset=None,
                                            control_period=PERIOD, seed=1),
                       [(make_controller('p', machine=MACHINE, control_period=PERIOD), [c])
                        for c in CHANNELS], make_trajectory(twin.trajectory), 3.0, RATE)
    for key in ('position_left', 'position_right', *(f'command_{c}' for c in CHANNELS)):
        assert np.array_equal(two[key], local[key]), key


def test_one_of_two_controllers_missing_every_period_waits_and_is_missed(twin, tmp_path):
    """(b) Only the left controller runs: each period waits lockstep_timeout for the right
    channel and counts as missed (partial); the left channel is applied (the left rod
    follows its reference), the right one holds its last value (neutral: the rod stays at
    rest). No watchdog trip (watchdog_periods above the run's length)."""
    out = tmp_path / 'b'
    nodes = NodeSet(out)
    n, timeout, start = 60, 0.05, 8.0
    traj = {'type': 'joints', 'joints': [
        {'type': 'cycloidal', 'start': 0.05, 'segments': [[0.03, 0.3, 0.0]]},
        {'type': 'cycloidal', 'start': 0.05, 'segments': [[0.03, 0.3, 0.0]]}]}
    nodes.start('plant', 'hydro_plants.plant_node', plant_params(
        out, n * PERIOD, lockstep_timeout=timeout, start_timeout=start,
        watchdog_periods=1000, min_state_subscribers=1, min_clock_subscribers=1),
        namespace=NAMESPACE, ends_run=True)
    nodes.start('reference', 'hydro_controllers.reference_node',
                {'machine': MACHINE, 'min_subscribers': 1, 'trajectory': json.dumps(traj)},
                namespace=NAMESPACE)
    controller(nodes, 'p_left', ['left_valve'], min_command_subscribers=1)
    s = finish(nodes, out)
    sup = s['supervisor']
    assert s['finished'] and s['periods'] == n, s['failure']
    assert sup['missed_periods'] == sup['partial_periods'] == n
    assert sup['event_counts'] == {'partial_command': n}
    assert all(e['missing'] == ['right_valve'] for e in sup['events'])
    assert sup['watchdog_trips'] == 0 and s['controllers']['p_left']['count'] == n
    assert s['first_answer_s'] is None            # period 0 never complete
    # period 0 waits start_timeout (a command publisher is matched), the others the timeout
    assert s['wall_s'] >= start + (n - 1) * timeout
    final = s['final_state']
    assert final['left_position'] == pytest.approx(0.08, abs=3e-3)
    assert final['right_position'] == pytest.approx(0.05, abs=1e-6)
    assert abs(final['right_velocity']) < 1e-6


INJECTOR = r'''
import json, sys
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from hydro_msgs_py import qos

BAD = [(['left_valve', 'bogus'], [0.0, 0.0]), (['left_valve', 'left_valve'], [0.0, 0.0]),
       (['left_valve'], [0.0, 0.0]), ([], [0.0])]
rclpy.init()
node = Node('injector')
q = qos.data_qos('lockstep')
pub = node.create_publisher(JointState, '/test_twin/command', q)
sent = {'bad': 0, 'full': 0, 'duplicate': 0}

def on_js(msg):
    k = round((msg.header.stamp.sec * 1e9 + msg.header.stamp.nanosec) / 5e6)
    names, values = BAD[k % len(BAD)]
    pub.publish(JointState(header=msg.header, name=names, position=values))
    sent['bad'] += 1
    msg.header.frame_id = 'injector'
    pub.publish(JointState(header=msg.header, name=[], position=[0.3, 0.0]))
    sent['full'] += 1
    pub.publish(JointState(header=msg.header, name=['right_valve'], position=[0.8]))
    sent['duplicate'] += 1

attached = []

def attach():
    if not attached and pub.get_subscription_count() >= 1:
        attached.append(node.create_subscription(JointState, '/test_twin/joint_states', on_js,
                                                 q))
node.create_timer(0.02, attach)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
print(json.dumps(sent), flush=True)
'''


def test_bad_channel_names_are_rejected_and_a_nameless_full_command_works(twin, tmp_path):
    """(c) Every period first gets a command that does not fit the channels (an unknown
    channel, a channel twice, names and values of different lengths, no names and one value
    for two channels): each is rejected, counted and named in an event, and answers nothing.
    (d) Then a full command without names (what ``ros2 topic pub`` sends): applied, no period
    missed. Then a duplicate of the right channel: not applied (a duplicate, or late)."""
    out = tmp_path / 'cd'
    nodes = NodeSet(out)
    n = 100
    nodes.start('plant', 'hydro_plants.plant_node', plant_params(
        out, n * PERIOD, min_state_subscribers=1), namespace=NAMESPACE, ends_run=True)
    inj = nodes.start_cmd('injector', [PY, '-c', INJECTOR])
    try:
        nodes.wait(timeout=180)
        os.killpg(inj.proc.pid, signal.SIGINT)
        inj.proc.wait(timeout=20)
    finally:
        nodes.stop()
    sent = json.loads(inj.log.read_text().strip().splitlines()[-1])
    s = json.loads((out / 'plant_summary.json').read_text())
    sup = s['supervisor']
    assert s['finished'] and s['periods'] == n and sent['full'] >= n, (s['failure'], sent)
    assert sup['missed_periods'] == 0 and sup['partial_periods'] == 0
    assert sup['wrong_length'] == sup['event_counts']['wrong_length'] == n
    reasons = [e['reason'] for e in sup['events'] if e['event'] == 'wrong_length']
    for part in ("unknown channel 'bogus'", "channel 'left_valve' named twice",
                 '1 channel names for 2 values', '1 values without channel names'):
        assert any(r.startswith(part) for r in reasons), (part, reasons)
    named = [e for e in sup['events'] if e['event'] == 'wrong_length' and 'names' in e]
    assert named and named[0]['names'] == ['left_valve', 'bogus']
    # every duplicate was counted: as a duplicate while the plant was still in its period,
    # as late after it (the last one may come after the plant finished)
    assert n - 1 <= s['duplicate_commands'] + s['late_commands'] <= n
    final = s['final_state']
    assert final['left_position'] > 0.06                          # 0.3 on the left valve
    assert final['right_position'] == pytest.approx(0.05, abs=1e-6)   # 0.8 never applied
    log = (out / 'logs' / 'plant.log').read_text()
    assert "rejected a command: unknown channel 'bogus'" in log


def test_two_controllers_one_per_channel_in_realtime(twin, tmp_path):
    """(e) Realtime: the plant holds the latest value of each channel; both controllers
    command (each its channel) and both rods reach their references' plateaus."""
    out = tmp_path / 'e'
    nodes = NodeSet(out)
    nodes.start('plant', 'hydro_plants.plant_node', plant_params(
        out, 2.1, mode='realtime', min_state_subscribers=3), namespace=NAMESPACE,
        ends_run=True)
    nodes.start('reference', 'hydro_controllers.reference_node',
                {'machine': MACHINE, 'mode': 'realtime', 'min_subscribers': 2},
                namespace=NAMESPACE)
    controller(nodes, 'p_left', ['left_valve'], mode='realtime', min_command_subscribers=1)
    controller(nodes, 'p_right', ['right_valve'], mode='realtime', min_command_subscribers=1)
    s = finish(nodes, out)
    sup = s['supervisor']
    assert s['finished'] and s['periods'] > 200, s['failure']
    assert sup['wrong_length'] == 0 and sup['rejected_nonfinite'] == 0
    for cid in ('p_left', 'p_right'):
        assert s['controllers'][cid]['count'] > 0.5 * s['periods'], s['controllers']
    # a tick that saw only one of the two answers is partial (the other held): a few
    assert sup['partial_periods'] <= sup['missed_periods'] < 0.5 * s['periods']
    final = s['final_state']
    assert final['left_position'] == pytest.approx(0.17, abs=0.01)
    assert final['right_position'] == pytest.approx(0.13, abs=0.02)
