"""The scenario's own view of the run's ROS graph: run progress from the plant's status topic,
and whether a domain is already in use on the network.

A scenario that runs nodes on other hosts cannot read their state from local files: the plant
may be on this computer and the controller on another, or the other way round. So the
scenario joins the run's domain with one small participant of its own (its own rclpy context,
its own executor thread), subscribes to ``<namespace>/plant/status`` (the plant's
``diagnostic_msgs/DiagnosticArray``, 10 Hz) and takes the run time from it, on whatever host
the plant runs. The same participant, before any
node starts, tells whether other ROS nodes are already on the domain: with discovery beyond
this host a local lock file cannot know about another computer's runs, the network can.
"""
from __future__ import annotations

import os
import threading
import time
from typing import Any

# the discovery settings rclpy reads from the environment when its context is made
_DDS_VARS = ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS', 'FASTDDS_BUILTIN_TRANSPORTS',
             'RMW_IMPLEMENTATION', 'ROS_LOCALHOST_ONLY')
NS = 1_000_000_000


def status_time(stamp_ns: int, values: dict[str, str]) -> float | None:
    """Run time (s) of a plant status: its stamp on the run's time line (lockstep stamps are
    simulated time from 0; realtime stamps are wall clock, 0 at ``time_origin_ns``)."""
    if values.get('mode') == 'realtime':
        origin = values.get('time_origin_ns', '')
        if not origin:
            return None
        try:
            return (stamp_ns - int(origin)) / NS
        except ValueError:
            return None
    return stamp_ns / NS


class GraphMonitor:
    """One rclpy participant of the scenario on the run's domain (see the module).

    ``env``: the run's environment (``ROS_DOMAIN_ID`` and the discovery settings of
    :func:`hydro_scenarios.orchestration.ros_env`); the process environment is left as it was.
    """

    def __init__(self, env: dict[str, str]) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        saved = {k: os.environ.get(k) for k in _DDS_VARS}
        try:
            for k in _DDS_VARS:
                if env.get(k):
                    os.environ[k] = env[k]
                else:
                    os.environ.pop(k, None)
            from rclpy.signals import SignalHandlerOptions
            self.context = rclpy.Context()
            # the scenario's own Ctrl-C / SIGTERM handling stays in charge (it stops the nodes)
            rclpy.init(context=self.context, domain_id=int(env['ROS_DOMAIN_ID']),
                       signal_handler_options=SignalHandlerOptions.NO)
            self.name = f'hydro_scenario_{os.getpid()}'
            self.node = rclpy.create_node(self.name, context=self.context,
                                          enable_rosout=False, start_parameter_services=False)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        self._lock = threading.Lock()
        self._t: dict[str, float] = {}     # status topic -> run time of its newest status
        self._gate: Any = None              # (publisher, topic, message type) of start_gate
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, name='graph-monitor', daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException
        try:
            while self.context.ok():
                self.executor.spin_once(timeout_sec=0.1)
        except (ExternalShutdownException, RuntimeError):
            pass

    # --- run progress ------------------------------------------------------------------
    def watch_status(self, topic: str) -> None:
        """Follow the plant's status on ``topic`` (see :meth:`progress`); called once per
        plant of a run with several machines."""
        from diagnostic_msgs.msg import DiagnosticArray
        from hydro_msgs_py import qos
        self.node.create_subscription(DiagnosticArray, topic,
                                      lambda msg: self._on_status(topic, msg),
                                      qos.status_qos())

    def _on_status(self, topic: str, msg: Any) -> None:
        if not len(msg.status):
            return
        st = msg.status[0]
        values = {kv.key: kv.value for kv in st.values}
        t = status_time(msg.header.stamp.sec * NS + msg.header.stamp.nanosec, values)
        if t is not None:
            with self._lock:
                self._t[topic] = t

    def progress(self) -> float | None:
        """The run time of the plant's newest status (s), or None before the first; with
        several plants, that of the one furthest behind among those heard from."""
        with self._lock:
            return min(self._t.values()) if self._t else None

    # --- a common start ----------------------------------------------------------------
    def start_gate(self, topic: str) -> None:
        """Offer the start gate ``topic`` (see the plant's ``start_gate`` parameter)."""
        from std_msgs.msg import Empty
        from hydro_msgs_py import qos
        self._gate = (self.node.create_publisher(Empty, topic, qos.latched_qos()), topic, Empty)

    def gate_waiters(self) -> int:
        """How many plants are ready and waiting at the gate (its subscribers)."""
        return len(self.node.get_subscriptions_info_by_topic(self._gate[1]))

    def open_gate(self) -> None:
        """Start every plant waiting at the gate (transient local: one that subscribes a
        moment later gets it too)."""
        pub, _, empty = self._gate
        pub.publish(empty())

    # --- the domain check --------------------------------------------------------------
    def other_nodes(self, wait_s: float = 2.0) -> list[str]:
        """ROS nodes other than this one seen on the domain within ``wait_s`` seconds."""
        deadline = time.monotonic() + wait_s
        seen: set[str] = set()
        while time.monotonic() < deadline:
            for name, ns in self.node.get_node_names_and_namespaces():
                if name != self.name:
                    seen.add(f'{ns.rstrip("/")}/{name}')
            time.sleep(0.1)
        return sorted(seen)

    def close(self) -> None:
        try:
            self.executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            if self.context.ok():
                self.context.try_shutdown()
        self._thread.join(timeout=2.0)


def check_domain_free(wait_s: float = 2.0):
    """A ``check_domain`` for :class:`hydro_scenarios.orchestration.NodeSet`: the domain is in
    use when ROS nodes answer on it within ``wait_s`` seconds (from any host discovery
    reaches)."""
    def check(domain_id: int, env: dict[str, str]) -> str | None:
        mon = GraphMonitor(env)
        try:
            others = mon.other_nodes(wait_s)
        finally:
            mon.close()
        if others:
            more = f' and {len(others) - 3} more' if len(others) > 3 else ''
            return 'nodes ' + ', '.join(others[:3]) + more + ' answer on it'
        return None
    return check
