"""Controller node: runs one controller family against a machine's topics.

Thin ROS adapter around a plain controller object (:func:`hydro_controllers.registry.
make_controller`). Each period it joins the joint state and pressures of one stamp with the
reference for that stamp (lockstep) or the latest reference (realtime), calls
``controller.update`` and publishes the command with the same stamp; ``header.frame_id``
names the controller, so the recording shows who commanded each period.

Swapping controllers: start another controller node on the same topics. It runs in shadow
(computing, not publishing) for ``warmup_periods``, then claims ``<ns>/controller/active``
(transient-local): "I command from t = T", with T = ``activate_at`` or, if that has passed,
``takeover_lead`` seconds ahead, so that the controller in charge learns it in time. The
controller in charge stops at T, the new one starts at T; the plant takes the first answer
to each stamp, so it never misses a period even if a claim arrives late (then both answer
for a while and the old one's answers still count).

Its inputs are attached only once its command publisher is matched by ``min_command_subscribers``
subscribers (the plant, and the recorder when there is one), so a plant that sees this node
subscribed knows the whole loop is connected.
"""
from __future__ import annotations

import math
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import FluidPressure, JointState
from trajectory_msgs.msg import JointTrajectory

from hydro_msgs_py import cdr, convert, qos
from hydro_msgs_py.spin import LeanSpinner
from hydro_msgs_py.domain import Measurement
from hydro_msgs_py.interfaces import default_control_rate, machine_interface
from hydro_controllers.excitation import EXPERIMENTS, make_experiment
from hydro_controllers.registry import make_controller

NS = 1_000_000_000


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__('controller', start_parameter_services=False)
        P = self.declare_parameter
        self.machine = P('machine', 'forestry_crane').value
        self.family = P('family', 'smc1_sd').value
        params_file = P('params_file', '').value
        self.mode = P('mode', 'lockstep').value
        rate = float(P('control_rate', default_control_rate(self.machine)).value)
        self.controller_id = P('controller_id', '').value or self.family
        self.activate_at = float(P('activate_at', -1.0).value)
        self.warmup = int(P('warmup_periods', 0).value)
        self.lead = float(P('takeover_lead', 1.0).value)
        self.min_cmd_subs = int(P('min_command_subscribers', 1).value)
        if self.mode not in qos.MODES:
            raise ValueError(f'mode must be one of {qos.MODES}, not {self.mode!r}')
        self.mi = mi = machine_interface(self.machine)
        self.pressures = mi.control_pressures or mi.pressures
        if self.family in EXPERIMENTS:      # identification experiments (periodic valve inputs)
            self.controller = make_experiment(self.family, params_file or None)
        else:
            self.controller = make_controller(self.family, params_file or None,
                                              machine=self.machine, control_period=1.0 / rate)
        self.dq = qos.data_qos(self.mode)
        self.pub_cmd = self.create_publisher(JointState, mi.command, self.dq)
        self.pub_active = self.create_publisher(DiagnosticArray, mi.active_controller,
                                                qos.latched_qos())
        self.create_subscription(DiagnosticArray, mi.active_controller, self._on_claim,
                                 qos.latched_qos())
        self.meas: dict[int, dict] = {}
        self.refs: dict[int, object] = {}
        self.latest_ref = None
        self.claim_stamp: int | None = None    # I command stamps >= claim_stamp ...
        self.until_stamp: int | None = None    # ... and < until_stamp (set by a takeover)
        self.other_claims: list[int] = []     # stamps from which other controllers command
        self.computed = 0
        self.published = 0
        self.failures = 0
        self.t0_ns: int | None = None
        self.attached = False
        self._enc_cmd = cdr.JointStateEncoder(self.controller_id, mi.commands)
        self.malformed = 0
        self.spinner = LeanSpinner(self)

    # --- connection -------------------------------------------------------------------
    def _attach_when_matched(self) -> None:
        if self.attached or self.pub_cmd.get_subscription_count() < self.min_cmd_subs:
            return
        self.attached = True
        mi = self.mi
        # hot path: raw CDR in, CDR bytes out (hydro_msgs_py.cdr; standard messages on the wire)
        self.create_subscription(JointState, mi.joint_states, self._on_joint_state, self.dq,
                                 raw=True)
        for name in self.pressures:
            self.create_subscription(FluidPressure, mi.pressure(name),
                                     lambda buf, n=name: self._on_pressure(n, buf), self.dq,
                                     raw=True)
        self.create_subscription(JointTrajectory, mi.reference, self._on_reference, self.dq,
                                 raw=True)
        self.get_logger().info(f'{self.controller_id} ({self.family}) attached to '
                               f'{mi.namespace}')

    # --- inputs -----------------------------------------------------------------------
    def _entry(self, stamp: int) -> dict:
        e = self.meas.get(stamp)
        if e is None:
            e = self.meas[stamp] = {'p': {}}
        return e

    def _bad(self, what: str, exc: Exception) -> None:
        self.malformed += 1
        if self.malformed <= 5:
            self.get_logger().warning(f'ignoring a bad {what} message: {exc}')

    def _on_joint_state(self, buf: bytes) -> None:
        try:
            msg = cdr.decode_joint_state(buf)
        except cdr.CdrError as exc:
            return self._bad('joint state', exc)
        e = self._entry(msg.stamp_ns)
        e['js'] = msg
        self._try(msg.stamp_ns)

    def _on_pressure(self, name: str, buf: bytes) -> None:
        try:
            msg = cdr.decode_fluid_pressure(buf)
        except cdr.CdrError as exc:
            return self._bad('pressure', exc)
        self._entry(msg.stamp_ns)['p'][name] = msg.fluid_pressure
        self._try(msg.stamp_ns)

    def _on_reference(self, buf: bytes) -> None:
        try:
            ref = convert.from_reference_data(cdr.decode_joint_trajectory(buf))
        except ValueError as exc:     # CdrError included
            return self._bad('reference', exc)
        self.latest_ref = ref
        if self.mode == 'lockstep':
            self.refs[ref.stamp_ns] = ref
            self._try(ref.stamp_ns)

    def _on_claim(self, msg: DiagnosticArray) -> None:
        if not msg.status:
            return
        name, message, _ = convert.status_values(msg)
        if name == self.controller_id or message != 'active':
            return
        stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        self.other_claims.append(stamp)
        if self.claim_stamp is not None and stamp >= self.claim_stamp and \
                (self.until_stamp is None or stamp < self.until_stamp):
            self.until_stamp = stamp
            self.get_logger().info(f'{self.controller_id}: {name} takes over at '
                                   f't={stamp / NS:.3f} s; my commands stop there')

    def _claim(self, stamp: int, t: float) -> None:
        """Announce from which stamp this controller commands. A takeover is announced
        ``takeover_lead`` ahead, so the controller in charge learns it before it happens; the
        claim waits until every controller on the graph has matched the claim topic."""
        in_charge = any(c <= stamp for c in self.other_claims)   # someone commands now
        if in_charge and self.pub_active.get_subscription_count() < \
                max(self.count_subscribers(self.mi.active_controller), 3):
            return   # a takeover: wait until every listener (the controller in charge, the
            # recorder, this node) is matched, so the one in charge can hear the claim
        start = max(self.activate_at, t + (self.lead if in_charge else 0.0))
        self.claim_stamp = stamp + int(round((start - t) * NS))
        later = [c for c in self.other_claims if c > self.claim_stamp]
        if later:      # a takeover already announced for later: stop there
            self.until_stamp = min(later)
        self.pub_active.publish(convert.status_msg(
            self.claim_stamp, self.controller_id, 'active',
            {'family': self.family, 'since_s': f'{start:.6f}'}))
        self.get_logger().info(f'{self.controller_id} commands from t={start:.3f} s')

    # --- control ----------------------------------------------------------------------
    def _try(self, stamp: int) -> None:
        e = self.meas.get(stamp)
        if e is None or 'js' not in e or len(e['p']) < len(self.pressures):
            return
        if self.mode == 'lockstep':
            ref = self.refs.pop(stamp, None)
            if ref is None:
                return
        else:
            ref = self.latest_ref
            if ref is None:
                return
        del self.meas[stamp]
        for old in [s for s in self.meas if s < stamp]:
            del self.meas[old]
        for old in [s for s in self.refs if s < stamp]:
            del self.refs[old]
        js = e['js']
        m = Measurement(stamp_ns=stamp, position=js.position, velocity=js.velocity,
                        effort=js.effort, pressures=e['p'])
        if self.t0_ns is None:
            self.t0_ns = stamp if self.mode == 'realtime' else 0
        t = (stamp - self.t0_ns) / NS
        try:
            values = self.controller.update(t, m, ref)
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f'non-finite command {values}')
        except Exception as exc:  # a failing law must not take the loop down silently
            self.failures += 1
            if self.failures <= 5:
                self.get_logger().error(f'{self.controller_id}: control law failed at '
                                        f't={t:.4f}: {exc}; sending neutral')
            values = [0.0] * len(self.mi.commands)
        self.computed += 1
        if self.claim_stamp is None and self.computed > self.warmup:
            self._claim(stamp, t)
        if self.claim_stamp is not None and stamp >= self.claim_stamp and \
                (self.until_stamp is None or stamp < self.until_stamp):
            self.pub_cmd.publish(self._enc_cmd.encode(stamp, [float(v) for v in values]))
            self.published += 1


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv if argv is not None else sys.argv)
    node = None
    try:
        node = ControllerNode()
        while rclpy.ok():
            if not node.attached:
                node._attach_when_matched()
            node.spinner.spin_once(0.02 if not node.attached else 0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        print(f'controller_node: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.get_logger().info(f'{node.controller_id}: computed {node.computed}, '
                                   f'published {node.published}, failures {node.failures}')
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
