"""A lean replacement of ``executor.spin_once`` for the hydro nodes' hot loops.

rclpy's Python executor builds a wait set, a timeout timer and a task per callback on every
call; that costs tens of microseconds per message, which at 1 kHz and ten topics per period is
most of a core. :class:`LeanSpinner` waits on the node's subscriptions with one reusable rcl
wait set (rebuilt only when subscriptions or services are added) and takes every queued
message of each ready subscription in one go, calling the subscription's own callback.

It also serves the node's services (the standard parameter services, so ``ros2 param
list/get/dump/describe`` work, and ``~/get_type_description``): they join the wait set at most
every :data:`SERVICE_POLL_S` seconds (and on every wait when the node has no subscriptions),
so a request is answered within about that time and the hot loop does not pay for them on
every wait; :func:`serve_requests` answers one service's queued requests and is public for
other spinners (no timers, clients or actions: the hydro nodes use none in their loops). Falls
back to a ``SingleThreadedExecutor`` when this rclpy has no wait-set API.

The nodes' start-up parameters are in :mod:`hydro_msgs_py.node_params`, their process start
and signals in :mod:`hydro_msgs_py.lifecycle`.
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable

SERVICE_POLL_S = 0.01
IDLE_WAIT_S = 0.1     # longest single wait, so that a signal is handled promptly


# --- serving services --------------------------------------------------------------------
def serve_requests(srv: Any, on_error: Callable[[Any, Exception], None] | None = None) -> int:
    """Answer every request queued on the rclpy ``Service`` ``srv``: take it, call the
    service's callback with a fresh response, send the response -- what rclpy's executor
    does (``_take_service``), without its task machinery. Returns how many were answered.
    A callback that raises is reported to ``on_error(srv, exc)`` (if given) and its request
    goes unanswered (the client times out); the node goes on."""
    from rclpy.exceptions import InvalidHandle
    answered = 0
    while True:
        try:
            with srv.handle:
                got = srv.handle.service_take_request(srv.srv_type.Request)
        except InvalidHandle:      # destroyed meanwhile
            return answered
        if got is None:
            return answered
        request, header = got
        if header is None:
            return answered
        try:
            response = srv.callback(request, srv.srv_type.Response())
            srv.send_response(response, header)
        except InvalidHandle:
            return answered
        except Exception as exc:  # noqa: BLE001 -- a bad request must not stop the node
            if on_error is not None:
                on_error(srv, exc)
            continue
        answered += 1


class LeanSpinner:
    """``spin_once(timeout_sec) -> number of messages handled`` over ``node``'s
    subscriptions; the node's services are served as well (see the module doc)."""

    def __init__(self, node: Any, service_poll_s: float = SERVICE_POLL_S) -> None:
        self.node = node
        self.service_poll_s = service_poll_s
        self._key: tuple[int, int] | None = None
        self._ws: Any = None          # rcl WaitSet (rclpy's C extension), built by _rebuild
        self._subs: list = []
        self._srvs: list = []
        self._table: dict = {}
        self._srv_table: dict = {}
        self._last_srv = -math.inf
        self.requests_answered = 0
        try:
            from rclpy.impl.implementation_singleton import rclpy_implementation as impl
            self._wait_set_type = impl.WaitSet
            self._executor = None
        except (ImportError, AttributeError):  # pragma: no cover - other rclpy versions
            from rclpy.executors import SingleThreadedExecutor
            self._wait_set_type = None
            self._executor = SingleThreadedExecutor(context=node.context)
            self._executor.add_node(node)

    def _rebuild(self) -> None:
        subs = list(self.node._subscriptions)
        srvs = list(self.node._services)
        ctx = self.node.context
        with ctx.handle:
            self._ws = self._wait_set_type(len(subs), 0, 0, 0, len(srvs), 0, ctx.handle)
        self._subs, self._srvs = subs, srvs
        self._table = {s.handle.pointer: s for s in subs}
        self._srv_table = {s.handle.pointer: s for s in srvs}
        self._key = (len(subs), len(srvs))

    def _service_error(self, srv: Any, exc: Exception) -> None:
        self.node.get_logger().warning(f'service {srv.srv_name}: request failed: {exc}')

    def spin_once(self, timeout_sec: float) -> int:
        if self._executor is not None:
            self._executor.spin_once(timeout_sec=timeout_sec)
            return 1
        node = self.node
        # cheap checks; the public properties are generators
        if (len(node._subscriptions), len(node._services)) != self._key:
            self._rebuild()
        timeout = min(max(0.0, timeout_sec), IDLE_WAIT_S)
        if not self._subs and not self._srvs:
            time.sleep(min(timeout, 0.01))   # nothing to wait on: poll again soon
            return 0
        now = time.monotonic()
        with_services = bool(self._srvs) and (
            not self._subs or now - self._last_srv >= self.service_poll_s)
        if with_services:
            self._last_srv = now
        elif self._srvs:   # come back in time to serve the services
            timeout = min(timeout, max(0.0, self._last_srv + self.service_poll_s - now))
        ws = self._ws
        ws.clear_entities()
        for s in self._subs:
            ws.add_subscription(s.handle)
        if with_services:
            for srv in self._srvs:
                ws.add_service(srv.handle)
        ws.wait(int(timeout * 1e9))
        handled = 0
        for pointer in ws.get_ready_entities('subscription'):
            sub = self._table[pointer]
            take = sub.handle.take_message
            msg_type, raw, cb = sub.msg_type, sub.raw, sub.callback
            while True:
                got = take(msg_type, raw)
                if got is None:
                    break
                handled += 1
                cb(got[0])
        if with_services:
            for pointer in ws.get_ready_entities('service'):
                srv = self._srv_table.get(pointer)
                if srv is not None:
                    self.requests_answered += serve_requests(srv, self._service_error)
        return handled
