"""Identification experiments of the pressure-coupling drive (seed 003, Ahn, Ho & Do 2011) as a
controller family: an open-loop schedule on all three command channels (DCM voltage, pump P1,
brake torque), with light safety feedback.

The paper states that the losses of PM2 are found by experiment (Sect. 2.2.2, eqs. (3)-(6)) and
gives neither the experiments nor the values; its nominal model's tau, Ksv (eq. (7)) and the
dead-zone bounds (eq. (14)) are likewise given without the tests behind them. The schedule
here holds the experiments that determine them (docs/models/pressure_coupling_drive.md; the
recommended identification of the drive):

* **DCM steps** (``u`` steps with the speed held low by the brake): tau, Ksv and the
  dead-zone bp, bn of eqs. (7), (14), read from the shaft torque: beta = T_meas / (Dmax dp)
  up to the losses; steps inside the dead-zone move nothing;
* **steady-speed grid** over displacement (DCM voltage) and pressure (the accumulator's swing
  between the pump's phases): the brake holds the speed at each target (``hold``), so that
  Ti - T_meas = Tloss = T0 + Cv |w| + Cf |Ti| and the pressure fall gives Qloss = Cs dp
  (eqs. (3)-(6));
* **coast-down** at beta = 0 (``u`` = 0, no brake): J w' = -Tfr - Tloss of eqs. (10)-(11), for
  C, Tc;
* **accumulator** (P1 forced on, then off with PM2 drawing): ps against the integrated flow
  q1 - q2 gives V0 and n of eq. (8);
* **break-away** (the flywheel braked to rest, then a slow ramp of the measured shaft torque,
  both ways): the torque at which it starts moving is Ts plus PM2's loss torque, eq. (10).

Each segment of the schedule sets ``u`` (V), the brake (a torque, or ``hold`` a speed target
by brake feedback) and the pump (``on``, ``off`` or ``band``: on below ``pressure_low``, off
above ``pressure_high``, a hysteresis on the measured HP pressure). The pump is always
commanded 1 or 0 (never the plant's own switch), so that the pump's state is in the record.
Safety, over every segment: the brake rises as k (|w| - speed_limit) above the speed limit,
and the pump is forced off above ``pressure_max`` and on below ``pressure_min``. The schedule
repeats. Plain floats, no ROS.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from hydro_msgs_py.domain import Measurement, Reference

MACHINE = 'pressure_coupling_drive'
FAMILY = 'identification'
CHANNELS = ('dcm_voltage', 'pump', 'brake_torque')
PUMP_MODES = ('on', 'off', 'band')
SECTIONS = ('family', 'machine', 'description', 'safety', 'schedule')


@dataclass(frozen=True)
class Segment:
    """One experiment step: ``duration`` s of DCM voltage ``u`` (V; with ``u_end`` set, a
    ramp from ``u`` to ``u_end`` over the segment; with ``torque_end`` set, the voltage
    starts at ``u`` and follows, by integral action on the torque sensor, a ramp of the
    measured shaft torque from ``torque`` to ``torque_end`` N m over the segment), brake
    torque ``brake`` (N m) or, with ``hold`` > 0, the brake holding the speed at ``hold``
    rad/s, and the pump ``pump`` (one of :data:`PUMP_MODES`)."""

    duration: float
    u: float = 0.0
    u_end: float | None = None
    torque: float = 0.0
    torque_end: float | None = None
    brake: float = 0.0
    hold: float = 0.0
    pump: str = 'band'
    label: str = ''


@dataclass(frozen=True)
class Safety:
    """The feedback over every segment (see the module docstring)."""

    speed_limit: float = 150.0          # rad/s
    brake_gain: float = 5.0             # N m per rad/s above the limit (and of ``hold``)
    brake_max: float = 80.0             # N m
    pressure_low: float = 130e5         # Pa: ``band`` switches the pump on below
    pressure_high: float = 175e5        # Pa: and off above
    pressure_min: float = 105e5         # Pa: the pump forced on below
    pressure_max: float = 190e5         # Pa: the pump forced off above
    torque_gain: float = 0.1            # V per N m s: integral gain of a shaft-torque ramp
    voltage_limit: float = 3.4          # V: the ramp's voltage bound (full displacement)


def default_schedule() -> tuple[Segment, ...]:
    """The packaged schedule (60.9 s): DCM steps, the steady-speed grid, a coast-down, the
    accumulator phases and a break-away from rest (the same as ``params/identification.yaml``)."""
    s = []
    # DCM steps, speed held near 30 rad/s by the brake: inside the dead-zone, then up, down,
    # reversed
    for u in (0.2, 0.8, 1.6, 0.5, 2.4, -0.2, -1.2):
        s.append(Segment(1.2, u=u, hold=30.0, label='dcm_step'))
    # steady-speed grid: three displacements by three speeds
    for u in (1.2, 2.2, 3.2):
        for w in (50.0, 90.0, 130.0):
            s.append(Segment(1.6, u=u, hold=w, label='grid'))
    # coast-down at beta = 0
    s.append(Segment(9.0, u=0.0, label='coast'))
    # accumulator: P1 on with PM2 idle, then off while PM2 motors against the brake
    s.append(Segment(2.5, u=0.0, pump='on', label='accumulator_charge'))
    s.append(Segment(3.0, u=2.8, hold=80.0, pump='off', label='accumulator_draw'))
    s.append(Segment(1.6, u=-1.5, pump='off', label='regeneration'))
    s += break_away()
    return tuple(s)


def break_away() -> list[Segment]:
    """The flywheel braked to rest, then a slow ramp of the shaft torque from rest (0 to 5 N m
    over 8 s, 0.63 N m/s, the voltage found by integral action on the torque sensor whatever
    the dead-zone), braked to rest again and the same ramp backwards (22 s): the flywheel
    breaks away where the torque passes the static friction Ts plus PM2's loss torque,
    eq. (10); a larger Ts holds it at rest longer, a gap of speed that grows with the time
    held (the Stribeck rise itself acts below one A/D step of the speed)."""
    return [Segment(4.5, u=0.0, brake=80.0, label='stop'),
            Segment(8.0, u=0.25, torque=0.0, torque_end=5.0, label='break_away'),
            Segment(1.5, u=0.0, brake=80.0, label='stop'),
            Segment(8.0, u=-0.25, torque=0.0, torque_end=-5.0, label='break_away')]


class IdentificationExperiment:
    """The schedule with its safety feedback; ``update`` returns one value per channel of
    :meth:`use_channels` (default: all three, in the machine's order)."""

    family = FAMILY

    def __init__(self, schedule: Sequence[Segment] | None = None,
                 safety: Safety | None = None) -> None:
        self.schedule = tuple(schedule) if schedule is not None else default_schedule()
        if not self.schedule:
            raise ValueError('identification: the schedule is empty')
        self.safety = safety or Safety()
        self.period = sum(seg.duration for seg in self.schedule)
        self.channels: tuple[str, ...] = CHANNELS
        self.reset()

    def use_channels(self, channels: Sequence[str]) -> None:
        """Command ``channels`` (names of the drive's command channels), in this order."""
        channels = tuple(channels)
        unknown = [c for c in channels if c not in CHANNELS]
        if unknown or not channels or len(set(channels)) != len(channels):
            raise ValueError(f'the identification family commands {", ".join(CHANNELS)} '
                             f'(each once); got {", ".join(channels) or "none"}')
        self.channels = channels

    def reset(self) -> None:
        self._pump = 1.0
        self._index = 0
        self._u = math.nan              # the integrator of a shaft-torque ramp
        self._t = math.nan

    def segment(self, t: float) -> tuple[int, Segment]:
        """The segment active at ``t`` (the schedule repeats)."""
        i, seg, _ = self._locate(t)
        return i, seg

    def _locate(self, t: float) -> tuple[int, Segment, float]:
        tau = t % self.period
        for i, seg in enumerate(self.schedule):
            if tau < seg.duration:
                return i, seg, tau
            tau -= seg.duration
        last = self.schedule[-1]
        return len(self.schedule) - 1, last, last.duration

    def voltage(self, t: float, torque: float = math.nan) -> float:
        """The DCM voltage of the schedule at ``t`` (V): the segment's ``u``, its ramp, or
        the integral action of its shaft-torque ramp on the measured ``torque`` (N m; called
        once a period, in time order)."""
        i, seg, tau = self._locate(t)
        if seg.torque_end is not None:
            first = i != self._index or not math.isfinite(self._u) or not t > self._t
            if first:
                self._u = seg.u
            elif math.isfinite(torque):
                target = seg.torque + (seg.torque_end - seg.torque) * min(
                    tau / seg.duration, 1.0)
                limit = self.safety.voltage_limit
                self._u = min(max(self._u + self.safety.torque_gain * (target - torque)
                                  * (t - self._t), -limit), limit)
            self._t = t
            return self._u
        self._u = math.nan
        if seg.u_end is None:
            return seg.u
        return seg.u + (seg.u_end - seg.u) * min(tau / seg.duration, 1.0)

    def commands(self, t: float, speed: float, hp: float,
                 torque: float = math.nan) -> tuple[float, float, float]:
        """(DCM voltage V, pump 0/1, brake torque N m >= 0) at ``t`` for the measured speed
        (rad/s), HP pressure (Pa) and shaft torque (N m)."""
        sf = self.safety
        u = self.voltage(t, torque)
        self._index, seg = self.segment(t)
        w = abs(speed) if math.isfinite(speed) else 0.0
        brake = seg.brake
        if seg.hold > 0.0:
            brake = max(brake, sf.brake_gain * (w - seg.hold))
        brake = max(brake, sf.brake_gain * (w - sf.speed_limit))
        brake = min(max(brake, 0.0), sf.brake_max)
        if seg.pump == 'on':
            pump = 1.0
        elif seg.pump == 'off':
            pump = 0.0
        else:
            pump = self._pump
            if math.isfinite(hp):
                if hp <= sf.pressure_low:
                    pump = 1.0
                elif hp >= sf.pressure_high:
                    pump = 0.0
        if math.isfinite(hp):
            if hp >= sf.pressure_max:
                pump = 0.0
            elif hp <= sf.pressure_min:
                pump = 1.0
        self._pump = pump
        return u, pump, brake

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        speed = meas.velocity[0] if meas.velocity else 0.0
        hp = meas.pressures.get('hp', math.nan)
        torque = meas.effort[0] if meas.effort else math.nan
        u, pump, brake = self.commands(t, speed, hp, torque)
        values = {'dcm_voltage': u, 'pump': pump, 'brake_torque': brake}
        return [values[c] for c in self.channels]

    def diagnostics(self) -> dict[str, float]:
        return {'segment': float(self._index), 'pump_latch': self._pump}


# --- parameter file ---------------------------------------------------------------------------

def _float(d: dict, key: str, where: str, errors: list[str], default: float,
           low: float = -math.inf) -> float:
    raw = d.get(key, default)
    try:
        v = float(raw)
    except (TypeError, ValueError):
        errors.append(f'{where}.{key}: {raw!r} is not a number')
        return default
    if not math.isfinite(v) or v < low:
        errors.append(f'{where}.{key}: {v} must be a finite number >= {low:g}')
        return default
    return v


def load_config(family: str, path: Path, overrides: dict[str, Any] | None = None) -> dict:
    """Read and validate an identification file (every problem in one ValueError): ``safety``
    (the :class:`Safety` fields) and ``schedule`` (a list of segments ``{duration, u, u_end,
    torque, torque_end, brake, hold, pump, label}``; none: the default schedule)."""
    from hydro_controllers.registry import read_controller_file
    if family != FAMILY:
        raise ValueError(f'unknown controller family {family!r} here; this module is the '
                         f'{FAMILY} family of {MACHINE}')
    data, errors = read_controller_file(Path(path), family, MACHINE, SECTIONS, overrides)
    sf = data.get('safety') or {}
    if not isinstance(sf, dict):
        errors.append('safety: must be a mapping')
        sf = {}
    d = Safety()
    known = tuple(Safety.__dataclass_fields__)
    errors += [f'safety.{k}: unknown key (known: {", ".join(known)})' for k in sf
               if k not in known]
    safety = {k: _float(sf, k, 'safety', errors, getattr(d, k), 0.0) for k in known}
    if not safety['pressure_low'] < safety['pressure_high']:
        errors.append('safety: pressure_low must be below pressure_high')
    schedule = []
    raw = data.get('schedule')
    if raw is not None:
        if not isinstance(raw, list) or not raw:
            errors.append('schedule: must be a non-empty list of segments')
            raw = []
        keys = tuple(Segment.__dataclass_fields__)
        for i, seg in enumerate(raw):
            where = f'schedule[{i}]'
            if not isinstance(seg, dict):
                errors.append(f'{where}: must be a mapping')
                continue
            errors += [f'{where}.{k}: unknown key (known: {", ".join(keys)})' for k in seg
                       if k not in keys]
            pump = seg.get('pump', 'band')
            if pump not in PUMP_MODES:
                errors.append(f'{where}.pump: {pump!r} (known: {", ".join(PUMP_MODES)})')
                pump = 'band'
            dur = _float(seg, 'duration', where, errors, 1.0, 0.0)
            if dur <= 0.0:
                errors.append(f'{where}.duration: must be > 0 s')
            ends = {k: (_float(seg, k, where, errors, 0.0) if seg.get(k) is not None
                        else None) for k in ('u_end', 'torque_end')}
            if ends['u_end'] is not None and ends['torque_end'] is not None:
                errors.append(f'{where}: u_end (a voltage ramp) and torque_end (a shaft-torque '
                              'ramp) exclude each other')
            schedule.append({'duration': dur, 'u': _float(seg, 'u', where, errors, 0.0),
                             'torque': _float(seg, 'torque', where, errors, 0.0), **ends,
                             'brake': _float(seg, 'brake', where, errors, 0.0, 0.0),
                             'hold': _float(seg, 'hold', where, errors, 0.0, 0.0),
                             'pump': pump, 'label': str(seg.get('label', ''))})
    if errors:
        raise ValueError(f'{path}: ' + '; '.join(errors))
    return {'family': family, 'machine': MACHINE, 'source': str(path), 'safety': safety,
            'schedule': schedule or None}


def make(cfg: dict, control_period: float) -> IdentificationExperiment:
    """The experiment of a validated config (:func:`load_config`)."""
    schedule = None
    if cfg.get('schedule'):
        schedule = [Segment(**s) for s in cfg['schedule']]
    return IdentificationExperiment(schedule, Safety(**cfg.get('safety', {})))


__all__ = ['CHANNELS', 'IdentificationExperiment', 'Safety', 'Segment', 'default_schedule',
           'load_config', 'make']
