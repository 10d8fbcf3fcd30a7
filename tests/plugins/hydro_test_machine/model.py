"""The test cylinder's numerical core (a test fixture, not a model from the literature): the
right-hand side of the package docstring's equations and a fixed-step RK4 over a batch.

One implementation serves the plant adapter (a batch of one), in-process simulation and
identification (:class:`hydro_identification.simulators.WindowSimulator` calls
:func:`simulate_batch`). State ``[x, v, p]`` (m, m/s, Pa gauge); command u in [-1, 1]
(clipped here too), held over a control period; external force tau (N, along +x). Parameter
vectors in :data:`hydro_test_machine.params.FIELDS` order.

The functions are plain Python on float64 arrays; numba compiles them when it is installed
(the library's machines need it anyway), else they run as they are, only slower.
"""
from __future__ import annotations

import math

import numpy as np

from hydro_test_machine.params import INDEX

try:
    from numba import njit as _njit

    def jit(fn):
        return _njit(cache=True)(fn)
except ImportError:   # pragma: no cover - numba is a dependency of the library's machines
    def jit(fn):
        return fn

NX = 3
X, V, P = 0, 1, 2
MASS = INDEX['mass']
AREA = INDEX['piston_area']
STROKE = INDEX['stroke']
V0 = INDEX['dead_volume']
BETA = INDEX['bulk_modulus']
PS = INDEX['supply_pressure']
KV = INDEX['valve_gain']
PLAM = INDEX['laminar_pressure']
G = INDEX['gravity']
KSPRING = INDEX['spring_rate']
CVISC = INDEX['viscous_friction']
VEPS = INDEX['friction_smoothing_speed']
KSTOP = INDEX['end_stop_stiffness']
DSTOP = INDEX['end_stop_damping']
FC = INDEX['coulomb_friction.force']


@jit
def orifice(dp, plam):
    """g(dp) = dp' / sqrt(dp' + p_lam), dp' = max(dp, 0): sqrt(dp) when turbulent, linear
    (laminar) near 0."""
    d = dp if dp > 0.0 else 0.0
    return d / math.sqrt(d + plam)


@jit
def flow(u, p, prm):
    """Valve flow into the chamber Q (m^3/s) at command u and chamber pressure p."""
    if u >= 0.0:
        return prm[KV] * u * orifice(prm[PS] - p, prm[PLAM])
    return prm[KV] * u * orifice(p, prm[PLAM])


@jit
def rod_force(x, v, p, tau, prm):
    """Net force on the mass (N): pressure, gravity, spring, viscous and Coulomb friction
    (the effect), end stops, external force."""
    f = (p * prm[AREA] - prm[MASS] * prm[G] - prm[KSPRING] * x - prm[CVISC] * v
         - prm[FC] * math.tanh(v / prm[VEPS]) + tau)
    if x < 0.0:
        f -= prm[KSTOP] * x + prm[DSTOP] * v
    elif x > prm[STROKE]:
        f -= prm[KSTOP] * (x - prm[STROKE]) + prm[DSTOP] * v
    return f


@jit
def rhs(x, v, p, u, tau, prm):
    """(x', v', p')."""
    a = rod_force(x, v, p, tau, prm) / prm[MASS]
    dp = prm[BETA] / (prm[V0] + prm[AREA] * x) * (flow(u, p, prm) - prm[AREA] * v)
    return v, a, dp


@jit
def rk4_period(state, u, tau, prm, dt, nsub):
    """Integrate ``state`` (3,) in place over ``dt`` s in ``nsub`` RK4 steps, u and tau
    held."""
    if u > 1.0:
        u = 1.0
    elif u < -1.0:
        u = -1.0
    h = dt / nsub
    x, v, p = state[X], state[V], state[P]
    for _ in range(nsub):
        k1x, k1v, k1p = rhs(x, v, p, u, tau, prm)
        k2x, k2v, k2p = rhs(x + 0.5 * h * k1x, v + 0.5 * h * k1v, p + 0.5 * h * k1p, u, tau,
                            prm)
        k3x, k3v, k3p = rhs(x + 0.5 * h * k2x, v + 0.5 * h * k2v, p + 0.5 * h * k2p, u, tau,
                            prm)
        k4x, k4v, k4p = rhs(x + h * k3x, v + h * k3v, p + h * k3p, u, tau, prm)
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        p += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p)
    state[X], state[V], state[P] = x, v, p


@jit
def _simulate_batch(x0, u, tau, vectors, period, substeps):
    b, n = u.shape
    out = np.empty((b, n + 1, NX))
    state = np.empty(NX)
    for i in range(b):
        state[:] = x0[i]
        out[i, 0] = state
        prm = vectors[i]
        for k in range(n):
            rk4_period(state, u[i, k], tau[i, k], prm, period, substeps)
            out[i, k + 1] = state
    return out


def simulate_batch(x0, u, tau, vectors, period, substeps):
    """States (B, N + 1, 3) of B runs from ``x0`` (B, 3) under commands ``u`` (B, N) and
    external forces ``tau`` (B, N), with parameter vectors ``vectors`` (B, n_params), over
    control periods of ``period`` s in ``substeps`` RK4 steps each (the first state is
    ``x0``)."""
    return _simulate_batch(np.ascontiguousarray(x0, dtype=np.float64),
                           np.ascontiguousarray(u, dtype=np.float64),
                           np.ascontiguousarray(tau, dtype=np.float64),
                           np.ascontiguousarray(vectors, dtype=np.float64),
                           float(period), int(substeps))


def equilibrium_pressure(x: float, prm: np.ndarray) -> float:
    """The chamber pressure (Pa) that holds the rod at rest at ``x`` (inside the stroke)."""
    return float((prm[MASS] * prm[G] + prm[KSPRING] * x) / prm[AREA])


def rest_state(x: float, prm: np.ndarray) -> np.ndarray:
    """At rest at ``x``, held by the sealed chamber (valve closed)."""
    return np.array([x, 0.0, equilibrium_pressure(x, prm)], dtype=np.float64)


__all__ = ['NX', 'equilibrium_pressure', 'flow', 'orifice', 'rest_state', 'rhs', 'rk4_period',
           'rod_force', 'simulate_batch']
