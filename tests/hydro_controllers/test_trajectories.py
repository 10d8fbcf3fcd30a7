"""Reference trajectories: derivatives, cycloidal displacements, specs, defaults."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_controllers.trajectories import (Constant, JointSet, MinimumJerk, MultiCycloidal,
                                            Sine, default_trajectory, make_trajectory,
                                            reference)


def _check_derivatives(traj, t0: float, t1: float, h: float = 1e-5, tol: float = 1e-4) -> None:
    """Each returned derivative matches the central difference of the one below it."""
    for t in np.linspace(t0, t1, 97):
        s_minus = np.array(traj.sample(t - h))
        s_plus = np.array(traj.sample(t + h))
        s = np.array(traj.sample(t))
        numeric = (s_plus[:3] - s_minus[:3]) / (2 * h)
        scale = 1.0 + np.abs(s[1:])
        assert np.all(np.abs(numeric - s[1:]) <= tol * scale), (t, numeric, s[1:])


def test_sine_derivatives_and_smooth_start():
    tr = Sine(offset=0.2, amplitude=0.1, frequency=0.5, phase=0.7, ramp_time=1.5)
    assert tr.sample(0.0) == (0.2, 0.0, 0.0, 0.0)
    p, v, a, j = tr.sample(1e-4)
    assert abs(p - 0.2) < 1e-12 and abs(v) < 1e-9 and abs(a) < 1e-6 and abs(j) < 1e-2
    # avoid the ramp end (C3 but not analytic there) and the start
    _check_derivatives(tr, 0.01, 1.49)
    _check_derivatives(tr, 1.51, 6.0)
    # after the ramp it is the plain sine through the offset at t = 0
    t = 3.3
    assert tr.sample(t)[0] == pytest.approx(
        0.2 + 0.1 * (math.sin(2 * math.pi * 0.5 * t + 0.7) - math.sin(0.7)))


def test_sine_without_ramp_is_plain():
    tr = Sine(0.0, 0.07, 0.25, ramp_time=0.0)
    p, v, a, j = tr.sample(1.0)
    w = 2 * math.pi * 0.25
    assert (p, v, a, j) == pytest.approx((0.07 * math.sin(w), 0.07 * w * math.cos(w),
                                          -0.07 * w * w * math.sin(w),
                                          -0.07 * w ** 3 * math.cos(w)))


def test_cycloidal_displacements_match_models_table():
    # the pneumatic trajectories (docs/models/pneumatic_cylinder.md): 2 pi A / omega^2 gives
    # 100, 150, 3 mm from (A, omega)
    for A, w, mm in [(0.63, 6.3, 100.0), (0.94, 6.3, 150.0), (0.21, 20.9, 3.0)]:
        assert MultiCycloidal.displacement(A, w) * 1e3 == pytest.approx(mm, rel=0.02)


def test_cycloidal_segments_and_derivatives():
    segs = [(0.10, 1.0, 2.0), (0.15, 1.0, 2.0), (-0.25, 1.0, 2.0), (0.003, 0.3, 0.0)]
    tr = MultiCycloidal(-0.1, segs, t0=0.5)
    # (T1)-(T2) in segment 2: A = d omega^2 / (2 pi), y'' = A sin(omega tau)
    w = 2 * math.pi / 1.0
    A = 0.15 * w * w / (2 * math.pi)
    ts = 0.5 + 3.0
    tau = 0.3
    p, v, a, j = tr.sample(ts + tau)
    assert p == pytest.approx(0.0 - A / w ** 2 * math.sin(w * tau) + A / w * tau)
    assert v == pytest.approx(A / w * (1 - math.cos(w * tau)))
    assert a == pytest.approx(A * math.sin(w * tau))
    assert j == pytest.approx(w * A * math.cos(w * tau))
    # rest at every segment end, positions add up
    assert tr.sample(0.5 + 1.0 + 1.0) == pytest.approx((0.0, 0.0, 0.0, 0.0))
    assert tr.sample(tr.duration + 1)[0] == pytest.approx(-0.1 + 0.003)
    assert tr.duration == pytest.approx(0.5 + 3 * 3.0 + 0.3)
    for k, (d, dur, dwell) in enumerate(segs):
        start = 0.5 + sum(s[1] + s[2] for s in segs[:k])
        _check_derivatives(tr, start + 0.001, start + dur - 0.001)


def test_minimum_jerk():
    tr = MinimumJerk(0.1, 0.6, 2.0, t0=1.0)
    assert tr.sample(0.5) == (0.1, 0.0, 0.0, 0.0)
    assert tr.sample(2.0)[0] == pytest.approx(0.35)       # midpoint
    assert tr.sample(2.0)[1] == pytest.approx(1.875 * 0.5 / 2.0)  # peak speed 15/8 d/T
    assert tr.sample(3.5) == (0.6, 0.0, 0.0, 0.0)
    _check_derivatives(tr, 1.001, 2.999)


def test_make_trajectory_types_and_aliases():
    tr = make_trajectory({'type': 'cycloidal', 'start': 0.2,
                          'segments': [[0.3, 1.0, 0.5], {'displacement': -0.3, 'duration': 2.0}]})
    assert isinstance(tr, MultiCycloidal) and tr.sample(10.0)[0] == pytest.approx(0.2)
    assert isinstance(make_trajectory({'type': 'multi_cycloidal', 'start': 0,
                                       'segments': [[0.1, 1]]}), MultiCycloidal)
    assert isinstance(make_trajectory({'type': 'sine', 'offset': 0.1, 'amplitude': 0.05,
                                       'frequency': 0.25}), Sine)
    assert isinstance(make_trajectory({'type': 'min_jerk', 'start': 0, 'goal': 1,
                                       'duration': 2}), MinimumJerk)
    assert make_trajectory({'type': 'constant', 'position': 0.3}).sample(5.0) == (0.3, 0, 0, 0)
    js = make_trajectory({'type': 'joints', 'joints': [
        {'type': 'constant', 'position': 0.1}, {'type': 'minimum_jerk', 'start': 0,
                                                'goal': 1, 'duration': 1}]})
    assert isinstance(js, JointSet) and js.joints == 2
    p, v, a, j = js.sample_joints(2.0)
    assert p == [0.1, 1.0] and v == [0.0, 0.0]
    assert js.starts == [0.1, 0.0]


@pytest.mark.parametrize('spec, words', [
    ({'type': 'spline'}, ['unknown trajectory type', 'cycloidal', 'sine']),
    ({'type': 'sine', 'offset': 0, 'amplitude': 1}, ['missing frequency']),
    ({'type': 'sine', 'offset': 0, 'amplitude': 1, 'frequency': 1, 'fase': 1}, ['unknown fase']),
    ({'type': 'sine', 'offset': 'a', 'amplitude': 1, 'frequency': 1}, ['offset', 'not a number']),
    ({'type': 'sine', 'offset': 0, 'amplitude': 1, 'frequency': 0}, ['frequency must be > 0']),
    ({'type': 'cycloidal', 'start': 0, 'segments': []}, ['non-empty list']),
    ({'type': 'cycloidal', 'start': 0, 'segments': [[0.1, -1, 0]]}, ['duration must be > 0']),
    ({'type': 'cycloidal', 'start': 0, 'segments': [[0.1, 'x', 0]]}, ['non-number']),
    ({'type': 'minimum_jerk', 'start': 0, 'goal': 1, 'duration': 0}, ['duration must be > 0']),
    ({'type': 'joints', 'joints': []}, ['non-empty list']),
    ('sine', ['must be a mapping']),
])
def test_bad_specs_raise_clear_errors(spec, words):
    with pytest.raises(ValueError) as exc:
        make_trajectory(spec)
    for w in words:
        assert w in str(exc.value)


def test_default_crane_manoeuvre():
    tr = default_trajectory('forestry_crane')
    assert tr.start == 0.0 and tr.sample(0.0) == (0.0, 0.0, 0.0, 0.0)
    t = np.arange(0.0, tr.duration + 1.0, 1e-3)
    s = np.array([tr.sample(x) for x in t])
    assert s[:, 0].max() == pytest.approx(0.4)              # lift by 0.4 rad
    assert s[-1, 0] == pytest.approx(0.0) and s[-1, 1] == 0.0  # back at rest at the start
    assert s[:, 1].max() > 0 and s[:, 1].min() < 0           # both directions
    # lowering is slower than raising (the valve lowers ~3x slower at full opening)
    assert abs(s[:, 1].min()) < 0.4 * s[:, 1].max()
    assert 8.0 <= tr.duration <= 12.0
    with pytest.raises(ValueError, match='installed: forestry_crane'):
        default_trajectory('excavator')


def test_reference_object():
    ref = reference(Constant(0.25), 1.5)
    assert ref.stamp_ns == 1_500_000_000
    assert ref.position == [0.25] and ref.jerk == [0.0]


def test_a_task_repeated_as_trials_runs_back_to_back():
    """Trials: the task again and again from where it ended (the plant is not reset), the
    reference holding the task's end after the last trial; a task that does not end where it
    starts cannot be repeated."""
    from hydro_controllers.trajectories import Trials, make_trajectory
    task = {'type': 'cycloidal', 'start': 0.0, 't0': 0.5, 'segments': [[0.2, 1.0, 0.5],
                                                                      [-0.2, 1.0, 0.5]]}
    one = make_trajectory(task)
    tr = make_trajectory({'type': 'trials', 'trials': 3, 'trajectory': task})
    assert isinstance(tr, Trials) and tr.duration == pytest.approx(3 * one.duration)
    T = one.duration
    for t in (0.0, 0.7, 1.3, 2.9):
        for i in range(3):
            assert tr.sample(t + i * T) == pytest.approx(one.sample(t)), (t, i)
        assert tr.trial(t + T) == 1
    assert tr.sample(10 * T) == pytest.approx(one.sample(T))
    with pytest.raises(ValueError, match='must end where it starts'):
        make_trajectory({'type': 'trials', 'trials': 2, 'trajectory': {
            'type': 'cycloidal', 'start': 0.0, 'segments': [[0.2, 1.0, 0.5]]}})
    for bad in ({'type': 'trials', 'trials': 0, 'trajectory': task},
                {'type': 'trials', 'trials': 2}, {'type': 'trials', 'trials': 2.5,
                                                  'trajectory': task}):
        with pytest.raises(ValueError, match="'trials'"):
            make_trajectory(bad)
