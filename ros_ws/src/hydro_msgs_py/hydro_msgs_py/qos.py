"""QoS profiles of the hydro graph.

* lockstep: RELIABLE + KEEP_ALL, so nothing published is lost (the recorder holds exactly what
  was published; the plant waits for each command anyway, so queues stay short).
* realtime: RELIABLE + KEEP_LAST for measurements and commands, and subscribers that ask for
  BEST_EFFORT (Foxglove, PlotJuggler, ``ros2 topic echo --qos-reliability best_effort``) still
  match. Subscribers keep the last 10 samples (a control loop wants the newest, late samples
  are dropped instead of queued); publishers keep the last :data:`REALTIME_PUBLISHER_DEPTH`
  (one second at 1 kHz) for retransmission, so a reliable recorder that stalls for a moment
  (a chunk written, a busy core) still gets every sample instead of losing what a 10-deep
  writer history had already overwritten. A writer with KEEP_LAST never blocks on a slow
  reader: the depth costs memory (a few hundred kB per topic), not latency.
* status (active controller): RELIABLE + TRANSIENT_LOCAL depth 1, so a controller or a recorder
  that joins late learns who is in charge.
"""
from __future__ import annotations

from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

MODES = ('lockstep', 'realtime')
REALTIME_SUBSCRIBER_DEPTH = 10
REALTIME_PUBLISHER_DEPTH = 1000


def data_qos(mode: str, publisher: bool = False) -> QoSProfile:
    """QoS of measurement, reference and command topics for ``mode``: a subscription's, or
    with ``publisher=True`` a publisher's (realtime: a deeper history, see the module)."""
    if mode == 'lockstep':
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if mode == 'realtime':
        depth = REALTIME_PUBLISHER_DEPTH if publisher else REALTIME_SUBSCRIBER_DEPTH
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    raise ValueError(f'unknown mode {mode!r}; expected one of {MODES}')


def clock_qos(mode: str = 'lockstep', publisher: bool = False) -> QoSProfile:
    """QoS of ``/clock`` as published by the plant (reliable, so the recorder gets every tick;
    rclpy's own time source subscribes best-effort, which matches)."""
    return data_qos(mode, publisher)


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
