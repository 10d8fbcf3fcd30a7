"""Find what a model is missing: rank candidate effects by evidence, add the best, repeat.

The workflow of issue 4, on a recording and a nominal model:

1. simulate the nominal model on the recorded inputs (windows from the measured state) and
   measure the gap per signal (NRMSE);
2. for every candidate effect of the machine's effects library (:mod:`hydro_plants.effects`)
   and for corrections of the base parameters that no effect represents, fit its parameters
   by output error on the recorded inputs (a batched grid over the bounds, then local least
   squares; the three leading candidates then refined by the likelihood they are scored
   with, each signal weighted by its effective samples over its residual), and score it
   with the Bayesian information criterion summed over the signals,
   ``BIC = sum_i N_i ln(SSR_i / N_i) + k ln(sum_i N_i)`` (Schwarz 1978; one Gaussian error
   variance per signal, profiled out), with ``N_i`` the number of independent residual
   samples of signal i: its record length over its residual correlation length (the longer of
   the current model's and the candidate's, so structured residuals are not over-counted).
   An encoder residual dominated by slow structure counts a few dozen samples, a pressure
   residual that is transducer noise thousands; an extra parameter must pay for itself. The
   residual signature (direction dependence, amplitude dependence, lag against the command)
   is reported beside each candidate;
3. name the best-supported effect, where it acts and its size in physical units;
4. add it to the model and re-calibrate it with the output-error tool (jointly with the base
   parameters), re-simulate;
5. repeat while the best candidate lowers BIC by more than ``min_delta_bic`` (10: "very
   strong" evidence in Kass & Raftery's scale) and the gap (NRMSE) of at least one signal
   falls by ``min_gain`` (0.005) or to half; when nothing passes, "no significant missing
   effect". Candidates the data cannot tell from the best are named beside it
   (``alternatives``): those within 2 of its BIC, and strongly supported ones that beat it on
   one half of the record (a split-half check of the evidence: on near-equivalent candidates
   the BIC's count of independent samples can make noise and small systematic structure look
   decisive).

A base-parameter correction that wins is applied as re-calibration, never reported as a
missing effect, so a model whose parameters are merely off is re-calibrated, not augmented.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy.optimize import least_squares


#: candidates whose BIC differ by less than this are reported as indistinguishable
AMBIGUOUS_DELTA_BIC = 2.0
#: how many leading candidates of a round are refined by the evidence's likelihood
REWEIGH_TOP = 3


@dataclass
class Candidate:
    name: str
    kind: str                      # 'effect' or 'recalibration'
    location: str
    fields: list[str]
    bounds: list[tuple[float, float]]
    start: list[float]
    units: list[str]
    param_names: list[str]
    values: list[float] = field(default_factory=list)
    ssr: float = math.inf
    ssr_signals: list[float] = field(default_factory=list)
    corr_lengths: list[int] = field(default_factory=list)
    ssr_halves: list[list[float]] = field(default_factory=list)  # per signal, each half
    alternatives: list[str] = field(default_factory=list)   # as well supported (see run)
    delta_bic: float = 0.0
    gap: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {'name': self.name, 'kind': self.kind, 'location': self.location,
                'parameters': {n: v for n, v in zip(self.param_names, self.values)},
                'units': dict(zip(self.param_names, self.units)),
                'delta_bic': self.delta_bic, 'gap': self.gap}


def correlation_length(r: np.ndarray) -> int:
    """Samples until the residual's autocorrelation first drops below 1/e (>= 1)."""
    r = np.asarray(r, dtype=float) - np.mean(r)
    n = len(r)
    if n < 8 or not np.any(r):
        return 1
    f = np.fft.rfft(r, 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    ac /= ac[0]
    below = np.nonzero(ac < 1 / math.e)[0]
    return int(below[0]) if below.size else n


def effective_samples(n: int, lengths) -> list[float]:
    """Independent samples of each signal: ``n`` over its residual correlation length (at
    least 10)."""
    return [max(10.0, n / max(1, int(L))) for L in lengths]


def half_evidence(best: Candidate, other: Candidate, n: int) -> list[float]:
    """BIC(other) - BIC(best) on each half of a record of ``n`` samples (> 0: ``best`` is
    better on that half), from the candidates' per-half SSR, each signal counted with the
    effective samples of :meth:`Diagnoser.delta_bic` (half of them per half)."""
    ne = [0.5 * x for x in effective_samples(
        n, [max(a, b) for a, b in zip(best.corr_lengths, other.corr_lengths)])]
    out = []
    for sb, so in zip(best.ssr_halves, other.ssr_halves):
        fit = sum(n_i * math.log(max(s1, 1e-300) / max(s0, 1e-300))
                  for n_i, s0, s1 in zip(ne, sb, so))
        out.append(fit + (len(other.fields) - len(best.fields)) * math.log(sum(ne)))
    return out


class Diagnoser:
    """Runs the search on one conditioned experiment.

    ``simulator`` is a :class:`~hydro_identification.simulators.WindowSimulator` whose index
    knows every effect field; ``measured`` the measured outputs at the simulated samples.
    """

    def __init__(self, simulator, measured: dict[str, np.ndarray], u: np.ndarray,
                 velocity: np.ndarray, min_delta_bic: float = 10.0, min_gain: float = 0.005,
                 progress: Callable[[str], None] = lambda m: None):
        self.sim = simulator
        self.meas = measured
        self.u = np.asarray(u)[simulator.used]
        self.qd = np.asarray(velocity)[simulator.used]
        self.min_delta_bic = min_delta_bic
        self.min_gain = min_gain
        self.say = progress
        self.scale = {k: max(float(np.std(v)), 1e-12) for k, v in measured.items()}
        self.fixed_names: list[str] = []
        self.fixed_values: list[float] = []
        self.fixed_bounds: list[tuple[float, float]] = []
        base = self._residual_matrix(self._simulate([], np.zeros((1, 0))))[0]
        self.n_eff = dict(zip(measured, self.effective_samples(self.corr_lengths(base))))

    # --- simulation with the effects found so far ------------------------------------
    def _simulate(self, names: list[str], values: np.ndarray) -> dict[str, np.ndarray]:
        values = np.atleast_2d(values)
        b = values.shape[0]
        fixed = np.repeat(np.array(self.fixed_values, dtype=float)[None, :], b, axis=0)
        return self.sim.simulate(self.fixed_names + list(names),
                                 np.concatenate([fixed, values], axis=1))

    def _residual_matrix(self, out: dict[str, np.ndarray]) -> np.ndarray:
        parts = [(out[k] - self.meas[k][None, :]) / self.scale[k] for k in self.meas]
        r = np.concatenate(parts, axis=1)
        return np.where(np.isfinite(r), r, 1e3)

    def ssr(self, names, values) -> np.ndarray:
        """The SSR of parameter sets (B, k) (residuals scaled by each signal's std)."""
        r = self._residual_matrix(self._simulate(names, values))
        return np.sum(r * r, axis=1)

    def likelihood_weights(self, r: np.ndarray) -> np.ndarray:
        """Per-sample weights (sqrt) that make least squares the likelihood the evidence is
        scored with: each signal's squared residuals weighted by its effective samples over
        its residual sum of squares in ``r`` (the profiled per-signal Gaussian likelihood of
        the BIC, linearised at ``r``), so a signal with few independent samples, like an
        encoder residual of slow structure, does not outweigh a pressure residual of many."""
        ssr = self.ssr_signals(r)
        ne = self.effective_samples(self.corr_lengths(r))
        w = np.array([n_i / max(s_i, 1e-300) for n_i, s_i in zip(ne, ssr)])
        w = w / w.mean()
        return np.repeat(np.sqrt(w), len(self.u))

    def _split(self, r: np.ndarray) -> list[np.ndarray]:
        n = len(self.u)
        return [r[i * n:(i + 1) * n] for i in range(len(self.meas))]

    def corr_lengths(self, r: np.ndarray) -> list[int]:
        return [correlation_length(part) for part in self._split(r)]

    def ssr_signals(self, r: np.ndarray) -> list[float]:
        return [float(part @ part) for part in self._split(r)]

    def ssr_halves(self, r: np.ndarray) -> list[list[float]]:
        """[[SSR of signal i over the first half of the record], [... second half]]."""
        h = len(self.u) // 2
        parts = self._split(r)
        return [[float(p[:h] @ p[:h]) for p in parts], [float(p[h:] @ p[h:]) for p in parts]]

    def effective_samples(self, lengths) -> list[float]:
        return effective_samples(len(self.u), lengths)

    def improves(self, base_ssr: list[float], ssr: list[float]) -> bool:
        """Some signal's gap (NRMSE = sqrt(SSR / n), residuals scaled by the signal's std)
        falls by ``min_gain`` or to half."""
        n = len(self.u)
        for s0, s1 in zip(base_ssr, ssr):
            g0, g1 = math.sqrt(s0 / n), math.sqrt(s1 / n)
            if g0 - g1 >= self.min_gain or (g0 > 0 and g1 <= 0.5 * g0):
                return True
        return False

    def delta_bic(self, base_ssr: list[float], base_cl: list[int], ssr: list[float],
                  cl: list[int], k: int) -> float:
        """BIC(current model) - BIC(current model + candidate with ``k`` parameters)."""
        ne = self.effective_samples([max(a, b) for a, b in zip(base_cl, cl)])
        fit = sum(n_i * math.log(max(s0, 1e-300) / max(s1, 1e-300))
                  for n_i, s0, s1 in zip(ne, base_ssr, ssr))
        return fit - k * math.log(sum(ne))

    def gaps(self, names=(), values=()) -> dict[str, float]:
        out = self._simulate(list(names), np.atleast_2d(np.asarray(values, dtype=float))
                             if len(names) else np.zeros((1, 0)))
        g = {}
        for k, y in self.meas.items():
            den = np.linalg.norm(y - y.mean())
            g[k] = float(np.linalg.norm(out[k][0] - y) / den) if den > 0 else math.inf
        return g

    # --- one candidate -----------------------------------------------------------------
    def fit_candidate(self, c: Candidate, grid: int = 9) -> Candidate:
        lo = np.array([b[0] for b in c.bounds], dtype=float)
        hi = np.array([b[1] for b in c.bounds], dtype=float)
        axes = []
        for i in range(len(c.fields)):
            if lo[i] > 0 and hi[i] / lo[i] > 20:
                axes.append(np.geomspace(lo[i], hi[i], grid))
            elif i == 0 and lo[i] == 0 and hi[i] > 0:
                # an effect's size from 0: real sizes span decades below the bound (a leakage
                # of 5e-13 under a bound of 2e-11), so 0 and a log grid over three decades
                axes.append(np.concatenate([[0.0], np.geomspace(hi[i] / 1000, hi[i], grid - 1)]))
            else:
                axes.append(np.linspace(lo[i], hi[i], grid))
        if len(axes) > 1:
            mesh = np.stack(np.meshgrid(*[a[::2] for a in axes], indexing='ij'), -1)
            pts = mesh.reshape(-1, len(axes))
        else:
            pts = axes[0][:, None]
        pts = np.vstack([np.array(c.start)[None, :], pts])
        costs = self.ssr(c.fields, pts)
        best = pts[int(np.argmin(costs))]
        span = hi - lo

        def residual(z):
            x = lo + z * span
            return self._residual_matrix(self._simulate(c.fields, x[None, :]))[0]

        try:
            ls = least_squares(residual, (best - lo) / span, bounds=(0.0, 1.0), diff_step=1e-3,
                               max_nfev=20)
            x = lo + ls.x * span
            s = float(ls.fun @ ls.fun)
            if s > costs.min():
                x, s = best, float(costs.min())
        except ValueError:
            x, s = best, float(costs.min())
        return self._with_residual(c, x, residual((x - lo) / span))

    def _with_residual(self, c: Candidate, x, r: np.ndarray) -> Candidate:
        """``c`` at parameter values ``x`` with what the evidence needs of residual ``r``."""
        c.values = [float(v) for v in x]
        c.ssr = float(r @ r)
        c.ssr_signals = self.ssr_signals(r)
        c.corr_lengths = self.corr_lengths(r)
        c.ssr_halves = self.ssr_halves(r)
        return c

    def reweigh(self, c: Candidate) -> Candidate:
        """A copy of a fitted candidate refined by the likelihood its evidence is scored with:
        least squares weighted with :meth:`likelihood_weights` of its own residual, from its
        fit (``c`` itself when that fails). The plain fit sums the scaled residuals of all
        signals alike, so a signal of few independent samples (an encoder residual of slow
        structure) can pull the size off and leave the other signals' evidence to judge a
        mis-sized candidate; between two near-equivalent candidates that decides the ranking
        (the crane's two leakages)."""
        lo = np.array([b[0] for b in c.bounds], dtype=float)
        span = np.array([b[1] for b in c.bounds], dtype=float) - lo

        def residual(z):
            return self._residual_matrix(self._simulate(c.fields, (lo + z * span)[None, :]))[0]
        z0 = np.clip((np.array(c.values) - lo) / span, 0.0, 1.0)
        w = self.likelihood_weights(residual(z0))
        try:
            z = least_squares(lambda z: residual(z) * w, z0, bounds=(0.0, 1.0), diff_step=1e-3,
                              max_nfev=10).x
        except ValueError:
            return c
        return self._with_residual(dataclasses.replace(c), lo + z * span, residual(z))

    def refine_fixed(self) -> float:
        """Re-calibrate everything added so far jointly (output error, local) -> SSR."""
        lo = np.array([b[0] for b in self.fixed_bounds], dtype=float)
        hi = np.array([b[1] for b in self.fixed_bounds], dtype=float)
        span = hi - lo
        names = list(self.fixed_names)
        keep_names, keep_vals = self.fixed_names, self.fixed_values
        self.fixed_names, self.fixed_values = [], []
        try:
            def fun(z):
                return self._residual_matrix(self._simulate(names, (lo + z * span)[None, :]))[0]
            z0 = np.clip((np.array(keep_vals) - lo) / span, 0, 1)
            r0 = fun(z0)
            ls = least_squares(fun, z0, bounds=(0.0, 1.0), diff_step=1e-3, max_nfev=15)
            vals, ssr = list(lo + ls.x * span), float(ls.fun @ ls.fun)
            if ssr > float(r0 @ r0):
                vals, ssr = list(keep_vals), float(r0 @ r0)
        finally:
            self.fixed_names = keep_names
        self.fixed_values = [float(v) for v in vals]
        return ssr

    def signature(self) -> dict:
        """Features of the current residual: where and how it lives. Thresholds are relative
        to the record (no machine units): moving = |velocity| above 3 % of its 99th
        percentile (positive: extending / lifting), small / large command = |u| below 20 % /
        above 50 % of the command's 99th percentile; lags in samples."""
        out = self._simulate([], np.zeros((1, 0)))
        v_ref = max(float(np.percentile(np.abs(self.qd), 99)), 1e-12)
        u_ref = max(float(np.percentile(np.abs(self.u), 99)), 1e-12)
        up, down = self.qd > 0.03 * v_ref, self.qd < -0.03 * v_ref
        small, large = np.abs(self.u) < 0.2 * u_ref, np.abs(self.u) > 0.5 * u_ref
        lags = range(0, 60, 2)
        du = np.diff(self.u, prepend=self.u[0])
        feats = {}
        for k, y in self.meas.items():
            r = (y - out[k][0]) / self.scale[k]
            xc = [float(np.corrcoef(du[:len(du) - L], r[L:])[0, 1]) if L else
                  float(np.corrcoef(du, r)[0, 1]) for L in lags]
            feats[k] = {
                'rms': float(np.sqrt(np.mean(r * r))),
                'mean_moving_positive': float(r[up].mean()) if up.any() else 0.0,
                'mean_moving_negative': float(r[down].mean()) if down.any() else 0.0,
                'rms_small_command': (float(np.sqrt(np.mean(r[small] ** 2))) if small.any()
                                      else 0.0),
                'rms_large_command': (float(np.sqrt(np.mean(r[large] ** 2))) if large.any()
                                      else 0.0),
                'lag_of_peak_correlation_samples': int(list(lags)[int(np.nanargmax(np.abs(xc)))]),
            }
        return feats

    # --- the loop ----------------------------------------------------------------------
    def run(self, candidates: list[Candidate], max_effects: int = 3) -> dict:
        found: list[Candidate] = []
        recal: list[Candidate] = []
        rounds: list[dict] = []
        gap_before = self.gaps()
        remaining = list(candidates)
        while remaining and len(found) < max_effects:
            r0 = self._residual_matrix(self._simulate([], np.zeros((1, 0))))[0]
            base_ssr, base_cl = self.ssr_signals(r0), self.corr_lengths(r0)
            sig = self.signature()
            self.say(f'round {len(rounds) + 1}: testing {len(remaining)} candidates '
                     f'(gap {", ".join(f"{k} {v:.3f}" for k, v in self.gaps().items())})')
            scored = []
            for c in remaining:
                c = self.fit_candidate(c)
                c.delta_bic = self.delta_bic(base_ssr, base_cl, c.ssr_signals,
                                             c.corr_lengths, len(c.fields))
                scored.append(c)
            scored.sort(key=lambda c: -c.delta_bic)
            # the leading candidates, where the ranking is decided, refined by the evidence's
            # own likelihood and scored again; the refinement kept where the evidence rises
            for i, c in enumerate(scored[:REWEIGH_TOP]):
                r = self.reweigh(c)
                r.delta_bic = self.delta_bic(base_ssr, base_cl, r.ssr_signals,
                                             r.corr_lengths, len(r.fields))
                if r.delta_bic > c.delta_bic:
                    scored[i] = r
            scored.sort(key=lambda c: -c.delta_bic)
            best = scored[0]
            # improvement: some signal's gap (NRMSE) falls by min_gain, or is halved (an effect
            # may live in one signal only, e.g. a sensor bias in the position, and a small one
            # in a signal the model already fits well)
            significant = self.improves(base_ssr, best.ssr_signals)
            rounds.append({'signature': sig, 'ranking': [
                {'name': c.name, 'kind': c.kind, 'delta_bic': c.delta_bic,
                 'parameters': dict(zip(c.param_names, c.values))} for c in scored]})
            if best.delta_bic < self.min_delta_bic or not significant:
                break
            # candidates the data support as well: BIC within 2 of the best ("not worth more
            # than a bare mention", Kass & Raftery 1995), or, themselves strongly supported,
            # better than the best on one half of the record (evidence that changes sides
            # between the halves is not evidence for either)
            best.alternatives = [
                c.name for c in scored[1:]
                if best.delta_bic - c.delta_bic < AMBIGUOUS_DELTA_BIC
                or (c.delta_bic >= self.min_delta_bic
                    and min(half_evidence(best, c, len(self.u))) < 0.0)]
            self.fixed_names += best.fields
            self.fixed_values += best.values
            self.fixed_bounds += best.bounds
            self.refine_fixed()
            best.values = [self.fixed_values[self.fixed_names.index(f)] for f in best.fields]
            best.gap = self.gaps()
            (found if best.kind == 'effect' else recal).append(best)
            remaining = [c for c in remaining if c.name != best.name]
            self.say(f'  best: {best.name} ({best.kind}), delta BIC {best.delta_bic:.1f}')
        return {'gap_before': gap_before, 'gap_after': self.gaps(), 'effects': found,
                'recalibrations': recal, 'rounds': rounds, 'n_eff': self.n_eff,
                'fixed': dict(zip(self.fixed_names, self.fixed_values))}


def describe(c: Candidate) -> str:
    """A sentence a control engineer understands."""
    parts = [f'{n} {v:.3g} {u}'.strip() for n, v, u in zip(c.param_names, c.values, c.units)]
    what = c.name.replace('_', ' ')
    text = f'{what} on the {c.location}: ' + ', '.join(parts)
    if c.alternatives:
        text += (' (the data support ' + ', '.join(a.replace('_', ' ') for a in c.alternatives)
                 + ' as well: not distinguishable with these signals)')
    return text
