#!/usr/bin/env python3
"""Bare rclpy processes for the lockstep benchmark: the same topics, types, QoS and message
sizes as the crane node set, with no physics and no control.

Roles (one per process): ``ping`` / ``pong`` (a two-process round trip: one JointState out,
one Float64MultiArray back) and ``plant`` / ``reference`` / ``controller`` (the crane's
per-period exchange: /clock, joint state, three pressures, joint torque out; reference in
answer to /clock; command in answer to joint state + pressures + reference). The plant and
ping roles print one JSON line with their rate.

``--codec cdr`` exchanges the messages as the hydro nodes do on their hot path: serialized
bytes built by :mod:`hydro_msgs_py.cdr` and raw subscriptions decoded by it (the same
standard messages on the wire); ``--codec rclpy`` uses rclpy message objects.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory

from hydro_msgs_py import cdr, convert, qos
from hydro_msgs_py.domain import Reference
from hydro_msgs_py.interfaces import machine_interface
from hydro_msgs_py.spin import LeanSpinner

MI = machine_interface('forestry_crane')
Q = qos.data_qos('lockstep')
NS = 1_000_000_000


def stamp_of(msg) -> int:
    return msg.header.stamp.sec * NS + msg.header.stamp.nanosec


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond():
        rem = end - time.monotonic()
        if rem <= 0:
            return False
        ex.spin_once(min(rem, 0.05))
    return True


def role_pong(node, ex, args):
    pub = node.create_publisher(Float64MultiArray, '/bench/pong', Q)
    out = Float64MultiArray(data=[0.0])
    node.create_subscription(JointState, '/bench/ping', lambda m: pub.publish(out), Q)
    while rclpy.ok():
        ex.spin_once(0.1)


def role_ping(node, ex, args):
    got = []
    pub = node.create_publisher(JointState, '/bench/ping', Q)
    node.create_subscription(Float64MultiArray, '/bench/pong', lambda m: got.append(1), Q)
    spin_until(ex, lambda: pub.get_subscription_count() >= 1
               and node.count_publishers('/bench/pong') >= 1, 60)
    msg = JointState(name=['j'], position=[0.0], effort=[0.0])
    for _ in range(200):  # warm-up: also makes sure the reply path is matched
        n = len(got)
        pub.publish(msg)
        spin_until(ex, lambda: len(got) > n, 2.0)
    lat = []
    t0 = time.perf_counter()
    for _ in range(args.periods):
        n = len(got)
        t = time.perf_counter()
        pub.publish(msg)
        spin_until(ex, lambda: len(got) > n, 2.0)
        lat.append(time.perf_counter() - t)
    wall = time.perf_counter() - t0
    lat.sort()
    print(json.dumps({'role': 'ping', 'round_trips_per_s': args.periods / wall,
                      'median_ms': 1e3 * lat[len(lat) // 2],
                      'p99_ms': 1e3 * lat[int(0.99 * len(lat))]}), flush=True)


def role_plant(node, ex, args):
    pend = set()
    raw = args.codec == 'cdr'
    pub_c = node.create_publisher(Clock, MI.clock, Q)
    pub_js = node.create_publisher(JointState, MI.joint_states, Q)
    pub_p = [node.create_publisher(FluidPressure, MI.pressure(n), Q) for n in MI.pressures]
    pub_t = node.create_publisher(WrenchStamped, MI.joint_torque, Q)
    if raw:
        node.create_subscription(JointState, MI.command,
                                 lambda b: pend.add(cdr.decode_joint_state(b).stamp_ns), Q,
                                 raw=True)
    else:
        node.create_subscription(JointState, MI.command, lambda m: pend.add(stamp_of(m)), Q)
    ok = spin_until(ex, lambda: pub_js.get_subscription_count() >= args.state_subs
                    and pub_c.get_subscription_count() >= args.clock_subs
                    and all(p.get_subscription_count() >= args.topic_subs for p in pub_p), 60)
    if not ok:
        print(f'bare plant: graph not connected: joint_states {pub_js.get_subscription_count()}'
              f'/{args.state_subs}, clock {pub_c.get_subscription_count()}/{args.clock_subs}, '
              f'pressures {[p.get_subscription_count() for p in pub_p]}/{args.topic_subs}',
              file=sys.stderr)
        sys.exit(3)
    js = JointState(name=list(MI.joints), effort=[0.0])
    pm = [FluidPressure() for _ in pub_p]
    tq = WrenchStamped()
    ck = Clock()
    enc_c, enc_js = cdr.ClockEncoder(), cdr.JointStateEncoder('', MI.joints)
    enc_p = [cdr.FluidPressureEncoder(n) for n in MI.pressures]
    enc_t = cdr.WrenchStampedEncoder(MI.torque_frames[0])
    t0 = time.perf_counter()
    missed = 0
    for k in range(args.periods):
        t = k * 1_000_000
        if raw:
            pub_c.publish(enc_c.encode(t))
            pub_js.publish(enc_js.encode(t, [0.001 * k], (), [0.0]))
            for p, e in zip(pub_p, enc_p):
                p.publish(e.encode(t, 1e6))
            pub_t.publish(enc_t.encode(t))
            if not spin_until(ex, lambda: t in pend, 0.5):
                missed += 1
            pend.discard(t)
            continue
        st = convert.to_time(t)
        ck.clock = st
        pub_c.publish(ck)
        js.header.stamp = st
        js.position = [0.001 * k]
        pub_js.publish(js)
        for p, m in zip(pub_p, pm):
            m.header.stamp = st
            m.fluid_pressure = 1e6
            p.publish(m)
        tq.header.stamp = st
        pub_t.publish(tq)
        if not spin_until(ex, lambda: t in pend, 0.5):
            missed += 1
        pend.discard(t)
    wall = time.perf_counter() - t0
    print(json.dumps({'role': 'plant', 'periods_per_s': args.periods / wall,
                      'missed': missed}), flush=True)


def role_reference(node, ex, args):
    pub = node.create_publisher(JointTrajectory, MI.reference, Q)
    spin_until(ex, lambda: pub.get_subscription_count() >= args.ref_subs, 60)
    if args.codec == 'cdr':
        enc = cdr.JointTrajectoryEncoder(MI.joints, [0, 1_000_000])
        zero = ([0.0], [0.0], [0.0])

        def on_clock_raw(buf):
            t = cdr.decode_clock(buf)
            for s in ((t, t + 1_000_000) if t == 0 else (t + 1_000_000,)):
                pub.publish(enc.encode(s, [zero, zero]))
        node.create_subscription(Clock, MI.clock, on_clock_raw, Q, raw=True)
        while rclpy.ok():
            ex.spin_once(0.1)
        return

    def on_clock(msg):
        t = convert.from_time(msg.clock)
        for s in ((t, t + 1_000_000) if t == 0 else (t + 1_000_000,)):
            r0 = Reference(s, [0.0], [0.0], [0.0], [0.0])
            r1 = Reference(s + 1_000_000, [0.0], [0.0], [0.0], [0.0])
            pub.publish(convert.reference_msg(r0, r1, MI.joints))
    node.create_subscription(Clock, MI.clock, on_clock, Q)
    while rclpy.ok():
        ex.spin_once(0.1)


def role_controller(node, ex, args):
    pub = node.create_publisher(JointState, MI.command, Q)
    spin_until(ex, lambda: pub.get_subscription_count() >= args.cmd_subs, 60)
    have: dict[int, int] = {}
    need = 2 + len(MI.control_pressures)
    cmd = JointState(name=list(MI.commands))
    if args.codec == 'cdr':
        enc = cdr.JointStateEncoder('bare', MI.commands)

        def mark_raw(stamp):
            have[stamp] = have.get(stamp, 0) + 1
            if have[stamp] == need:
                del have[stamp]
                pub.publish(enc.encode(stamp, [0.0]))
        node.create_subscription(JointState, MI.joint_states,
                                 lambda b: mark_raw(cdr.decode_joint_state(b).stamp_ns), Q,
                                 raw=True)
        for n in MI.control_pressures:
            node.create_subscription(FluidPressure, MI.pressure(n),
                                     lambda b: mark_raw(cdr.decode_fluid_pressure(b).stamp_ns),
                                     Q, raw=True)
        node.create_subscription(JointTrajectory, MI.reference,
                                 lambda b: mark_raw(cdr.decode_joint_trajectory(b).stamp_ns),
                                 Q, raw=True)
        while rclpy.ok():
            ex.spin_once(0.1)
        return

    def mark(stamp, msg):
        have[stamp] = have.get(stamp, 0) + 1
        if have[stamp] == need:
            del have[stamp]
            cmd.header.stamp = msg.header.stamp
            cmd.position = [0.0]
            pub.publish(cmd)
    node.create_subscription(JointState, MI.joint_states, lambda m: mark(stamp_of(m), m), Q)
    for n in MI.control_pressures:
        node.create_subscription(FluidPressure, MI.pressure(n), lambda m: mark(stamp_of(m), m), Q)
    node.create_subscription(JointTrajectory, MI.reference, lambda m: mark(stamp_of(m), m), Q)
    while rclpy.ok():
        ex.spin_once(0.1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('role', choices=('ping', 'pong', 'plant', 'reference', 'controller'))
    ap.add_argument('--periods', type=int, default=5000)
    ap.add_argument('--state-subs', type=int, default=2)
    ap.add_argument('--clock-subs', type=int, default=2)
    ap.add_argument('--topic-subs', type=int, default=1)
    ap.add_argument('--ref-subs', type=int, default=2)
    ap.add_argument('--cmd-subs', type=int, default=2)
    ap.add_argument('--spinner', choices=('lean', 'executor'), default='lean',
                    help="lean: hydro_msgs_py.spin.LeanSpinner, as the hydro nodes use; "
                         "executor: rclpy's SingleThreadedExecutor")
    ap.add_argument('--codec', choices=('cdr', 'rclpy'), default='cdr',
                    help='cdr: serialized bytes and raw subscriptions with hydro_msgs_py.cdr, '
                         'as the hydro nodes; rclpy: rclpy message objects')
    args = ap.parse_args()
    rclpy.init()
    node = Node(f'bare_{args.role}')
    if args.spinner == 'lean':
        ex = LeanSpinner(node)
    else:
        ex = SingleThreadedExecutor()
        ex.add_node(node)
    try:
        globals()[f'role_{args.role}'](node, ex, args)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
