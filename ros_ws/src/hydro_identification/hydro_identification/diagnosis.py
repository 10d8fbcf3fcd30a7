"""Find what a model is missing: rank candidate effects by evidence, add the best, repeat.

The workflow, on a recording and a nominal model:

1. simulate the nominal model on the recorded inputs (windows from the measured state, each
   entering its window in the state the record's history implies) and measure the gap per
   signal (NRMSE);
2. the candidates are every effect of the machine's effects library
   (:mod:`hydro_plants.effects`) and the re-calibration of every identifiable base parameter
   of its parameter specification, alone and in its natural groups (both flow gains, the
   friction terms, the rigid-body constants; :meth:`hydro_plants.paramspec.ParameterSpec.
   recalibration_groups`). An effect that is exactly a change of base parameters (its
   ``same_as``) is represented by their re-calibration. Each candidate is fitted by output
   error (a batched grid over its bounds, local least squares for the promising ones, a
   group's checked and, where it stalled, continued by a batched compass search; a
   long record is screened on a spread subset of its windows, integrated with half the
   substeps where that leaves the nominal output unchanged, and only the leaders within
   reach of the first are fitted on all of them at the full substeps; the two leading
   candidates refined by the likelihood they are scored with) and scored with the Bayesian
   information criterion summed over the signals,
   ``BIC = sum_i N_i ln(SSR_i / N_i) + k ln(sum_i N_i)`` (Schwarz 1978; one Gaussian error
   variance per signal, profiled out), with ``N_i`` the independent samples of signal i as
   the candidate sees them (:func:`projected_samples`): the record length times the residual
   variance over the residual variance along the candidate's change, from the residual's
   autocovariance within the windows. On data the model fits, the fit term is then
   chi-square distributed with the candidate's parameters as degrees of freedom whatever the
   colour of the residual (transducer noise in a pressure, window-start offsets in an
   encoder), so the criterion's false-alarm rate is that of the BIC, not of an over-counted
   likelihood. The residual signature (direction dependence, amplitude dependence, lag
   against the command) is reported beside each candidate;
3. name the best-supported candidate, where it acts and its size in physical units, when
   - its evidence passes ``min_delta_bic`` (10: "very strong" in Kass & Raftery's scale) and
     the gap (NRMSE) of at least one signal falls by ``min_gain`` (0.005) or to half;
   - it is an effect that beats every re-calibration by :data:`RECALIBRATION_MARGIN`; a
     re-calibration that explains the data as well wins: a model whose parameters are
     merely off is re-calibrated, never augmented;
   - some size of the effect exceeds its ``resolution`` (a change the machine could show);
   - its evidence survives moving every window start by half a window (evidence that lives
     in where the windows start is not evidence of the model);
   candidates the data cannot tell from the best are named beside it (``alternatives``):
   those within 2 of its BIC, and strongly supported ones that beat it on one half of the
   record (a split-half check of the evidence);
4. add it to the model and re-calibrate everything added so far jointly by output error,
   re-simulate;
5. repeat until nothing passes: "no significant missing effect".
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
REWEIGH_TOP = 2
#: an effect is named only when it beats every re-calibration of base parameters by this
#: much BIC ("strong" evidence, Kass & Raftery 1995): a wrong nominal value that explains
#: the data as well is re-calibrated, never blamed on an effect
RECALIBRATION_MARGIN = 6.0
#: windows of the screening pass (a record of more than twice as many windows is screened on
#: this many, spread over it; only the leaders are fitted on every window)
SCREEN_WINDOWS = 6
#: candidates of the screening pass fitted again on every window (the best re-calibration
#: and the best effect always among them)
LEADERS = 3
#: a screened candidate is fitted on every window unless its screening evidence is below
#: the leader's divided by this (less twice the re-calibration margin)
OUT_OF_REACH = 4.0
#: candidates of the screening pass refined by local least squares after their grid
SCREEN_LOCAL = 4
#: candidates a round after the first screens again: the best of the round before (with the
#: re-calibration groups that share a parameter with them); the others showed nothing there
NEXT_ROUND = 12
#: grid points along each size of a candidate
GRID = 9
#: the compass search of a stalled group (:meth:`Diagnoser._unstall`): first step and
#: smallest step as fractions of each parameter's range, most iterations
COMPASS_START, COMPASS_END, COMPASS_ITERATIONS = 0.05, 1e-3, 40
#: the screening pass integrates with half the substeps where that changes the nominal
#: model's output on the screening windows by less than this fraction of its residual (RMS,
#: every signal); a candidate whose coarse simulation is not finite (an integration unstable
#: at its values) is simulated again at the full substeps. The leaders are always fitted and
#: scored at the full substeps
COARSE_TOLERANCE = 1e-3
#: the smallest relative change of a base parameter a re-calibration reports: a parameter
#: file is not known better than that, and a smaller change is the fit of residual structure
RECALIBRATION_RESOLUTION = 0.01


@dataclass
class Candidate:
    name: str
    kind: str                      # 'effect' or 'recalibration'
    location: str
    fields: list[str]
    bounds: list[tuple[float, float]]
    start: list[float]             # the grid's first point; a re-calibration's nominal values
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
    sizes: int = 1                 # an effect's leading size parameters
    neutral: list[float] = field(default_factory=list)      # an effect's neutral values
    resolution: list[float] = field(default_factory=list)   # of each size
    equivalent: list[str] = field(default_factory=list)     # effects a re-calibration equals
    grid: bool = True              # search a grid before the local fit (one-parameter sets)
    n_eff: list[float] = field(default_factory=list)        # independent samples per signal
    # the evidence as the significance test sees it: the BIC gain with the fit term taken
    # through the small-sample correction (:func:`chi2_equivalent`); ``delta_bic`` (without
    # it) ranks the candidates
    significance: float = 0.0
    statistic: float = 0.0         # its likelihood-ratio statistic (chi-square equivalent)
    delta_bic_shifted: float | None = None                  # with the window starts moved
    note: str = ''

    def resolved(self) -> bool:
        """A re-calibration when some parameter moves by more than
        :data:`RECALIBRATION_RESOLUTION` of its nominal value and by more than the resolution
        of the effect it is the same as (``resolution``, per parameter); an effect when some size
        departs from neutral by more than its resolution (a change the machine could
        show)."""
        if self.kind != 'effect':
            res = self.resolution or [0.0] * len(self.values)
            return any(abs(v - s) > max(RECALIBRATION_RESOLUTION * abs(s), r)
                       for v, s, r in zip(self.values, self.start, res))
        if not self.resolution:
            return True
        return any(abs(v - n) > r for v, n, r in
                   zip(self.values[:self.sizes], self.neutral, self.resolution))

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


def projected_samples(residual: np.ndarray, change: np.ndarray, segment: int,
                      with_dof: bool = False):
    """Independent samples of one signal as seen by one candidate: the record length times
    the residual variance over the residual variance along the candidate's change.

    ``residual`` is the signal's residual with the candidate, ``change`` what the candidate
    changes in the simulated signal (both over the simulated windows, ``segment`` samples
    each). The residual's autocovariance (within windows, the biased estimate, so the
    quadratic form is never negative) gives the variance of the residual projected on the
    change, ``s2 = change' C change / change' change``; the samples that make the profiled
    Gaussian likelihood's gain ``N ln(SSR0 / SSR1)`` the generalised least-squares statistic
    ``|change|^2 / s2`` are ``N = n C(0) / s2``. A white residual gives ``N = n``; a residual
    whose structure lives where the change lives (a bias against window-start offsets, a
    pressure transient against the small inconsistencies of measured start states) counts as
    few samples as that structure has independent parts, so on data a correct model fits the
    gain of fitting the structure is chi-square distributed with the candidate's parameters
    as degrees of freedom, whatever the noise's colour (the heteroskedasticity and
    autocorrelation consistent variance of Newey & West 1987, with the window as bandwidth).

    With ``with_dof``: ``(N, dof)``, ``dof`` the degrees of freedom of that variance
    estimate: the windows times the independent frequency bins the change occupies (the
    participation ratio of its spectrum; a change constant over each window has one bin, so
    its variance is estimated from the windows alone: a sensor offset's evidence grows with
    the number of windows, not of samples).
    """
    r = np.asarray(residual, dtype=float)
    d = np.asarray(change, dtype=float)
    n = len(r)
    dd = float(d @ d)
    seg = max(1, min(int(segment), n))
    nw = n // seg
    if n == 0 or not math.isfinite(dd) or dd <= 0.0 or nw == 0:
        return (float(max(n, 1)), float(max(n, 1))) if with_dof else float(max(n, 1))
    m = 1 << int(math.ceil(math.log2(2 * seg)))
    fr = np.fft.rfft(r[:nw * seg].reshape(nw, seg), m, axis=1)
    fd = np.fft.rfft(d[:nw * seg].reshape(nw, seg), m, axis=1)
    gam = np.fft.irfft((fr * fr.conj()).real.sum(axis=0), m)[:seg] / (nw * seg)
    cd = np.fft.irfft((fd * fd.conj()).real.sum(axis=0), m)[:seg]
    quad = float(gam[0] * cd[0] + 2.0 * np.dot(gam[1:], cd[1:]))
    if not quad > 0.0 or not gam[0] > 0.0:
        out = float(n)
    else:
        out = float(min(n, max(1.0, n * gam[0] * dd / quad)))
    if not with_dof:
        return out
    power = (fd * fd.conj()).real.sum(axis=0)
    ratio = float(power.sum() ** 2 / max(float((power * power).sum()), 1e-300))
    # zero padding to twice the window correlates neighbouring bins: half are independent.
    # (A bandwidth shorter than the window, where the residual's autocorrelation seems to
    # have died out, was tried: small structure that lasts over a window -- a few per cent
    # of the variance -- then escapes it, and a constant change is over-counted again.)
    return out, float(min(n, nw * max(1.0, 0.5 * ratio)))


def chi2_equivalent(stat: float, k: int, dof: float) -> float:
    """The chi-square(k) value with the tail probability an F(k, dof) statistic ``stat / k``
    has: the likelihood-ratio statistic of a candidate whose error variance along its change
    is estimated from ``dof`` independent samples (a few window offsets, a slow encoder
    residual) is F- rather than chi-square distributed, with a heavier tail; converted, its
    BIC keeps the false-alarm rate of the chi-square case. Large ``dof``: ``stat``."""
    if stat <= 0.0 or k < 1 or dof > 1e6:
        return stat
    from scipy.optimize import brentq
    from scipy.stats import chi2, f
    target = float(f.logsf(stat / k, k, max(dof, 1.0)))
    if not math.isfinite(target):
        return stat
    if target >= -1e-12:
        return 0.0
    hi = stat
    if chi2.logsf(hi, k) < target:
        return float(brentq(lambda x: chi2.logsf(x, k) - target, 0.0, hi, xtol=1e-6))
    return stat


def half_evidence(best: Candidate, other: Candidate, n: int) -> list[float]:
    """BIC(other) - BIC(best) on each half of a record of ``n`` samples (> 0: ``best`` is
    better on that half), from the candidates' per-half SSR, each signal counted with the
    fewer of the two candidates' independent samples (:func:`projected_samples`; from the
    correlation lengths where a candidate has none), half of them per half."""
    if best.n_eff and other.n_eff:
        full = [min(a, b) for a, b in zip(best.n_eff, other.n_eff)]
    else:
        full = effective_samples(
            n, [max(a, b) for a, b in zip(best.corr_lengths, other.corr_lengths)])
    ne = [0.5 * x for x in full]
    out = []
    for sb, so in zip(best.ssr_halves, other.ssr_halves):
        fit = sum(n_i * math.log(max(s1, 1e-300) / max(s0, 1e-300))
                  for n_i, s0, s1 in zip(ne, sb, so))
        out.append(fit + (len(other.fields) - len(best.fields)) * math.log(sum(ne)))
    return out


class _View:
    """One set of simulated windows of the record and the measured signals there;
    ``fine``: the same windows at the full substeps, where ``sim`` integrates coarser."""

    def __init__(self, sim, measured: dict[str, np.ndarray], scale: dict[str, float],
                 fine: '_View | None' = None):
        self.sim = sim
        self.meas = measured
        self.scale = scale
        self.n = len(sim.used)
        self.segment = sim.window - sim.burn
        self.fine = fine


class Diagnoser:
    """Runs the search on one conditioned experiment.

    ``simulator`` is a :class:`~hydro_identification.simulators.WindowSimulator` whose index
    knows every effect field; ``measured`` the measured outputs, either over the whole record
    (then the window-start check of the evidence runs, see :meth:`run`) or at the simulated
    samples only; ``u`` and ``velocity`` over the whole record. ``progress`` receives a line
    per candidate (``[i/n] name: delta BIC, best so far``) and per round.
    """

    def __init__(self, simulator, measured: dict[str, np.ndarray], u: np.ndarray,
                 velocity: np.ndarray, min_delta_bic: float = 10.0, min_gain: float = 0.005,
                 progress: Callable[[str], None] = lambda m: None,
                 screen_windows: int = SCREEN_WINDOWS):
        self.sim = simulator
        n_all, n_used = len(simulator.u), len(simulator.used)
        self.series: dict[str, np.ndarray] | None = None
        if all(len(v) == n_all for v in measured.values()) and n_all != n_used:
            self.series = {k: np.asarray(v, dtype=float) for k, v in measured.items()}
            measured = {k: v[simulator.used] for k, v in self.series.items()}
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
        self.full = _View(simulator, measured, self.scale)
        nw = len(simulator.starts)
        self.screen = self.full
        if screen_windows and nw >= 2 * screen_windows:
            sub = simulator.subset(nw // screen_windows)
            pos = np.searchsorted(simulator.used, sub.used)
            self.screen = _View(sub, {k: v[pos] for k, v in measured.items()}, self.scale)
            self.screen = self._coarse(self.screen)
        self.shift: _View | None = None
        if self.series is not None and nw >= 2:
            sh = simulator.shifted(simulator.window // 2)
            if len(sh.starts):
                self.shift = _View(sh, {k: v[sh.used] for k, v in self.series.items()},
                                   self.scale)
        base = self._residual_matrix(self._simulate([], np.zeros((1, 0))))[0]
        self.n_eff = dict(zip(measured, self.effective_samples(self.corr_lengths(base))))

    def _coarse(self, view: _View) -> _View:
        """``view`` integrated with half its substeps where the nominal model's output
        changes by less than :data:`COARSE_TOLERANCE` of its residual there (``view`` itself
        otherwise): the screening pass ranks candidates, the leaders are fitted at the full
        substeps."""
        n = view.sim.substeps // 2
        if n < 1:
            return view
        coarse = _View(view.sim.with_substeps(n), view.meas, self.scale, fine=view)
        fine_out = self._simulate([], np.zeros((1, 0)), view)
        coarse_out = self._simulate([], np.zeros((1, 0)), coarse)
        worst = 0.0
        for k, y in view.meas.items():
            a, b = fine_out[k][0], coarse_out[k][0]
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                return view
            res = max(float(np.sqrt(np.mean((y - a) ** 2))), 1e-12 * self.scale[k])
            worst = max(worst, float(np.sqrt(np.mean((b - a) ** 2))) / res)
        if worst > COARSE_TOLERANCE:
            self.say(f'screening at the full {view.sim.substeps} substeps (at {n} the nominal '
                     f'output moves by {100 * worst:.2g} % of its residual)')
            return view
        self.say(f'screening at {n} of {view.sim.substeps} substeps (the nominal output moves '
                 f'by {100 * worst:.2g} % of its residual); leaders at {view.sim.substeps}')
        return coarse

    # --- simulation with the effects found so far ------------------------------------
    def _simulate(self, names: list[str], values: np.ndarray,
                  view: _View | None = None) -> dict[str, np.ndarray]:
        view = view or self.full
        values = np.atleast_2d(values)
        b = values.shape[0]
        fixed = np.repeat(np.array(self.fixed_values, dtype=float)[None, :], b, axis=0)
        allv = np.concatenate([fixed, values], axis=1)
        names = self.fixed_names + list(names)
        out = view.sim.simulate(names, allv)
        if view.fine is not None:
            # a coarse integration unstable at some candidate's values: those at full substeps
            bad = np.zeros(b, dtype=bool)
            for v in out.values():
                bad |= ~np.all(np.isfinite(v), axis=1)
            if bad.any():
                again = view.fine.sim.simulate(names, allv[bad])
                for k in out:
                    out[k][bad] = again[k]
        return out

    def _residual_matrix(self, out: dict[str, np.ndarray],
                         view: _View | None = None) -> np.ndarray:
        view = view or self.full
        parts = [(out[k] - view.meas[k][None, :]) / self.scale[k] for k in view.meas]
        r = np.concatenate(parts, axis=1)
        return np.clip(np.where(np.isfinite(r), r, 1e3), -1e3, 1e3)

    def residuals(self, names, values, view: _View | None = None) -> np.ndarray:
        """Scaled residuals (B, signals x samples) of parameter sets (B, k) on a view."""
        return self._residual_matrix(self._simulate(names, values, view), view)

    def ssr(self, names, values, view: _View | None = None) -> np.ndarray:
        """The SSR of parameter sets (B, k) (residuals scaled by each signal's std)."""
        r = self.residuals(names, values, view)
        return np.sum(r * r, axis=1)

    def _split(self, r: np.ndarray, view: _View | None = None) -> list[np.ndarray]:
        n = (view or self.full).n
        return [r[i * n:(i + 1) * n] for i in range(len(self.meas))]

    def corr_lengths(self, r: np.ndarray, view: _View | None = None) -> list[int]:
        return [correlation_length(part) for part in self._split(r, view)]

    def ssr_signals(self, r: np.ndarray, view: _View | None = None) -> list[float]:
        return [float(part @ part) for part in self._split(r, view)]

    def ssr_halves(self, r: np.ndarray, view: _View | None = None) -> list[list[float]]:
        """[[SSR of signal i over the first half of the record], [... second half]]."""
        view = view or self.full
        h = view.n // 2
        parts = self._split(r, view)
        return [[float(p[:h] @ p[:h]) for p in parts], [float(p[h:] @ p[h:]) for p in parts]]

    def effective_samples(self, lengths) -> list[float]:
        return effective_samples(len(self.u), lengths)

    def samples_seen(self, r0: np.ndarray, r1: np.ndarray,
                     view: _View | None = None) -> list[float]:
        """Independent samples per signal for the change from residual ``r0`` to ``r1``
        (:func:`projected_samples` with the candidate's residual ``r1``)."""
        return [n for n, _ in self.samples_and_dof(r0, r1, view)]

    def samples_and_dof(self, r0: np.ndarray, r1: np.ndarray,
                        view: _View | None = None) -> list[tuple[float, float]]:
        """(independent samples, degrees of freedom of their variance) per signal."""
        view = view or self.full
        return [projected_samples(b, b - a, view.segment, with_dof=True)
                for a, b in zip(self._split(r0, view), self._split(r1, view))]

    def likelihood_weights(self, r: np.ndarray, n_eff: list[float],
                           view: _View | None = None) -> np.ndarray:
        """Per-sample weights (sqrt) that make least squares the likelihood the evidence is
        scored with: each signal's squared residuals weighted by its independent samples over
        its residual sum of squares in ``r`` (the profiled per-signal Gaussian likelihood of
        the BIC, linearised at ``r``), so a signal with few independent samples, like an
        encoder residual of slow structure, does not outweigh a pressure residual of many."""
        view = view or self.full
        ssr = self.ssr_signals(r, view)
        w = np.array([n_i / max(s_i, 1e-300) for n_i, s_i in zip(n_eff, ssr)])
        w = w / w.mean()
        return np.repeat(np.sqrt(w), view.n)

    def improves(self, base_ssr: list[float], ssr: list[float], n: int | None = None) -> bool:
        """Some signal's gap (NRMSE = sqrt(SSR / n), residuals scaled by the signal's std)
        falls by ``min_gain`` or to half."""
        n = n or len(self.u)
        for s0, s1 in zip(base_ssr, ssr):
            g0, g1 = math.sqrt(s0 / n), math.sqrt(s1 / n)
            if g0 - g1 >= self.min_gain or (g0 > 0 and g1 <= 0.5 * g0):
                return True
        return False

    @staticmethod
    def bic_gain(base_ssr: list[float], ssr: list[float], n_eff: list[float], k: int,
                 dof: list[float] | None = None) -> float:
        """BIC(current model) - BIC(current model + candidate with ``k`` parameters), each
        signal's profiled Gaussian likelihood counted with ``n_eff`` samples; with ``dof``
        (per signal, of its variance estimate) the fit term is taken through
        :func:`chi2_equivalent` with the degrees of freedom of the signals that carry it, and
        each parameter pays the log of those degrees of freedom (the independent pieces of
        the record the change is seen by) instead of the log of the samples."""
        terms = [n_i * math.log(max(s0, 1e-300) / max(s1, 1e-300))
                 for n_i, s0, s1 in zip(n_eff, base_ssr, ssr)]
        fit = sum(terms)
        if dof is None:
            return fit - k * math.log(max(sum(n_eff), 1.0))
        stat, nu = Diagnoser.corrected_fit(terms, dof, k)
        # each parameter pays the log of the independent pieces the change is seen by
        return stat - k * math.log(max(nu, 1.0))

    @staticmethod
    def corrected_fit(terms: list[float], dof: list[float], k: int) -> tuple[float, float]:
        """(the fit term through :func:`chi2_equivalent`, the degrees of freedom used: those
        of the signals carrying the fit, weighted by their terms) from per-signal fit terms
        ``N_i ln(SSR0_i / SSR1_i)``."""
        fit = sum(terms)
        pos = [(t, d_i) for t, d_i in zip(terms, dof) if t > 0.0]
        if fit > 0.0 and pos:
            nu = sum(t * d_i for t, d_i in pos) / sum(t for t, _ in pos)
            return chi2_equivalent(fit, k, nu), nu
        return fit, sum(dof) / max(len(dof), 1)

    def delta_bic(self, base_ssr: list[float], base_cl: list[int], ssr: list[float],
                  cl: list[int], k: int) -> float:
        """The gain of :meth:`bic_gain` with samples counted by correlation length (the
        longer of the two residuals'); :meth:`score` counts them by the candidate's change."""
        ne = self.effective_samples([max(a, b) for a, b in zip(base_cl, cl)])
        return self.bic_gain(base_ssr, ssr, ne, k)

    def score(self, c: Candidate, r0: np.ndarray, r1: np.ndarray,
              view: _View | None = None) -> float:
        """The evidence for candidate ``c`` whose residual is ``r1`` against the current
        model's ``r0`` on a view: :meth:`bic_gain` with :meth:`samples_seen`, returned (it
        ranks the candidates: how much better each explains the data), and with the
        small-sample correction of its fit term in ``c.significance`` (it decides whether
        the data show the candidate at all: the correction keeps the false-alarm rate of the
        criterion where a change is seen by few independent pieces of the record, but it
        compresses large evidence, so it does not rank)."""
        nd = self.samples_and_dof(r0, r1, view)
        c.n_eff = [n for n, _ in nd]
        s0, s1 = self.ssr_signals(r0, view), self.ssr_signals(r1, view)
        dof = [d for _, d in nd]
        c.significance = self.bic_gain(s0, s1, c.n_eff, len(c.fields), dof)
        c.statistic = self.corrected_fit(
            [n_i * math.log(max(a, 1e-300) / max(b, 1e-300))
             for n_i, a, b in zip(c.n_eff, s0, s1)], dof, len(c.fields))[0]
        return self.bic_gain(s0, s1, c.n_eff, len(c.fields))

    def gaps(self, names=(), values=()) -> dict[str, float]:
        out = self._simulate(list(names), np.atleast_2d(np.asarray(values, dtype=float))
                             if len(names) else np.zeros((1, 0)))
        g = {}
        for k, y in self.meas.items():
            den = np.linalg.norm(y - y.mean())
            g[k] = float(np.linalg.norm(out[k][0] - y) / den) if den > 0 else math.inf
        return g

    # --- one candidate -----------------------------------------------------------------
    def _grid(self, c: Candidate, grid: int) -> np.ndarray:
        """The grid points of ``c``: its start, then along each size parameter in turn (the
        others at their start: an effect's shapes at their default, its other sizes
        neutral) ``grid`` points over its bounds -- from 0, 0 and a log grid over three
        decades below the bound (real sizes span decades: a leakage of 5e-13 under a bound
        of 2e-11), a log grid over a range of more than a factor 20, else even steps. The
        shapes are left to the local fit. None but the start for ``grid=False``."""
        start = np.array(c.start, dtype=float)
        if not c.grid:
            return start[None, :]
        pts = [start]
        for i in range(max(1, min(c.sizes, len(c.fields)))):
            lo, hi = float(c.bounds[i][0]), float(c.bounds[i][1])
            if lo > 0 and hi / lo > 20:
                axis = np.geomspace(lo, hi, grid)
            elif lo == 0 and hi > 0:
                axis = np.concatenate([[0.0], np.geomspace(hi / 1000, hi, grid - 1)])
            else:
                axis = np.linspace(lo, hi, grid)
            for v in axis:
                p = start.copy()
                p[i] = v
                pts.append(p)
        return np.unique(np.array(pts), axis=0)

    def grid_fit(self, c: Candidate, grid: int = GRID, view: _View | None = None) -> np.ndarray:
        """``c`` at the best point of a batched grid over its bounds (its start alone for a
        candidate without a grid); returns that point's residual."""
        view = view or self.full
        if c.kind == 'recalibration':
            return self._newton_probe(c, view)
        pts = self._grid(c, grid)
        r = self.residuals(c.fields, pts, view)
        i = int(np.argmin(np.sum(r * r, axis=1)))
        self._with_residual(c, pts[i], r[i], view)
        if any(c.bounds[j][0] < 0.0 for j in range(min(c.sizes, len(c.bounds)))):
            # a signed size (an offset, a gain error, an asymmetry) is usually smooth, often
            # linear, in the output: a Gauss-Newton step from the grid's best lands on it
            return self._newton_probe(c, view, start=pts[i], r_start=r[i])
        return r[i]

    def _newton_probe(self, c: Candidate, view: _View, start: np.ndarray | None = None,
                      r_start: np.ndarray | None = None) -> np.ndarray:
        """A smooth re-calibration at the best of its nominal values and one Gauss-Newton
        step from them (finite differences of 0.1 % of each range, all in one batched
        simulation; the step clipped to the bounds, and its half): k + 3 simulations instead
        of a grid's, as good for parameters the output depends on smoothly, and for a group
        a start the local fit can finish from."""
        x0 = np.array(c.start if start is None else start, dtype=float)
        lo = np.array([b[0] for b in c.bounds], dtype=float)
        hi = np.array([b[1] for b in c.bounds], dtype=float)
        h = 1e-3 * (hi - lo)
        h = np.where(x0 + h <= hi, h, -h)          # stay inside the bounds
        k = len(x0)
        if r_start is None:
            r = self.residuals(c.fields, np.vstack([x0[None, :], x0[None, :] + np.diag(h)]),
                               view)
        else:
            r = np.vstack([r_start[None, :],
                           self.residuals(c.fields, x0[None, :] + np.diag(h), view)])
        jac = ((r[1:] - r[0][None, :]) / h[:, None]).T          # (n, k)
        try:
            step = -np.linalg.lstsq(jac, r[0], rcond=None)[0]
        except np.linalg.LinAlgError:
            step = np.zeros(k)
        if not np.all(np.isfinite(step)):
            step = np.zeros(k)
        trial = np.clip(x0[None, :] + np.array([1.0, 0.5])[:, None] * step[None, :], lo, hi)
        rt = self.residuals(c.fields, trial, view)
        pts = np.vstack([x0[None, :], trial])
        rr = np.vstack([r[:1], rt])
        i = int(np.argmin(np.sum(rr * rr, axis=1)))
        self._with_residual(c, pts[i], rr[i], view)
        return rr[i]

    def local_fit(self, c: Candidate, view: _View | None = None,
                  max_nfev: int = 20) -> np.ndarray:
        """``c`` refined by bounded least squares from its values (kept where that does not
        lower the SSR); returns its residual."""
        view = view or self.full
        lo = np.array([b[0] for b in c.bounds], dtype=float)
        hi = np.array([b[1] for b in c.bounds], dtype=float)
        span = np.where(hi > lo, hi - lo, 1.0)

        def residual(z):
            return self.residuals(c.fields, (lo + z * span)[None, :], view)[0]

        x0 = np.array(c.values if c.values else c.start, dtype=float)
        z0 = np.clip((x0 - lo) / span, 0.0, 1.0)
        r0 = residual(z0)
        x, r = lo + z0 * span, r0
        try:
            ls = least_squares(residual, z0, bounds=(0.0, 1.0), diff_step=1e-3,
                               max_nfev=max_nfev)
            if float(ls.fun @ ls.fun) < float(r0 @ r0):
                x, r = lo + ls.x * span, ls.fun
        except ValueError:
            pass
        self._with_residual(c, x, r, view)
        return r

    def _unstall(self, c: Candidate, scored: list[Candidate], view: _View,
                 r: np.ndarray) -> np.ndarray:
        """A group's local fit may stall where the model is not smooth in the group's
        parameters (stick/slip decisions that flip under a finite difference): it is checked,
        and where it stalled continued, by a batched compass search (each parameter moved up
        and down by a step in one simulation; the step halved where no move lowers the SSR,
        from 5 % to 0.1 % of each range), kept where it lowers the SSR. It starts from the
        group's fit, and stops at once where no move of the first step lowers the SSR (a
        minimum on that scale: the fit had not stalled); a group whose fit ends worse than one
        of its members re-calibrated alone (a point of the group's own space) has stalled for
        certain and is searched from that member's values. Returns the residual."""
        singles = [m for m in scored if m.kind == 'recalibration' and len(m.fields) == 1
                   and m.fields[0] in c.fields and m.values and m.ssr < c.ssr]
        lo = np.array([b[0] for b in c.bounds], dtype=float)
        hi = np.array([b[1] for b in c.bounds], dtype=float)
        span = np.where(hi > lo, hi - lo, 0.0)
        if singles:
            best = min(singles, key=lambda m: m.ssr)
            x = np.array(c.start, dtype=float)
            x[c.fields.index(best.fields[0])] = best.values[0]
            rx = self.residuals(c.fields, x[None, :], view)[0]
        else:
            x, rx = np.array(c.values, dtype=float), r
        fx = float(rx @ rx)
        step = COMPASS_START * span
        for it in range(COMPASS_ITERATIONS):
            if np.all(step < COMPASS_END * span + 1e-300):
                break
            pts = np.clip(np.vstack([x + np.diag(step), x - np.diag(step)]), lo, hi)
            rr = self.residuals(c.fields, pts, view)
            f = np.sum(rr * rr, axis=1)
            j = int(np.argmin(f))
            if f[j] < fx:
                x, rx, fx = pts[j], rr[j], float(f[j])
            elif it == 0 and not singles:
                break       # a minimum at the largest step too: the local fit had not stalled
            else:
                step = step / 2.0
        if fx < c.ssr:
            self._with_residual(c, x, rx, view)
            return self._newton_probe(c, view, start=np.array(c.values), r_start=rx)
        return r

    def fit_candidate(self, c: Candidate, grid: int = GRID, view: _View | None = None,
                      max_nfev: int = 20) -> Candidate:
        """Fit ``c`` by output error on a view: a batched grid over its bounds, then local
        least squares."""
        self.grid_fit(c, grid, view)
        self.local_fit(c, view, max_nfev)
        return c

    def _with_residual(self, c: Candidate, x, r: np.ndarray,
                       view: _View | None = None) -> Candidate:
        """``c`` at parameter values ``x`` with what the evidence needs of residual ``r``."""
        c.values = [float(v) for v in x]
        c.ssr = float(r @ r)
        c.ssr_signals = self.ssr_signals(r, view)
        c.corr_lengths = self.corr_lengths(r, view)
        c.ssr_halves = self.ssr_halves(r, view)
        return c

    def reweigh(self, c: Candidate, r0: np.ndarray) -> Candidate:
        """A copy of a fitted candidate refined by the likelihood its evidence is scored with:
        least squares weighted with :meth:`likelihood_weights` of its own residual, from its
        fit (``c`` itself when that fails). The plain fit sums the scaled residuals of all
        signals alike, so a signal of few independent samples (an encoder residual of slow
        structure) can pull the size off and leave the other signals' evidence to judge a
        mis-sized candidate; between two near-equivalent candidates that decides the ranking
        (the crane's two leakages)."""
        lo = np.array([b[0] for b in c.bounds], dtype=float)
        span = np.array([b[1] for b in c.bounds], dtype=float) - lo
        span = np.where(span > 0, span, 1.0)

        def residual(z):
            return self.residuals(c.fields, (lo + z * span)[None, :])[0]
        z0 = np.clip((np.array(c.values) - lo) / span, 0.0, 1.0)
        r_start = residual(z0)
        w = self.likelihood_weights(r_start, self.samples_seen(r0, r_start))
        try:
            z = least_squares(lambda z: residual(z) * w, z0, bounds=(0.0, 1.0), diff_step=1e-3,
                              max_nfev=5).x
        except ValueError:
            return c
        return self._with_residual(dataclasses.replace(c), lo + z * span, residual(z))

    def refine_fixed(self) -> float:
        """Re-calibrate everything added so far jointly (output error, local) -> SSR."""
        lo = np.array([b[0] for b in self.fixed_bounds], dtype=float)
        hi = np.array([b[1] for b in self.fixed_bounds], dtype=float)
        span = np.where(hi > lo, hi - lo, 1.0)
        names = list(self.fixed_names)
        keep_names, keep_vals = self.fixed_names, self.fixed_values
        self.fixed_names, self.fixed_values = [], []
        try:
            def fun(z):
                return self.residuals(names, (lo + z * span)[None, :])[0]
            z0 = np.clip((np.array(keep_vals) - lo) / span, 0, 1)
            r0 = fun(z0)
            ls = least_squares(fun, z0, bounds=(0.0, 1.0), diff_step=1e-3,
                               max_nfev=8 + 3 * len(names))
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
            with np.errstate(invalid='ignore', divide='ignore'):
                xc = [float(np.corrcoef(du[:len(du) - L], r[L:])[0, 1]) if L else
                      float(np.corrcoef(du, r)[0, 1]) for L in lags]
            xc = [x if math.isfinite(x) else 0.0 for x in xc]
            feats[k] = {
                'rms': float(np.sqrt(np.mean(r * r))),
                'mean_moving_positive': float(r[up].mean()) if up.any() else 0.0,
                'mean_moving_negative': float(r[down].mean()) if down.any() else 0.0,
                'rms_small_command': (float(np.sqrt(np.mean(r[small] ** 2))) if small.any()
                                      else 0.0),
                'rms_large_command': (float(np.sqrt(np.mean(r[large] ** 2))) if large.any()
                                      else 0.0),
                'lag_of_peak_correlation_samples': int(list(lags)[int(np.argmax(np.abs(xc)))]),
            }
        return feats

    # --- the loop ----------------------------------------------------------------------
    def _screen(self, remaining: list[Candidate], label: str) -> list[Candidate]:
        """Every candidate scored on the screening view, with progress: each one-set
        candidate at the best point of its batched grid, then local fits for the promising
        ones only (the :data:`SCREEN_LOCAL` best by their grid evidence, any whose evidence
        already passes, and the groups with a member among them); a candidate whose grid
        shows nothing within reach of the leaders keeps its grid evidence."""
        view = self.screen
        r0 = self.residuals([], np.zeros((1, 0)), view)[0]
        n = len(remaining)
        scored: list[Candidate] = []
        best: Candidate | None = None

        def tell(i: int, c: Candidate, what: str) -> None:
            nonlocal best
            if best is None or c.delta_bic > best.delta_bic:
                best = c
            self.say(f'  {label} {what} [{i + 1}/{n}] {c.name}: delta BIC {c.delta_bic:.1f} '
                     f'(best so far {best.name}, {best.delta_bic:.1f})')

        for i, c in enumerate(remaining):
            c = dataclasses.replace(c)
            c.delta_bic = self.score(c, r0, self.grid_fit(c, view=view), view)
            scored.append(c)
            tell(i, c, 'grid')
        ranked = sorted(range(n), key=lambda i: -scored[i].delta_bic)
        # the leaders of each kind: a grid's best point is coarser than a re-calibration's
        # Newton step, so effects would lose a common ranking before their local fits
        local = set([i for i in ranked if scored[i].kind == 'effect'][:SCREEN_LOCAL]
                    + [i for i in ranked if scored[i].kind != 'effect'][:SCREEN_LOCAL])
        members = {f for i in local for f in scored[i].fields}
        local |= {i for i, c in enumerate(scored) if not c.grid and set(c.fields) & members}
        single = {c.fields[0]: c.values[0] for c in scored
                  if c.kind == 'recalibration' and len(c.fields) == 1 and c.values}
        for i in sorted(local, key=lambda i: -scored[i].delta_bic):
            c = scored[i]
            if not c.grid and all(f in single for f in c.fields):
                # a group may start better from its members' own re-calibrations than from
                # its joint Newton step (which a non-smooth model can send astray)
                alt = np.array([single[f] for f in c.fields])
                r_alt = self.residuals(c.fields, alt[None, :], view)[0]
                if float(r_alt @ r_alt) < c.ssr:
                    self._with_residual(c, alt, r_alt, view)
            # a group's parameters move together: more steps for more of them
            r1 = self.local_fit(c, view, max_nfev=5 if c.grid else 4 + 3 * len(c.fields))
            # and polished by a Gauss-Newton step from there (kept only where it lowers the
            # SSR): the evidence of a near-exact candidate rises steeply as its residual turns
            # white, so the leaders are compared at their optimum, not a few % short of it
            r1 = self._newton_probe(c, view, start=np.array(c.values), r_start=r1)
            if not c.grid:
                r1 = self._unstall(c, scored, view, r1)
            c.delta_bic = self.score(c, r0, r1, view)
            tell(i, c, 'local fit')
        return sorted(scored, key=lambda c: -c.delta_bic)

    def _shift_evidence(self, c: Candidate) -> float | None:
        """``c``'s evidence at its fitted values on windows started half a window later."""
        if self.shift is None:
            return None
        r0 = self.residuals([], np.zeros((1, 0)), self.shift)[0]
        r1 = self.residuals(c.fields, np.array([c.values]), self.shift)[0]
        probe = dataclasses.replace(c)
        self.score(probe, r0, r1, self.shift)
        return probe.significance

    def run(self, candidates: list[Candidate], max_effects: int = 3,
            on_round: Callable[[dict], object] | None = None) -> dict:
        """The rounds of the workflow (module docstring); ``on_round`` receives the result so
        far after every round (what a killed run leaves)."""
        found: list[Candidate] = []
        recal: list[Candidate] = []
        rounds: list[dict] = []
        gap_before = self.gaps()
        remaining = list(candidates)
        screening = self.screen is not self.full
        while remaining and len(found) < max_effects:
            r0 = self.residuals([], np.zeros((1, 0)))[0]
            base_ssr = self.ssr_signals(r0)
            sig = self.signature()
            how = (f'screened on {len(self.screen.sim.starts)} of {len(self.sim.starts)} '
                   'windows' if screening else f'{len(self.sim.starts)} windows')
            self.say(f'round {len(rounds) + 1}: testing {len(remaining)} candidates ({how}; '
                     f'gap {", ".join(f"{k} {v:.3f}" for k, v in self.gaps().items())})')
            scored = self._screen(remaining, f'round {len(rounds) + 1}')
            if screening:
                # the leaders, the best re-calibration and the best effect fitted on every
                # window from their screening values and scored there; the rest keep their
                # screening evidence (marked) below them
                lead = scored[:LEADERS]
                for kind in ('recalibration', 'effect'):
                    top = next((c for c in scored if c.kind == kind), None)
                    if top is not None and top not in lead:
                        lead.append(top)
                # not those out of reach of the first: evidence grows with the data, and
                # what shows less than a quarter of the leader's on the screening windows
                # cannot overtake it, nor come within the margins that decide, on all
                reach = scored[0].delta_bic / OUT_OF_REACH - 2 * RECALIBRATION_MARGIN
                lead = [c for c in lead if c is scored[0] or c.delta_bic >= reach]
                full = []
                for c in lead:
                    c.delta_bic = self.score(c, r0, self.local_fit(
                        c, max_nfev=6 if c.grid else 4 + 3 * len(c.fields)))
                    full.append(c)
                rest = [dataclasses.replace(c, note='screening only') for c in scored
                        if c not in lead]
                scored = sorted(full, key=lambda c: -c.delta_bic)
            else:
                rest = []
            # the leading candidates, where the ranking is decided, refined by the evidence's
            # own likelihood and scored again; the refinement kept where the evidence rises
            for i, c in enumerate(scored[:REWEIGH_TOP]):
                r = self.reweigh(c, r0)
                r.delta_bic = self.score(r, r0, self.residuals(r.fields, np.array([r.values]))[0])
                if r.delta_bic > c.delta_bic:
                    scored[i] = r
            scored.sort(key=lambda c: -c.delta_bic)
            for c in scored:
                if not c.resolved():
                    c.note = ('below the resolution of its size' if c.kind == 'effect' else
                              f'a change below {100 * RECALIBRATION_RESOLUTION:g} % of nominal')
            # the best-ranked candidate the data show (significant, above its resolution)
            eligible = [c for c in scored if c.resolved()]
            shown = [c for c in eligible if c.significance >= self.min_delta_bic]
            best = shown[0] if shown else (eligible[0] if eligible else scored[0])
            for c in eligible:
                if c is best:
                    break
                c.note = (f'not significant after the small-sample correction '
                          f'({c.significance:.1f})')
            if best.kind == 'effect':
                # an effect is named only where no re-calibration explains the data as well
                rival = next((c for c in shown if c.kind == 'recalibration'), None)
                if rival is not None and best.delta_bic - rival.delta_bic < RECALIBRATION_MARGIN:
                    best.note = (f're-calibrating {rival.name} explains the data as well '
                                 f'(delta BIC {rival.delta_bic:.1f})')
                    best = rival
            # improvement: some signal's gap (NRMSE) falls by min_gain, or is halved (an effect
            # may live in one signal only, e.g. a sensor bias in the position, and a small one
            # in a signal the model already fits well)
            significant = (best.resolved() and best.significance >= self.min_delta_bic
                           and self.improves(base_ssr, best.ssr_signals))
            if best.significance < self.min_delta_bic <= best.delta_bic:
                best.note = (f'not significant after the small-sample correction '
                             f'({best.significance:.1f})')
            if significant:
                best.delta_bic_shifted = self._shift_evidence(best)
                if best.delta_bic_shifted is not None and \
                        best.delta_bic_shifted < self.min_delta_bic:
                    significant = False
                    best.note = (f'its evidence does not survive moving the window starts '
                                 f'(delta BIC {best.delta_bic_shifted:.1f} there)')
            rounds.append({'signature': sig, 'ranking': [
                {'name': c.name, 'kind': c.kind, 'delta_bic': c.delta_bic,
                 'significance': c.significance,
                 'parameters': dict(zip(c.param_names, c.values)),
                 **({'note': c.note} if c.note else {})} for c in scored + rest],
                'chosen': best.name if significant else None,
                **({'delta_bic_shifted_starts': best.delta_bic_shifted}
                   if best.delta_bic_shifted is not None else {})})
            if not significant:
                if on_round is not None:
                    on_round(self._result(gap_before, found, recal, rounds, final=True))
                break
            # candidates the data support as well: BIC within 2 of the best ("not worth more
            # than a bare mention", Kass & Raftery 1995), or, themselves strongly supported,
            # better than the best on one half of the record (evidence that changes sides
            # between the halves is not evidence for either)
            best.alternatives = [
                c.name for c in scored
                if c is not best and c.kind == best.kind
                and (best.delta_bic - c.delta_bic < AMBIGUOUS_DELTA_BIC
                     or (c.significance >= self.min_delta_bic
                         and min(half_evidence(best, c, len(self.u))) < 0.0))]
            for f, v, b in zip(best.fields, best.values, best.bounds):
                if f in self.fixed_names:      # a group re-calibrating a parameter again
                    i = self.fixed_names.index(f)
                    self.fixed_values[i] = v
                else:
                    self.fixed_names.append(f)
                    self.fixed_values.append(v)
                    self.fixed_bounds.append(b)
            self.refine_fixed()
            best.gap = self.gaps()
            (found if best.kind == 'effect' else recal).append(best)
            # the next round screens the leaders of this one again (and the groups sharing a
            # parameter with them): a candidate that explained nothing here does not start
            # to after a better one is added
            keep = [c.name for c in scored + rest if c.name != best.name][:NEXT_ROUND]
            shared = {f for c in scored + rest if c.name in keep for f in c.fields}
            keep += [c.name for c in remaining if not c.grid and set(c.fields) & shared]
            remaining = [c for c in remaining if c.name != best.name and c.name in keep]
            self.say(f'  best: {best.name} ({best.kind}), delta BIC {best.delta_bic:.1f}')
            if on_round is not None:
                on_round(self._result(gap_before, found, recal, rounds, final=False))
        return self._result(gap_before, found, recal, rounds, final=True)

    def _result(self, gap_before, found, recal, rounds, final: bool) -> dict:
        fixed = dict(zip(self.fixed_names, self.fixed_values))
        for c in found + recal:        # the values after the last joint re-calibration
            c.values = [fixed.get(f, v) for f, v in zip(c.fields, c.values)]
        return {'gap_before': gap_before, 'gap_after': self.gaps(), 'effects': list(found),
                'recalibrations': list(recal), 'rounds': list(rounds), 'n_eff': self.n_eff,
                'fixed': fixed, 'complete': final}


def _unit_text(unit: str) -> str:
    """A unit as printed after a value: nothing for a dimensionless '1', the words of
    '1 (normalised command)'."""
    unit = unit.strip()
    if unit == '1':
        return ''
    if unit.startswith('1 (') and unit.endswith(')'):
        return unit[2:]
    return unit


def describe(c: Candidate) -> str:
    """A sentence a control engineer understands."""
    parts = [f'{n} {v:.3g} {_unit_text(u)}'.strip()
             for n, v, u in zip(c.param_names, c.values, c.units)]
    what = c.name.replace('_', ' ')
    if c.kind == 'recalibration':
        changes = [f'{n} {s:.4g} -> {v:.4g} {_unit_text(u)}'.strip()
                   + (f' ({100 * (v / s - 1):+.1f} %)' if s else '')
                   for n, s, v, u in zip(c.param_names, c.start, c.values, c.units)]
        text = f're-calibrated {what}: ' + ', '.join(changes)
        if c.equivalent:
            text += (' (the same as ' + ' or '.join(e.replace('_', ' ') for e in c.equivalent)
                     + ' of that size)')
        return text
    text = f'{what} on the {c.location}: ' + ', '.join(parts)
    if c.alternatives:
        text += (' (the data support ' + ', '.join(a.replace('_', ' ') for a in c.alternatives)
                 + ' as well: not distinguishable with these signals)')
    return text
