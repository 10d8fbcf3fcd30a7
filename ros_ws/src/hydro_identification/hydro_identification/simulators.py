"""Batch simulators of recorded experiments: a model driven by the recorded inputs.

A hydraulic boom integrates its valve flow, so a long open-loop simulation from recorded
commands accumulates every small error into position drift. As is usual for such plants,
the simulation error is taken over **windows**: the record is cut into windows of
``window_s`` seconds, each simulated from the measured (smoothed) state at its start. With
``window_s=None`` the whole record is one window. All windows of all candidate parameter
sets are one batched kernel call.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

OutputFns = dict[str, Callable[[np.ndarray], np.ndarray]]


class WindowSimulator:
    """Simulates parameter candidates on one recorded experiment.

    Parameters
    ----------
    kernel:
        ``simulate_batch(x0 (B, nx), u (B, N), tau (B, N), params (B, P), dt, nsub)`` ->
        states (B, N + 1, nx), e.g. a machine's ``kernels.simulate_batch``.
    base_vector:
        (P,) parameter vector of the model; candidates replace some of its entries.
    index:
        parameter name -> position in the vector.
    states:
        (N, nx) measured/smoothed states (window starts are taken from here).
    u:
        (N,) commands, one per period.
    outputs:
        name -> function of states (B, n, nx) -> (B, n).
    """

    def __init__(self, kernel, base_vector: np.ndarray, index: dict[str, int],
                 states: np.ndarray, u: np.ndarray, period: float, substeps: int,
                 outputs: OutputFns, window_s: float | None = 2.0,
                 derived: Callable[[np.ndarray, list[str]], None] | None = None,
                 sensor_offsets: dict[str, tuple[int, int]] | None = None,
                 burn_in_s: float = 0.0):
        self.kernel = kernel
        self.base = np.asarray(base_vector, dtype=np.float64)
        self.index = index
        self.u = np.asarray(u, dtype=np.float64)
        self.states = np.asarray(states, dtype=np.float64)
        self.period = period
        self.substeps = substeps
        self.outputs = outputs
        self.derived = derived
        # output -> (state index, parameter index) of a sensor offset: the simulated reading
        # is state + offset, and a window starts from the reading minus the offset
        self.sensor_offsets = sensor_offsets or {}
        n = len(self.u)
        w = n if not window_s else max(2, int(round(window_s / period)))
        w = min(w, n)
        self.window = w
        self.starts = np.arange(0, n - w + 1, w)
        # the first ``burn_in_s`` of each window are simulated but not compared: a window
        # starts from measured (noisy, smoothed) states, whose small inconsistency excites
        # the lightly damped hydraulic mode for a few tenths of a second
        self.burn = min(w - 1, max(0, int(round(burn_in_s / period))))
        self.used = (self.starts[:, None] + np.arange(self.burn, w)[None, :]).ravel()

    def vectors(self, names: list[str], values: np.ndarray) -> np.ndarray:
        values = np.atleast_2d(values)
        vec = np.repeat(self.base[None, :], values.shape[0], axis=0)
        for j, n in enumerate(names):
            if n not in self.index:
                raise KeyError(f'model has no parameter {n!r}')
            vec[:, self.index[n]] = values[:, j]
        if self.derived is not None:
            self.derived(vec, names)
        return vec

    def simulate(self, names: list[str], values: np.ndarray) -> dict[str, np.ndarray]:
        vec = self.vectors(names, values)
        b, nw, w = vec.shape[0], len(self.starts), self.window
        x0 = np.repeat(self.states[self.starts][None], b, axis=0).reshape(b * nw, -1)
        pv = np.repeat(vec, nw, axis=0)
        for si, pi in self.sensor_offsets.values():
            x0[:, si] -= pv[:, pi]
        full = (self.starts[:, None] + np.arange(w)[None, :])
        uu = np.tile(self.u[full], (b, 1))
        tau = np.zeros_like(uu)
        st = self.kernel(np.ascontiguousarray(x0), np.ascontiguousarray(uu), tau,
                         np.ascontiguousarray(pv), self.period, self.substeps)[:, self.burn:w]
        st = st.reshape(b, nw * (w - self.burn), st.shape[-1])
        out = {k: f(st) for k, f in self.outputs.items()}
        for k, (_, pi) in self.sensor_offsets.items():
            out[k] = out[k] + vec[:, pi][:, None]
        return out

    def measured(self, signals: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The measured signals at the samples the simulation covers."""
        return {k: np.asarray(signals[k])[self.used] for k in self.outputs}
