"""Conversions between ROS messages and the plain domain objects of :mod:`hydro_msgs_py.domain`.

Stamps are integer nanoseconds. The reference carries its jerk as a one-period preview: the
``JointTrajectory`` holds two points, the reference at ``header.stamp`` and at
``header.stamp + time_from_start[1]``; jerk = difference of accelerations / preview time
(exact for piecewise-linear acceleration, within O(h) otherwise). Standard types only, so any
ROS 2 Jazzy tool decodes every topic.
"""
from __future__ import annotations

import math

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from hydro_msgs_py.domain import Reference

NS = 1_000_000_000


def to_time(stamp_ns: int) -> Time:
    return Time(sec=int(stamp_ns // NS), nanosec=int(stamp_ns % NS))


def from_time(t: Time) -> int:
    return int(t.sec) * NS + int(t.nanosec)


def reference_msg(now: Reference, preview: Reference, names) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = to_time(now.stamp_ns)
    msg.joint_names = list(names)
    for ref in (now, preview):
        dt = ref.stamp_ns - now.stamp_ns
        pt = JointTrajectoryPoint()
        pt.positions = [float(v) for v in ref.position]
        pt.velocities = [float(v) for v in ref.velocity]
        pt.accelerations = [float(v) for v in ref.acceleration]
        pt.time_from_start = Duration(sec=int(dt // NS), nanosec=int(dt % NS))
        msg.points.append(pt)
    return msg


def reference_from_points(stamp_ns: int, points) -> Reference:
    """The :class:`Reference` of a two-point reference: ``points`` are (positions, velocities,
    accelerations, time_from_start_ns) of the points at the stamp and one preview later."""
    if not points:
        raise ValueError('reference message has no points')
    pos, vel, acc, _ = points[0]
    if not (len(pos) == len(vel) == len(acc)):
        raise ValueError('reference point has positions, velocities and accelerations of '
                         'different lengths')
    jerk = [0.0] * len(acc)
    if len(points) > 1:
        _, _, acc1, h_ns = points[1]
        h = h_ns / NS
        if h > 0 and len(acc1) == len(acc):
            jerk = [(a1 - a0) / h for a0, a1 in zip(acc, acc1)]
    return Reference(stamp_ns=stamp_ns, position=list(pos), velocity=list(vel),
                     acceleration=list(acc), jerk=jerk)


def from_reference_data(data) -> Reference:
    """From a decoded :class:`hydro_msgs_py.cdr.JointTrajectoryData` (the nodes' fast path)."""
    return reference_from_points(data.stamp_ns, [
        (p.positions, p.velocities, p.accelerations, p.time_from_start_ns)
        for p in data.points])


def status_msg(stamp_ns: int, name: str, message: str, values: dict, level: int = 0,
               hardware_id: str = '') -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp = to_time(stamp_ns)
    st = DiagnosticStatus(level=bytes([level]), name=name, message=message,
                          hardware_id=hardware_id)
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    arr.status = [st]
    return arr


def status_values(msg: DiagnosticArray) -> tuple[str, str, dict[str, str]]:
    """(name, message, values) of the first status in a DiagnosticArray."""
    st = msg.status[0]
    return st.name, st.message, {kv.key: kv.value for kv in st.values}


def finite(values) -> bool:
    return all(math.isfinite(v) for v in values)
