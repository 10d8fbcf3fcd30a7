"""Reference node: publishes the desired trajectory with the derivatives the laws need.

Thin ROS adapter around a trajectory object (:mod:`hydro_controllers.trajectories`). It is
driven by the plant's tick, so reference and measurement stamps match exactly:

* lockstep: on ``/clock`` = t it publishes the reference for t + h (one period of preview, so
  the reference is off the loop's critical path; on the first tick also for t itself);
* realtime: on each joint-state message stamped s it publishes the reference for trajectory
  time s - s0 + h, stamped s + h (the controller uses the latest one).

Each message is a ``trajectory_msgs/JointTrajectory`` with two points, at the stamp and one
period later, so the controller gets the jerk as well (see :mod:`hydro_msgs_py.convert`).
Its ``/clock`` input is attached only once ``min_subscribers`` subscribers (controller,
recorder) are matched to its output.

Parameters are read at start-up (``ros2 param get/list/dump`` work; changes are refused); a
bad one is a one-line error naming it and what it allows (exit 2).
"""
from __future__ import annotations

import json
import sys

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from hydro_msgs_py import cdr, lifecycle, node_params, qos
from hydro_msgs_py.node_params import (Param, StartupParameterError, integer, machine_parameter,
                                       number, one_line, read_parameters, text)
from hydro_msgs_py.spin import LeanSpinner
from hydro_msgs_py.interfaces import default_control_rate, node_interface
from hydro_controllers.trajectories import default_trajectory, make_trajectory

NS = 1_000_000_000
EXIT_BAD_PARAMS = 2


def reference_parameters(namespace: str = '') -> dict[str, Param]:
    """The reference node's parameters, in the order they are read."""
    return {
        'machine': machine_parameter(namespace, 'machine whose topics it uses'),
        'mode': Param('lockstep', text(qos.MODES), 'lockstep (driven by /clock) or realtime '
                      '(driven by the joint states)'),
        'control_rate': Param(lambda v: default_control_rate(v['machine']),
                              number(positive=True, unit='Hz'),
                              "control rate, Hz (default: the machine's)"),
        'min_subscribers': Param(1, integer(0), 'reference subscribers needed before its tick '
                                 'input is attached'),
        'trajectory': Param('', text(note="a YAML/JSON trajectory spec or a file of one; empty = "
                                          "the machine's manoeuvre"), 'the desired trajectory'),
    }


def load_trajectory_spec(text: str) -> dict | None:
    """'' -> None (machine default); a path to a YAML/JSON file; or inline YAML/JSON."""
    text = text.strip()
    if not text:
        return None
    if not text.lstrip().startswith(('{', '[')) and (text.endswith(('.yaml', '.yml', '.json'))):
        with open(text) as f:
            return yaml.safe_load(f)
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return yaml.safe_load(text)


class ReferenceNode(Node):
    def __init__(self) -> None:
        super().__init__('reference', start_parameter_services=False)
        v = read_parameters(self, reference_parameters(self.get_namespace()))
        self.machine, self.mode = v['machine'], v['mode']
        rate = v['control_rate']
        self.min_subs = v['min_subscribers']
        self.mi = mi = node_interface(self.machine, self.get_namespace())
        try:
            spec = load_trajectory_spec(v['trajectory'])
            self.traj = default_trajectory(self.machine) if spec is None else make_trajectory(spec)
            pos = self.traj.sample_joints(0.0)[0]    # also its first sample before time starts
            if len(pos) != len(mi.joints):
                raise ValueError(f'it gives {len(pos)} joint positions, {self.machine} has '
                                 f'{len(mi.joints)} ({", ".join(mi.joints)})')
        except (ValueError, TypeError, KeyError, AttributeError, OSError, yaml.YAMLError) as exc:
            raise StartupParameterError(one_line(f"bad parameter 'trajectory': {exc}")) from None
        self.h_ns = int(round(NS / rate))
        self.pub = self.create_publisher(JointTrajectory, mi.reference,
                                        qos.data_qos(self.mode, publisher=True))
        # hot path: CDR bytes out, raw CDR in (hydro_msgs_py.cdr; standard messages)
        self.out = cdr.JointTrajectoryEncoder(mi.joints, [0, self.h_ns])
        self.first = True
        self.s0: int | None = None
        self.count = 0
        self.attached = False
        self.malformed = 0
        self.spinner = LeanSpinner(self)

    def _attach_when_matched(self) -> None:
        if self.attached or self.pub.get_subscription_count() < self.min_subs:
            return
        self.attached = True
        if self.mode == 'lockstep':
            self.create_subscription(Clock, self.mi.clock, self._on_clock, qos.clock_qos(),
                                     raw=True)
        else:
            self.create_subscription(JointState, self.mi.joint_states, self._on_tick,
                                     qos.data_qos('realtime'), raw=True)
        self.get_logger().info('reference attached')

    def sample(self, traj_ns: int) -> tuple[list[float], list[float], list[float]]:
        pos, vel, acc, _ = self.traj.sample_joints(traj_ns / NS)
        return pos, vel, acc

    def publish(self, stamp_ns: int, traj_ns: int) -> None:
        self.pub.publish(self.out.encode(stamp_ns, [self.sample(traj_ns),
                                                   self.sample(traj_ns + self.h_ns)]))
        self.count += 1

    def _bad(self, exc: Exception) -> None:
        self.malformed += 1
        if self.malformed <= 5:
            self.get_logger().warning(f'ignoring a malformed tick: {exc}')

    def _on_clock(self, buf: bytes) -> None:
        try:
            t = cdr.decode_clock(buf)
        except cdr.CdrError as exc:
            return self._bad(exc)
        if self.first:
            self.first = False
            self.publish(t, t)
        self.publish(t + self.h_ns, t + self.h_ns)

    def _on_tick(self, buf: bytes) -> None:
        try:
            s = cdr.decode_joint_state(buf).stamp_ns
        except cdr.CdrError as exc:
            return self._bad(exc)
        if self.s0 is None:
            self.s0 = s
        self.publish(s + self.h_ns, s - self.s0 + self.h_ns)


def main(argv: list[str] | None = None) -> int:
    node = None
    code = 0
    try:
        lifecycle.init(argv if argv is not None else sys.argv)
        node = ReferenceNode()
        while rclpy.ok():
            if not node.attached:
                node._attach_when_matched()
            node.spinner.spin_once(0.02 if not node.attached else 0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except node_params.startup_errors() as exc:
        print(f'reference_node: {node_params.startup_error_text(exc)}', file=sys.stderr)
        code = EXIT_BAD_PARAMS
    finally:
        lifecycle.shutdown(node)
    return code


if __name__ == '__main__':
    sys.exit(main())
