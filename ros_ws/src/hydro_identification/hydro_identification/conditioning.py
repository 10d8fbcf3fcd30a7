"""Signal conditioning for identification: derivatives of sampled, quantised or noisy signals.

What it holds
-------------
* :func:`rts_smooth` -- a Rauch-Tung-Striebel (RTS) fixed-interval smoother: a forward Kalman
  filter followed by the backward RTS pass (Rauch, Tung & Striebel, AIAA J. 3(8), 1965;
  Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and Navigation*,
  2001, Sect. 6.2 (white-noise jerk model) and 8.6 (smoother); Saerkkae, *Bayesian Filtering
  and Smoothing*, 2013, Ch. 8). Two kinematic models:

  - ``order=3``, constant jerk: state ``[x, x', x'']``, white jerk ``x''' = w`` with
    spectral density ``psd`` (units of ``x``\\ :sup:`2`/s\\ :sup:`5`, e.g. rad^2/s^5). For
    velocity and acceleration from a quantised position (encoder), as seed 000 Sect. 4.1 does
    with Kalman filtering for ``q'`` and ``q''`` (offline, so the smoother, not the filter:
    no lag, lower variance).
  - ``order=2``, constant velocity: state ``[x, x']``, white ``x'' = w`` with spectral density
    ``psd`` (units^2/s^3). For the derivative of a noisy pressure.

* :func:`savgol_derivatives` -- Savitzky-Golay smoothing and differentiation
  (:func:`scipy.signal.savgol_filter`; Savitzky & Golay, Anal. Chem. 36, 1964; Schafer, "What
  is a Savitzky-Golay filter?", IEEE Signal Processing Magazine 28(4), 2011), the usual
  choice for pressure derivatives ``p'`` in a regressor.

* :func:`derivatives` -- one entry point, ``(x_s, dx, ddx)`` by either method.

Which to use
------------
* Position from an encoder (quantised, 1 sample = 1 period): ``method='rts'`` (``order=3``)
  with ``resolution=`` the encoder step. The measurement noise is then the quantisation
  noise ``step/sqrt(12)``; the jerk spectral density ``psd`` says how hard the motion may
  change its acceleration. :data:`DEFAULT_JERK_PSD` suits a forestry-crane boom sampled at
  1 kHz with a 4000 count/rev encoder (1.57 mrad steps); ``psd='auto'`` picks it by maximum
  likelihood of the innovations over a grid (a few ms per grid point for 60 000 samples).
* Pressure derivative: ``method='savgol'`` (window :data:`DEFAULT_SAVGOL_WINDOW_S`, cubic),
  or ``method='rts', order=2`` (``psd='auto'`` by default, measurement noise estimated from the
  data unless ``meas_std`` is given). Prefer regressions that avoid ``p'`` when possible (the
  chamber-A regression of seed 000 takes the valve input as the dependent variable for that
  reason); where ``p'`` is needed, compute it once with the same method on all pressures.
* Savitzky-Golay has no state-space model behind it and treats the ends with a polynomial fit
  over the last window (``mode='interp'``); the RTS smoother handles the ends, missing samples
  (NaN: prediction only) and gives a standard deviation per sample.

Choosing ``psd`` (how smooth the estimate is)
---------------------------------------------
For the ``order``-state model sampled at period ``T`` with measurement noise standard deviation
``r``, the steady-state filter behaves like an ``order``-th order Butterworth low-pass of corner
``w_c = (psd / (r^2 T))^(1/(2 order))`` rad/s (continuous-time limit; the forward-backward
smoother squares its magnitude, -6 dB at ``w_c``, zero phase). :func:`bandwidth_to_psd` and
:func:`psd_to_bandwidth` convert; pass ``bandwidth_hz=`` instead of ``psd`` to set the corner
directly. Choose ``w_c`` above the motion's significant content (a boom's periodic test
inputs, hydraulic natural frequency a few Hz) and as low as the noise requires: velocity noise
grows like ``w_c^1.5``, acceleration noise like ``w_c^2.5``. With ``r = 1.57e-3/sqrt(12)`` rad at
1 kHz, :data:`DEFAULT_JERK_PSD` = 10 rad^2/s^5 corresponds to ``w_c`` = 2 pi x 9.6 Hz. It was
chosen on the crane plant excited as seed 000 does (periodic valve inputs, 0.4-2 Hz, amplitudes
0.25-0.8, quantised to 1.57 mrad): over psd = 0.1 ... 1000 the velocity and acceleration errors
are smallest near 10 (velocity RMS error 4 mrad/s, acceleration 0.25 rad/s^2 against 1.4 rad/s^2
RMS acceleration). Raise it for faster motion (larger jerk), lower it for slower, smoother
motion. ``psd='auto'`` maximises the innovation likelihood; on quantised encoder data it tends
to choose a wider band than the error-optimal one (there it picked 14 Hz), because quantisation
error is not white when the position moves slowly across the steps.

All functions are plain numpy/scipy/numba (``NUMBA_DISABLE_JIT=1`` runs the kernels as Python);
no ROS import.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numba import njit

#: Jerk spectral density (rad^2/s^5) of a forestry-crane boom sampled at 1 kHz with a 4000
#: count/rev encoder: corner 9.6 Hz with 1.57 mrad quantisation (see module docstring).
DEFAULT_JERK_PSD = 10.0
#: Savitzky-Golay window (s): 25 samples at 1 kHz; with polyorder 2 or 3 the -3 dB corner of
#: the smoothing filter is about 1.07/window_s = 43 Hz, so pressure transients of ~10 ms are
#: kept while white transducer noise above the corner is averaged out.
DEFAULT_SAVGOL_WINDOW_S = 0.025
DEFAULT_SAVGOL_POLYORDER = 3

Method = Literal['rts', 'savgol']


# --------------------------------------------------------------------------------------------
# model and parameter conversions
# --------------------------------------------------------------------------------------------

def _unit_model(order: int) -> tuple[np.ndarray, np.ndarray]:
    """Transition F and noise shape Q1 of the kinematic chain in time units of one period.

    States are scaled ``[x, x' T, x'' T^2]`` so that ``F`` is the same for every ``T`` and the
    covariances stay well scaled; the process noise is ``psd * T^(2 order - 1) * Q1``.
    """
    if order == 3:
        F = np.array([[1.0, 1.0, 0.5], [0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
        Q1 = np.array([[1 / 20, 1 / 8, 1 / 6], [1 / 8, 1 / 3, 1 / 2], [1 / 6, 1 / 2, 1.0]])
    elif order == 2:
        F = np.array([[1.0, 1.0], [0.0, 1.0]])
        Q1 = np.array([[1 / 3, 1 / 2], [1 / 2, 1.0]])
    else:
        raise ValueError(f'order must be 2 (constant velocity) or 3 (constant jerk), not {order}')
    return F, Q1


def kinematic_model(order: int, period: float, psd: float) -> tuple[np.ndarray, np.ndarray]:
    """Discrete transition matrix ``F`` and process noise ``Q`` (physical units) of the
    white-noise ``order``-state kinematic model (Bar-Shalom et al. 2001, Sect. 6.2)."""
    F1, Q1 = _unit_model(order)
    s = np.array([period ** -i for i in range(order)])     # scaled -> physical
    F = F1 * s[:, None] / s[None, :]
    Q = psd * period ** (2 * order - 1) * Q1 * s[:, None] * s[None, :]
    return F, Q


def bandwidth_to_psd(bandwidth_hz: float, meas_std: float, period: float,
                     order: int = 3) -> float:
    """Noise spectral density giving the filter corner ``bandwidth_hz``:
    ``psd = (2 pi f_c)^(2 order) r^2 T``."""
    return (2 * math.pi * bandwidth_hz) ** (2 * order) * meas_std ** 2 * period


def psd_to_bandwidth(psd: float, meas_std: float, period: float, order: int = 3) -> float:
    """Filter corner (Hz) of noise spectral density ``psd``:
    ``f_c = (psd / (r^2 T))^(1/(2 order)) / (2 pi)``."""
    return (psd / (meas_std ** 2 * period)) ** (1.0 / (2 * order)) / (2 * math.pi)


def estimate_noise_std(x: np.ndarray, resolution: float | None = None) -> float:
    """Measurement-noise standard deviation of a densely sampled signal.

    With ``resolution`` (quantisation step): ``step / sqrt(12)`` (uniform quantisation error).
    Otherwise from the third differences, which remove a smooth signal and leave white noise
    with variance ``20 r^2``: ``r = 1.4826 MAD(diff3) / sqrt(20)`` (robust to outliers). When
    that is zero (a quantised signal that mostly stays on one step), the smallest non-zero step
    of the data is taken as the quantisation step.
    """
    if resolution is not None:
        if not resolution > 0:
            raise ValueError(f'resolution must be > 0, not {resolution}')
        return float(resolution) / math.sqrt(12.0)
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size < 8:
        raise ValueError('need at least 8 finite samples to estimate the noise')
    d3 = np.diff(x, 3)
    r = 1.4826 * float(np.median(np.abs(d3 - np.median(d3)))) / math.sqrt(20.0)
    if r > 0:
        return r
    steps = np.abs(np.diff(x))
    steps = steps[steps > 0]
    if steps.size:
        return float(steps.min()) / math.sqrt(12.0)
    scale = max(float(np.max(np.abs(x))), 1.0)
    return 1e-9 * scale                      # a constant signal: any tiny noise will do


# --------------------------------------------------------------------------------------------
# numba kernels (scaled states, H = [1, 0, ...], scalar measurement)
# --------------------------------------------------------------------------------------------

@njit(cache=True)
def _forward(z, F, Q, R, x0, P0, keep):
    """Kalman filter. Returns (xp, Pp, xf, Pf, loglik); xp..Pf are empty unless ``keep``."""
    N = z.shape[0]
    n = x0.shape[0]
    m = N if keep else 0
    xp_all = np.empty((m, n))
    Pp_all = np.empty((m, n, n))
    xf_all = np.empty((m, n))
    Pf_all = np.empty((m, n, n))
    x = x0.copy()
    P = P0.copy()
    xp = np.empty(n)
    Pp = np.empty((n, n))
    FP = np.empty((n, n))
    K = np.empty(n)
    A = np.empty((n, n))
    loglik = 0.0
    log2pi = math.log(2.0 * math.pi)
    for k in range(N):
        if k == 0:
            for i in range(n):
                xp[i] = x0[i]
                for j in range(n):
                    Pp[i, j] = P0[i, j]
        else:
            for i in range(n):
                s = 0.0
                for j in range(n):
                    s += F[i, j] * x[j]
                xp[i] = s
            for i in range(n):
                for j in range(n):
                    s = 0.0
                    for l in range(n):
                        s += F[i, l] * P[l, j]
                    FP[i, j] = s
            for i in range(n):
                for j in range(i, n):
                    s = Q[i, j]
                    for l in range(n):
                        s += FP[i, l] * F[j, l]
                    Pp[i, j] = s
                    Pp[j, i] = s
        if keep:
            for i in range(n):
                xp_all[k, i] = xp[i]
                for j in range(n):
                    Pp_all[k, i, j] = Pp[i, j]
        zk = z[k]
        if math.isfinite(zk):
            S = Pp[0, 0] + R
            nu = zk - xp[0]
            for i in range(n):
                K[i] = Pp[i, 0] / S
                x[i] = xp[i] + K[i] * nu
            # Joseph form: P = (I - K H) Pp (I - K H)^T + K R K^T
            for i in range(n):
                for j in range(n):
                    A[i, j] = Pp[i, j] - K[i] * Pp[0, j]
            for i in range(n):
                for j in range(i, n):
                    s = A[i, j] - A[i, 0] * K[j] + R * K[i] * K[j]
                    P[i, j] = s
                    P[j, i] = s
            loglik -= 0.5 * (log2pi + math.log(S) + nu * nu / S)
        else:
            for i in range(n):
                x[i] = xp[i]
                for j in range(n):
                    P[i, j] = Pp[i, j]
        if keep:
            for i in range(n):
                xf_all[k, i] = x[i]
                for j in range(n):
                    Pf_all[k, i, j] = P[i, j]
    return xp_all, Pp_all, xf_all, Pf_all, loglik


@njit(cache=True)
def _chol_solve(A, B, L, out):
    """out = A^-1 B for symmetric positive definite A (n x n), B (n x n); L is workspace."""
    n = A.shape[0]
    for i in range(n):
        for j in range(i + 1):
            s = A[i, j]
            for l in range(j):
                s -= L[i, l] * L[j, l]
            if i == j:
                L[i, i] = math.sqrt(s) if s > 0.0 else 1e-300
            else:
                L[i, j] = s / L[j, j]
    for c in range(n):
        for i in range(n):                      # L y = b
            s = B[i, c]
            for l in range(i):
                s -= L[i, l] * out[l, c]
            out[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):          # L^T x = y
            s = out[i, c]
            for l in range(i + 1, n):
                s -= L[l, i] * out[l, c]
            out[i, c] = s / L[i, i]


@njit(cache=True)
def _backward(F, xp, Pp, xf, Pf):
    """RTS pass: smoothed states and the diagonal of their covariances."""
    N, n = xf.shape
    xs = np.empty((N, n))
    var = np.empty((N, n))
    Ps = Pf[N - 1].copy()
    for i in range(n):
        xs[N - 1, i] = xf[N - 1, i]
        var[N - 1, i] = Ps[i, i]
    FP = np.empty((n, n))
    CT = np.empty((n, n))
    L = np.empty((n, n))
    D = np.empty((n, n))
    CD = np.empty((n, n))
    dx = np.empty(n)
    Pnew = np.empty((n, n))
    for k in range(N - 2, -1, -1):
        # C = Pf[k] F^T Pp[k+1]^-1  <=>  C^T = Pp[k+1]^-1 (F Pf[k])
        for i in range(n):
            for j in range(n):
                s = 0.0
                for l in range(n):
                    s += F[i, l] * Pf[k, l, j]
                FP[i, j] = s
        _chol_solve(Pp[k + 1], FP, L, CT)
        for i in range(n):
            dx[i] = xs[k + 1, i] - xp[k + 1, i]
            for j in range(n):
                D[i, j] = Ps[i, j] - Pp[k + 1, i, j]
        for i in range(n):
            s = xf[k, i]
            for l in range(n):
                s += CT[l, i] * dx[l]
            xs[k, i] = s
        for i in range(n):                      # CD = C D
            for j in range(n):
                s = 0.0
                for l in range(n):
                    s += CT[l, i] * D[l, j]
                CD[i, j] = s
        for i in range(n):                      # Ps = Pf + C D C^T
            for j in range(i, n):
                s = Pf[k, i, j]
                for l in range(n):
                    s += CD[i, l] * CT[l, j]
                Pnew[i, j] = s
                Pnew[j, i] = s
        for i in range(n):
            for j in range(n):
                Ps[i, j] = Pnew[i, j]
            var[k, i] = Ps[i, i]
    return xs, var


# --------------------------------------------------------------------------------------------
# smoother
# --------------------------------------------------------------------------------------------

@dataclass
class SmootherResult:
    """What :func:`rts_smooth` found.

    ``states`` (N x order): smoothed ``[x, x', (x'')]`` in physical units; ``std``: their
    standard deviations (model-based, assuming the model and noise levels are right);
    ``filtered``: the forward Kalman filter's (causal) estimates when asked for, else None;
    ``meas_std``, ``psd`` (used), ``bandwidth_hz`` (its corner), ``loglik`` (innovation
    log-likelihood at that ``psd``), ``order``, ``period``.
    """

    states: np.ndarray
    std: np.ndarray
    filtered: np.ndarray | None
    meas_std: float
    psd: float
    bandwidth_hz: float
    loglik: float
    order: int
    period: float

    @property
    def position(self) -> np.ndarray:
        """Smoothed signal ``x``."""
        return self.states[:, 0]

    @property
    def velocity(self) -> np.ndarray:
        """Smoothed first derivative ``x'``."""
        return self.states[:, 1]

    @property
    def acceleration(self) -> np.ndarray | None:
        """Smoothed second derivative ``x''`` (``order=3``), None for ``order=2``."""
        return self.states[:, 2] if self.order >= 3 else None

    def info(self) -> dict[str, Any]:
        """Settings as plain data (for report.json)."""
        return {'method': 'rts', 'order': self.order, 'period_s': self.period,
                'meas_std': self.meas_std, 'psd': self.psd, 'bandwidth_hz': self.bandwidth_hz,
                'loglik': self.loglik}


def _prepare(x: np.ndarray, period: float, order: int) -> np.ndarray:
    z = np.ascontiguousarray(np.asarray(x, dtype=float).ravel())
    if not (period > 0 and math.isfinite(period)):
        raise ValueError(f'period must be a positive number of seconds, not {period}')
    if order not in (2, 3):
        raise ValueError(f'order must be 2 (constant velocity) or 3 (constant jerk), not {order}')
    if int(np.isfinite(z).sum()) < order + 1:
        raise ValueError(f'need at least {order + 1} finite samples, have '
                         f'{int(np.isfinite(z).sum())} of {z.size}')
    return z


def _initial_state(z: np.ndarray, order: int, meas_std: float,
                   n_fit: int = 25) -> tuple[np.ndarray, np.ndarray]:
    """Prior at sample 0 (scaled states): a least-squares polynomial of degree order-1 through
    the first ``n_fit`` finite samples; its covariance, inflated 100x against model error.

    A polynomial of degree < order is reproduced exactly (the prior mean is exact and the
    innovations vanish), which makes a ramp's slope exact.
    """
    idx = np.flatnonzero(np.isfinite(z))[:max(n_fit, order + 1)]
    tk = idx.astype(float)
    A = np.vander(tk, order, increasing=True)             # [1, k, k^2]
    coef, *_ = np.linalg.lstsq(A, z[idx], rcond=None)
    fact = np.array([math.factorial(i) for i in range(order)], dtype=float)
    x0 = coef * fact                                      # [c0, c1, 2 c2] at k = 0
    cov = np.linalg.pinv(A.T @ A) * meas_std ** 2
    P0 = cov * fact[:, None] * fact[None, :] * 100.0
    P0 += np.eye(order) * 1e-12 * max(meas_std ** 2, 1e-300)
    return x0, P0


def _loglik(z: np.ndarray, order: int, meas_std: float, psd: float, period: float) -> float:
    F, Q1 = _unit_model(order)
    x0, P0 = _initial_state(z, order, meas_std)
    Q = psd * period ** (2 * order - 1) * Q1
    return float(_forward(z, F, Q, meas_std ** 2, x0, P0, False)[4])


def tune_psd(x: np.ndarray, period: float, *, order: int = 3, meas_std: float,
             bandwidths_hz: np.ndarray | None = None) -> tuple[float, dict[str, Any]]:
    """Maximum-likelihood noise spectral density over a grid of filter corners.

    The innovation log-likelihood of the forward filter (Gaussian, ``meas_std`` fixed) is
    evaluated at corners ``bandwidths_hz`` (default 15 log-spaced from 0.2 Hz to a fifth of
    the sampling rate), then refined by a parabola through the best point and its neighbours
    (in log corner). Cost: one forward pass per point, ~2 ms for 60 000 samples.
    Quantisation noise is not white when the signal rests on one step, so prefer the default
    for encoders at rest most of the time; ``auto`` suits well-excited records.

    Returns ``(psd, info)``, info holding the grid, its log-likelihoods and the chosen corner.
    """
    z = _prepare(x, period, order)
    fs = 1.0 / period
    if bandwidths_hz is None:
        bandwidths_hz = np.geomspace(0.2, fs / 5.0, 15)
    bw = np.asarray(bandwidths_hz, dtype=float)
    ll = np.array([_loglik(z, order, meas_std, bandwidth_to_psd(b, meas_std, period, order),
                           period) for b in bw])
    i = int(np.nanargmax(ll))
    best = float(bw[i])
    if 0 < i < bw.size - 1:
        u = np.log(bw[i - 1:i + 2])
        a, b, _ = np.polyfit(u, ll[i - 1:i + 2], 2)
        if a < 0:
            cand = float(np.exp(-b / (2 * a)))
            if bw[i - 1] <= cand <= bw[i + 1]:
                lc = _loglik(z, order, meas_std, bandwidth_to_psd(cand, meas_std, period, order),
                             period)
                if lc >= ll[i]:
                    best = cand
    psd = bandwidth_to_psd(best, meas_std, period, order)
    return psd, {'bandwidths_hz': bw.tolist(), 'loglik': ll.tolist(), 'bandwidth_hz': best,
                 'psd': psd}


def rts_smooth(x: np.ndarray, period: float, *, order: int = 3,
               resolution: float | None = None, meas_std: float | None = None,
               psd: float | Literal['auto'] | None = None, bandwidth_hz: float | None = None,
               keep_filtered: bool = False) -> SmootherResult:
    """RTS smoothing of a uniformly sampled signal with the ``order``-state kinematic model.

    ``x``: samples (NaN = missing: the filter predicts through them). ``period``: sample time
    (s). ``order``: 3 (constant jerk; ``x, x', x''``) or 2 (constant velocity; ``x, x'``).
    Measurement noise: ``meas_std``, else ``resolution / sqrt(12)`` for a quantised signal,
    else estimated from the data (:func:`estimate_noise_std`). Process noise: ``psd``
    (spectral density of the highest derivative's rate; :data:`DEFAULT_JERK_PSD` for
    ``order=3`` when neither ``psd`` nor ``bandwidth_hz`` is given, ``'auto'`` for
    ``order=2``), or ``bandwidth_hz`` (corner, converted by :func:`bandwidth_to_psd`), or
    ``'auto'`` (:func:`tune_psd`).

    Cost: O(N) with 3x3 matrices, about 10 ms for 60 000 samples (after numba's one-time
    compilation, cached on disk).
    """
    z = _prepare(x, period, order)
    r = float(meas_std) if meas_std is not None else estimate_noise_std(z, resolution)
    if not r > 0:
        raise ValueError(f'meas_std must be > 0, not {r}')
    if psd is not None and bandwidth_hz is not None:
        raise ValueError('give psd or bandwidth_hz, not both')
    if bandwidth_hz is not None:
        q = bandwidth_to_psd(float(bandwidth_hz), r, period, order)
    elif psd is None:
        q = DEFAULT_JERK_PSD if order == 3 else tune_psd(z, period, order=order, meas_std=r)[0]
    elif isinstance(psd, str):
        if psd != 'auto':
            raise ValueError(f"psd must be a number or 'auto', not {psd!r}")
        q = tune_psd(z, period, order=order, meas_std=r)[0]
    else:
        q = float(psd)
    if not q > 0:
        raise ValueError(f'psd must be > 0, not {q}')
    F, Q1 = _unit_model(order)
    Q = q * period ** (2 * order - 1) * Q1
    x0, P0 = _initial_state(z, order, r)
    xp, Pp, xf, Pf, ll = _forward(z, F, Q, r * r, x0, P0, True)
    xs, var = _backward(F, xp, Pp, xf, Pf)
    scale = np.array([period ** -i for i in range(order)])
    states = xs * scale
    std = np.sqrt(np.maximum(var, 0.0)) * scale
    filtered = xf * scale if keep_filtered else None
    return SmootherResult(states=states, std=std, filtered=filtered, meas_std=r, psd=q,
                          bandwidth_hz=psd_to_bandwidth(q, r, period, order), loglik=float(ll),
                          order=order, period=float(period))


# --------------------------------------------------------------------------------------------
# Savitzky-Golay
# --------------------------------------------------------------------------------------------

def savgol_window(period: float, window_s: float = DEFAULT_SAVGOL_WINDOW_S,
                  polyorder: int = DEFAULT_SAVGOL_POLYORDER) -> int:
    """Odd number of samples closest to ``window_s`` (at least ``polyorder + 2``)."""
    w = int(round(window_s / period))
    if w % 2 == 0:
        w += 1
    return max(w, polyorder + 2 + (polyorder + 2 + 1) % 2)


def savgol_derivatives(x: np.ndarray, period: float, *, window: int | None = None,
                       window_s: float = DEFAULT_SAVGOL_WINDOW_S,
                       polyorder: int = DEFAULT_SAVGOL_POLYORDER,
                       mode: str = 'interp') -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Savitzky-Golay smoothing, first and second derivative (least-squares polynomial of
    degree ``polyorder`` over a sliding window of ``window`` samples, default the odd count
    closest to ``window_s`` = 25 ms; :func:`scipy.signal.savgol_filter` with ``deriv`` 0, 1,
    2 and ``delta=period``). The second derivative is None when ``polyorder < 2``.

    The window sets the trade-off: the -3 dB corner of the smoothing filter is about
    ``1.07 / window_s`` for polyorder 2 or 3 (43 Hz for 25 ms, 21 Hz for 51 ms, 10.6 Hz for
    101 ms; Schafer 2011 gives the general approximation), higher for higher polyorder; noise
    in the first derivative falls like ``window^-1.5``. NaN samples are not allowed (resample
    or interpolate first).
    """
    from scipy.signal import savgol_filter
    z = np.asarray(x, dtype=float).ravel()
    if not (period > 0 and math.isfinite(period)):
        raise ValueError(f'period must be a positive number of seconds, not {period}')
    if not np.all(np.isfinite(z)):
        raise ValueError('savgol_derivatives needs finite samples (NaN/inf found)')
    w = window if window is not None else savgol_window(period, window_s, polyorder)
    if w % 2 == 0 or w <= polyorder:
        raise ValueError(f'window must be odd and > polyorder ({polyorder}), not {w}')
    if z.size < w:
        raise ValueError(f'need at least window = {w} samples, have {z.size}')
    xs = savgol_filter(z, w, polyorder, deriv=0, delta=period, mode=mode)
    dx = savgol_filter(z, w, polyorder, deriv=1, delta=period, mode=mode)
    ddx = savgol_filter(z, w, polyorder, deriv=2, delta=period, mode=mode) \
        if polyorder >= 2 else None
    return xs, dx, ddx


# --------------------------------------------------------------------------------------------
# entry point
# --------------------------------------------------------------------------------------------

def derivatives(x: np.ndarray, period: float, method: Method = 'rts',
                **opts: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Smoothed signal and its first two derivatives, ``(x_s, dx, ddx)``.

    ``method='rts'``: :func:`rts_smooth` (options ``order`` (3: ``ddx`` estimated; 2: ``ddx``
    is None), ``resolution``, ``meas_std``, ``psd``, ``bandwidth_hz``). Use it for positions
    from encoders (``resolution=`` the step) and wherever a model-based, lag-free estimate
    with missing-sample handling is wanted.

    ``method='savgol'``: :func:`savgol_derivatives` (options ``window``, ``window_s``,
    ``polyorder``, ``mode``). Use it for derivatives of noisy pressures in regressors.

    See the module docstring for choosing between them and their parameters.
    """
    if method == 'rts':
        res = rts_smooth(x, period, **opts)
        return res.position, res.velocity, res.acceleration
    if method == 'savgol':
        return savgol_derivatives(x, period, **opts)
    raise ValueError(f"method must be 'rts' or 'savgol', not {method!r}")


__all__ = ['DEFAULT_JERK_PSD', 'DEFAULT_SAVGOL_POLYORDER', 'DEFAULT_SAVGOL_WINDOW_S',
           'SmootherResult', 'bandwidth_to_psd', 'derivatives', 'estimate_noise_std',
           'kinematic_model', 'psd_to_bandwidth', 'rts_smooth', 'savgol_derivatives',
           'savgol_window', 'tune_psd']
