"""Plain domain objects exchanged between nodes and the pure model/controller objects.

No ROS import here: conversions to and from messages live in :mod:`hydro_msgs_py.convert`.
Times are integer nanoseconds of simulation (lockstep) or wall (realtime) time, so stamps can
be matched exactly.
"""
from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Measurement:
    """One period's measurements of a machine.

    position/velocity/effort per joint (velocity may be empty when the machine has no velocity
    sensor); pressures by name in Pa; torque per torque frame of the interface in N m (may be
    empty).
    """

    stamp_ns: int
    position: list[float]
    velocity: list[float] = field(default_factory=list)
    effort: list[float] = field(default_factory=list)
    pressures: dict[str, float] = field(default_factory=dict)
    torque: list[float] = field(default_factory=list)


@dataclass
class Reference:
    """Desired trajectory at ``stamp_ns`` with the derivatives the control laws need."""

    stamp_ns: int
    position: list[float]
    velocity: list[float]
    acceleration: list[float]
    jerk: list[float]
