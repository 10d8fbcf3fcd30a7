"""Batch simulators of recorded experiments: a model driven by the recorded inputs.

A hydraulic boom integrates its valve flow, so a long open-loop simulation from recorded
commands accumulates every small error into position drift. As is usual for such plants,
the simulation error is taken over **windows**: the record is cut into windows of
``window_s`` seconds, each simulated from the measured (smoothed) state at its start. With
``window_s=None`` the whole record is one window. All windows of all candidate parameter
sets are one batched kernel call.

A window starts in the state the record's history implies: with a ``history_kernel`` each
window is given the ``history_s`` seconds of commands before its start, so that the memory
elements of a model (the delay line of a dead time, the play of a hysteresis) enter the window
as the recorded commands left them, not as if the first command had always been applied.

Sensors (a transducer's offset and gain error) act on the measurement only: a window starts
from the reading converted back (``x = (reading - offset) / (1 + gain)``) and the simulated
output is read through the same sensor (``reading = (1 + gain) x + offset``), each candidate
with its own values.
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
    sensors:
        output -> (state index, offset parameter, gain parameter) of a transducer acting on
        the measurement only (parameter names of ``index``, or None for none).
    history_kernel:
        ``kernel(x0, u_before (B, H), u, tau, params, dt, nsub)`` -> states, ``u_before`` the
        H periods of commands before each window (the last column the period just before;
        at the record's start the first command repeated); used instead of ``kernel`` with
        ``history_s`` > 0.
    """

    def __init__(self, kernel, base_vector: np.ndarray, index: dict[str, int],
                 states: np.ndarray, u: np.ndarray, period: float, substeps: int,
                 outputs: OutputFns, window_s: float | None = 2.0,
                 derived: Callable[[np.ndarray, list[str]], None] | None = None,
                 sensor_offsets: dict[str, tuple[int, int]] | None = None,
                 burn_in_s: float = 0.0,
                 sensors: dict[str, tuple[int, str | None, str | None]] | None = None,
                 history_kernel: Callable[..., np.ndarray] | None = None,
                 history_s: float = 0.0):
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
        self.sensors: dict[str, tuple[int, int | None, int | None]] = {}
        for out_name, (si, off, gain) in (sensors or {}).items():
            if out_name not in outputs:
                raise KeyError(f'sensor on {out_name!r}, which is not an output '
                               f'({", ".join(outputs)})')
            self.sensors[out_name] = (int(si), None if off is None else index[off],
                                      None if gain is None else index[gain])
        self.history_kernel = history_kernel
        self.history = (max(0, int(round(history_s / period)))
                        if history_kernel is not None else 0)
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
        for si, oi, gi in self.sensors.values():
            if oi is not None:
                x0[:, si] -= pv[:, oi]
            if gi is not None:
                x0[:, si] /= 1.0 + pv[:, gi]
        full = (self.starts[:, None] + np.arange(w)[None, :])
        uu = np.tile(self.u[full], (b, 1))
        tau = np.zeros_like(uu)
        if self.history and self.history_kernel is not None:
            past = np.clip(self.starts[:, None] - self.history + np.arange(self.history)[None, :],
                           0, None)
            before = np.tile(self.u[past], (b, 1))
            st = self.history_kernel(np.ascontiguousarray(x0), np.ascontiguousarray(before),
                                     np.ascontiguousarray(uu), tau, np.ascontiguousarray(pv),
                                     self.period, self.substeps)
        else:
            st = self.kernel(np.ascontiguousarray(x0), np.ascontiguousarray(uu), tau,
                             np.ascontiguousarray(pv), self.period, self.substeps)
        st = st[:, self.burn:w]
        st = st.reshape(b, nw * (w - self.burn), st.shape[-1])
        out = {k: f(st) for k, f in self.outputs.items()}
        for k, (_, pi) in self.sensor_offsets.items():
            out[k] = out[k] + vec[:, pi][:, None]
        for k, (_, oi, gi) in self.sensors.items():
            if gi is not None:
                out[k] = out[k] * (1.0 + vec[:, gi][:, None])
            if oi is not None:
                out[k] = out[k] + vec[:, oi][:, None]
        return out

    def shifted(self, offset: int) -> 'WindowSimulator':
        """The same simulator with every window start moved by ``offset`` samples (windows
        that no longer fit in the record dropped): evidence that depends on where the
        windows start is not evidence of the model."""
        import copy
        sub = copy.copy(self)
        n = len(self.u)
        starts = self.starts + int(offset)
        sub.starts = starts[(starts >= 0) & (starts + self.window <= n)]
        sub.used = (sub.starts[:, None] + np.arange(self.burn, self.window)[None, :]).ravel()
        return sub

    def subset(self, every: int) -> 'WindowSimulator':
        """A simulator of every ``every``-th window only (a quicker screen of the same record,
        the windows spread over it); :attr:`used` says which samples it covers."""
        import copy
        sub = copy.copy(self)
        sub.starts = self.starts[::max(1, int(every))]
        sub.used = (sub.starts[:, None] + np.arange(self.burn, self.window)[None, :]).ravel()
        return sub

    def with_substeps(self, substeps: int) -> 'WindowSimulator':
        """The same simulator integrating with ``substeps`` substeps per period (a quicker,
        coarser integration of the same windows)."""
        import copy
        sub = copy.copy(self)
        sub.substeps = max(1, int(substeps))
        return sub

    def measured(self, signals: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The measured signals at the samples the simulation covers."""
        return {k: np.asarray(signals[k])[self.used] for k in self.outputs}
