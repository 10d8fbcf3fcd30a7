"""Plant node: simulates one machine and publishes what its sensors measure.

Thin ROS adapter around a machine adapter (:mod:`hydro_plants.machines`) and the command
supervisor (:mod:`hydro_plants.supervision`). Two modes:

* ``lockstep`` (default): the node owns simulation time. Each control period it publishes
  ``/clock``, the joint state, pressures and joint torque stamped with simulation time, then
  waits (at most ``lockstep_timeout`` wall seconds) for the command answering that stamp
  before it integrates the period. Same seed, same recording.
* ``realtime``: a wall-clock loop at the control rate; the latest command is held; deadline
  misses and command age are measured.

Before time starts it waits until the graph is connected (``min_*_subscribers``). At the end
(``duration``), on SIGINT/SIGTERM or on failure it writes ``summary_path`` (JSON: message
counts per topic, watchdog events, bad-command counters, realtime statistics).

Run: ``ros2 run hydro_plants plant_node --ros-args -p params_file:=crane.yaml`` or
``python -m hydro_plants.plant_node --ros-args -p duration:=10.0``.
"""
from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from collections import Counter

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState

from hydro_msgs_py import cdr, convert, qos
from hydro_msgs_py.interfaces import default_control_rate
from hydro_msgs_py.spin import LeanSpinner
from hydro_plants.machines import make_adapter
from hydro_plants.paramfile import ParameterError
from hydro_plants.supervision import CommandSupervisor

EXIT_OK, EXIT_FAILED, EXIT_BAD_PARAMS, EXIT_NOT_CONNECTED = 0, 1, 2, 3


class PlantNode(Node):
    """ROS adapter of a simulated machine."""

    def __init__(self) -> None:
        super().__init__('plant', start_parameter_services=False)
        P = self.declare_parameter
        self.machine = P('machine', 'forestry_crane').value
        self.mode = P('mode', 'lockstep').value
        self.rate = float(P('control_rate', default_control_rate(self.machine)).value)
        self.duration = float(P('duration', 10.0).value)
        self.seed = int(P('seed', 0).value)
        self.watchdog_periods = int(P('watchdog_periods', 10).value)
        self.lockstep_timeout = float(P('lockstep_timeout', 0.5).value)
        self.start_timeout = float(P('start_timeout', 60.0).value)
        self.min_state_subs = int(P('min_state_subscribers', 1).value)
        self.min_clock_subs = int(P('min_clock_subscribers', 0).value)
        self.min_topic_subs = int(P('min_topic_subscribers', 0).value)
        self.summary_path = P('summary_path', '').value
        self.status_period = float(P('status_period', 0.1).value)
        params_file = P('params_file', '').value
        preset = P('preset', '').value
        load = P('load', '').value
        noise = bool(P('sensor_noise', True).value)
        if self.mode not in qos.MODES:
            raise ParameterError(f'mode must be one of {qos.MODES}, not {self.mode!r}')
        if not (self.rate > 0 and math.isfinite(self.rate)):
            raise ParameterError(f'control_rate must be > 0, not {self.rate}')
        self.period_ns = int(round(1e9 / self.rate))
        self.adapter = make_adapter(self.machine, params_file=params_file, preset=preset,
                                    control_period=self.period_ns / 1e9, seed=self.seed,
                                    load=load or None, sensor_noise=noise)
        lo, hi = self.adapter.command_range
        mi = self.mi = self.adapter.interface
        self.supervisor = CommandSupervisor(len(mi.commands), lo, hi, self.adapter.neutral,
                                            self.watchdog_periods)
        dq = qos.data_qos(self.mode)
        self.pub_clock = self.create_publisher(Clock, mi.clock, qos.clock_qos(self.mode)) \
            if self.mode == 'lockstep' else None
        self.pub_js = self.create_publisher(JointState, mi.joint_states, dq)
        self.pub_p = {n: self.create_publisher(FluidPressure, mi.pressure(n), dq)
                      for n in mi.pressures}
        self.pub_tq = self.create_publisher(WrenchStamped, mi.joint_torque, dq) \
            if mi.torque_frames else None
        self.pub_status = self.create_publisher(DiagnosticArray, mi.plant_status,
                                                qos.status_qos())
        # hot path: commands taken as raw CDR and measurements published as CDR bytes
        # (hydro_msgs_py.cdr; the same standard messages on the wire)
        self.sub_cmd = self.create_subscription(JointState, mi.command, self._on_command, dq,
                                                raw=True)
        self.counts: Counter = Counter()
        self.sources: dict[str, dict] = {}
        self.pending: dict[int, list[float]] = {}
        self.latest: tuple[int, list[float]] | None = None
        self.new_command = False
        self.late_commands = 0
        self.malformed_commands = 0
        self.expect_ns = 0
        self.k = 0
        self.finished = False
        self.failure = ''
        self.wall_s = 0.0
        self.rt = {'deadline_misses': 0, 'max_lateness_s': 0.0, 'command_age_s': []}
        self._enc_clock = cdr.ClockEncoder()
        self._enc_js = cdr.JointStateEncoder('', mi.joints)
        self._enc_p = [(self.pub_p[n], cdr.FluidPressureEncoder(n), n, mi.pressure(n))
                       for n in mi.pressures]
        self._enc_tq = cdr.WrenchStampedEncoder(mi.torque_frames[0]) if mi.torque_frames \
            else None
        self.spinner = LeanSpinner(self)

    # --- inputs -----------------------------------------------------------------------
    def _on_command(self, buf: bytes) -> None:
        try:
            msg = cdr.decode_joint_state(buf)
        except cdr.CdrError as exc:
            self.malformed_commands += 1
            if self.malformed_commands <= 5:
                self.get_logger().warning(f'ignoring a malformed command message: {exc}')
            return
        stamp = msg.stamp_ns
        values = msg.position
        src = msg.frame_id or '?'
        info = self.sources.get(src)
        if info is None:
            info = self.sources[src] = {'first_stamp_s': stamp / 1e9, 'count': 0}
            self.get_logger().info(f'commands from controller {src!r} start at t={stamp/1e9:.3f} s')
        info['count'] += 1
        info['last_stamp_s'] = stamp / 1e9
        if self.mode == 'lockstep':
            if stamp < self.expect_ns:
                self.late_commands += 1
            elif stamp not in self.pending:   # the first answer to a stamp wins
                self.pending[stamp] = values
        else:
            self.latest = (stamp, values)
            self.new_command = True

    # --- outputs ----------------------------------------------------------------------
    def publish_measurement(self, stamp_ns: int) -> None:
        m = self.adapter.measure(stamp_ns)
        counts = self.counts
        if self.pub_clock is not None:
            self.pub_clock.publish(self._enc_clock.encode(stamp_ns))
            counts[self.mi.clock] += 1
        self.pub_js.publish(self._enc_js.encode(stamp_ns, m.position, m.velocity, m.effort))
        counts[self.mi.joint_states] += 1
        for pub, enc, name, topic in self._enc_p:
            pub.publish(enc.encode(stamp_ns, m.pressures[name]))
            counts[topic] += 1
        if self.pub_tq is not None:
            self.pub_tq.publish(self._enc_tq.encode(stamp_ns, torque=(0.0, 0.0, m.torque[0])))
            counts[self.mi.joint_torque] += 1

    def publish_status(self, stamp_ns: int, message: str = 'running') -> None:
        r = self.supervisor.report
        level = 1 if self.supervisor.tripped else 0
        msg = convert.status_msg(stamp_ns, f'{self.machine}/plant', message, {
            'mode': self.mode, 'period': self.k, 'watchdog_tripped': self.supervisor.tripped,
            'missed_periods': r.missed_periods, 'rejected_nonfinite': r.rejected_nonfinite,
            'clamped': r.clamped, 'deadline_misses': self.rt['deadline_misses']}, level=level)
        self.pub_status.publish(msg)
        self.counts[self.mi.plant_status] += 1

    # --- start condition --------------------------------------------------------------
    def connected(self) -> bool:
        if self.pub_js.get_subscription_count() < self.min_state_subs:
            return False
        if self.pub_clock is not None and self.pub_clock.get_subscription_count() < self.min_clock_subs:
            return False
        pubs = [*self.pub_p.values(), self.pub_status] + ([self.pub_tq] if self.pub_tq else [])
        return all(p.get_subscription_count() >= self.min_topic_subs for p in pubs)

    def wait_for_graph(self) -> bool:
        deadline = time.monotonic() + self.start_timeout
        while rclpy.ok() and not self.connected():
            if time.monotonic() > deadline:
                self.failure = (f'graph not connected after {self.start_timeout:.0f} s: '
                                f'joint_states has {self.pub_js.get_subscription_count()} '
                                f'subscribers (needs {self.min_state_subs})')
                return False
            self.spinner.spin_once(0.05)
        return True

    # --- loops ------------------------------------------------------------------------
    def n_periods(self) -> int | None:
        return int(round(self.duration * self.rate)) if self.duration > 0 else None

    def run_lockstep(self) -> None:
        n = self.n_periods()
        status_every = max(1, int(round(self.status_period * self.rate)))
        poll = min(self.lockstep_timeout, 0.002)
        progress_every = status_every * max(1, int(round(1.0 / self.status_period)))
        while rclpy.ok() and (n is None or self.k < n):
            t_ns = self.k * self.period_ns
            self.expect_ns = t_ns
            self.publish_measurement(t_ns)
            if self.k % status_every == 0:
                self.publish_status(t_ns)
                if self.k % progress_every == 0:
                    self.get_logger().info(f'progress t={t_ns / 1e9:.1f}')
            timeout = poll if self.supervisor.tripped else self.lockstep_timeout
            deadline = time.monotonic() + timeout
            while t_ns not in self.pending:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self.spinner.spin_once(remaining)
            values = self.pending.pop(t_ns, None)
            for stale in [s for s in self.pending if s < t_ns]:
                del self.pending[stale]
            command = self.supervisor.command_for_period(t_ns / 1e9, values)
            self.adapter.step(t_ns / 1e9, command)
            self.k += 1
            if not self.adapter.finite():
                self.failure = f'model state became non-finite at t={t_ns/1e9:.4f} s'
                return

    def run_realtime(self) -> None:
        n = self.n_periods()
        period = self.period_ns / 1e9
        status_every = max(1, int(round(self.status_period * self.rate)))
        ages = self.rt['command_age_s']
        last_ns = None
        next_t = time.perf_counter()
        while rclpy.ok() and (n is None or self.k < n):
            next_t += period
            while True:
                remaining = next_t - time.perf_counter()
                if remaining <= 0:
                    break
                self.spinner.spin_once(remaining)
            lateness = time.perf_counter() - next_t
            if lateness > period:
                self.rt['deadline_misses'] += 1
                self.rt['max_lateness_s'] = max(self.rt['max_lateness_s'], lateness)
                if lateness > 10 * period:   # far behind: re-anchor instead of bursting
                    next_t = time.perf_counter()
            now_ns = self.get_clock().now().nanoseconds
            # integrate the time that really passed (capped), so the stamps and the physics
            # agree even when a tick is late
            elapsed = period if last_ns is None else min(10 * period, (now_ns - last_ns) / 1e9)
            last_ns = now_ns
            values = None
            if self.new_command and self.latest is not None:
                values = self.latest[1]
                ages.append((now_ns - self.latest[0]) / 1e9)
                self.new_command = False
            command = self.supervisor.command_for_period(self.k * period, values)
            self.adapter.step(self.k * period, command, elapsed)
            self.k += 1
            self.publish_measurement(now_ns)
            if self.k % status_every == 0:
                self.publish_status(now_ns)
                if self.k % max(1, int(round(self.rate))) == 0:
                    self.get_logger().info(f'progress t={self.k * period:.1f}')
            if not self.adapter.finite():
                self.failure = f'model state became non-finite at period {self.k}'
                return

    def wait_for_acks(self, timeout_s: float = 5.0) -> bool:
        """Before exiting, wait (at most ``timeout_s``) until every reliable subscriber has
        acknowledged what was published: a slow recorder would otherwise lose the samples
        still in flight when this process (and its DDS writers) goes away."""
        from rclpy.duration import Duration
        deadline = time.monotonic() + timeout_s
        pubs = [self.pub_clock, self.pub_js, *self.pub_p.values(), self.pub_tq, self.pub_status]
        ok = True
        for pub in pubs:
            if pub is None:
                continue
            left = deadline - time.monotonic()
            ok = pub.wait_for_all_acked(Duration(nanoseconds=int(max(0.0, left) * 1e9))) and ok
        return ok

    # --- summary ----------------------------------------------------------------------
    def summary(self) -> dict:
        r = self.supervisor.report
        ages = sorted(self.rt['command_age_s'])
        rt = {'deadline_misses': self.rt['deadline_misses'],
              'max_lateness_s': self.rt['max_lateness_s']}
        if ages:
            rt.update(command_age_mean_s=sum(ages) / len(ages),
                      command_age_p99_s=ages[min(len(ages) - 1, int(0.99 * len(ages)))],
                      command_age_max_s=ages[-1])
        return {
            'machine': self.machine, 'mode': self.mode, 'control_rate_hz': self.rate,
            'periods': self.k, 'simulated_s': self.k * self.period_ns / 1e9,
            'wall_s': self.wall_s,
            'finished': self.finished, 'failure': self.failure,
            'published': dict(self.counts),
            'supervisor': {'rejected_nonfinite': r.rejected_nonfinite, 'clamped': r.clamped,
                           'wrong_length': r.wrong_length, 'missed_periods': r.missed_periods,
                           'watchdog_trips': r.watchdog_trips, 'events': r.events,
                           'watchdog_periods': self.watchdog_periods},
            'late_commands': self.late_commands,
            'malformed_commands': self.malformed_commands,
            'controllers': self.sources,
            'realtime': rt if self.mode == 'realtime' else None,
            'final_state': self.adapter.true_state(),
        }

    def write_summary(self) -> None:
        if not self.summary_path:
            return
        tmp = self.summary_path + '.tmp'
        with open(tmp, 'w') as f:
            json.dump(self.summary(), f, indent=1)
        os.replace(tmp, self.summary_path)


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv if argv is not None else sys.argv, signal_handler_options=None)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    node = None
    code = EXIT_OK
    try:
        node = PlantNode()
        log = node.get_logger()
        log.info(f'{node.machine} plant, {node.mode} at {node.rate:g} Hz, '
                 f'duration {node.duration:g} s; waiting for the graph')
        if not node.wait_for_graph():
            log.error(node.failure)
            code = EXIT_NOT_CONNECTED
        else:
            log.info('graph connected; time starts')
            t0 = time.perf_counter()
            (node.run_lockstep if node.mode == 'lockstep' else node.run_realtime)()
            wall = node.wall_s = time.perf_counter() - t0
            if node.failure:
                log.error(node.failure)
                code = EXIT_FAILED
            else:
                node.finished = True
                node.publish_status(node.k * node.period_ns, 'finished')
                log.info(f'finished {node.k} periods in {wall:.2f} s wall '
                         f'({node.k / max(wall, 1e-9):.0f} periods/s)')
                if not node.wait_for_acks():
                    log.warning('not every subscriber acknowledged the last messages')
    except ParameterError as exc:
        print(f'plant_node: bad parameters: {exc}', file=sys.stderr)
        code = EXIT_BAD_PARAMS
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None:
            node.failure = node.failure or 'interrupted'
    finally:
        if node is not None:
            node.write_summary()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
