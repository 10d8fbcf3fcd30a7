"""Controller node: runs one controller family against a machine's topics.

Thin ROS adapter around a plain controller object (:func:`hydro_controllers.registry.
make_controller`). Each period it joins the joint state and pressures of one stamp with the
reference for that stamp (lockstep) or the latest reference (realtime), calls
``controller.update`` and publishes the command with the same stamp; ``header.frame_id``
names the controller, so the recording shows who commanded each period.

Command channels: ``channels`` (default: every command channel of the machine) names the
channels this node commands; its commands carry them in ``name`` (in the parameter's order)
and ``position`` holds one value each, so several controller nodes can share a machine, each
commanding its own channels (one per hoist of a double-lift crane; the plant merges their
commands channel by channel, :mod:`hydro_plants.plant_node`). An unknown or repeated channel
is a one-line start-up error (exit 2). The control law must give one value per channel: a
law that can command a subset of its machine's channels has a method
``use_channels(channels)`` (a tuple of channel names), which the node calls before the first
update; the length of the law's output is checked on the warm-up call (a start-up error,
exit 2) and on every update (a wrong length is a failure of the law: neutral is sent). Give
each controller node of a machine its own ``controller_id`` (the plant counts answers per id).

Swapping controllers: start another controller node on the same topics. It runs in shadow
(computing, not publishing) for ``warmup_periods``, then claims ``<ns>/controller/active``
(transient-local): "I command channels C from t = T", with T = ``activate_at`` or, if that
has passed, ``takeover_lead`` seconds ahead, so that the controller in charge learns it in
time. The controller in charge stops at T, the new one starts at T; the plant takes the first
answer to each stamp and channel, so it never misses a period even if a claim arrives late
(then both answer for a while and the old one's answers still count). T is run time: seconds
from the plant's first measurement. In lockstep that is the stamp itself; in realtime the
stamps are the wall clock, so a controller with ``activate_at`` learns the run's origin from
the plant's status (``time_origin_ns``, 10 Hz) before it claims.

A claim covers its channels (the status value ``channels``, comma-separated; a claim without
it covers every channel): it displaces a controller whose channels it all covers (the same
channels, or more), and no other. Controllers of disjoint channels (one per hoist) both stay
active; a claim that overlaps some of another's channels displaces nobody (both answer the
shared channels, the plant takes the first answer of each; the node warns).

Its inputs are attached only once its command publisher is matched by ``min_command_subscribers``
subscribers (the plant, and the recorder when there is one), and only after its control law
has been called once on a throw-away instance (the first call of a law loads its compiled
model terms, which takes longer than a lockstep period may wait), so a plant that sees this
node subscribed knows the whole loop is connected and can answer period 0 at once.

Parameters are read at start-up (``ros2 param get/list/dump`` work; changes are refused); a
bad one is a one-line error naming it and what it allows (exit 2).
"""
from __future__ import annotations

import math
import sys
from typing import Callable

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import FluidPressure, JointState
from trajectory_msgs.msg import JointTrajectory

from hydro_msgs_py import cdr, convert, lifecycle, node_params, qos
from hydro_msgs_py.node_params import (Param, Rule, StartupParameterError, bad_parameter,
                                       integer, machine_parameter, number, one_line,
                                       read_parameters, text)
from hydro_msgs_py.spin import LeanSpinner
from hydro_msgs_py.domain import Measurement, Reference
from hydro_msgs_py import plugins
from hydro_msgs_py.interfaces import default_control_rate, node_interface
from hydro_controllers.excitation import EXPERIMENTS, make_experiment, packaged_experiment_file
from hydro_controllers.registry import make_controller

NS = 1_000_000_000
EXIT_BAD_PARAMS = 2


def _names(value):
    """A list of names: a string array, an empty array, or a text of comma-separated names
    (``'a,b'``) or a YAML list (``'[a, b]'``)."""
    if value is None or (isinstance(value, (bytes, bytearray, list, tuple)) and not value):
        return []
    if isinstance(value, str):
        text = value.strip()
        if text.startswith('['):
            try:
                loaded = yaml.safe_load(text)
            except yaml.YAMLError:
                raise ValueError(text) from None
            if not isinstance(loaded, list) or not all(isinstance(x, str) for x in loaded):
                raise ValueError
            return [x.strip() for x in loaded]
        return [x.strip() for x in text.split(',') if x.strip()]
    if isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value):
        return [x.strip() for x in value]
    raise ValueError


NAMES = Rule('a list of command channel names (empty = every channel of the machine)', _names)


def controller_parameters(namespace: str = '') -> dict[str, Param]:
    """The controller node's parameters, in the order they are read."""
    return {
        'machine': machine_parameter(namespace, 'machine whose topics it uses'),
        'family': Param(lambda v: plugins.machine(v['machine']).default_family,
                        text(note='a controller family of the machine'),
                        "controller family (or an identification experiment); default: the "
                        "machine's"),
        'params_file': Param('', text(note="a controller parameter file; empty = the family's"),
                             'controller parameter file (YAML)'),
        'mode': Param('lockstep', text(qos.MODES), 'lockstep or realtime (as the plant)'),
        'control_rate': Param(lambda v: default_control_rate(v['machine']),
                              number(positive=True, unit='Hz'),
                              "control rate, Hz (default: the machine's)"),
        'controller_id': Param('', text(note='empty = the family'),
                               'name in header.frame_id of its commands'),
        'channels': Param([], NAMES, 'command channels it commands (empty = every channel of '
                          "the machine), in its commands' order"),
        'activate_at': Param(-1.0, number(unit='seconds', note='negative = as soon as warm'),
                             'simulated time from which it commands'),
        'warmup_periods': Param(0, integer(0), 'periods computed in shadow before it claims'),
        'takeover_lead': Param(1.0, number(minimum=0, unit='seconds'),
                               'how far ahead a takeover is announced'),
        'min_command_subscribers': Param(1, integer(0), 'command subscribers (plant, recorder) '
                                         'needed before its inputs are attached'),
    }


def _controller_of(family: str, params_file: str, machine: str, period: float):
    if family in EXPERIMENTS:      # identification experiments (periodic valve inputs)
        return make_experiment(family, params_file or packaged_experiment_file(machine, family))
    return make_controller(family, params_file or None, machine=machine, control_period=period)


class ControllerNode(Node):
    def __init__(self) -> None:
        super().__init__('controller', start_parameter_services=False)
        v = read_parameters(self, controller_parameters(self.get_namespace()))
        self.machine, self.family, self.mode = v['machine'], v['family'], v['mode']
        params_file = v['params_file']
        rate = v['control_rate']
        self.controller_id = v['controller_id'] or self.family
        self.activate_at, self.warmup = v['activate_at'], v['warmup_periods']
        self.lead, self.min_cmd_subs = v['takeover_lead'], v['min_command_subscribers']
        self.mi = mi = node_interface(self.machine, self.get_namespace())
        self.pressures = mi.control_pressures or mi.pressures
        self.channels = self._channels(v['channels'])
        self.mine = frozenset(self.channels)
        known = (*plugins.family_names(self.machine), *EXPERIMENTS)
        if self.family not in known:
            raise bad_parameter('family', self.family,
                                f'one of {", ".join(known)} (for {self.machine})')
        try:
            self.controller = self._law(params_file, 1.0 / rate)
            out = self._warm_up(params_file, 1.0 / rate)
        except (ValueError, OSError, yaml.YAMLError) as exc:
            what = "parameter 'params_file'" if params_file else 'parameters'
            raise StartupParameterError(one_line(f'bad {what}: {exc}')) from None
        if out is not None and len(out) != len(self.channels):
            what = 'channels' if v['channels'] else 'family'
            raise StartupParameterError(one_line(
                f'bad parameter {what!r}: the control law of {self.family} gives '
                f'{len(out)} command value(s), this node commands {len(self.channels)} channel(s) '
                f'({", ".join(self.channels)})'))
        self.dq = qos.data_qos(self.mode)
        self.pub_cmd = self.create_publisher(JointState, mi.command,
                                               qos.data_qos(self.mode, publisher=True))
        self.pub_active = self.create_publisher(DiagnosticArray, mi.active_controller,
                                                qos.latched_qos())
        self.create_subscription(DiagnosticArray, mi.active_controller, self._on_claim,
                                 qos.latched_qos())
        # run time 0 on the stamps' time line: 0 in lockstep, the plant's first wall-clock
        # stamp in realtime (from its status)
        self.origin_ns: int | None = 0 if self.mode == 'lockstep' else None
        if self.mode == 'realtime' and self.activate_at >= 0:
            self.create_subscription(DiagnosticArray, mi.plant_status, self._on_plant_status,
                                     qos.status_qos())
        self.meas: dict[int, dict] = {}
        self.refs: dict[int, object] = {}
        self.latest_ref: Reference | None = None
        self.claim_stamp: int | None = None    # I command stamps >= claim_stamp ...
        self.until_stamp: int | None = None    # ... and < until_stamp (set by a takeover)
        # (stamp from which, channels) other controllers command
        self.other_claims: list[tuple[int, frozenset[str]]] = []
        self.overlaps: set[str] = set()        # controllers warned about sharing channels
        self.computed = 0
        self.published = 0
        self.failures = 0
        self.t0_ns: int | None = None
        self.attached = False
        self._enc_cmd = cdr.JointStateEncoder(self.controller_id, self.channels)
        self.malformed = 0
        self.spinner = LeanSpinner(self)

    def _channels(self, given: list[str]) -> tuple[str, ...]:
        """The channels this node commands: ``given`` (checked against the machine's), or
        every channel of the machine."""
        commands = self.mi.commands
        if not given:
            return tuple(commands)
        unknown = [c for c in given if c not in commands]
        twice = sorted({c for c in given if given.count(c) > 1})
        if unknown or twice:
            raise bad_parameter('channels', given, f'distinct command channels of '
                                f'{self.machine} ({", ".join(commands)})'
                                + (f'; unknown: {", ".join(unknown)}' if unknown else '')
                                + (f'; named twice: {", ".join(twice)}' if twice else ''))
        return tuple(given)

    def _law(self, params_file: str, period: float):
        """A fresh control law, told which channels it commands (``use_channels``)."""
        law = _controller_of(self.family, params_file, self.machine, period)
        use = getattr(law, 'use_channels', None)
        if use is not None:
            use(self.channels)
        return law

    def _warm_up(self, params_file: str, period: float) -> list[float] | None:
        """Call the control law twice on a throw-away instance with a made-up measurement,
        so that its first call (which loads its compiled model terms) happens before the
        inputs are attached; the law that runs is a fresh one (the run stays reproducible).
        Returns its last output (None when a call failed)."""
        law = self._law(params_file, period)
        n = len(self.mi.joints)
        meas = Measurement(stamp_ns=0, position=[0.0] * n, velocity=[], effort=[0.0] * n,
                           pressures={p: 5e5 for p in self.pressures})
        ref = Reference(stamp_ns=0, position=[0.0] * n, velocity=[0.0] * n,
                        acceleration=[0.0] * n, jerk=[0.0] * n)
        out = None
        try:
            for k in range(2):
                out = list(law.update(k * period, meas, ref))
        except Exception as exc:  # noqa: BLE001 -- made-up data; the real run reports its own
            self.get_logger().debug(f'warm-up call of the control law failed: {exc}')
            return None
        return out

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
                                     self._pressure_callback(name), self.dq, raw=True)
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

    def _pressure_callback(self, name: str) -> Callable[[bytes], None]:
        """The raw-message callback of pressure ``name``."""
        return lambda buf: self._on_pressure(name, buf)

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

    def _claimed(self, values: dict[str, str]) -> frozenset[str]:
        """The channels a claim covers (every channel of the machine when it names none)."""
        text = values.get('channels', '')
        names = [c.strip() for c in text.split(',') if c.strip()]
        return frozenset(names or self.mi.commands)

    def _on_claim(self, msg: DiagnosticArray) -> None:
        if not msg.status:
            return
        name, message, values = convert.status_values(msg)
        if message != 'active':
            return
        theirs = self._claimed(values)
        if name == self.controller_id and theirs == self.mine:
            return       # my own claim
        stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        self.other_claims.append((stamp, theirs))
        if not theirs & self.mine:
            return       # other channels: no business of mine
        if not theirs >= self.mine:
            if name not in self.overlaps:
                self.overlaps.add(name)
                self.get_logger().warning(
                    f'{self.controller_id}: {name} claims channel(s) '
                    f'{", ".join(sorted(theirs & self.mine))} of mine too, not all of mine: '
                    'both answer them (the plant takes the first answer of each)')
            return
        if self.claim_stamp is not None and stamp >= self.claim_stamp and \
                (self.until_stamp is None or stamp < self.until_stamp):
            self.until_stamp = stamp
            self.get_logger().info(f'{self.controller_id}: {name} takes over at '
                                   f't={stamp / NS:.3f} s; my commands stop there')

    def _on_plant_status(self, msg: DiagnosticArray) -> None:
        if self.origin_ns is not None or not len(msg.status):
            return
        origin = convert.status_values(msg)[2].get('time_origin_ns', '')
        if origin.isdigit():
            self.origin_ns = int(origin)

    def _claim(self, stamp: int, t: float) -> None:
        """Announce from which stamp this controller commands. A takeover is announced
        ``takeover_lead`` ahead, so the controller in charge learns it before it happens; the
        claim waits until every controller on the graph has matched the claim topic."""
        # someone commands (some of) my channels now
        in_charge = any(c <= stamp and ch & self.mine for c, ch in self.other_claims)
        if in_charge and self.pub_active.get_subscription_count() < \
                max(self.count_subscribers(self.mi.active_controller), 3):
            return   # a takeover: wait until every listener (the controller in charge, the
            # recorder, this node) is matched, so the one in charge can hear the claim
        if self.activate_at >= 0 and self.origin_ns is None:
            return   # realtime: activate_at is run time; wait for the plant's origin
        earliest = stamp + (int(round(self.lead * NS)) if in_charge else 0)
        if self.activate_at >= 0 and self.origin_ns is not None:
            wanted = self.origin_ns + int(round(self.activate_at * NS))
        else:
            wanted = stamp
        self.claim_stamp = max(wanted, earliest)
        start = (self.claim_stamp - (self.origin_ns if self.origin_ns is not None
                                     else stamp - int(round(t * NS)))) / NS
        later = [c for c, ch in self.other_claims if c > self.claim_stamp and ch >= self.mine]
        if later:      # a takeover already announced for later: stop there
            self.until_stamp = min(later)
        self.pub_active.publish(convert.status_msg(
            self.claim_stamp, self.controller_id, 'active',
            {'family': self.family, 'since_s': f'{start:.6f}',
             'channels': ','.join(self.channels)}))
        self.get_logger().info(f'{self.controller_id} commands {", ".join(self.channels)} '
                               f'from t={start:.3f} s')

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
            if len(values) != len(self.channels):
                raise ValueError(f'{len(values)} command values for {len(self.channels)} '
                                 'channel(s)')
        except Exception as exc:  # a failing law must not take the loop down silently
            self.failures += 1
            if self.failures <= 5:
                self.get_logger().error(f'{self.controller_id}: control law failed at '
                                        f't={t:.4f}: {exc}; sending neutral')
            values = [0.0] * len(self.channels)
        self.computed += 1
        if self.claim_stamp is None and self.computed > self.warmup:
            self._claim(stamp, t)
        if self.claim_stamp is not None and stamp >= self.claim_stamp and \
                (self.until_stamp is None or stamp < self.until_stamp):
            self.pub_cmd.publish(self._enc_cmd.encode(stamp, [float(v) for v in values]))
            self.published += 1


def main(argv: list[str] | None = None) -> int:
    node = None
    code = 0
    try:
        lifecycle.init(argv if argv is not None else sys.argv)
        node = ControllerNode()
        while rclpy.ok():
            if not node.attached:
                node._attach_when_matched()
            node.spinner.spin_once(0.02 if not node.attached else 0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except node_params.startup_errors() as exc:
        print(f'controller_node: {node_params.startup_error_text(exc)}', file=sys.stderr)
        code = EXIT_BAD_PARAMS
    finally:
        if node is not None:   # before the node and the context go (its log reaches rosout)
            node.get_logger().info(f'{node.controller_id}: computed {node.computed}, '
                                   f'published {node.published}, failures {node.failures}')
        lifecycle.shutdown(node)
    return code


if __name__ == '__main__':
    sys.exit(main())
