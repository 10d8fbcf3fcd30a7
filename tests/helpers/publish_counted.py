#!/usr/bin/env python3
"""A test publisher: JointState on ``NS/joint_states`` and FluidPressure on ``NS/pressure/<p>``.

Waits until every publisher has ``--wait-subscribers`` subscriptions (e.g. the recorder), then
publishes ``--count`` periods (one message per topic per period; 0 = until SIGINT/SIGTERM) at
``--rate`` periods/s (0 = as fast as the middleware takes them), RELIABLE + KEEP_ALL, waits for
all messages to be acknowledged, and prints one JSON line ``{"published": {topic: n}, ...}``.
Before publishing it prints ``{"ready": [topics]}``.

Message content is predictable: in period k, ``position = [k * 1e-3]``,
``fluid_pressure = 1e5 + k``, header stamps = node clock.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import FluidPressure, JointState


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--count', type=int, default=100, help='periods to publish (0 = forever)')
    ap.add_argument('--rate', type=float, default=200.0, help='periods per second (0 = max)')
    ap.add_argument('--namespace', default='/test')
    ap.add_argument('--pressures', default='chamber_a', help='comma-separated pressure names')
    ap.add_argument('--wait-subscribers', type=int, default=1)
    ap.add_argument('--timeout', type=float, default=30.0, help='s to wait for subscribers')
    args = ap.parse_args()

    stop = {'now': False}

    def on_signal(*_):
        stop['now'] = True
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('publish_counted', start_parameter_services=False)
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    ns = args.namespace.rstrip('/')
    js_pub = node.create_publisher(JointState, f'{ns}/joint_states', qos)
    p_pubs = [node.create_publisher(FluidPressure, f'{ns}/pressure/{p}', qos)
              for p in args.pressures.split(',') if p]
    pubs = [js_pub, *p_pubs]
    counts = {p.topic_name: 0 for p in pubs}

    deadline = time.monotonic() + args.timeout
    while any(p.get_subscription_count() < args.wait_subscribers for p in pubs):
        if time.monotonic() > deadline or stop['now']:
            print(json.dumps({'error': 'subscribers did not appear',
                              'subscriptions': {p.topic_name: p.get_subscription_count()
                                                for p in pubs}}), flush=True)
            node.destroy_node()
            rclpy.shutdown()
            return 3
        time.sleep(0.02)
    print(json.dumps({'ready': list(counts)}), flush=True)

    js = JointState()
    js.name = ['boom_lift']
    fp = FluidPressure()
    clock = node.get_clock()
    period = 1.0 / args.rate if args.rate > 0 else 0.0
    t_next = time.perf_counter()
    k = 0
    t0 = time.perf_counter()
    while not stop['now'] and (args.count == 0 or k < args.count):
        if period:
            t_next += period
            delay = t_next - time.perf_counter()
            if delay > 0.0015:
                time.sleep(delay - 0.001)
            while time.perf_counter() < t_next:
                pass
        stamp = clock.now().to_msg()
        js.header.stamp = stamp
        js.position = [k * 1e-3]
        js.velocity = [0.0]
        js.effort = [float(k)]
        js_pub.publish(js)
        counts[js_pub.topic_name] += 1
        for p in p_pubs:
            fp.header.stamp = stamp
            fp.fluid_pressure = 1e5 + k
            p.publish(fp)
            counts[p.topic_name] += 1
        k += 1
    elapsed = time.perf_counter() - t0
    for p in pubs:
        p.wait_for_all_acked(Duration(seconds=10))
    print(json.dumps({'published': counts, 'periods': k, 'elapsed_s': round(elapsed, 4)}),
          flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
