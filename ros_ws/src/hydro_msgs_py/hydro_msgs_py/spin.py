"""A lean replacement of ``executor.spin_once`` for the hydro nodes' hot loops.

rclpy's Python executor builds a wait set, a timeout timer and a task per callback on every
call; that costs tens of microseconds per message, which at 1 kHz and ten topics per period is
most of a core. :class:`LeanSpinner` waits on the node's subscriptions with one reusable rcl
wait set (rebuilt only when subscriptions are added) and takes every queued message of each
ready subscription in one go, calling the subscription's own callback.

Scope: subscriptions only (the hydro nodes use no timers, services or actions in their loops;
parameters are set at start-up). Falls back to a ``SingleThreadedExecutor`` when this rclpy
has no wait-set API.
"""
from __future__ import annotations

import time
from typing import Any


class LeanSpinner:
    """``spin_once(timeout_sec) -> number of messages handled`` over ``node``'s subscriptions."""

    def __init__(self, node: Any) -> None:
        self.node = node
        self._n = -1
        self._ws = None
        self._subs: list = []
        self._table: dict = {}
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
        subs = list(self.node.subscriptions)
        ctx = self.node.context
        with ctx.handle:
            self._ws = self._wait_set_type(len(subs), 0, 0, 0, 0, 0, ctx.handle)
        self._subs = subs
        self._table = {s.handle.pointer: s for s in subs}
        self._n = len(subs)

    def spin_once(self, timeout_sec: float) -> int:
        if self._executor is not None:
            self._executor.spin_once(timeout_sec=timeout_sec)
            return 1
        if len(self.node._subscriptions) != self._n:   # cheap check; the public one is a generator
            self._rebuild()
        if not self._subs:
            time.sleep(min(max(0.0, timeout_sec), 0.01))   # nothing to wait on: poll again soon
            return 0
        ws = self._ws
        ws.clear_entities()
        for s in self._subs:
            ws.add_subscription(s.handle)
        ws.wait(int(max(0.0, timeout_sec) * 1e9))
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
        return handled
