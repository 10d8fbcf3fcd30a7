"""Speed references of the pressure-coupling drive (seed 003, Ahn, Ho & Do 2011, Sect. 4.2,
Figs. 5-6): the Japanese 10-mode cycle, a multiple step, a sine and a triangle, as trajectory
types of their own (entry points of ``hydro.trajectory_types``,
:func:`hydro_controllers.trajectories.plugin_trajectory_types`).

The drive is speed controlled: its joint is the flywheel shaft, and a reference gives the
speed w_d (``velocity``), its derivatives w_d' (``acceleration``) and w_d'' (``jerk``), and the
angle (``position``, the integral of w_d from 0). The sliding-mode laws need y_d'' = w_d''
(seed eq. (18)): every reference here has continuous w_d and w_d' and a bounded w_d''.

How: a piecewise-linear speed schedule whose corners are rounded over ``blend`` seconds. A
corner at t_k where the slope changes by dm_k contributes dm_k r(t - t_k), r the ramp
max(0, x) smoothed by a quintic smoothstep over [-blend/2, blend/2]; its integral and
derivatives are closed-form polynomials, so sampling is stateless and exact. A step of a
multiple step is a ramp of ``rise`` s with both corners rounded.

Units: the specs take speeds in rpm (the paper's unit) unless ``unit: rad/s``; everything
returned is SI (rad, rad/s, rad/s^2, rad/s^3).

The 10-mode cycle: the Japanese 10-mode urban cycle (135 s, 0.664 km, 17.7 km/h on average,
40 km/h at most) played as a speed schedule with 40 km/h scaled to ``peak`` (default 1000 rpm,
as the paper's Fig. 5a reaches about that; speed in rpm = 25 x km/h). The breakpoints below
are a reconstruction from the cycle's published shape -- idle, a 20 km/h cruise, idle, an
acceleration to a 40 km/h cruise, a deceleration through a short 20 km/h plateau to rest --
with the segment times chosen so that it matches the published duration, peak and distance
(the official table was not at hand); :func:`ten_mode_summary` prints its figures.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

from hydro_controllers.trajectories import Sample, Trajectory

RPM = 2.0 * math.pi / 60.0
KMH_TO_RPM = 25.0          # 40 km/h -> 1000 rpm at the default peak

#: the 10-mode schedule as (time s, speed km/h) breakpoints, linear in between (see above)
TEN_MODE_KMH: tuple[tuple[float, float], ...] = (
    (0.0, 0.0), (20.0, 0.0),            # idle 20 s
    (27.0, 20.0), (42.0, 20.0),         # 0 -> 20 km/h in 7 s, cruise 15 s
    (49.0, 0.0), (65.0, 0.0),           # 20 -> 0 in 7 s, idle 16 s
    (79.0, 40.0), (109.5, 40.0),        # 0 -> 40 km/h in 14 s, cruise 30.5 s
    (119.5, 20.0), (123.5, 20.0),       # 40 -> 20 in 10 s, cruise 4 s
    (130.5, 0.0), (135.0, 0.0),         # 20 -> 0 in 7 s, idle to 135 s
)


def _corner(x: float, b: float) -> tuple[float, float, float, float]:
    """The smoothed ramp r(x) = max(0, x) rounded over [-b/2, b/2]: (integral of r, r, r',
    r'') at x. r' is the quintic smoothstep, so r is C3."""
    if b <= 0.0:
        if x <= 0.0:
            return 0.0, 0.0, 0.0, 0.0
        return 0.5 * x * x, x, 1.0, 0.0
    h = 0.5 * b
    if x <= -h:
        return 0.0, 0.0, 0.0, 0.0
    if x >= h:
        return 0.5 * x * x + b * b / 56.0, x, 1.0, 0.0
    u = (x + h) / b
    u2 = u * u
    u3 = u2 * u
    u4 = u3 * u
    return (b * b * (0.5 * u4 * u - 0.5 * u4 * u2 + u4 * u3 / 7.0),
            b * (2.5 * u4 - 3.0 * u4 * u + u4 * u2),
            10.0 * u3 - 15.0 * u4 + 6.0 * u4 * u,
            (30.0 * u2 - 60.0 * u3 + 30.0 * u4) / b)


class SpeedProfile(Trajectory):
    """A piecewise-linear speed schedule (rad/s) through ``points`` ((t, w) pairs, times
    increasing), its corners rounded over ``blend`` s; constant before the first and after the
    last point. ``start`` is the angle at t = 0 (0). A corner is rounded on both sides of its
    time: a profile that starts from rest begins with a flat segment of at least blend/2."""

    def __init__(self, points: Sequence[tuple[float, float]], blend: float = 1.0) -> None:
        pts = [(float(t), float(w)) for t, w in points]
        if len(pts) < 1:
            raise ValueError('a speed profile needs at least one point')
        for (t0, _), (t1, _) in zip(pts, pts[1:]):
            if not t1 > t0:
                raise ValueError(f'speed profile times must increase ({t0} then {t1})')
        gaps = [t1 - t0 for (t0, _), (t1, _) in zip(pts, pts[1:])]
        if not (math.isfinite(blend) and blend >= 0.0):
            raise ValueError(f'blend must be >= 0 s, not {blend!r}')
        if gaps and blend > min(gaps) + 1e-12:
            raise ValueError(f'blend {blend} s is longer than the shortest segment '
                             f'({min(gaps)} s): corners would overlap')
        self.points = pts
        self.blend = float(blend)
        self.start = 0.0
        self.duration = pts[-1][0] + 0.5 * self.blend
        self.w0 = pts[0][1]
        slopes = [0.0] + [(w1 - w0) / (t1 - t0) for (t0, w0), (t1, w1) in zip(pts, pts[1:])] \
            + [0.0]
        self.corners = [(pts[k][0], slopes[k + 1] - slopes[k]) for k in range(len(pts))]
        self.corners = [(t, dm) for t, dm in self.corners if dm != 0.0]

    def sample(self, t: float) -> Sample:
        p, w, a, j = self.w0 * t, self.w0, 0.0, 0.0
        for tk, dm in self.corners:
            ip, r, r1, r2 = _corner(t - tk, self.blend)
            # the corner's contribution to the angle counts from t = 0
            ip0 = _corner(-tk, self.blend)[0]
            p += dm * (ip - ip0)
            w += dm * r
            a += dm * r1
            j += dm * r2
        return p, w, a, j


class SpeedSine(Trajectory):
    """w = offset - amplitude cos(2 pi f (t - lead_in)) after a rest-to-rest quintic lead-in
    from 0 to offset - amplitude over ``lead_in`` s (so w, w' are continuous; w'' steps at the
    lead-in's end), for ``cycles`` periods; then held at the last value (rad/s)."""

    def __init__(self, offset: float, amplitude: float, frequency: float,
                 lead_in: float = 5.0, cycles: float = 2.0) -> None:
        if not (frequency > 0 and lead_in > 0 and cycles > 0):
            raise ValueError('speed sine: frequency, lead_in and cycles must be > 0')
        self.offset, self.amplitude, self.frequency = float(offset), float(amplitude), \
            float(frequency)
        self.lead_in, self.cycles = float(lead_in), float(cycles)
        self.start = 0.0
        self.duration = self.lead_in + self.cycles / self.frequency
        self._low = self.offset - self.amplitude
        # the lead-in is a quintic, w = low s(t/T) with s the smoothstep: its angle
        self._angle_lead = self._low * self.lead_in / 2.0

    def _quintic(self, t: float) -> Sample:
        T = self.lead_in
        u = min(max(t / T, 0.0), 1.0)
        s = u ** 3 * (10 - 15 * u + 6 * u * u)
        s1 = 30 * u * u * (1 - u) ** 2 / T
        s2 = 60 * u * (1 - u) * (1 - 2 * u) / (T * T)
        # integral of s over [0, u] times T
        si = T * (2.5 * u ** 4 - 3.0 * u ** 5 + u ** 6)
        return self._low * si, self._low * s, self._low * s1, self._low * s2

    def sample(self, t: float) -> Sample:
        if t <= 0.0:
            return 0.0, 0.0, 0.0, 0.0
        if t < self.lead_in:
            return self._quintic(t)
        end = min(t, self.duration) - self.lead_in
        om = 2.0 * math.pi * self.frequency
        a_, off = self.amplitude, self.offset
        w = off - a_ * math.cos(om * end)
        angle = self._angle_lead + off * end - a_ * math.sin(om * end) / om
        if t > self.duration:
            return angle + w * (t - self.duration), w, 0.0, 0.0
        return angle, w, a_ * om * math.sin(om * end), a_ * om * om * math.cos(om * end)


# --- specs -----------------------------------------------------------------------------------

def _unit(spec: dict[str, Any], kind: str) -> float:
    unit = spec.get('unit', 'rpm')
    if unit == 'rpm':
        return RPM
    if unit in ('rad/s', 'rad_s'):
        return 1.0
    raise ValueError(f"trajectory {kind!r}: unit must be 'rpm' or 'rad/s', not {unit!r}")


def _number(spec: dict[str, Any], key: str, kind: str, default: float | None = None,
            positive: bool = False, nonnegative: bool = False) -> float:
    if key not in spec:
        if default is None:
            raise ValueError(f'trajectory {kind!r}: missing {key}')
        return default
    v = spec[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f'trajectory {kind!r}: {key} must be a finite number, not {v!r}')
    if positive and not v > 0:
        raise ValueError(f'trajectory {kind!r}: {key} must be > 0, not {v!r}')
    if nonnegative and v < 0:
        raise ValueError(f'trajectory {kind!r}: {key} must be >= 0, not {v!r}')
    return float(v)


def _check_keys(spec: dict[str, Any], kind: str, allowed: set[str]) -> None:
    unknown = sorted(set(spec) - allowed - {'type'})
    if unknown:
        raise ValueError(f'trajectory {kind!r}: unknown {", ".join(unknown)} (allowed: '
                         f'{", ".join(sorted(allowed))})')


def speed_profile(spec: dict[str, Any]) -> SpeedProfile:
    """``{type: speed_profile, points: [[t, w], ...], blend: 1.0, unit: rpm}``."""
    kind = 'speed_profile'
    _check_keys(spec, kind, {'points', 'blend', 'unit'})
    scale = _unit(spec, kind)
    pts = spec.get('points')
    if not isinstance(pts, (list, tuple)) or not pts:
        raise ValueError(f'trajectory {kind!r}: points must be a list of [t, speed] pairs')
    out = []
    for p in pts:
        if not isinstance(p, (list, tuple)) or len(p) != 2 or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
                for x in p):
            raise ValueError(f'trajectory {kind!r}: point {p!r} is not [t, speed]')
        out.append((float(p[0]), float(p[1]) * scale))
    return SpeedProfile(out, _number(spec, 'blend', kind, 1.0, nonnegative=True))


def speed_steps(spec: dict[str, Any]) -> SpeedProfile:
    """``{type: speed_steps, levels: [0, 300, 600, 900, 600, 300], hold: 10, rise: 1.0,
    blend: 0.5, unit: rpm}``: each level held ``hold`` s, reached by a ramp of ``rise`` s at
    the start of its interval (the first level from t = 0) -- the paper's multiple step
    (Fig. 5b, 6c) with finite rise times."""
    kind = 'speed_steps'
    _check_keys(spec, kind, {'levels', 'hold', 'rise', 'blend', 'unit'})
    scale = _unit(spec, kind)
    levels = spec.get('levels')
    if not isinstance(levels, (list, tuple)) or not levels or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
            for x in levels):
        raise ValueError(f'trajectory {kind!r}: levels must be a list of speeds')
    hold = _number(spec, 'hold', kind, 10.0, positive=True)
    rise = _number(spec, 'rise', kind, 1.0, positive=True)
    blend = _number(spec, 'blend', kind, min(0.5, rise), nonnegative=True)
    if rise >= hold:
        raise ValueError(f'trajectory {kind!r}: rise ({rise} s) must be shorter than hold '
                         f'({hold} s)')
    # a first level other than 0 is reached from rest by a ramp after one blend at rest
    lead = blend if float(levels[0]) != 0.0 else 0.0
    pts: list[tuple[float, float]] = [(0.0, 0.0)] + ([(lead, 0.0)] if lead > 0.0 else [])
    for k, lev in enumerate(levels):
        t0 = k * hold + lead
        w = float(lev) * scale
        if k == 0 and w == 0.0:
            continue
        if pts[-1][0] < t0:
            pts.append((t0, pts[-1][1]))
        pts.append((t0 + rise, w))
    pts.append((len(levels) * hold + lead, pts[-1][1]))
    return SpeedProfile(pts, blend)


def speed_triangle(spec: dict[str, Any]) -> SpeedProfile:
    """``{type: speed_triangle, low: 0, high: 800, period: 40, cycles: 2, blend: 2.0,
    unit: rpm}``: held at ``low`` for ``blend`` s, then from ``low`` up to ``high`` in half a
    period and back, ``cycles`` times, corners rounded over ``blend`` s (the paper's Fig. 5d;
    the rounding takes ``high`` down by slope x blend / 8)."""
    kind = 'speed_triangle'
    _check_keys(spec, kind, {'low', 'high', 'period', 'cycles', 'blend', 'unit'})
    scale = _unit(spec, kind)
    low = _number(spec, 'low', kind, 0.0) * scale
    high = _number(spec, 'high', kind) * scale
    period = _number(spec, 'period', kind, 40.0, positive=True)
    cycles = int(_number(spec, 'cycles', kind, 2.0, positive=True))
    blend = _number(spec, 'blend', kind, 2.0, nonnegative=True)
    lead = blend          # held at low for one blend, so the first corner starts at rest
    pts = [(0.0, low)]
    for c in range(cycles):
        pts.append((lead + c * period + period / 2.0, high))
        pts.append((lead + (c + 1) * period, low))
    if lead > 0.0:
        pts.insert(1, (lead, low))
    return SpeedProfile(pts, blend)


def speed_sine(spec: dict[str, Any]) -> SpeedSine:
    """``{type: speed_sine, offset: 500, amplitude: 300, frequency: 0.05, lead_in: 5,
    cycles: 2, unit: rpm}`` (the paper's Fig. 5c: 500 + 300 sin(2 pi 0.05 t) rpm, here started
    at its lowest point after a lead-in from rest)."""
    kind = 'speed_sine'
    _check_keys(spec, kind, {'offset', 'amplitude', 'frequency', 'lead_in', 'cycles', 'unit'})
    scale = _unit(spec, kind)
    return SpeedSine(_number(spec, 'offset', kind) * scale,
                     _number(spec, 'amplitude', kind) * scale,
                     _number(spec, 'frequency', kind, positive=True),
                     _number(spec, 'lead_in', kind, 5.0, positive=True),
                     _number(spec, 'cycles', kind, 2.0, positive=True))


def ten_mode(spec: dict[str, Any]) -> SpeedProfile:
    """``{type: ten_mode, peak: 1000, repeats: 1, blend: 1.0, unit: rpm}``: the 10-mode cycle
    (:data:`TEN_MODE_KMH`) with 40 km/h played as ``peak``."""
    kind = 'ten_mode'
    _check_keys(spec, kind, {'peak', 'repeats', 'blend', 'unit'})
    scale = _unit(spec, kind)
    peak = _number(spec, 'peak', kind, 1000.0, positive=True) * scale
    repeats = int(_number(spec, 'repeats', kind, 1.0, positive=True))
    k = peak / 40.0
    length = TEN_MODE_KMH[-1][0]
    pts: list[tuple[float, float]] = []
    for r in range(repeats):
        for t, v in TEN_MODE_KMH:
            if r and t == 0.0:
                continue
            pts.append((r * length + t, v * k))
    return SpeedProfile(pts, _number(spec, 'blend', kind, 1.0, nonnegative=True))


def ten_mode_summary() -> dict[str, float]:
    """Duration (s), distance (km), mean and peak speed (km/h) of :data:`TEN_MODE_KMH`."""
    dist = sum(0.5 * (v0 + v1) / 3.6 * (t1 - t0)
               for (t0, v0), (t1, v1) in zip(TEN_MODE_KMH, TEN_MODE_KMH[1:]))
    dur = TEN_MODE_KMH[-1][0]
    return {'duration_s': dur, 'distance_km': dist / 1000.0,
            'mean_kmh': dist / dur * 3.6, 'peak_kmh': max(v for _, v in TEN_MODE_KMH)}


#: the paper's four references (Sect. 4.2) as specs, and the multiple step's 50 N m brake
PAPER_REFERENCES: dict[str, dict[str, Any]] = {
    'ten_mode': {'type': 'ten_mode', 'peak': 1000.0},
    'multiple_step': {'type': 'speed_steps', 'levels': [0, 300, 600, 900, 600, 300],
                      'hold': 10.0, 'rise': 1.0},
    'sine': {'type': 'speed_sine', 'offset': 500.0, 'amplitude': 300.0, 'frequency': 0.05,
             'lead_in': 5.0, 'cycles': 2.0},
    'triangle': {'type': 'speed_triangle', 'low': 0.0, 'high': 800.0, 'period': 40.0,
                 'cycles': 2},
}

__all__ = ['KMH_TO_RPM', 'PAPER_REFERENCES', 'RPM', 'SpeedProfile', 'SpeedSine', 'TEN_MODE_KMH',
           'speed_profile', 'speed_sine', 'speed_steps', 'speed_triangle', 'ten_mode',
           'ten_mode_summary']
