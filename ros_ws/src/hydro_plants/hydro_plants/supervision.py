"""Command supervision of a plant: validation of incoming commands and the watchdog.

Pure logic shared by every plant node mode. A NaN or infinite command is never integrated
(rejected: the last valid command is held); an out-of-range command is clamped to the
actuator's range; both are counted and the first few are reported with their time. A
watchdog counts consecutive periods without a valid command and, after ``watchdog_periods``,
puts the actuators in neutral until valid commands return.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class SupervisorReport:
    rejected_nonfinite: int = 0
    clamped: int = 0
    wrong_length: int = 0
    missed_periods: int = 0
    watchdog_trips: int = 0
    events: list[dict] = field(default_factory=list)  # {'t', 'event', ...}, capped


class CommandSupervisor:
    """Validates commands and runs the watchdog.

    Parameters
    ----------
    n_channels: number of command channels.
    low, high: actuator range per channel (commands are clamped into it).
    neutral: the safe command (valve centred).
    watchdog_periods: consecutive periods without a valid command before neutral.
    """

    MAX_EVENTS = 200

    def __init__(self, n_channels: int, low: float, high: float, neutral: float = 0.0,
                 watchdog_periods: int = 10):
        self.n = n_channels
        self.low, self.high = low, high
        self.neutral = [neutral] * n_channels
        self.watchdog_periods = max(1, int(watchdog_periods))
        self.report = SupervisorReport()
        self.last_valid = list(self.neutral)
        self.missing = 0
        self.tripped = False

    def _event(self, t: float, event: str, **info) -> None:
        if len(self.report.events) < self.MAX_EVENTS:
            self.report.events.append({'t': round(t, 6), 'event': event, **info})

    def validate(self, t: float, values) -> list[float] | None:
        """A usable command from ``values`` (clamped), or None if it must be rejected."""
        if len(values) != self.n:
            self.report.wrong_length += 1
            self._event(t, 'wrong_length', length=len(values))
            return None
        if not all(math.isfinite(v) for v in values):
            self.report.rejected_nonfinite += 1
            self._event(t, 'rejected_nonfinite', values=[repr(v) for v in values])
            return None
        out = [min(self.high, max(self.low, v)) for v in values]
        if out != list(values):
            self.report.clamped += 1
            if self.report.clamped <= 20:
                self._event(t, 'clamped', values=list(values))
        return out

    def command_for_period(self, t: float, values) -> list[float]:
        """The command to integrate over the period starting at ``t`` given what arrived
        (``values`` or None when nothing valid arrived)."""
        valid = None if values is None else self.validate(t, values)
        if valid is not None:
            if self.tripped:
                self.tripped = False
                self._event(t, 'watchdog_recovered')
            self.missing = 0
            self.last_valid = valid
            return valid
        self.missing += 1
        self.report.missed_periods += 1
        if not self.tripped and self.missing >= self.watchdog_periods:
            self.tripped = True
            self.report.watchdog_trips += 1
            self._event(t, 'watchdog_tripped', missed_periods=self.missing)
        return list(self.neutral) if self.tripped else list(self.last_valid)
