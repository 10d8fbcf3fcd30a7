"""The fast CDR codecs against rclpy's own serialisation, both directions."""
from __future__ import annotations

import math
import random
import struct

import pytest
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import WrenchStamped
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from hydro_msgs_py import cdr

NS = 1_000_000_000
FRAMES = ['', 'a', 'ab', 'abc', 'boom_lift', 'chamber_a', 'smc1_sd-takeover', 'ünïcödé']


def stamps(rng):
    yield 0
    yield NS - 1
    for _ in range(20):
        yield rng.randrange(0, 2**31 * NS)


def vals(rng, n):
    return [rng.uniform(-1e7, 1e7) for _ in range(n)]


def t_of(ns):
    return Time(sec=ns // NS, nanosec=ns % NS)


def test_clock_both_ways():
    rng = random.Random(1)
    enc = cdr.ClockEncoder()
    for ns in stamps(rng):
        msg = deserialize_message(enc.encode(ns), Clock)
        assert msg.clock.sec * NS + msg.clock.nanosec == ns
        assert cdr.decode_clock(serialize_message(Clock(clock=t_of(ns)))) == ns


@pytest.mark.parametrize('frame', FRAMES)
def test_fluid_pressure_both_ways(frame):
    rng = random.Random(len(frame))
    enc = cdr.FluidPressureEncoder(frame)
    for ns in stamps(rng):
        p, var = rng.uniform(-1e8, 1e8), rng.uniform(0, 1e6)
        msg = deserialize_message(enc.encode(ns, p, var), FluidPressure)
        assert (msg.header.stamp.sec * NS + msg.header.stamp.nanosec, msg.header.frame_id,
                msg.fluid_pressure, msg.variance) == (ns, frame, p, var)
        ref = FluidPressure(fluid_pressure=p, variance=var)
        ref.header.stamp, ref.header.frame_id = t_of(ns), frame
        assert cdr.decode_fluid_pressure(serialize_message(ref)) == (ns, frame, p, var)


@pytest.mark.parametrize('frame', FRAMES[:5])
def test_wrench_both_ways(frame):
    rng = random.Random(7)
    enc = cdr.WrenchStampedEncoder(frame)
    for ns in stamps(rng):
        f, t = vals(rng, 3), vals(rng, 3)
        msg = deserialize_message(enc.encode(ns, f, t), WrenchStamped)
        w = msg.wrench
        assert [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z] == f + t
        assert msg.header.frame_id == frame
        assert msg.header.stamp.sec * NS + msg.header.stamp.nanosec == ns


@pytest.mark.parametrize('frame', FRAMES)
@pytest.mark.parametrize('names', [[], ['boom_lift'], ['slide'], ['a', 'bc', 'def', 'ghij'],
                                   ['boom_valve', 'x']])
def test_joint_state_both_ways(frame, names):
    rng = random.Random(hash((frame, tuple(names))) & 0xffff)
    enc = cdr.JointStateEncoder(frame, names)
    for ns in stamps(rng):
        lens = [rng.randrange(0, 4) for _ in range(3)]
        pos, vel, eff = (vals(rng, n) for n in lens)
        msg = deserialize_message(enc.encode(ns, pos, vel, eff), JointState)
        assert msg.header.stamp.sec * NS + msg.header.stamp.nanosec == ns
        assert msg.header.frame_id == frame and list(msg.name) == names
        assert (list(msg.position), list(msg.velocity), list(msg.effort)) == (pos, vel, eff)
        ref = JointState(name=names, position=pos, velocity=vel, effort=eff)
        ref.header.stamp, ref.header.frame_id = t_of(ns), frame
        d = cdr.decode_joint_state(serialize_message(ref))
        assert d == (ns, frame, names, pos, vel, eff)


@pytest.mark.parametrize('names', [['boom_lift'], ['slide', 'x', 'yz']])
def test_joint_trajectory_both_ways(names):
    rng = random.Random(3)
    times = [0, 1_000_000, 3 * NS + 5]
    enc = cdr.JointTrajectoryEncoder(names, times, frame_id='ref')
    n = len(names)
    for ns in stamps(rng):
        pts = [(vals(rng, n), vals(rng, n), vals(rng, n)) for _ in times]
        msg = deserialize_message(enc.encode(ns, pts), JointTrajectory)
        assert msg.header.stamp.sec * NS + msg.header.stamp.nanosec == ns
        assert list(msg.joint_names) == names and msg.header.frame_id == 'ref'
        for p, (pos, vel, acc), t in zip(msg.points, pts, times):
            assert (list(p.positions), list(p.velocities), list(p.accelerations)) == \
                (pos, vel, acc)
            assert list(p.effort) == []
            assert p.time_from_start.sec * NS + p.time_from_start.nanosec == t
        ref = JointTrajectory(joint_names=names)
        ref.header.stamp = t_of(ns)
        ref.points = [JointTrajectoryPoint(positions=a, velocities=b, accelerations=c,
                                           effort=[1.0] * n if i == 1 else [],
                                           time_from_start=Duration(sec=t // NS,
                                                                    nanosec=t % NS))
                      for i, ((a, b, c), t) in enumerate(zip(pts, times))]
        d = cdr.decode_joint_trajectory(serialize_message(ref))
        assert d.stamp_ns == ns and d.joint_names == names and len(d.points) == 3
        for p, (pos, vel, acc), t in zip(d.points, pts, times):
            assert (p.positions, p.velocities, p.accelerations, p.time_from_start_ns) == \
                (pos, vel, acc, t)
        assert d.points[1].effort == [1.0] * n


def test_big_endian_buffers_decode():
    frame = b'ab\x00'
    be = (b'\x00\x00\x00\x00' + struct.pack('>iI', 3, 4) + struct.pack('>I', 3) + frame +
          b'\x00' * 1 + struct.pack('>2d', 1.5e5, 2.0))
    assert cdr.decode_fluid_pressure(be) == (3 * NS + 4, 'ab', 1.5e5, 2.0)


def test_special_floats_survive():
    enc = cdr.JointStateEncoder('', ['j'])
    d = cdr.decode_joint_state(enc.encode(5, [math.nan], [math.inf], [-math.inf]))
    assert math.isnan(d.position[0]) and d.velocity == [math.inf] and d.effort == [-math.inf]


@pytest.mark.parametrize('buf', [b'', b'\x00', b'\x01\x01\x00\x00' + b'\x00' * 40,
                                 b'\x00\x01\x00\x00\x01\x00',
                                 b'\x00\x01\x00\x00' + b'\x00' * 8 + b'\xff\xff\xff\x7f'])
def test_malformed_buffers_raise_cdr_error(buf):
    for decode in (cdr.decode_joint_state, cdr.decode_fluid_pressure,
                   cdr.decode_joint_trajectory):
        with pytest.raises(cdr.CdrError):
            decode(buf)


def test_truncated_joint_state_raises():
    enc = cdr.JointStateEncoder('x', ['a', 'b'])
    full = enc.encode(1, [1.0, 2.0], [], [3.0, 4.0])
    for cut in range(4, len(full)):
        with pytest.raises(cdr.CdrError):
            cdr.decode_joint_state(full[:cut])
