#!/usr/bin/env python3
"""A rogue command publisher for the fault-injection script: beside a machine's healthy
controller it answers every 10th measurement (stamp k with k % 10 == 5) with a malformed
command of one ``--kind``:

* ``nan`` / ``inf``: the right stamp and channel, a non-finite value;
* ``length``: the machine's channel names with one value too many, or no value;
* ``names``: a channel the machine does not have;
* ``stale``: a stamp one second older than the measurement's;
* ``future``: a stamp ten seconds ahead of it;
* ``garbage``: bytes that are no JointState (a truncated CDR message).

Its ``header.frame_id`` is ``rogue``. On SIGINT it prints how many it sent, one JSON line
``{"kind": ..., "sent": n, "answered": n}``. Run it in the graph's domain:
``python benchmarks/rogue_commands.py --machine forestry_crane --kind nan``.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

KINDS = ('nan', 'inf', 'length', 'names', 'stale', 'future', 'garbage')
NS = 1_000_000_000


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--machine', default='forestry_crane')
    ap.add_argument('--kind', choices=KINDS, required=True)
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    args = ap.parse_args(argv)
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from hydro_msgs_py import qos
    from hydro_msgs_py.interfaces import machine_interface
    mi = machine_interface(args.machine)
    rclpy.init()
    node = Node('rogue_commands')
    q = qos.data_qos(args.mode)
    pub = node.create_publisher(JointState, mi.command, q)
    count = {'kind': args.kind, 'sent': 0, 'answered': 0}
    names = list(mi.commands)

    def on_js(msg):
        stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        count['answered'] += 1
        if count['answered'] % 10 != 5:
            return
        count['sent'] += 1
        if args.kind == 'garbage':
            pub.publish(b'\x00\x01\x00\x00\x05\x00\x00')
            return
        out = JointState()
        out.header.frame_id = 'rogue'
        out.header.stamp = msg.header.stamp
        out.name = names
        out.position = [0.0] * len(names)
        if args.kind in ('nan', 'inf'):
            out.position = [math.nan if args.kind == 'nan' else math.inf] * len(names)
        elif args.kind == 'length':
            out.position = [0.0] * (len(names) + 1) if count['sent'] % 2 else []
        elif args.kind == 'names':
            out.name = ['no_such_channel'] + names[1:]
        elif args.kind in ('stale', 'future'):
            t = max(0, stamp - NS) if args.kind == 'stale' else stamp + 10 * NS
            out.header.stamp.sec, out.header.stamp.nanosec = divmod(t, NS)
        pub.publish(out)

    node.create_subscription(JointState, mi.joint_states, on_js, q)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    print(json.dumps(count), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
