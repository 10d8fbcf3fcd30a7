"""QoS profiles of the hydro graph.

* lockstep: RELIABLE + KEEP_ALL, so nothing published is lost (the recorder holds exactly what
  was published; the plant waits for each command anyway, so queues stay short).
* realtime: RELIABLE + KEEP_LAST(10) for measurements and commands: late samples are dropped
  instead of queued, and subscribers that ask for BEST_EFFORT (Foxglove, PlotJuggler,
  ``ros2 topic echo --qos-reliability best_effort``) still match.
* status (active controller): RELIABLE + TRANSIENT_LOCAL depth 1, so a controller or a recorder
  that joins late learns who is in charge.
"""
from __future__ import annotations

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

MODES = ('lockstep', 'realtime')


def data_qos(mode: str) -> QoSProfile:
    """QoS of measurement, reference and command topics for ``mode``."""
    if mode == 'lockstep':
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if mode == 'realtime':
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f'unknown mode {mode!r}; expected one of {MODES}')


def clock_qos(mode: str = 'lockstep') -> QoSProfile:
    """QoS of ``/clock`` as published by the plant (reliable, so the recorder gets every tick;
    rclpy's own time source subscribes best-effort, which matches)."""
    return data_qos(mode)


def latched_qos() -> QoSProfile:
    """QoS of state-like topics a late joiner must see (active controller)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def status_qos() -> QoSProfile:
    """QoS of periodic status/diagnostics."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
