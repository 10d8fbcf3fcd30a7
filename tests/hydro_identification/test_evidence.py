"""The diagnosis' evidence criterion is calibrated on null data.

A linear stand-in for a machine (its "kernel" reads the command through a gain and adds the
candidates' terms) lets the null distribution of the evidence be checked on hundreds of noise
seeds in seconds: the data are the nominal model plus noise that is coloured (a first-order
autoregressive transducer noise) and carries per-window offsets (what starting each window from
a noisy measured state leaves), the structure that made the former sample count (record length
over the residual's correlation length) call a re-calibration of a pressure "decisive" on data
a correct model fits. Counted by :func:`~hydro_identification.diagnosis.projected_samples`, the
fit term of a one-parameter candidate is chi-square with one degree of freedom: its mean is
about 1, and no seed reaches the threshold.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hydro_identification.diagnosis import Candidate, Diagnoser, projected_samples
from hydro_identification.simulators import WindowSimulator

INDEX = {'gain': 0, 'offset': 1, 'square': 2, 'lag': 3}
PERIOD, WINDOW_S, N = 1e-3, 2.0, 16000
NAMES = ('offset', 'square', 'lag')
SEEDS = 30


def kernel(x0, u, tau, params, dt, nsub):
    """y = gain u + offset + square u^2 + lag u(k-1) (state 0), from x0 for bookkeeping."""
    b, n = u.shape
    out = np.empty((b, n + 1, 1))
    out[:, 0, 0] = x0[:, 0]
    prev = np.concatenate([u[:, :1], u[:, :-1]], axis=1)
    out[:, 1:, 0] = (params[:, 0:1] * u + params[:, 1:2] + params[:, 2:3] * u * u
                     + params[:, 3:4] * prev)
    return out


def record(seed: int, extra: dict | None = None, noise: float = 0.05, ar: float = 0.9,
           window_offsets: float = 0.03):
    rng = np.random.default_rng(seed)
    t = np.arange(N) * PERIOD
    u = np.sin(2 * math.pi * 0.7 * t) + 0.5 * np.sign(np.sin(2 * math.pi * 0.23 * t))
    y = 1.0 * u
    for name, v in (extra or {}).items():
        y = y + {'offset': v, 'square': v * u * u,
                 'lag': v * np.concatenate([u[:1], u[:-1]])}[name]
    e = np.empty(N)
    w = rng.normal(0.0, noise, N)
    e[0] = w[0]
    for k in range(1, N):
        e[k] = ar * e[k - 1] + math.sqrt(1 - ar * ar) * w[k]
    win = int(WINDOW_S / PERIOD)
    e += np.repeat(rng.normal(0.0, window_offsets, N // win + 1), win)[:N]
    return u, y + e


def diagnoser(u, y) -> Diagnoser:
    base = np.array([1.0, 0.0, 0.0, 0.0])
    # the window simulated from one step before its first compared sample
    sim = WindowSimulator(lambda x0, uu, tau, p, dt, ns: kernel(x0, uu, tau, p, dt, ns)[:, 1:],
                          base, INDEX, np.zeros((len(u), 1)), u, PERIOD, 1,
                          {'y': lambda s: s[..., 0]}, WINDOW_S)
    return Diagnoser(sim, {'y': y}, u, np.gradient(u), screen_windows=0)


def candidate(name: str) -> Candidate:
    return Candidate(name, 'effect', 'test', [name], [(-1.0, 1.0)], [0.0], ['1'], [name])


@pytest.fixture(scope='module')
def null_stats():
    """Per null seed and candidate: (BIC gain as the significance test sees it, its
    likelihood-ratio statistic (chi-square equivalent), the former count's BIC gain)."""
    out: dict[str, list[tuple[float, float, float]]] = {n: [] for n in NAMES}
    for seed in range(SEEDS):
        dg = diagnoser(*record(seed))
        r0 = dg.residuals([], np.zeros((1, 0)))[0]
        for name in NAMES:
            c = candidate(name)
            dg.fit_candidate(c)
            r1 = dg.residuals(c.fields, np.array([c.values]))[0]
            dg.score(c, r0, r1)
            gain = c.significance          # what decides whether a candidate is named
            old = dg.delta_bic(dg.ssr_signals(r0), dg.corr_lengths(r0), dg.ssr_signals(r1),
                               dg.corr_lengths(r1), 1)
            out[name].append((gain, c.statistic, old))
    return out


def test_projected_samples_of_white_noise_is_the_record_length():
    rng = np.random.default_rng(1)
    r = rng.normal(size=8000)
    d = np.sin(np.arange(8000) / 50.0)
    assert projected_samples(r, d, 2000) == pytest.approx(8000, rel=0.1)
    # the same residual seen by a change that is constant per window: its offsets count
    # (four windows: the variance along a constant is that of the window means)
    r_off = r + np.repeat(rng.normal(0, 1.0, 4), 2000)
    assert projected_samples(r_off, np.ones(8000), 2000) < 40


@pytest.mark.parametrize('name', NAMES)
def test_null_fit_term_is_chi_square_with_one_degree_of_freedom(null_stats, name):
    stats = np.array([x[1] for x in null_stats[name]])
    # chi2(1): mean 1, 95th percentile 3.84; allowed: the spread over the seeds and the
    # upward bias of a window-long bandwidth (up to 3/2 for structure constant over a
    # window, as the per-window offsets here are), nothing like the thousands of the count
    # by correlation length
    assert 0.3 < stats.mean() < 3.0, stats.mean()
    assert np.percentile(stats, 95) < 10.0, np.percentile(stats, 95)


def test_no_null_record_reaches_the_threshold_and_the_old_count_did(null_stats):
    gains = [x[0] for v in null_stats.values() for x in v]
    old = [x[2] for v in null_stats.values() for x in v]
    assert max(gains) < 10.0, max(gains)            # the diagnosis' min_delta_bic
    assert sum(g >= 10.0 for g in old) > 0          # the former count over-counted this


@pytest.mark.parametrize('name, size', [('offset', 0.1), ('square', 0.2), ('lag', 0.3)])
def test_a_real_term_is_still_found_and_the_run_names_nothing_else(name, size):
    u, y = record(7, {name: size})
    dg = diagnoser(u, y)
    res = dg.run([candidate(n) for n in ('offset', 'square', 'lag')], max_effects=3)
    assert [c.name for c in res['effects']] == [name], res['rounds'][-1]['ranking']
    assert res['effects'][0].values[0] == pytest.approx(size, rel=0.2)
