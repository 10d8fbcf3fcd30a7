"""Plant node: simulates one machine and publishes what its sensors measure.

Thin ROS adapter around a machine adapter (:mod:`hydro_plants.machines`), the command
supervisor and the realtime schedule (:mod:`hydro_plants.supervision`). Two modes:

* ``lockstep`` (default): the node owns simulation time. Each control period it publishes
  ``/clock``, the joint state, pressures and joint torque stamped with simulation time, then
  waits (at most ``lockstep_timeout`` wall seconds) until every command channel has an
  answer for that stamp before it integrates the period. ``duration`` is simulated seconds
  (``duration`` x ``control_rate`` periods). Period 0 waits for its answers up to
  ``start_timeout`` instead while a command publisher is matched: the first answer of a loop
  that just connected may take longer (first messages on new endpoints, a control law's
  first call). A command stamped with a period the plant has passed is late (counted,
  ignored); one stamped with a period it has not published yet (a future stamp) is stale
  (counted, an event, ignored). Same seed, same recording.
* ``realtime``: a wall-clock loop at the control rate (:class:`~hydro_plants.supervision.
  RealtimeSchedule`); ``duration`` is wall-clock seconds: the run ends at the first tick at
  least ``duration`` s after time started. Each tick integrates the real time elapsed since
  the previous one (at most 10 periods), so simulated time follows wall time; a tick more
  than one period late is a deadline miss and the slots it passed are skipped (not made up).
  The latest value of each channel is held. A command whose stamp is older than the watchdog
  window (``watchdog_periods`` periods: a zero or far-stale stamp) or more than one period in
  the future is stale: counted, recorded as an event, not integrated and not part of the
  command-age statistics.

Commands by channel (:class:`~hydro_plants.supervision.CommandChannels`): a command's
``name`` lists the channels it commands (a subset of the machine's command channels, any
order), ``position`` their values in that order; no names and one value per channel is every
channel in the interface's order (what ``ros2 topic pub`` sends). Several controllers may
share a machine, each commanding its own channels (one per hoist of a double-lift crane): the
plant merges the messages of a stamp channel by channel, the first answer of a channel wins,
a later answer of a channel already answered is a duplicate (``duplicate_commands``, not
applied). A message naming an unknown channel, a channel twice, or with names and values of
different lengths is rejected on arrival (``wrong_length``, an event with the reason) and
answers no channel. A period in which only some channels were answered by the lockstep
timeout (realtime: since the previous tick) is applied with the missing channels holding
their last value and counts as missed (``partial_periods``; the supervisor's rule, see
:mod:`hydro_plants.supervision`): the watchdog then puts every channel in neutral as usual.

Torque: one ``WrenchStamped`` per torque frame (``wrench.torque.z``), on
``<ns>/joint_torque`` when the machine has one torque frame, on ``<ns>/joint_torque/<frame>``
each when it has several (:attr:`~hydro_msgs_py.interfaces.MachineInterface.torque_topics`).

Stamps: everything the plant emits -- measurements, ``plant/status`` (also the final one) and
the ``t`` of its supervision events -- is on one time line: simulation time in lockstep, the
wall clock (ROS system time) in realtime; an event's ``t`` is the stamp of the period it
happened in.

Each rejected, clamped or stale command and each watchdog trip is logged as a warning: the
first 5 of each kind, then every 1000th, with the running count.

Before time starts it waits until the graph is connected (``min_*_subscribers``). At the end
(``duration``), on SIGINT/SIGTERM or on failure it writes ``summary_path`` (JSON: message
counts per topic, supervision counters and events, realtime statistics). Parameters are read
at start-up (``ros2 param get/list/dump`` work; changes are refused); a bad one is a one-line
error naming it and what it allows (exit 2).

Run: ``ros2 run hydro_plants plant_node --ros-args -r __ns:=/crane -p params_file:=my.yaml``
or ``python -m hydro_plants.plant_node --ros-args -p machine:=MACHINE -p duration:=10.0``
(``machine``: an installed machine plug-in; by default the one whose namespace the node runs
in).
"""
from __future__ import annotations

import json
import os
import sys
import time
from typing import Any
from collections import Counter

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, JointState

from hydro_msgs_py import cdr, convert, lifecycle, node_params, qos
from hydro_msgs_py.interfaces import default_control_rate
from hydro_msgs_py.node_params import (Param, StartupParameterError, bad_parameter, boolean,
                                       integer, machine_parameter, number, one_line,
                                       read_parameters, text)
from hydro_msgs_py.spin import LeanSpinner
from hydro_plants.loads import make_load
from hydro_plants.machines import make_adapter
from hydro_plants.paramfile import ParameterError
from hydro_plants.supervision import (ChannelMerge, CommandChannels, CommandSupervisor,
                                      RealtimeSchedule, worth_logging)

EXIT_OK, EXIT_FAILED, EXIT_BAD_PARAMS, EXIT_NOT_CONNECTED = 0, 1, 2, 3
WARN_FIRST, WARN_EVERY = 5, 1000
MAX_STEP_PERIODS = 10


def plant_parameters(namespace: str = '') -> dict[str, Param]:
    """The plant's parameters, in the order they are read."""
    return {
        'machine': machine_parameter(namespace, 'machine model'),
        'mode': Param('lockstep', text(qos.MODES),
                      'lockstep: the plant owns simulation time and waits for each command; '
                      'realtime: a wall-clock loop, the latest command held'),
        'control_rate': Param(lambda v: default_control_rate(v['machine']),
                              number(positive=True, unit='Hz'),
                              "control rate, Hz (default: the machine's)"),
        'duration': Param(10.0, number(minimum=0, unit='seconds', note='0 = until stopped'),
                          'run length: simulated seconds in lockstep, wall-clock seconds in '
                          'realtime (the run ends at the first tick that long after time '
                          'started); 0 = until stopped'),
        'seed': Param(0, integer(0), 'seed of the sensor noise'),
        'params_file': Param('', text(note='a plant parameter file; empty = the packaged one'),
                             'plant parameter file (YAML)'),
        'preset': Param('', text(note="a preset of the parameter file, e.g. 'perturbed'"),
                        'configuration preset of the parameter file'),
        'load': Param('', text(note="e.g. 'step:torque=-3000,start=4'; empty = none"),
                      'external load on the joint'),
        'sensor_noise': Param(True, boolean(), 'noisy pressure transducers'),
        'watchdog_periods': Param(10, integer(1), 'periods without a valid command before '
                                  'the valve goes neutral; also the oldest command age (in '
                                  'periods) accepted in realtime'),
        'lockstep_timeout': Param(0.5, number(positive=True, unit='seconds'),
                                  'lockstep: longest wall-time wait for the command of a period'),
        'start_gate': Param('', text(note='a topic name; empty = none'),
                            'a topic (std_msgs/msg/Empty, transient local) the plant subscribes '
                            'to once its graph is connected and whose first message starts '
                            'its time: several machines started together'),
        'ack_timeout': Param(5.0, number(positive=True, unit='seconds'),
                             'at the end, longest wait for every reliable subscriber (the '
                             'recorder) to acknowledge the last messages'),
        'start_timeout': Param(60.0, number(positive=True, unit='seconds'),
                               'longest wait for the graph to connect (and, in lockstep, for '
                               'the answer to period 0)'),
        'min_state_subscribers': Param(1, integer(0), 'joint-state subscribers needed before '
                                       'time starts'),
        'min_clock_subscribers': Param(0, integer(0), '/clock subscribers needed before time '
                                       'starts (lockstep)'),
        'min_topic_subscribers': Param(0, integer(0), 'subscribers of every other output '
                                       'needed before time starts'),
        'required_subscriber': Param('', text(note="a node name, e.g. 'hydro_recorder'; "
                                              'empty = none'),
                                     'a node that must subscribe to every output before time '
                                     'starts (the recorder: counts alone cannot tell its '
                                     'subscription from a controller\'s)'),
        'status_period': Param(0.1, number(positive=True, unit='seconds'),
                               'period of plant/status, s'),
        'summary_path': Param('', text(note='a file path; empty = none'),
                              'where the JSON summary is written at the end'),
    }


class PlantNode(Node):
    """ROS adapter of a simulated machine."""

    def __init__(self) -> None:
        super().__init__('plant', start_parameter_services=False)
        v = read_parameters(self, plant_parameters(self.get_namespace()))
        self.machine, self.mode = v['machine'], v['mode']
        self.rate, self.duration, self.seed = v['control_rate'], v['duration'], v['seed']
        self.watchdog_periods = v['watchdog_periods']
        self.lockstep_timeout, self.start_timeout = v['lockstep_timeout'], v['start_timeout']
        self.ack_timeout = v['ack_timeout']
        self.start_gate = v['start_gate']
        self.min_state_subs = v['min_state_subscribers']
        self.min_clock_subs = v['min_clock_subscribers']
        self.min_topic_subs = v['min_topic_subscribers']
        self.required_subscriber = v['required_subscriber']
        self.summary_path, self.status_period = v['summary_path'], v['status_period']
        self.period_ns = int(round(1e9 / self.rate))
        if self.period_ns < 1:
            raise bad_parameter('control_rate', v['control_rate'], 'a rate of at most 1e9 Hz')
        try:   # checked here so that a bad spec names the parameter
            make_load(v['load'] or None)
        except (ValueError, TypeError) as exc:
            raise StartupParameterError(one_line(f"bad parameter 'load': {exc}")) from None
        kwargs = dict(params_file=v['params_file'], preset=v['preset'],
                      control_period=self.period_ns / 1e9, seed=self.seed,
                      load=v['load'] or None, sensor_noise=v['sensor_noise'])
        self.adapter = make_adapter(self.machine, **kwargs)
        self._warm_up(kwargs)
        lo, hi = self.adapter.command_range
        # topics under the node's namespace when it runs in one (a second machine, /crane2)
        mi = self.mi = self.adapter.interface.in_namespace(self.get_namespace())
        self.supervisor = CommandSupervisor(len(mi.commands), lo, hi, self.adapter.neutral,
                                            self.watchdog_periods, period=self.period_ns / 1e9,
                                            on_event=self._on_supervision_event,
                                            channels=mi.commands)
        self.channels = CommandChannels(mi.commands)
        dq, pq = qos.data_qos(self.mode), qos.data_qos(self.mode, publisher=True)
        self.pub_clock = self.create_publisher(Clock, mi.clock, qos.clock_qos(self.mode, True)) \
            if self.mode == 'lockstep' else None
        # as remapped (-r /clock:=/crane2/clock: the clock of one machine among several)
        self.clock_topic = self.pub_clock.topic_name if self.pub_clock is not None else mi.clock
        self.pub_js = self.create_publisher(JointState, mi.joint_states, pq)
        self.pub_p = {n: self.create_publisher(FluidPressure, mi.pressure(n), pq)
                      for n in mi.pressures}
        self.pub_tq = [self.create_publisher(WrenchStamped, topic, pq)
                       for topic in mi.torque_topics]
        self.pub_status = self.create_publisher(DiagnosticArray, mi.plant_status,
                                                qos.status_qos())
        # hot path: commands taken as raw CDR and measurements published as CDR bytes
        # (hydro_msgs_py.cdr; the same standard messages on the wire)
        self.sub_cmd = self.create_subscription(JointState, mi.command, self._on_command, dq,
                                                raw=True)
        self.counts: Counter = Counter()
        self.sources: dict[str, dict] = {}
        # lockstep: the command of expect_ns, channel by channel
        self.answer = ChannelMerge(len(mi.commands))
        # realtime: the latest (stamp, value) of each channel and whether it is new since the
        # last tick
        self.latest: list[tuple[int, float] | None] = [None] * len(mi.commands)
        self.fresh = [False] * len(mi.commands)
        self.new_command = False
        self.late_commands = 0
        self.duplicate_commands = 0
        self.malformed_commands = 0
        self.expect_ns = -1          # lockstep: the period waited for (-1: time not started)
        self.tick_ns: int | None = None   # realtime: the stamp of the last tick
        self.time_origin_ns: int | None = None   # stamp of the first measurement (run time 0)
        self.k = 0
        self.sim_s = 0.0             # realtime: simulated seconds (the elapsed time integrated)
        self.first_answer_s: float | None = None
        self.finished = False
        self.failure = ''
        self.wall_s = 0.0
        self.rt: dict[str, Any] = {'deadline_misses': 0, 'max_lateness_s': 0.0,
                                   'skipped_slots': 0, 'command_age_s': []}
        self._enc_clock = cdr.ClockEncoder()
        self._enc_js = cdr.JointStateEncoder('', mi.joints)
        self._enc_p = [(self.pub_p[n], cdr.FluidPressureEncoder(n), n, mi.pressure(n))
                       for n in mi.pressures]
        self._enc_tq = [(pub, cdr.WrenchStampedEncoder(frame), j, topic)
                        for j, (pub, frame, topic) in enumerate(zip(
                            self.pub_tq, mi.torque_frames, mi.torque_topics))]
        self.spinner = LeanSpinner(self)

    def _warm_up(self, kwargs: dict) -> None:
        """Step a throw-away copy of the model once in each way the loop will, so that the
        kernels' first calls (loading or compiling them) happen before time starts."""
        warm = make_adapter(self.machine, **kwargs)
        neutral = [warm.neutral] * len(warm.interface.commands)
        warm.measure(0)
        warm.step(0.0, neutral)
        warm.step(0.0, neutral, 1.5 * self.period_ns / 1e9)

    # --- supervision events -------------------------------------------------------------
    def _on_supervision_event(self, e: dict, count: int) -> None:
        kind = e['event']
        if not worth_logging(count, WARN_FIRST, WARN_EVERY):
            return
        what = {
            'rejected_nonfinite': lambda: f"rejected a non-finite command {e.get('values')} "
                                          '(the last valid command is held)',
            'wrong_length': lambda: (f"rejected a command: {e['reason']}" if 'reason' in e
                                     else f"rejected a command of {e.get('length')} values "
                                          f'(expects {self.supervisor.n})'),
            'partial_command': lambda: f"no answer of channel(s) {', '.join(e['missing'])} "
                                       '(held; a missed period)',
            'clamped': lambda: f"clamped an out-of-range command {e.get('values')} to "
                               f'[{self.supervisor.low:g}, {self.supervisor.high:g}]',
            'stale_command': lambda: f"ignored a command stamped {e.get('stamp'):.6f} s "
                                     f"({e.get('reason')}"
                                     + (f", age {e['age_s']:.6f} s" if 'age_s' in e else '')
                                     + ')',
            'watchdog_tripped': lambda: f"watchdog: {e.get('missed_periods')} periods without a "
                                        'valid command, valve neutral',
            'watchdog_recovered': lambda: 'watchdog: valid commands again',
        }.get(kind, lambda: kind)()
        text = f"{what} at t={e['t']:.6f} s ({kind} #{count})"
        if kind == 'watchdog_recovered':   # (rclpy: one severity per call site)
            self.get_logger().info(text)
        else:
            self.get_logger().warning(text)

    # --- inputs -----------------------------------------------------------------------
    def _on_command(self, buf: bytes) -> None:
        try:
            msg = cdr.decode_joint_state(buf)
        except cdr.CdrError as exc:
            self.malformed_commands += 1
            if worth_logging(self.malformed_commands, WARN_FIRST, WARN_EVERY):
                self.get_logger().warning(f'ignoring a malformed command message: {exc} '
                                          f'(#{self.malformed_commands})')
            return
        stamp = msg.stamp_ns
        values = msg.position
        names = msg.name
        src = msg.frame_id or '?'
        info = self.sources.get(src)
        if info is None:
            info = self.sources[src] = {'first_stamp_s': stamp / 1e9, 'count': 0}
            self.get_logger().info(f'commands from controller {src!r} start at '
                                   f't={stamp/1e9:.3f} s')
        info['count'] += 1
        info['last_stamp_s'] = stamp / 1e9
        if self.mode == 'lockstep':
            if stamp == self.expect_ns:
                which = self._channels_of(stamp, names, values)
                # the first answer of each channel wins
                if which is not None and self.answer.add(which, values):
                    self.duplicate_commands += 1
            elif stamp < self.expect_ns:
                self.late_commands += 1
            else:   # a period not published yet: answers no measurement
                self.supervisor.reject_stamp(max(self.expect_ns, 0) / 1e9, stamp / 1e9,
                                             'future')
        else:
            now_ns = self.get_clock().now().nanoseconds
            t_ns = self.tick_ns if self.tick_ns is not None else now_ns
            if not self.supervisor.admit(t_ns / 1e9, stamp / 1e9, now_ns / 1e9):
                return
            which = self._channels_of(t_ns, names, values)
            if which is None:
                return
            # validated on arrival: the loop holds only the latest command, so a rejected or
            # clamped one overwritten before the next tick is still counted (exact counts)
            valid = self.supervisor.validate_values(t_ns / 1e9, values)
            if valid is not None:
                for i, v in zip(which, valid):
                    self.latest[i] = (stamp, v)
                    self.fresh[i] = True
                self.new_command = True

    def _channels_of(self, t_ns: int, names: list[str], values: list[float]
                     ) -> tuple[int, ...] | None:
        """The channels a command message commands, or None (counted, an event at ``t_ns``)
        when its names do not fit the machine's channels."""
        which = self.channels.resolve(names, len(values))
        if isinstance(which, str):
            self.supervisor.reject_channels(max(t_ns, 0) / 1e9, which, names, len(values))
            return None
        return which

    # --- outputs ----------------------------------------------------------------------
    def publish_measurement(self, stamp_ns: int) -> None:
        if self.time_origin_ns is None:
            self.time_origin_ns = stamp_ns
        m = self.adapter.measure(stamp_ns)
        counts = self.counts
        if self.pub_clock is not None:
            self.pub_clock.publish(self._enc_clock.encode(stamp_ns))
            counts[self.clock_topic] += 1
        self.pub_js.publish(self._enc_js.encode(stamp_ns, m.position, m.velocity, m.effort))
        counts[self.mi.joint_states] += 1
        for pub, enc, name, topic in self._enc_p:
            pub.publish(enc.encode(stamp_ns, m.pressures[name]))
            counts[topic] += 1
        for pub, tq_enc, j, topic in self._enc_tq:
            pub.publish(tq_enc.encode(stamp_ns, torque=(0.0, 0.0, m.torque[j])))
            counts[topic] += 1

    def stamp_now(self) -> int:
        """The stamp of "now" on the plant's time line: the current period's start in
        lockstep, the wall clock in realtime."""
        if self.mode == 'lockstep':
            return self.k * self.period_ns
        return self.get_clock().now().nanoseconds

    def publish_status(self, stamp_ns: int, message: str = 'running') -> None:
        r = self.supervisor.report
        level = 1 if self.supervisor.tripped else 0
        msg = convert.status_msg(stamp_ns, f'{self.machine}/plant', message, {
            'mode': self.mode, 'period': self.k, 'watchdog_tripped': self.supervisor.tripped,
            'missed_periods': r.missed_periods, 'rejected_nonfinite': r.rejected_nonfinite,
            'clamped': r.clamped, 'stale_commands': r.stale,
            'deadline_misses': self.rt['deadline_misses'],
            # run time 0 on the stamps' time line: a controller that joins a realtime run
            # learns from it what "activate_at" means
            'time_origin_ns': self.time_origin_ns if self.time_origin_ns is not None else ''},
            level=level)
        self.pub_status.publish(msg)
        self.counts[self.mi.plant_status] += 1

    # --- start condition --------------------------------------------------------------
    def connected(self) -> bool:
        if self.pub_js.get_subscription_count() < self.min_state_subs:
            return False
        if (self.pub_clock is not None
                and self.pub_clock.get_subscription_count() < self.min_clock_subs):
            return False
        pubs = [*self.pub_p.values(), self.pub_status, *self.pub_tq]
        if not all(p.get_subscription_count() >= self.min_topic_subs for p in pubs):
            return False
        if self.required_subscriber:
            # e.g. a pressure the controller subscribes to meets its count before the recorder
            # has matched it: the first samples would then never reach the recording
            outputs = [self.pub_js, *pubs] + ([self.pub_clock] if self.pub_clock else [])
            for pub in outputs:
                infos = self.get_subscriptions_info_by_topic(pub.topic_name)
                if not any(i.node_name == self.required_subscriber for i in infos):
                    return False
        return True

    def wait_for_graph(self) -> bool:
        deadline = time.monotonic() + self.start_timeout
        while rclpy.ok() and not self.connected():
            if time.monotonic() > deadline:
                self.failure = (f'graph not connected after {self.start_timeout:.0f} s: '
                                f'joint_states has {self.pub_js.get_subscription_count()} '
                                f'subscribers (needs {self.min_state_subs})')
                return False
            self.spinner.spin_once(0.05)
        return self.wait_for_gate(deadline)

    def wait_for_gate(self, deadline: float) -> bool:
        """With ``start_gate``: subscribe to it now (the subscription tells whoever opens the
        gate that this plant is ready) and wait for its first message."""
        if not self.start_gate:
            return True
        from std_msgs.msg import Empty
        opened: list[bool] = []
        self.create_subscription(Empty, self.start_gate, lambda _msg: opened.append(True),
                                 qos.latched_qos())
        self.get_logger().info(f'connected; waiting for the start gate {self.start_gate}')
        while rclpy.ok() and not opened:
            if time.monotonic() > deadline:
                self.failure = (f'the start gate {self.start_gate} was not opened within '
                                f'{self.start_timeout:.0f} s')
                return False
            self.spinner.spin_once(0.05)
        return bool(opened)

    # --- loops ------------------------------------------------------------------------
    def n_periods(self) -> int | None:
        return int(round(self.duration * self.rate)) if self.duration > 0 else None

    def _wait_for_answer(self, timeout: float, start_up: bool) -> None:
        """Spin until every channel of the command of ``expect_ns`` arrived or ``timeout`` s
        passed; with ``start_up`` (period 0) on, up to ``start_timeout`` while a command
        publisher is matched."""
        t0 = time.monotonic()
        deadline = t0 + timeout
        longest = t0 + self.start_timeout
        answer = self.answer
        while not answer.complete:
            now = time.monotonic()
            if now < deadline:
                wait = deadline - now
            elif start_up and now < longest and self.sub_cmd.get_publisher_count() > 0:
                wait = min(0.05, longest - now)
            else:
                return
            self.spinner.spin_once(wait)
        if start_up:
            self.first_answer_s = time.monotonic() - t0
            if self.first_answer_s > timeout:
                self.get_logger().info(f'period 0 answered after {self.first_answer_s:.3f} s '
                                       '(the loop starting up)')

    def run_lockstep(self) -> None:
        n = self.n_periods()
        status_every = max(1, int(round(self.status_period * self.rate)))
        poll = min(self.lockstep_timeout, 0.002)
        answer_s = 0.0     # the loop's answer time (exponential mean over ~20 answered periods)
        progress_every = status_every * max(1, int(round(1.0 / self.status_period)))
        while rclpy.ok() and (n is None or self.k < n):
            t_ns = self.k * self.period_ns
            self.expect_ns = t_ns
            self.answer.reset()
            self.publish_measurement(t_ns)
            if self.k % status_every == 0:
                self.publish_status(t_ns)
                if self.k % progress_every == 0:
                    self.get_logger().info(f'progress t={t_ns / 1e9:.1f}')
            # tripped (no controller answering): a short wait, so that a dead controller does
            # not hold every period for the full timeout; but never shorter than a few of the
            # loop's recent answer times, so that a controller behind a slow link (or one that
            # recovers) is still waited for and the watchdog can recover
            timeout = (min(self.lockstep_timeout, max(poll, 3.0 * answer_s))
                       if self.supervisor.tripped else self.lockstep_timeout)
            t_wait = time.monotonic()
            self._wait_for_answer(timeout, start_up=self.k == 0)
            if self.answer.complete and self.k > 0:
                answer_s += 0.05 * (time.monotonic() - t_wait - answer_s)
            values = self.answer.command()      # None entries: channels not answered
            self.answer.reset()
            command = self.supervisor.command_for_period(t_ns / 1e9, values)
            self.adapter.step(t_ns / 1e9, command)
            self.k += 1
            if not self.adapter.finite():
                self.failure = f'model state became non-finite at t={t_ns/1e9:.4f} s'
                return

    def run_realtime(self) -> None:
        period = self.period_ns / 1e9
        status_every = max(1, int(round(self.status_period * self.rate)))
        ages = self.rt['command_age_s']
        sched = RealtimeSchedule(period, self.duration, time.perf_counter(), MAX_STEP_PERIODS)
        next_progress = 0.0
        while rclpy.ok():
            while True:
                remaining = sched.due - time.perf_counter()
                if remaining <= 0:
                    break
                self.spinner.spin_once(remaining)
            tick = sched.tick(time.perf_counter())
            if tick.late:
                self.rt['deadline_misses'] += 1
                self.rt['max_lateness_s'] = max(self.rt['max_lateness_s'], tick.lateness)
            self.rt['skipped_slots'] += tick.skipped
            now_ns = self.get_clock().now().nanoseconds
            self.tick_ns = now_ns
            t = now_ns / 1e9
            fresh = self._fresh_command(t) if self.new_command else None
            values = None
            if fresh is not None:
                values, oldest = fresh
                ages.append((now_ns - oldest) / 1e9)
            command = self.supervisor.command_for_period(t, values)
            # integrate the time that really passed (capped), so the stamps and the physics
            # agree even when a tick is late
            self.adapter.step(self.sim_s, command, tick.elapsed)
            self.sim_s += tick.elapsed
            self.k += 1
            self.publish_measurement(now_ns)
            if self.k % status_every == 0:
                self.publish_status(now_ns)
            if self.sim_s >= next_progress:
                self.get_logger().info(f'progress t={self.sim_s:.1f}')
                next_progress += 1.0
            if not self.adapter.finite():
                self.failure = f'model state became non-finite at period {self.k}'
                return
            if tick.done:
                return

    def _fresh_command(self, t: float) -> tuple[list[float | None], int] | None:
        """Realtime: the channels commanded since the previous tick (None where a channel got
        nothing new, or its command is no longer admitted at ``t``) and the oldest stamp of
        them; None when there is none."""
        self.new_command = False
        values: list[float | None] = [None] * len(self.fresh)
        admitted: dict[int, bool] = {}
        oldest: int | None = None
        for i, entry in enumerate(self.latest):
            if not self.fresh[i] or entry is None:
                continue
            self.fresh[i] = False
            stamp, value = entry
            ok = admitted.get(stamp)
            if ok is None:      # one admission per message (stamp), as for a whole command
                ok = admitted[stamp] = self.supervisor.admit(t, stamp / 1e9, t)
            if ok:
                values[i] = value
                oldest = stamp if oldest is None else min(oldest, stamp)
        return None if oldest is None else (values, oldest)

    def wait_for_acks(self, timeout_s: float) -> bool:
        """Before exiting, wait (at most ``timeout_s``, the ``ack_timeout`` parameter) until
        every reliable subscriber has acknowledged what was published: a slow recorder would
        otherwise lose the samples still in flight when this process (and its DDS writers)
        goes away."""
        from rclpy.duration import Duration
        deadline = time.monotonic() + timeout_s
        pubs = [self.pub_clock, self.pub_js, *self.pub_p.values(), *self.pub_tq, self.pub_status]
        ok = True
        for pub in pubs:
            if pub is None:
                continue
            left = deadline - time.monotonic()
            ok = pub.wait_for_all_acked(Duration(nanoseconds=int(max(0.0, left) * 1e9))) and ok
        return ok

    # --- summary ----------------------------------------------------------------------
    def simulated_s(self) -> float:
        return self.k * self.period_ns / 1e9 if self.mode == 'lockstep' else self.sim_s

    def summary(self) -> dict:
        ages = sorted(self.rt['command_age_s'])
        rt = {k: v for k, v in self.rt.items() if k != 'command_age_s'}
        if ages:
            rt.update(command_age_mean_s=sum(ages) / len(ages),
                      command_age_p50_s=ages[len(ages) // 2],
                      command_age_p99_s=ages[min(len(ages) - 1, int(0.99 * len(ages)))],
                      command_age_max_s=ages[-1])
        return {
            'machine': self.machine, 'mode': self.mode, 'control_rate_hz': self.rate,
            'duration_s': self.duration,
            'duration_clock': 'simulated' if self.mode == 'lockstep' else 'wall',
            'watchdog_periods': self.watchdog_periods,
            'periods': self.k, 'simulated_s': self.simulated_s(),
            'wall_s': self.wall_s,
            'finished': self.finished, 'failure': self.failure,
            'published': dict(self.counts),
            'supervisor': self.supervisor.summary(),
            'late_commands': self.late_commands,
            'duplicate_commands': self.duplicate_commands,
            'malformed_commands': self.malformed_commands,
            'first_answer_s': self.first_answer_s,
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
    node = None
    code = EXIT_OK
    try:
        lifecycle.init(argv if argv is not None else sys.argv)
        node = PlantNode()
        log = node.get_logger()
        clock = 'simulated' if node.mode == 'lockstep' else 'wall'
        log.info(f'{node.machine} plant, {node.mode} at {node.rate:g} Hz, '
                 f'duration {node.duration:g} s {clock}; waiting for the graph')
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
                node.publish_status(node.stamp_now(), 'finished')
                log.info(f'finished {node.k} periods in {wall:.2f} s wall '
                         f'({node.k / max(wall, 1e-9):.0f} periods/s, '
                         f'{node.simulated_s():.3f} s simulated)')
                if not node.wait_for_acks(node.ack_timeout):
                    log.warning('not every subscriber acknowledged the last messages')
    except node_params.startup_errors() as exc:
        print(f'plant_node: {node_params.startup_error_text(exc)}', file=sys.stderr)
        code = EXIT_BAD_PARAMS
    except (ParameterError, ValueError, KeyError, OSError) as exc:
        if node is not None:     # not a start-up error: report it as a failure
            raise
        print(f'plant_node: bad parameters: {one_line(exc)}', file=sys.stderr)
        code = EXIT_BAD_PARAMS
    except (KeyboardInterrupt, ExternalShutdownException):
        if node is not None:
            node.failure = node.failure or 'interrupted'
            node.get_logger().info(f'interrupted after {node.k} periods')
    finally:
        if node is not None:
            node.write_summary()
        lifecycle.shutdown(node)
    return code


if __name__ == '__main__':
    sys.exit(main())
