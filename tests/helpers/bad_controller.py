#!/usr/bin/env python3
"""A misbehaving controller for tests: answers every plant stamp, but with NaN at periods
k % 7 == 3, +inf at k % 11 == 5 and an out-of-range 5.0 at k % 13 == 6 (else 0.0), and
instead of a command, bytes that are no JointState at k % 17 == 8 (checked first). Prints
how many of each it sent when interrupted (one JSON line)."""
import json
import math
import sys

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro_msgs_py import qos
from hydro_msgs_py.interfaces import machine_interface

MI = machine_interface('forestry_crane')


def value_for(k: int) -> float:
    if k % 7 == 3:
        return math.nan
    if k % 11 == 5:
        return math.inf
    if k % 13 == 6:
        return 5.0
    return 0.0


def main() -> int:
    rclpy.init()
    node = Node('bad_controller')
    q = qos.data_qos('lockstep')
    pub = node.create_publisher(JointState, MI.command, q)
    sent = {'nonfinite': 0, 'out_of_range': 0, 'malformed': 0, 'total': 0}

    def on_js(msg):
        k = round((msg.header.stamp.sec * 1e9 + msg.header.stamp.nanosec) / 1e6)
        sent['total'] += 1
        if k % 17 == 8:
            sent['malformed'] += 1
            pub.publish(b'\x00\x01\x00\x00\x05\x00\x00')   # truncated CDR
            return
        v = value_for(k)
        if not math.isfinite(v):
            sent['nonfinite'] += 1
        elif abs(v) > 1:
            sent['out_of_range'] += 1
        pub.publish(JointState(header=msg.header, name=list(MI.commands), position=[v]))

    attached = []

    def attach():
        if not attached and pub.get_subscription_count() >= 1:
            attached.append(node.create_subscription(JointState, MI.joint_states, on_js, q))
    node.create_timer(0.02, attach)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass
    print(json.dumps(sent), flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
