"""Signal conditioning: RTS smoother (constant-jerk and constant-velocity models) and
Savitzky-Golay derivatives, on quantised encoder angles and noisy pressures."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest

from hydro_identification.conditioning import (DEFAULT_JERK_PSD, bandwidth_to_psd, derivatives,
                                               estimate_noise_std, kinematic_model,
                                               psd_to_bandwidth, rts_smooth,
                                               savgol_derivatives, tune_psd)

T = 1e-3                                  # 1 kHz
STEP = 2 * math.pi / 4000                 # 4000 count/rev encoder: 1.57 mrad
# a boom-like smooth motion: 0.2 Hz sweep, 0.8 Hz and 2 Hz components (peak 0.6 rad/s,
# 3 rad/s^2)
COMPONENTS = [(0.2, 0.2, 0.0), (0.05, 0.8, 1.0), (0.01, 2.0, 2.0)]


def boom(duration: float = 20.0) -> tuple[np.ndarray, ...]:
    t = np.arange(int(round(duration / T))) * T
    q = 0.4 + sum(a * np.sin(2 * np.pi * f * t + p) for a, f, p in COMPONENTS)
    v = sum(a * 2 * np.pi * f * np.cos(2 * np.pi * f * t + p) for a, f, p in COMPONENTS)
    acc = sum(-a * (2 * np.pi * f) ** 2 * np.sin(2 * np.pi * f * t + p) for a, f, p in COMPONENTS)
    return t, q, v, acc


def quantise(q: np.ndarray) -> np.ndarray:
    return np.round(q / STEP) * STEP


def rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(e))))


def test_quantised_boom_velocity_and_acceleration():
    """Bounds: velocity RMS error < 0.01 rad/s (brief) -- observed 1.6e-3; acceleration RMS
    error < 0.15 rad/s^2, 5 % of the 3 rad/s^2 peak -- observed 0.084; smoothed angle within
    a fifth of an encoder step."""
    _, q, v, acc = boom()
    res = rts_smooth(quantise(q), T, resolution=STEP)
    assert res.meas_std == pytest.approx(STEP / math.sqrt(12))
    assert res.psd == DEFAULT_JERK_PSD
    assert rms(res.velocity - v) < 0.01
    assert rms(res.velocity - v) < 0.003
    assert rms(res.acceleration - acc) < 0.15
    assert rms(res.position - q) < 0.2 * STEP
    # the reported standard deviations are of the size of the actual errors
    assert 0.3 < rms(res.velocity - v) / float(np.mean(res.std[:, 1])) < 3
    # the same through the common entry point
    xs, dx, ddx = derivatives(quantise(q), T, 'rts', resolution=STEP)
    np.testing.assert_array_equal(dx, res.velocity)
    np.testing.assert_array_equal(ddx, res.acceleration)


def test_60s_at_1khz_smooths_well_under_a_second():
    _, q, _, _ = boom(60.0)
    z = quantise(q)
    rts_smooth(z[:100], T, resolution=STEP)          # numba compilation / cache load
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        res = rts_smooth(z, T, resolution=STEP)
        times.append(time.perf_counter() - t0)
    assert res.states.shape == (60_000, 3)
    assert min(times) < 0.25                          # ~20 ms on the 2-core machine


def test_exact_ramp_gives_the_exact_slope():
    t = np.arange(5000) * T
    for order in (3, 2):
        x = -0.7 + 0.25 * t
        res = rts_smooth(x, T, order=order, meas_std=1e-3)
        np.testing.assert_allclose(res.velocity, 0.25, rtol=0, atol=1e-10)
        np.testing.assert_allclose(res.position, x, rtol=0, atol=1e-12)
        if order == 3:
            np.testing.assert_allclose(res.acceleration, 0.0, atol=1e-8)
        else:
            assert res.acceleration is None
    # a parabola is exact for the constant-jerk model too
    x = 0.1 + 0.5 * t - 1.5 * t ** 2
    res = rts_smooth(x, T, meas_std=1e-4, psd=1.0)
    np.testing.assert_allclose(res.velocity, 0.5 - 3.0 * t, atol=1e-9)
    np.testing.assert_allclose(res.acceleration, -3.0, atol=1e-6)


def test_missing_samples_are_bridged():
    _, q, v, _ = boom(10.0)
    z = quantise(q)
    z[3000:3100] = np.nan
    res = rts_smooth(z, T, resolution=STEP)
    assert np.all(np.isfinite(res.states))
    assert rms(res.velocity - v) < 0.003
    assert np.max(np.abs(res.velocity[3000:3100] - v[3000:3100])) < 0.01
    # the uncertainty grows inside the hole
    assert res.std[3050, 0] > 3 * res.std[2000, 0]


def test_auto_psd_by_maximum_likelihood():
    _, q, v, acc = boom(10.0)
    z = quantise(q)
    psd, info = tune_psd(z, T, meas_std=STEP / math.sqrt(12))
    assert info['bandwidths_hz'][0] <= info['bandwidth_hz'] <= info['bandwidths_hz'][-1]
    assert info['psd'] == psd and np.argmax(info['loglik']) not in (0, 14)
    res = rts_smooth(z, T, resolution=STEP, psd='auto')
    assert res.psd == pytest.approx(psd)
    assert rms(res.velocity - v) < 0.005 and rms(res.acceleration - acc) < 0.3
    # the likelihood really is higher there than at a much narrower or wider band
    ll = lambda p: rts_smooth(z, T, resolution=STEP, psd=p).loglik  # noqa: E731
    assert ll(psd) > ll(psd / 1e4) and ll(psd) > ll(psd * 1e4)


def test_bandwidth_parametrisation():
    r = STEP / math.sqrt(12)
    q = bandwidth_to_psd(9.6, r, T)
    assert psd_to_bandwidth(q, r, T) == pytest.approx(9.6)
    assert psd_to_bandwidth(DEFAULT_JERK_PSD, r, T) == pytest.approx(9.6, abs=0.05)
    assert psd_to_bandwidth(bandwidth_to_psd(20.0, 3e3, T, 2), 3e3, T, 2) == pytest.approx(20.0)
    _, qq, _, _ = boom(5.0)
    a = rts_smooth(quantise(qq), T, resolution=STEP, bandwidth_hz=9.6)
    assert a.psd == pytest.approx(q) and a.bandwidth_hz == pytest.approx(9.6)
    # the physical model: F propagates a constant-acceleration trajectory exactly
    F, Q = kinematic_model(3, T, 2.0)
    x = np.array([1.0, 0.5, -2.0])
    np.testing.assert_allclose(F @ x, [1.0 + 0.5 * T - T * T, 0.5 - 2.0 * T, -2.0])
    assert Q[2, 2] == pytest.approx(2.0 * T) and Q[0, 0] == pytest.approx(2.0 * T ** 5 / 20)
    np.testing.assert_allclose(Q, Q.T)


def test_savgol_derivative_of_a_noisy_pressure():
    """1 MPa +- 0.5 MPa at 2 Hz with 2 kPa (0.02 bar) white noise: dp/dt within 5 % RMS of
    its amplitude with the default 25 ms cubic window (observed 3 %); the 2-state RTS smoother
    with maximum-likelihood tuning does about as well (observed 2 %)."""
    rng = np.random.default_rng(0)
    t = np.arange(20000) * T
    p = 1e6 + 5e5 * np.sin(2 * np.pi * 2 * t)
    dp = 5e5 * 2 * np.pi * 2 * np.cos(2 * np.pi * 2 * t)
    ddp = -5e5 * (2 * np.pi * 2) ** 2 * np.sin(2 * np.pi * 2 * t)
    pm = p + rng.normal(0.0, 2e3, t.size)
    xs, dx, ddx = derivatives(pm, T, 'savgol')
    scale = rms(dp)
    assert rms(dx - dp) < 0.05 * scale
    assert rms(xs - p) < 2e3                          # smoother than the raw signal
    assert ddx is not None and rms(ddx[100:-100] - ddp[100:-100]) < 0.5 * rms(ddp)
    # a longer window is less noisy
    _, dx51, _ = savgol_derivatives(pm, T, window=51)
    assert rms(dx51 - dp) < rms(dx - dp)
    # noiseless sine: only the window's bias remains
    _, dx0, _ = savgol_derivatives(p, T)
    assert rms(dx0 - dp) < 1e-3 * scale
    # the RTS alternative (constant velocity, 2 states)
    res = rts_smooth(pm, T, order=2)
    assert res.meas_std == pytest.approx(2e3, rel=0.1)       # estimated from the data
    assert rms(res.velocity - dp) < 0.05 * scale
    xs2, dx2, ddx2 = derivatives(pm, T, 'rts', order=2)
    assert ddx2 is None and np.allclose(dx2, res.velocity)


def test_noise_estimates():
    assert estimate_noise_std(np.zeros(10), resolution=STEP) == pytest.approx(STEP / 12 ** .5)
    rng = np.random.default_rng(3)
    t = np.arange(10000) * T
    x = np.sin(t) + rng.normal(0, 0.01, t.size)
    assert estimate_noise_std(x) == pytest.approx(0.01, rel=0.1)
    slow = quantise(0.4 + 0.01 * np.sin(0.5 * np.arange(5000) * T))   # rests on few steps
    assert estimate_noise_std(slow) == pytest.approx(STEP / 12 ** .5, rel=1e-6)


def test_bad_arguments():
    x = np.arange(100.0)
    with pytest.raises(ValueError, match="method must be 'rts' or 'savgol'"):
        derivatives(x, T, 'spline')
    with pytest.raises(ValueError, match='order must be 2'):
        rts_smooth(x, T, order=4, meas_std=1.0)
    with pytest.raises(ValueError, match='period'):
        rts_smooth(x, 0.0, meas_std=1.0)
    with pytest.raises(ValueError, match='psd or bandwidth_hz'):
        rts_smooth(x, T, meas_std=1.0, psd=1.0, bandwidth_hz=5.0)
    with pytest.raises(ValueError, match='at least 4 finite samples'):
        rts_smooth(np.array([1.0, np.nan, 2.0, np.nan]), T, meas_std=1.0)
    with pytest.raises(ValueError, match='finite'):
        savgol_derivatives(np.array([1.0, np.nan] * 20), T)
    with pytest.raises(ValueError, match='window must be odd'):
        savgol_derivatives(x, T, window=20)
