"""Numerical core of the forestry crane boom: right-hand side and RK4 integration.

La Hera & Ortiz Morales, "Model-Based Development of Control Systems for Forestry Cranes",
J. Control Sci. Eng. 2015 (seed 000); equation numbers are those of MODELS.md section A:

* rigid body (A1)-(A3):  M(q3) q'' + G(q, q3) + Ff(q') = tau + tau_stop + tau_ext
* friction (A4), smooth signum tanh(q'/v_eps)
* cylinder geometry (A5)-(A7): x(q), J(q) = dx/dq, tau = J F
* force (A8): F = pA AA - pB AB
* chamber A (A11): pA' = beta/(VA0 + AA x) [QA - AA J q' - Cil (pA - pB) - Cel pA - Qrelief]
* chamber B (A12): pB' = (1/CB) [AB J q' + Cil (pA - pB) - (pB - pT)/RB]
* valve (A14)-(A15): QA = K+ u sqrt(pS - pA) (u >= 0), K- u sqrt(pA - pT) (u < 0), with a
  signed square root that turns laminar below ``laminar_pressure`` so Q stays defined and
  smooth when pA leaves [pT, pS].

Safeguards documented in MODELS.md A3: chamber pressures never go below the vapour floor
(projection after each substep); a port relief valve on chamber A; stiff spring-damper end
stops at both stroke ends.

The functions are plain Python compiled by numba (``NUMBA_DISABLE_JIT=1`` runs them as pure
Python). State vector ``[q, q', pA, pB]``; parameter vector in ``params.VECTOR_FIELDS`` order.
Every function is the single implementation used by the plant node, the in-process batch
simulations of identification and the model-based terms of the controllers.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

# parameter indices (must match params.VECTOR_FIELDS)
TH1, TH2, TH3, TH4, Q3, GRAV = 0, 1, 2, 3, 4, 5
A_, B_, PHI0, LMIN, STROKE = 6, 7, 8, 9, 10
AA, AB, VA0, BETA, PS, PT = 11, 12, 13, 14, 15, 16
KP, KM, CIL, CEL, CB, RB = 17, 18, 19, 20, 21, 22
FC, DFC, FV, DFV, VEPS = 23, 24, 25, 26, 27
DPLAM, PREL, KREL, PVAP, KSTOP, CSTOP = 28, 29, 30, 31, 32, 33
N_PARAMS = 34
N_STATES = 4


@njit(cache=True)
def geometry(q, p):
    """Cylinder stroke x (A6), Jacobian J = dx/dq (A7) and dJ/dq at joint angle q."""
    a = p[A_]
    b = p[B_]
    ang = q + p[PHI0]
    l2 = a * a + b * b - 2.0 * a * b * math.cos(ang)
    length = math.sqrt(l2)
    x = length - p[LMIN]
    jac = a * b * math.sin(ang) / length
    djac = (a * b * math.cos(ang) - jac * jac) / length
    return x, jac, djac


@njit(cache=True)
def inertia(p):
    """M(q3) = th1 + 2 th4 cos q3 (A2)."""
    return p[TH1] + 2.0 * p[TH4] * math.cos(p[Q3])


@njit(cache=True)
def gravity(q, p):
    """G(q, q3) (A3) and its derivative dG/dq."""
    g = p[GRAV]
    gt = g * (p[TH2] * math.cos(q) + p[TH3] * math.cos(q + p[Q3]))
    gq = -g * (p[TH2] * math.sin(q) + p[TH3] * math.sin(q + p[Q3]))
    return gt, gq


@njit(cache=True)
def friction(qd, p):
    """Asymmetric Coulomb + viscous friction torque (A4), zero at rest:
    Fc sgn q' + dFc sgn^2 q' + Fv q' + dFv |q'|, sgn(v) = tanh(v / v_eps)."""
    s = math.tanh(qd / p[VEPS])
    return p[FC] * s + p[DFC] * s * s + p[FV] * qd + p[DFV] * qd * s


@njit(cache=True)
def signed_sqrt(dp, dp_lam):
    """sign(dp) sqrt(|dp|) for |dp| >> dp_lam, laminar (linear) near zero:
    dp / (dp^2 + dp_lam^2)^(1/4)."""
    return dp / math.sqrt(math.sqrt(dp * dp + dp_lam * dp_lam))


@njit(cache=True)
def valve_flow(u, pa, p):
    """Flow into chamber A through the valve (A15), m^3/s; u is the clipped spool command."""
    if u >= 0.0:
        return p[KP] * u * signed_sqrt(p[PS] - pa, p[DPLAM])
    return p[KM] * u * signed_sqrt(pa - p[PT], p[DPLAM])


@njit(cache=True)
def valve_gain(u, pa, p):
    """gA(pA, sgn u) of (A16): QA = gA u (the orifice gain for the direction of u)."""
    if u >= 0.0:
        return p[KP] * signed_sqrt(p[PS] - pa, p[DPLAM])
    return p[KM] * signed_sqrt(pa - p[PT], p[DPLAM])


@njit(cache=True)
def end_stop_force(x, xd, p):
    """Stiff spring-damper contact force (N) on the rod at both stroke ends (one-sided)."""
    if x < 0.0:
        return -p[KSTOP] * x - p[CSTOP] * xd if xd < 0.0 else -p[KSTOP] * x
    over = x - p[STROKE]
    if over > 0.0:
        return -p[KSTOP] * over - p[CSTOP] * xd if xd > 0.0 else -p[KSTOP] * over
    return 0.0


@njit(cache=True)
def rhs(state, u, tau_ext, p, out):
    """Time derivative of ``state`` = [q, q', pA, pB] into ``out``."""
    q = state[0]
    qd = state[1]
    pa = state[2]
    pb = state[3]
    x, jac, _ = geometry(q, p)
    xd = jac * qd
    force = pa * p[AA] - pb * p[AB] + end_stop_force(x, xd, p)
    gt, _ = gravity(q, p)
    qdd = (jac * force - gt - friction(qd, p) + tau_ext) / inertia(p)
    qa = valve_flow(u, pa, p)
    relief = p[KREL] * (pa - p[PREL]) if pa > p[PREL] else 0.0
    leak_i = p[CIL] * (pa - pb)
    va = p[VA0] + p[AA] * x
    if va < 0.1 * p[VA0]:
        va = 0.1 * p[VA0]
    out[0] = qd
    out[1] = qdd
    out[2] = p[BETA] / va * (qa - p[AA] * xd - leak_i - p[CEL] * pa - relief)
    out[3] = (p[AB] * xd + leak_i - (pb - p[PT]) / p[RB]) / p[CB]


@njit(cache=True)
def _project(state, p):
    if state[2] < p[PVAP]:
        state[2] = p[PVAP]
    if state[3] < p[PVAP]:
        state[3] = p[PVAP]


@njit(cache=True)
def rk4_period(state, u, tau_ext, p, dt, nsub):
    """Advance ``state`` in place over one control period dt with nsub RK4 substeps; the valve
    command and the external torque are held (zero-order hold) over the period."""
    h = dt / nsub
    k1 = np.empty(N_STATES)
    k2 = np.empty(N_STATES)
    k3 = np.empty(N_STATES)
    k4 = np.empty(N_STATES)
    tmp = np.empty(N_STATES)
    for _ in range(nsub):
        rhs(state, u, tau_ext, p, k1)
        for i in range(N_STATES):
            tmp[i] = state[i] + 0.5 * h * k1[i]
        rhs(tmp, u, tau_ext, p, k2)
        for i in range(N_STATES):
            tmp[i] = state[i] + 0.5 * h * k2[i]
        rhs(tmp, u, tau_ext, p, k3)
        for i in range(N_STATES):
            tmp[i] = state[i] + h * k3[i]
        rhs(tmp, u, tau_ext, p, k4)
        for i in range(N_STATES):
            state[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        _project(state, p)


@njit(cache=True)
def step_batch(states, u, tau_ext, params, dt, nsub):
    """One control period for a batch: states (B, 4) in place, u (B,), tau_ext (B,),
    params (B, N_PARAMS)."""
    for b in range(states.shape[0]):
        rk4_period(states[b], u[b], tau_ext[b], params[b], dt, nsub)


@njit(cache=True)
def simulate_batch(x0, u, tau_ext, params, dt, nsub):
    """Simulate B trajectories over N periods: x0 (B, 4), u (B, N), tau_ext (B, N),
    params (B, N_PARAMS) -> states (B, N + 1, 4), states[:, k] at the start of period k."""
    nb = x0.shape[0]
    n = u.shape[1]
    out = np.empty((nb, n + 1, N_STATES))
    for b in range(nb):
        s = x0[b].copy()
        out[b, 0] = s
        for k in range(n):
            uk = u[b, k]
            if uk > 1.0:
                uk = 1.0
            elif uk < -1.0:
                uk = -1.0
            rk4_period(s, uk, tau_ext[b, k], params[b], dt, nsub)
            out[b, k + 1] = s
    return out
