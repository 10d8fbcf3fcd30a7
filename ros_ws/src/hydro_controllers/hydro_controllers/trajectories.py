"""Reference trajectories with the derivatives the control laws need (position, velocity,
acceleration, jerk), as plain objects of time.

The sliding-mode laws of seed 000 ((A20)-(A28), seed eqs. (28)-(40)) need ``q_d`` three times
differentiable; every trajectory here has continuous position, velocity and acceleration and
a bounded, piecewise continuous jerk (the jerk of a cycloid or a quintic steps at the ends of
a segment, which only steps the feedforward ``q_d'''`` of the law):

* :class:`Sine` -- offset + amplitude sin(2 pi f t + phase), started from rest at ``offset``
  by a C3 amplitude ramp (seed 001 Sect. V-A sine);
* :class:`MultiCycloidal` -- segments of cycloidal motion with dwells, seed 001 eqs. (23)-(26);
* :class:`MinimumJerk` -- point-to-point quintic (minimum jerk for rest-to-rest motion);
* :class:`Constant` -- hold a position;
* :class:`JointSet` -- one trajectory per joint for multi-joint machines.

``sample(t)`` returns four floats for a single joint; ``sample_joints(t)`` returns four lists
(one entry per joint) for any trajectory, and :func:`reference` builds the
:class:`~hydro_msgs_py.domain.Reference` the controllers read. :func:`make_trajectory` builds
any of them from a dict (a parameter file or a scenario's spec), :func:`default_trajectory`
gives each machine's default manoeuvre. A plug-in may add trajectory types of its own
(:func:`plugin_trajectory_types`).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

from hydro_msgs_py.domain import Reference

Sample = tuple[float, float, float, float]
TWO_PI = 2.0 * math.pi


class Trajectory:
    """Base class: a single-joint reference. Subclasses implement :meth:`sample`.

    Attributes
    ----------
    start:
        Position at t = 0 (rad or m): where the machine should rest when the run starts.
    duration:
        s, time after which the reference no longer changes (``math.inf`` if it never stops).
    """

    joints = 1
    start: float = 0.0
    duration: float = 0.0

    def sample(self, t: float) -> Sample:
        """(position, velocity, acceleration, jerk) at time ``t`` (s)."""
        raise NotImplementedError

    def sample_joints(self, t: float) -> tuple[list[float], list[float], list[float], list[float]]:
        """The sample at ``t`` as four lists with one entry per joint."""
        p, v, a, j = self.sample(t)
        return [p], [v], [a], [j]

    @property
    def starts(self) -> list[float]:
        """Start positions per joint."""
        return [self.start]


class Constant(Trajectory):
    """Hold ``position`` for ever.

    Parameters
    ----------
    position:
        rad or m.
    """

    def __init__(self, position: float) -> None:
        self.start = float(position)
        self.duration = 0.0

    def sample(self, t: float) -> Sample:
        return self.start, 0.0, 0.0, 0.0


def _smoothstep7(x: float) -> tuple[float, float, float, float]:
    """C3 ramp r(x) = 35x^4 - 84x^5 + 70x^6 - 20x^7 on [0, 1] and its first three derivatives
    (r', r'', r''' vanish at both ends)."""
    if x <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0, 0.0, 0.0
    x2 = x * x
    x3 = x2 * x
    r = x3 * x * (35.0 - 84.0 * x + 70.0 * x2 - 20.0 * x3)
    r1 = x3 * (140.0 - 420.0 * x + 420.0 * x2 - 140.0 * x3)
    r2 = x2 * (420.0 - 1680.0 * x + 2100.0 * x2 - 840.0 * x3)
    r3 = x * (840.0 - 5040.0 * x + 8400.0 * x2 - 4200.0 * x3)
    return r, r1, r2, r3


class Sine(Trajectory):
    """offset + amplitude * r(t) * [sin(2 pi f t + phase) - sin(phase)], started from rest.

    r(t) is a C3 amplitude ramp (7th-order smoothstep) from 0 to 1 over ``ramp_time``, so the
    reference starts at rest at ``offset`` (position ``offset``, velocity, acceleration and
    jerk zero) whatever the phase. With ``ramp_time = 0`` it is the plain sine, shifted so it
    passes through ``offset`` at t = 0. Before ``t0`` the reference holds ``offset``.

    Parameters
    ----------
    offset:
        rad or m, the start position and centre of the oscillation (for phase 0).
    amplitude:
        rad or m.
    frequency:
        Hz, > 0.
    phase:
        rad.
    ramp_time:
        s, amplitude ramp length; default one period.
    t0:
        s, start time.
    duration:
        s, nominal length of a run on this reference (a sine never stops); default 10 periods.
    """

    def __init__(self, offset: float, amplitude: float, frequency: float, phase: float = 0.0,
                 ramp_time: float | None = None, t0: float = 0.0,
                 duration: float | None = None) -> None:
        if not frequency > 0:
            raise ValueError(f'sine: frequency must be > 0 Hz, got {frequency}')
        self.start = float(offset)
        self.amplitude = float(amplitude)
        self.frequency = float(frequency)
        self.phase = float(phase)
        self.ramp_time = 1.0 / self.frequency if ramp_time is None else float(ramp_time)
        if self.ramp_time < 0:
            raise ValueError(f'sine: ramp_time must be >= 0 s, got {ramp_time}')
        self.t0 = float(t0)
        self.duration = self.t0 + (10.0 / self.frequency if duration is None else float(duration))
        self._w = TWO_PI * self.frequency
        self._s0 = math.sin(self.phase)

    def sample(self, t: float) -> Sample:
        tau = t - self.t0
        if tau <= 0.0:
            return self.start, 0.0, 0.0, 0.0
        w = self._w
        arg = w * tau + self.phase
        sn = math.sin(arg)
        cs = math.cos(arg)
        g = sn - self._s0
        g1 = w * cs
        g2 = -w * w * sn
        g3 = -w * w * w * cs
        if self.ramp_time > 0.0 and tau < self.ramp_time:
            T = self.ramp_time
            r, r1, r2, r3 = _smoothstep7(tau / T)
            r1 /= T
            r2 /= T * T
            r3 /= T * T * T
        else:
            r, r1, r2, r3 = 1.0, 0.0, 0.0, 0.0
        A = self.amplitude
        return (self.start + A * r * g,
                A * (r1 * g + r * g1),
                A * (r2 * g + 2.0 * r1 * g1 + r * g2),
                A * (r3 * g + 3.0 * r2 * g1 + 3.0 * r1 * g2 + r * g3))


class MultiCycloidal(Trajectory):
    """Segments of cycloidal rest-to-rest motion with dwells, (T1)-(T2) of
    docs/models/pneumatic_cylinder.md (seed 001 eqs. (23)-(26)).

    In a segment of length ``2 pi / omega`` starting at y0, with tau the time since its start,
    y_d = y0 - (A / omega^2) sin(omega tau) + (A / omega) tau (T1), y_d'' = A sin(omega tau),
    y_d''' = omega A cos(omega tau) (T2), displacement 2 pi A / omega^2. Here each segment is
    given by its displacement and duration, so omega = 2 pi / duration and
    A = displacement omega^2 / (2 pi). Velocity and acceleration are zero at both ends of a
    segment; the jerk steps (by omega A) at the segment ends.

    Parameters
    ----------
    start:
        Initial position (rad or m).
    segments:
        Sequence of (displacement, duration s > 0, dwell_after s >= 0).
    t0:
        s, rest at ``start`` before the first segment.
    """

    def __init__(self, start: float, segments: Sequence[Sequence[float]], t0: float = 0.0) -> None:
        self.start = float(start)
        self.t0 = float(t0)
        if self.t0 < 0:
            raise ValueError(f'cycloidal: t0 must be >= 0 s, got {t0}')
        segs = []
        t = self.t0
        y = self.start
        for i, seg in enumerate(segments):
            try:
                disp, dur, dwell = (float(v) for v in seg)
            except (TypeError, ValueError):
                raise ValueError(f'cycloidal: segment {i} must be (displacement, duration, '
                                 f'dwell_after), got {seg!r}') from None
            if not dur > 0 or not dwell >= 0 or not math.isfinite(disp):
                raise ValueError(f'cycloidal: segment {i}: duration must be > 0 s and '
                                 f'dwell_after >= 0 s, got {seg!r}')
            w = TWO_PI / dur
            A = disp * w * w / TWO_PI
            segs.append((t, t + dur, y, A, w))
            t += dur + dwell
            y += disp
        self.segments = segs
        self.duration = t
        self.goal = y

    @staticmethod
    def displacement(A: float, omega: float) -> float:
        """Displacement 2 pi A / omega^2 of one segment (T2)."""
        return TWO_PI * A / (omega * omega)

    def sample(self, t: float) -> Sample:
        y = self.start
        for ts, te, y0, A, w in self.segments:
            if t < ts:
                return y0, 0.0, 0.0, 0.0
            if t < te:
                tau = t - ts
                sn = math.sin(w * tau)
                cs = math.cos(w * tau)
                return (y0 - A / (w * w) * sn + A / w * tau, A / w * (1.0 - cs), A * sn,
                        w * A * cs)
            y = y0 + TWO_PI * A / (w * w)
        return y, 0.0, 0.0, 0.0


class MinimumJerk(Trajectory):
    """Point-to-point minimum-jerk motion (quintic 10 x^3 - 15 x^4 + 6 x^5 of x = (t - t0)/T),
    at rest at both ends; the jerk steps at the ends (60 (goal - start) / T^3).

    Parameters
    ----------
    start, goal:
        rad or m.
    duration:
        s, > 0.
    t0:
        s, start time (holds ``start`` before).
    """

    def __init__(self, start: float, goal: float, duration: float, t0: float = 0.0) -> None:
        if not duration > 0:
            raise ValueError(f'minimum_jerk: duration must be > 0 s, got {duration}')
        self.start = float(start)
        self.goal = float(goal)
        self.T = float(duration)
        self.t0 = float(t0)
        self.duration = self.t0 + self.T

    def sample(self, t: float) -> Sample:
        x = (t - self.t0) / self.T
        if x <= 0.0:
            return self.start, 0.0, 0.0, 0.0
        if x >= 1.0:
            return self.goal, 0.0, 0.0, 0.0
        d = self.goal - self.start
        T = self.T
        x2 = x * x
        return (self.start + d * x2 * x * (10.0 - 15.0 * x + 6.0 * x2),
                d / T * x2 * (30.0 - 60.0 * x + 30.0 * x2),
                d / (T * T) * x * (60.0 - 180.0 * x + 120.0 * x2),
                d / (T * T * T) * (60.0 - 360.0 * x + 360.0 * x2))


class Trials(Trajectory):
    """A task repeated as trials, back to back: trial i runs ``trajectory`` over
    [i T, (i + 1) T), T = ``period`` (default: the task's duration), and the reference stays at
    the task's end after the last trial. The machine is not reset between trials (the plant
    runs on), so each trial starts in the state the previous one left it: what repetitive and
    iterative-learning controllers (and a double-lift crane's repeated lifts) are tuned on.
    ``trial(t)`` is the index of the trial at time t.

    The task must end where it started (position, and rest) for the trials to join smoothly;
    :func:`make_trajectory` checks the position.
    """

    def __init__(self, trajectory: Trajectory, trials: int, period: float | None = None):
        if trials < 1:
            raise ValueError('trials: need at least one trial')
        task = trajectory.duration if period is None else float(period)
        if not (math.isfinite(task) and task > 0):
            raise ValueError('trials: the task needs a finite duration > 0 (or a period)')
        self.task, self.trials, self.period = trajectory, int(trials), task
        self.joints = trajectory.joints
        self.start = trajectory.start
        self.duration = self.trials * self.period

    def trial(self, t: float) -> int:
        return min(self.trials - 1, max(0, int(t // self.period)))

    def _local(self, t: float) -> float:
        if t >= self.duration:
            return self.period
        return t - self.trial(t) * self.period

    def sample(self, t: float) -> Sample:
        return self.task.sample(self._local(t))

    def sample_joints(self, t: float) -> tuple[list[float], list[float], list[float], list[float]]:
        return self.task.sample_joints(self._local(t))

    @property
    def starts(self) -> list[float]:
        return self.task.starts


class JointSet(Trajectory):
    """One single-joint trajectory per joint.

    Parameters
    ----------
    trajectories:
        Sequence of single-joint trajectories, in joint order.
    """

    def __init__(self, trajectories: Sequence[Trajectory]) -> None:
        if not trajectories:
            raise ValueError('joints: need at least one trajectory')
        self.trajectories = list(trajectories)
        self.joints = len(self.trajectories)
        self.start = self.trajectories[0].start
        self.duration = max(tr.duration for tr in self.trajectories)

    def sample(self, t: float) -> Sample:
        """The first joint's sample (single-joint callers)."""
        return self.trajectories[0].sample(t)

    def sample_joints(self, t: float) -> tuple[list[float], list[float], list[float], list[float]]:
        p, v, a, j = zip(*(tr.sample(t) for tr in self.trajectories))
        return list(p), list(v), list(a), list(j)

    @property
    def starts(self) -> list[float]:
        return [tr.start for tr in self.trajectories]


def reference(traj: Trajectory, t: float, stamp_ns: int | None = None) -> Reference:
    """The :class:`Reference` of ``traj`` at time ``t`` (stamp defaults to ``t`` in ns).

    Parameters
    ----------
    traj:
        Any trajectory.
    t:
        Trajectory time, s.
    stamp_ns:
        Stamp of the reference; ``round(t * 1e9)`` if None.

    Returns
    -------
    Reference
        Lists with one entry per joint.
    """
    p, v, a, j = traj.sample_joints(t)
    return Reference(stamp_ns=int(round(t * 1e9)) if stamp_ns is None else stamp_ns,
                     position=p, velocity=v, acceleration=a, jerk=j)


# --- construction from a spec ---------------------------------------------------------------

_SPECS: dict[str, tuple[type, tuple[str, ...], tuple[str, ...]]] = {
    # type: (class, required keys, optional keys)
    'constant': (Constant, ('position',), ()),
    'sine': (Sine, ('offset', 'amplitude', 'frequency'), ('phase', 'ramp_time', 't0', 'duration')),
    'cycloidal': (MultiCycloidal, ('start', 'segments'), ('t0',)),
    'minimum_jerk': (MinimumJerk, ('start', 'goal', 'duration'), ('t0',)),
}
_ALIASES = {'multi_cycloidal': 'cycloidal', 'min_jerk': 'minimum_jerk', 'quintic': 'minimum_jerk',
            'hold': 'constant'}
TRAJECTORY_TYPES = tuple(sorted(_SPECS)) + ('joints', 'trials')


def make_trajectory(spec: dict[str, Any]) -> Trajectory:
    """Build a trajectory from a dict.

    Examples: ``{'type': 'cycloidal', 'start': 0.0, 't0': 1.0, 'segments': [[0.4, 1.6, 1.4],
    [-0.4, 5.0, 1.0]]}``, ``{'type': 'sine', 'offset': 0.2, 'amplitude': 0.1, 'frequency':
    0.25}``, ``{'type': 'minimum_jerk', 'start': 0, 'goal': 0.5, 'duration': 2}``,
    ``{'type': 'constant', 'position': 0.1}``, ``{'type': 'joints', 'joints': [spec, ...]}``,
    ``{'type': 'trials', 'trials': 5, 'trajectory': spec}`` (:class:`Trials`); and the types
    plug-ins install (:func:`plugin_trajectory_types`). Segments may also be dicts
    ``{'displacement', 'duration', 'dwell_after'}`` or, in seed
    001's form, ``{'acceleration', 'omega', 'dwell_after'}`` (A in m/s^2, omega in rad/s).

    Parameters
    ----------
    spec:
        Mapping with ``type`` (one of :data:`TRAJECTORY_TYPES`) and that type's keys.

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        Unknown type, missing or unknown keys, non-numeric or invalid values.
    """
    if not isinstance(spec, dict):
        raise ValueError(f'trajectory spec must be a mapping, got {type(spec).__name__}')
    # whatever the spec holds (not necessarily a string): an unknown type is reported below
    kind: Any = spec.get('type')
    kind = _ALIASES.get(kind, kind)
    if kind == 'trials':
        unknown_keys = sorted(set(spec) - {'type', 'trials', 'trajectory', 'period'})
        n, inner = spec.get('trials'), spec.get('trajectory')
        if unknown_keys or isinstance(n, bool) or not isinstance(n, int) or n < 1 \
                or not isinstance(inner, dict):
            raise ValueError("trajectory 'trials': needs 'trials' (a whole number >= 1) and "
                             "'trajectory' (a spec), optionally 'period' (s)"
                             + (f'; unknown: {", ".join(unknown_keys)}' if unknown_keys else ''))
        task = make_trajectory(inner)
        period = spec.get('period')
        if period is not None and (isinstance(period, bool)
                                   or not isinstance(period, (int, float))):
            raise ValueError("trajectory 'trials': 'period' must be a number of seconds")
        end = task.sample_joints(task.duration if period is None else float(period))[0]
        if any(abs(e - s0) > 1e-9 for e, s0 in zip(end, task.starts)):
            raise ValueError("trajectory 'trials': the task must end where it starts "
                             f'(starts {task.starts}, ends {end})')
        return Trials(task, n, None if period is None else float(period))
    if kind == 'joints':
        joints = spec.get('joints')
        if not isinstance(joints, (list, tuple)) or not joints:
            raise ValueError("trajectory 'joints': needs a non-empty list 'joints' of specs")
        return JointSet([make_trajectory(s) for s in joints])
    if kind not in _SPECS:
        plugged = plugin_trajectory_types()
        if isinstance(kind, str) and kind in plugged:
            return _plugged_trajectory(kind, plugged[kind], spec)
        raise ValueError(f'unknown trajectory type {spec.get("type")!r}; known: '
                         f'{", ".join(TRAJECTORY_TYPES + tuple(sorted(plugged)))}')
    cls, required, optional = _SPECS[kind]
    keys = set(spec) - {'type'}
    missing = [k for k in required if k not in keys]
    unknown = sorted(keys - set(required) - set(optional))
    problems = []
    if missing:
        problems.append(f'missing {", ".join(missing)}')
    if unknown:
        problems.append(f'unknown {", ".join(unknown)} (allowed: '
                        f'{", ".join(required + optional)})')
    kwargs: dict[str, Any] = {}
    for key in keys - set(unknown):
        value = spec[key]
        if key == 'segments':
            kwargs[key] = _segments(value)
            continue
        if value is None and key in optional:
            continue
        try:
            kwargs[key] = float(value)
        except (TypeError, ValueError):
            problems.append(f'{key}: {value!r} is not a number')
            continue
        if not math.isfinite(kwargs[key]):
            problems.append(f'{key}: {value!r} is not finite')
    if problems:
        raise ValueError(f'trajectory {kind!r}: ' + '; '.join(problems))
    return cls(**kwargs)


GROUP_TRAJECTORY_TYPES = 'hydro.trajectory_types'


def plugin_trajectory_types() -> dict[str, str]:
    """Trajectory types installed by plug-ins: entry points ``<type> = package.module:factory``
    of the group ``hydro.trajectory_types`` (declared in a package's ``setup.py``, like a
    machine's other parts; :mod:`hydro_msgs_py.plugins`). ``factory(spec)`` takes the whole
    spec (``type`` included) and returns a :class:`Trajectory`, raising ``ValueError`` naming
    what is wrong. A machine whose references are not positions of the built-in shapes (a
    speed-controlled drive's speed schedules) brings its own this way. A built-in type's name
    cannot be taken."""
    from importlib import metadata
    out: dict[str, str] = {}
    for ep in metadata.entry_points(group=GROUP_TRAJECTORY_TYPES):
        if ep.name not in _SPECS and ep.name not in ('joints', 'trials') \
                and ep.name not in _ALIASES:
            out.setdefault(ep.name, ep.value)
    return out


def _plugged_trajectory(kind: str, ref: str, spec: dict[str, Any]) -> Trajectory:
    from hydro_msgs_py.plugins import resolve
    try:
        factory = resolve(ref)
    except Exception as exc:  # noqa: BLE001 -- a broken plug-in is named, not a traceback
        raise ValueError(f'trajectory type {kind!r} ({ref}) does not load: '
                         f'{type(exc).__name__}: {exc}') from None
    traj = factory(spec)
    if not isinstance(traj, Trajectory):
        raise ValueError(f'trajectory type {kind!r} ({ref}) made a {type(traj).__name__}, '
                         'not a Trajectory')
    return traj


def _segments(value: Any) -> list[tuple[float, float, float]]:
    if not isinstance(value, (list, tuple)) or not value:
        raise ValueError("trajectory 'cycloidal': segments must be a non-empty list of "
                         '[displacement, duration, dwell_after]')
    out = []
    for i, seg in enumerate(value):
        if isinstance(seg, dict) and 'acceleration' in seg and 'omega' in seg:
            # seed 001's form (T1)-(T2): acceleration amplitude A (m/s^2), frequency omega
            # (rad/s) -> displacement 2 pi A / omega^2 over 2 pi / omega
            try:
                A, w = float(seg['acceleration']), float(seg['omega'])
                dwell = float(seg.get('dwell_after', 0.0))
            except (TypeError, ValueError):
                raise ValueError(f"trajectory 'cycloidal': segment {i} has a non-number: "
                                 f'{seg!r}') from None
            if not w > 0:
                raise ValueError(f"trajectory 'cycloidal': segment {i}: omega must be > 0")
            seg = (MultiCycloidal.displacement(A, w), TWO_PI / w, dwell)
        elif isinstance(seg, dict):
            try:
                seg = (seg['displacement'], seg['duration'], seg.get('dwell_after', 0.0))
            except KeyError as exc:
                raise ValueError(f"trajectory 'cycloidal': segment {i} lacks {exc}") from None
        elif isinstance(seg, (list, tuple)) and len(seg) == 2:
            seg = (seg[0], seg[1], 0.0)
        if not isinstance(seg, (list, tuple)) or len(seg) != 3:
            raise ValueError(f"trajectory 'cycloidal': segment {i} must be [displacement, "
                             f'duration, dwell_after], got {seg!r}')
        try:
            out.append((float(seg[0]), float(seg[1]), float(seg[2])))
        except (TypeError, ValueError):
            raise ValueError(f"trajectory 'cycloidal': segment {i} has a non-number: "
                             f'{seg!r}') from None
    return out



def paper_sine_spec(frequency: float, periods: float = 2.0) -> dict[str, Any]:
    """Seed 001's sine reference y_d = 0.070 sin(2 pi f t) m (Sect. V-A) as a spec: centred at
    mid-stroke, started from rest by a C3 amplitude ramp over the first period [A], then
    ``periods`` full periods.

    Parameters
    ----------
    frequency:
        Hz (the paper uses 0.25, 0.5 and 1.0).
    periods:
        Full-amplitude periods after the ramp.

    Returns
    -------
    dict
        A ``sine`` spec for :func:`make_trajectory`.
    """
    return {'type': 'sine', 'offset': 0.0, 'amplitude': 0.070, 'frequency': float(frequency),
            'ramp_time': 1.0 / frequency, 'duration': (1.0 + periods) / frequency}


def default_trajectory(machine: str) -> Trajectory:
    """The default manoeuvre of ``machine``: the trajectory spec its plug-in declares
    (:attr:`hydro_msgs_py.plugins.MachinePlugin.trajectory`).

    Parameters
    ----------
    machine:
        Model id.

    Returns
    -------
    Trajectory

    Raises
    ------
    ValueError
        ``machine`` is not installed.
    """
    from hydro_msgs_py.plugins import machine as _machine
    return make_trajectory(_machine(machine).trajectory)


def default_spec(machine: str) -> dict[str, Any]:
    """The default manoeuvre of ``machine`` as a spec (a copy)."""
    import copy
    from hydro_msgs_py.plugins import machine as _machine
    return copy.deepcopy(_machine(machine).trajectory)


__all__ = ['Trajectory', 'Constant', 'Sine', 'MultiCycloidal', 'MinimumJerk', 'JointSet',
           'Trials',
           'reference', 'make_trajectory', 'default_trajectory', 'default_spec',
           'paper_sine_spec', 'plugin_trajectory_types', 'GROUP_TRAJECTORY_TYPES',
           'TRAJECTORY_TYPES']
