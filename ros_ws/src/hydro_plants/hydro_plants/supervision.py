"""Command supervision of a plant: validation of incoming commands, the watchdog, the
realtime tick schedule and a bounded record of what happened.

Pure logic shared by every plant node mode (no ROS). A NaN or infinite command is never
integrated (rejected: the last valid command is held); an out-of-range command is clamped to
the actuator's range; a command whose stamp answers no recent measurement (zero, far-stale or
future stamps) is not integrated either (:meth:`CommandSupervisor.admit`). A watchdog counts
consecutive periods without a valid command and, after ``watchdog_periods``, puts the
actuators in neutral until valid commands return.

Command channels: a command message names the channels it commands (``JointState.name``,
a subset of the machine's channels in any order, ``position`` in that order); no names and
one value per channel means every channel in the interface's order
(:class:`CommandChannels`). A message naming an unknown channel or a channel twice, or with
names and values of different lengths, is rejected whole (counted as ``wrong_length``, an
event saying what was wrong). Several messages (one controller per channel, e.g. one per
hoist) make one period's command: :class:`ChannelMerge` takes the first answer of each
channel; a later one for a channel already answered is a duplicate (not applied).

A period whose command is **partial** (some channels answered, others not -- one of two
controllers did not answer in time) is applied and missed at once: the answered channels are
applied (after the usual checks: a non-finite value rejects the whole command, out-of-range
values are clamped), each missing channel holds its last applied value, and the period counts
as a missed period (``missed_periods``, ``partial_periods`` and a ``partial_command`` event
naming the missing channels), so the watchdog counts it like a period without a command. Once
the watchdog has tripped, every channel is neutral (the answered ones too) until a complete
valid command returns. See :meth:`CommandSupervisor.command_for_period`.

Events: every event has ``t``, the stamp (s) of the period it happened in -- simulation time
in lockstep, wall-clock time since the epoch in realtime, the same time line as the plant's
measurement stamps -- and ``event``, its kind: ``wrong_length`` (also a message whose channel
names do not fit: ``reason`` says what), ``rejected_nonfinite``, ``clamped``,
``stale_command``, ``partial_command``, ``watchdog_tripped``, ``watchdog_recovered``. Each
kind is counted exactly; of each kind the first :attr:`EventLog.FIRST` and the last
:attr:`EventLog.LAST` are kept (:class:`EventLog`), so a flood of one kind (a flapping
watchdog, a saturating controller) never pushes a rare kind out of the record.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Callable, Sequence


class EventLog:
    """Exact counts per event kind; the first ``first`` and the last ``last`` events of each
    kind, with their data.

    :meth:`summary` gives ``{'event_counts': {kind: n}, 'events': [...],
    'events_kept_per_kind': {'first': first, 'last': last}}``: ``events`` merges what is
    kept of every kind, sorted by ``t`` (events of equal ``t`` in the order they happened).
    """

    FIRST = 20
    LAST = 20

    def __init__(self, first: int = FIRST, last: int = LAST) -> None:
        self.first, self.last = int(first), int(last)
        self.counts: dict[str, int] = {}
        self._head: dict[str, list[tuple[int, dict]]] = {}
        self._tail: dict[str, deque] = {}
        self._seq = 0

    def add(self, event: dict) -> int:
        """Record ``event`` (a dict with ``t`` and ``event``); returns the running count of
        its kind."""
        kind = event['event']
        n = self.counts.get(kind, 0) + 1
        self.counts[kind] = n
        self._seq += 1
        item = (self._seq, event)
        if n <= self.first:
            self._head.setdefault(kind, []).append(item)
        else:
            tail = self._tail.get(kind)
            if tail is None:
                tail = self._tail[kind] = deque(maxlen=self.last)
            if self.last > 0:
                tail.append(item)
        return n

    def events(self) -> list[dict]:
        """What is kept of every kind, merged and sorted by time."""
        items = [it for head in self._head.values() for it in head]
        items += [it for tail in self._tail.values() for it in tail]
        items.sort(key=lambda it: (it[1]['t'], it[0]))
        return [e for _, e in items]

    def summary(self) -> dict:
        return {'event_counts': dict(self.counts), 'events': self.events(),
                'events_kept_per_kind': {'first': self.first, 'last': self.last}}


@dataclass
class SupervisorReport:
    rejected_nonfinite: int = 0
    clamped: int = 0
    wrong_length: int = 0
    stale: int = 0            # commands not integrated because of their stamp
    missed_periods: int = 0
    partial_periods: int = 0  # missed periods in which some channels were answered
    watchdog_trips: int = 0
    log: EventLog = field(default_factory=EventLog)

    @property
    def events(self) -> list[dict]:
        """Kept events of every kind, merged and sorted by ``t`` (see :class:`EventLog`)."""
        return self.log.events()


def worth_logging(count: int, first: int = 5, every: int = 1000) -> bool:
    """Rate limit of repeated warnings: the first ``first`` occurrences, then every
    ``every``-th (the caller prints the running ``count``)."""
    return count <= first or (every > 0 and count % every == 0)


class CommandChannels:
    """The command channels of a machine and how a command message names them.

    :meth:`resolve` gives the channel indices (interface order) a message commands, or the
    reason it is rejected: no names and one value per channel is every channel in order (what
    ``ros2 topic pub`` sends); otherwise every value needs a name, every name must be a
    channel, and no channel may be named twice.
    """

    def __init__(self, channels: Sequence[str]) -> None:
        self.names = list(channels)
        self.n = len(self.names)
        self.index = {name: i for i, name in enumerate(self.names)}
        self.every = tuple(range(self.n))

    def resolve(self, names: Sequence[str], n_values: int) -> tuple[int, ...] | str:
        """The indices of the channels a message with ``names`` and ``n_values`` values
        commands, or a text saying why it is rejected."""
        if not names:
            if n_values != self.n:
                return (f'{n_values} values without channel names (expects {self.n}: '
                        f'{", ".join(self.names)})')
            return self.every
        if names == self.names and n_values == self.n:     # the usual case: all, in order
            return self.every
        if len(names) != n_values:
            return f'{len(names)} channel names for {n_values} values'
        unknown = [name for name in names if name not in self.index]
        if unknown:
            return (f'unknown channel {", ".join(map(repr, unknown))} (channels: '
                    f'{", ".join(self.names)})')
        twice = sorted({name for name in names if list(names).count(name) > 1})
        if twice:
            return f'channel {", ".join(map(repr, twice))} named twice'
        return tuple(self.index[name] for name in names)


class ChannelMerge:
    """One period's command assembled from the messages answering it, channel by channel:
    the first value of each channel wins."""

    def __init__(self, n_channels: int) -> None:
        self.n = n_channels
        self.reset()

    def reset(self) -> None:
        """Nothing answered yet (a new period)."""
        self.values: list[float | None] = [None] * self.n
        self.missing = self.n

    @property
    def complete(self) -> bool:
        return self.missing == 0

    def add(self, indices: Sequence[int], values: Sequence[float]) -> int:
        """Take ``values`` for the channels ``indices``; the number of those channels that
        were answered already (duplicates, not applied)."""
        dup = 0
        mine = self.values
        for i, v in zip(indices, values):
            if mine[i] is None:
                mine[i] = v
                self.missing -= 1
            else:
                dup += 1
        return dup

    def command(self) -> list[float | None] | None:
        """What arrived: None when no channel was answered, else one entry per channel
        (None where a channel was not answered)."""
        if self.missing == self.n:
            return None
        return list(self.values)


class CommandSupervisor:
    """Validates commands and runs the watchdog.

    Parameters
    ----------
    n_channels: number of command channels.
    low, high: actuator range per channel (commands are clamped into it).
    neutral: the safe command (valve centred).
    watchdog_periods: consecutive periods without a valid command before neutral.
    period: s, the control period (needed by :meth:`admit` only).
    on_event: called as ``on_event(event, count)`` after each recorded event, with the
        running count of its kind (the plant node logs rate-limited warnings with it).
    channels: the channels' names (for the ``partial_command`` events); default
        ``'0'``, ``'1'``, ...
    """

    def __init__(self, n_channels: int, low: float, high: float, neutral: float = 0.0,
                 watchdog_periods: int = 10, period: float | None = None,
                 on_event: Callable[[dict, int], None] | None = None,
                 channels: Sequence[str] | None = None):
        self.n = n_channels
        self.channels = list(channels) if channels is not None else \
            [str(i) for i in range(n_channels)]
        self.low, self.high = low, high
        self.neutral = [neutral] * n_channels
        self.watchdog_periods = max(1, int(watchdog_periods))
        self.period = period
        self.on_event = on_event
        self.report = SupervisorReport()
        self.last_valid = list(self.neutral)
        self.missing = 0
        self.tripped = False

    def _event(self, t: float, event: str, **info) -> None:
        e = {'t': round(t, 6), 'event': event, **info}
        count = self.report.log.add(e)
        if self.on_event is not None:
            self.on_event(e, count)

    # --- stamps -------------------------------------------------------------------------
    @property
    def max_command_age(self) -> float:
        """s: the oldest command :meth:`admit` accepts, the watchdog window
        (``watchdog_periods`` periods): a command answering a measurement that old would
        have let the watchdog put the valve in neutral had it not arrived at all."""
        if self.period is None:
            raise ValueError('CommandSupervisor.admit needs the control period')
        return self.watchdog_periods * self.period

    @property
    def future_tolerance(self) -> float:
        """s: how far in the future a command's stamp may be (one period: a measurement
        stamp is never later than the plant's clock, this allows for rounding and for a
        controller that stamps with its own clock)."""
        if self.period is None:
            raise ValueError('CommandSupervisor.admit needs the control period')
        return self.period

    def admit(self, t: float, stamp: float, now: float) -> bool:
        """Whether a command stamped ``stamp`` (s) may be used at time ``now`` (s, the same
        clock). Not when it is older than :attr:`max_command_age` (a zero or far-stale stamp)
        or newer than ``now`` + :attr:`future_tolerance`; such a command is counted
        (``report.stale``) and recorded as a ``stale_command`` event at ``t``, the stamp of
        the current period."""
        age = now - stamp
        if age > self.max_command_age:
            self.reject_stamp(t, stamp, 'stale', age)
            return False
        if age < -self.future_tolerance:
            self.reject_stamp(t, stamp, 'future', age)
            return False
        return True

    def reject_stamp(self, t: float, stamp: float, reason: str, age: float | None = None) -> None:
        """Count and record a command that is ignored because of its stamp (``reason``:
        ``'stale'`` or ``'future'``)."""
        self.report.stale += 1
        info = {'stamp': round(stamp, 9), 'reason': reason}
        if age is not None:
            info['age_s'] = round(age, 6)
        self._event(t, 'stale_command', **info)

    # --- values -------------------------------------------------------------------------
    def reject_channels(self, t: float, reason: str, names: Sequence[str],
                        length: int) -> None:
        """Count and record a command message whose channels do not fit the machine's (an
        unknown channel, a channel named twice, names and values of different lengths, or
        no names and not one value per channel): a ``wrong_length`` event with the ``reason``."""
        self.report.wrong_length += 1
        info: dict = {'length': length, 'reason': reason}
        if names:
            info['names'] = list(names)
        self._event(t, 'wrong_length', **info)

    def validate(self, t: float, values) -> list[float] | None:
        """A usable command from ``values`` (clamped), or None if it must be rejected."""
        if len(values) != self.n:
            self.report.wrong_length += 1
            self._event(t, 'wrong_length', length=len(values))
            return None
        return self.validate_values(t, values)

    def validate_values(self, t: float, values) -> list[float] | None:
        """``values`` clamped, or None when one is not finite (any number of values: some
        channels of a command)."""
        if not all(math.isfinite(v) for v in values):
            self.report.rejected_nonfinite += 1
            self._event(t, 'rejected_nonfinite', values=[repr(v) for v in values])
            return None
        out = [min(self.high, max(self.low, v)) for v in values]
        if out != list(values):
            self.report.clamped += 1
            self._event(t, 'clamped', values=list(values))
        return out

    def command_for_period(self, t: float, values) -> list[float]:
        """The command to integrate over the period stamped ``t`` given what arrived
        (``values`` or None when nothing valid arrived).

        ``values`` may be partial: None for the channels nobody answered. Then the missing
        channels take their last applied value, the command is checked as a whole (a
        non-finite value rejects it all, out-of-range values are clamped) and applied, and
        the period still counts as missed (``partial_periods`` too, a ``partial_command``
        event): the watchdog trips after ``watchdog_periods`` periods without a complete
        valid command, and while it is tripped every channel is neutral."""
        missing: list[int] = []
        if values is not None:
            missing = [i for i, v in enumerate(values) if v is None]
            if missing:
                if len(missing) == len(values):
                    values, missing = None, []
                else:
                    last = self.last_valid
                    values = [last[i] if v is None else v for i, v in enumerate(values)]
        valid = None if values is None else self.validate(t, values)
        if valid is not None and not missing:
            if self.tripped:
                self.tripped = False
                self._event(t, 'watchdog_recovered')
            self.missing = 0
            self.last_valid = valid
            return valid
        self.missing += 1
        self.report.missed_periods += 1
        if missing:
            self.report.partial_periods += 1
            self._event(t, 'partial_command', missing=[self.channels[i] for i in missing])
        if not self.tripped and self.missing >= self.watchdog_periods:
            self.tripped = True
            self.report.watchdog_trips += 1
            self._event(t, 'watchdog_tripped', missed_periods=self.missing)
        if self.tripped:
            return list(self.neutral)
        if valid is not None:          # partial: the answered channels, the others held
            self.last_valid = valid
        return list(self.last_valid)

    def summary(self) -> dict:
        """The counters and the event record (see :class:`EventLog` for the shape)."""
        r = self.report
        return {'rejected_nonfinite': r.rejected_nonfinite, 'clamped': r.clamped,
                'wrong_length': r.wrong_length, 'stale': r.stale,
                'missed_periods': r.missed_periods, 'partial_periods': r.partial_periods,
                'watchdog_trips': r.watchdog_trips,
                'watchdog_periods': self.watchdog_periods, **r.log.summary()}


@dataclass
class Tick:
    """One realtime tick: integrate ``elapsed`` s; ``lateness`` s after its slot."""

    elapsed: float
    lateness: float
    late: bool       # more than one period after its slot: a deadline miss
    skipped: int     # slots passed without a tick (the loop fell behind)
    done: bool       # ``duration`` of wall time has passed: this was the last tick


class RealtimeSchedule:
    """Tick slots of the realtime loop, on the wall clock (the caller passes the time, s).

    Slots are ``start + m * period`` (m = 1, 2, ...). A tick integrates the wall time that
    really passed since the previous tick (since ``start`` for the first), at most
    ``max_step_periods`` periods, so simulated time follows wall time even when ticks are
    late. After a late tick the next slot is the next one on the grid: missed slots are
    skipped, not made up in a burst. The run is ``done`` at the first tick at least
    ``duration`` s (wall) after ``start``; ``duration`` <= 0 never ends.
    """

    def __init__(self, period: float, duration: float, start: float,
                 max_step_periods: int = 10) -> None:
        if not period > 0:
            raise ValueError(f'period must be > 0 s, not {period}')
        self.period = float(period)
        self.duration = float(duration)
        self.start = float(start)
        self.max_step = max_step_periods * self.period
        self.slot = 1                 # index of the next slot
        self.last = self.start        # time of the previous tick
        self.simulated = 0.0          # s integrated so far
        self.ticks = 0

    @property
    def due(self) -> float:
        """When the next tick is due."""
        return self.start + self.slot * self.period

    def tick(self, now: float) -> Tick:
        lateness = now - self.due
        elapsed = min(self.max_step, max(0.0, now - self.last))
        self.last = now
        self.simulated += elapsed
        self.ticks += 1
        # the next slot after now (at least the one after this tick's)
        nxt = max(self.slot + 1, int(math.floor((now - self.start) / self.period)) + 1)
        skipped = nxt - self.slot - 1
        self.slot = nxt
        done = self.duration > 0 and now - self.start >= self.duration - 1e-6
        return Tick(elapsed, lateness, lateness > self.period, skipped, done)
