"""Tracking and smoothness metrics of a closed-loop run (plain numpy).

Definitions (used by the tests, the benchmark table and the reports):

* RMSE and maximum absolute error of e = q - q_d;
* settling time: the last time |e| is outside a band of ``fraction`` (2 %) of the reference
  range (max q_d - min q_d), measured from ``t_from``; 0 if it never leaves the band after
  ``t_from``, ``inf`` if it is still outside at the end of the run;
* settling after the motion (:func:`settling_after_motion`, what the run reports give): the
  same band, measured from the end of the reference's last move, with a verdict that says
  which case it is (never left the band, settled after t s, not settled by the end, or the
  reference never rests, so there is nothing to settle to);
* chattering index: total variation of the command per second, sum |u_k - u_k-1| / duration
  (1/s). A smooth command moving once from 0 to 1 and back scores 2 / duration; a command
  alternating by +-0.01 every millisecond scores 20;
* pressure oscillation: RMS of the chamber pressure after removing everything below
  ``f_low`` (2 Hz, well below the ~6 Hz hydraulic natural frequency, above the manoeuvre)
  and optionally above ``f_high``: a zero-phase FFT band-pass of the signal minus the straight
  line through its end points (so the FFT's periodic extension has no jump). On measured
  data the transducer noise adds in quadrature; pass ``f_high`` to cut it.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np


def rmse(error: np.ndarray) -> float:
    """Root-mean-square of ``error``.

    Parameters
    ----------
    error:
        Error samples.

    Returns
    -------
    float
    """
    e = np.asarray(error, dtype=float)
    return float(np.sqrt(np.mean(e * e)))


def max_abs_error(error: np.ndarray) -> float:
    """Largest |error|.

    Parameters
    ----------
    error:
        Error samples.

    Returns
    -------
    float
    """
    return float(np.max(np.abs(np.asarray(error, dtype=float))))


def settling_band(reference: np.ndarray, fraction: float = 0.02) -> float:
    """Half-width of the settling band: ``fraction`` of the reference range.

    Parameters
    ----------
    reference:
        Reference samples.
    fraction:
        Fraction of max - min of the reference.

    Returns
    -------
    float
    """
    r = np.asarray(reference, dtype=float)
    return float(fraction * (np.max(r) - np.min(r)))


def settling_time(t: np.ndarray, error: np.ndarray, band: float, t_from: float | None = None
                  ) -> float:
    """Time from ``t_from`` until |error| stays within ``band`` for the rest of the run.

    Parameters
    ----------
    t:
        s, sample times (increasing).
    error:
        Error samples.
    band:
        Half-width of the band (same unit as ``error``), > 0.
    t_from:
        s, start of the measurement (default t[0]).

    Returns
    -------
    float
        s; 0 if |error| <= band at every sample from ``t_from`` on; ``inf`` if the last
        sample is outside the band.
    """
    t = np.asarray(t, dtype=float)
    e = np.abs(np.asarray(error, dtype=float))
    start = t[0] if t_from is None else float(t_from)
    outside = np.nonzero((e > band) & (t >= start))[0]
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == len(t) - 1:
        return math.inf
    return float(t[last + 1] - start)


def motion_end(t: np.ndarray, reference: np.ndarray, tol_fraction: float = 1e-6) -> float | None:
    """Time at which the reference stops moving for good (s), None if it moves to the end.

    A step counts as motion when the reference changes by more than ``tol_fraction`` of its
    range between two samples.
    """
    t = np.asarray(t, dtype=float)
    r = np.asarray(reference, dtype=float)
    if len(r) < 2:
        return None
    span = float(np.max(r) - np.min(r))
    moving = np.nonzero(np.abs(np.diff(r)) > tol_fraction * max(span, 1e-300))[0]
    if moving.size == 0:
        return float(t[0])
    last = moving[-1] + 1
    if last >= len(t) - 1:
        return None
    return float(t[last])


def settling_after_motion(t: np.ndarray, reference: np.ndarray, error: np.ndarray,
                          band: float, min_rest_s: float = 0.2) -> dict[str, object]:
    """Settling of a tracking run after the reference's last move.

    Parameters
    ----------
    t:
        s, sample times (increasing).
    reference, error:
        Reference and error samples (same unit).
    band:
        Half-width of the settling band, > 0.
    min_rest_s:
        s, the reference must rest at least this long at the end of the record for a
        settling time to mean anything.

    Returns
    -------
    dict
        ``verdict``: ``'never_left_band'`` (|e| <= band from the end of the move on: the
        settling time is 0 because nothing needed to settle), ``'settled'``, ``'not_settled'``
        (still outside the band at the end: ``settling_time_s`` is inf) or
        ``'reference_never_rests'`` (``settling_time_s`` None); ``settle_from_s`` (end of the
        last move, None if it never rests); ``settling_time_s``; ``max_error_at_rest``.
    """
    t = np.asarray(t, dtype=float)
    e = np.asarray(error, dtype=float)
    end = motion_end(t, reference)
    if end is None or t[-1] - end < min_rest_s:
        return {'verdict': 'reference_never_rests', 'settle_from_s': None,
                'settling_time_s': None, 'max_error_at_rest': None}
    rest = t >= end
    ts = settling_time(t, e, band, t_from=end)
    worst = float(np.max(np.abs(e[rest])))
    if ts == 0.0:
        verdict = 'never_left_band'
    elif math.isinf(ts):
        verdict = 'not_settled'
    else:
        verdict = 'settled'
    return {'verdict': verdict, 'settle_from_s': end, 'settling_time_s': ts,
            'max_error_at_rest': worst}


def moving_rms(x: np.ndarray, window: int) -> np.ndarray:
    """Centred moving RMS of ``x`` over ``window`` samples (shorter at the ends)."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    if n == 0:
        return x.copy()
    w = max(1, min(int(window), n))
    c = np.concatenate(([0.0], np.cumsum(x * x)))
    lo = np.clip(np.arange(n) - w // 2, 0, n)
    hi = np.clip(lo + w, 0, n)
    lo = np.clip(hi - w, 0, n)
    return np.sqrt((c[hi] - c[lo]) / (hi - lo))


def chattering_index(u: np.ndarray, duration: float | None = None, dt: float | None = None
                     ) -> float:
    """Total variation of the command per second, sum |u_k - u_k-1| / duration.

    Parameters
    ----------
    u:
        Command samples.
    duration:
        s, length of the record; or give ``dt`` (duration = len(u) dt).
    dt:
        s, sampling period.

    Returns
    -------
    float
        1/s.
    """
    u = np.asarray(u, dtype=float)
    if duration is None:
        if dt is None:
            raise ValueError('chattering_index needs duration or dt')
        duration = len(u) * dt
    return float(np.sum(np.abs(np.diff(u))) / duration)


def pressure_oscillation(t: np.ndarray, pressure: np.ndarray, f_low: float = 2.0,
                         f_high: float | None = None) -> float:
    """RMS of the pressure's content between ``f_low`` and ``f_high`` (see module doc).

    Parameters
    ----------
    t:
        s, uniformly spaced sample times.
    pressure:
        Pa.
    f_low:
        Hz, lower edge of the band.
    f_high:
        Hz, upper edge (None: up to Nyquist).

    Returns
    -------
    float
        Pa (RMS).
    """
    t = np.asarray(t, dtype=float)
    p = np.asarray(pressure, dtype=float)
    n = len(p)
    if n < 4:
        return 0.0
    dt = (t[-1] - t[0]) / (n - 1)
    line = p[0] + (p[-1] - p[0]) * np.arange(n) / (n - 1)
    spec = np.fft.rfft(p - line)
    freq = np.fft.rfftfreq(n, dt)
    keep = freq >= f_low
    if f_high is not None:
        keep &= freq <= f_high
    band = np.fft.irfft(np.where(keep, spec, 0.0), n)
    return float(np.sqrt(np.mean(band * band)))


def tracking_metrics(run: Mapping[str, np.ndarray], settle_from: float | None = None,
                     band_fraction: float = 0.02,
                     pressure: str | None = None) -> dict[str, float]:
    """All metrics of one closed-loop run (the dict of
    :func:`hydro_scenarios.inprocess.run_lockstep`), first joint and first command channel.

    Parameters
    ----------
    run:
        Needs ``t``, ``true_position`` (or ``position``), ``reference``, ``command`` and a
        pressure ``true_<name>_pressure`` (or ``pressure_<name>``).
    settle_from:
        s, start of the settling-time measurement (default the run's start).
    band_fraction:
        Settling band as a fraction of the reference range.
    pressure:
        Name of the pressure whose oscillation is reported (default: the first in ``run``).

    Returns
    -------
    dict
        ``rmse`` and ``max_error`` (of the true position, in its unit), ``settling_time``
        (s), ``chattering`` (1/s), ``pressure_oscillation`` (Pa, above 2 Hz; nan without a
        pressure).
    """
    t = np.asarray(run['t'])
    q = np.asarray(run['true_position'] if 'true_position' in run else run['position'])
    ref = np.asarray(run['reference'])
    e = q - ref
    dt = float(t[1] - t[0]) if len(t) > 1 else 1.0
    if pressure is None:
        names = [k for k in run if k.startswith('true_') and k.endswith('_pressure')] or \
            [k for k in run if k.startswith('pressure_')]
        p = np.asarray(run[names[0]]) if names else None
    else:
        key = f'true_{pressure}_pressure'
        p = np.asarray(run[key] if key in run else run[f'pressure_{pressure}'])
    return {
        'rmse': rmse(e),
        'max_error': max_abs_error(e),
        'settling_time': settling_time(t, e, settling_band(ref, band_fraction), settle_from),
        'chattering': chattering_index(run['command'], dt=dt),
        'pressure_oscillation': pressure_oscillation(t, p) if p is not None else math.nan,
    }


__all__ = ['rmse', 'max_abs_error', 'settling_band', 'settling_time', 'motion_end',
           'settling_after_motion', 'moving_rms', 'chattering_index',
           'pressure_oscillation', 'tracking_metrics']
