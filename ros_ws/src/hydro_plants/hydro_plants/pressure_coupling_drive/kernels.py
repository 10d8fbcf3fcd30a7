"""Numerical core of the pressure-coupling drive: laws, right-hand side, RK4 integration.

Ahn, Ho & Do, "Investigation of speed control of a pressure coupling energy saving hydraulic
system", FPM 2011 (seed 003); equation numbers are the paper's:

* secondary unit PM2, eqs. (1)-(2): Qi = beta Dmax w, Ti = beta Dmax dp, dp = ps - pr;
* its losses, eqs. (3)-(6): Qloss = Cs dp, drawn from the HP line in both modes, so the flow
  out of the HP line is q2 = Qi + Qloss (motoring: the unit takes Qi + Qloss; pumping, Qi < 0:
  it returns |Qi| - Qloss); Tloss = T0 + Cv |w| + Cf |Ti| always opposes the rotation, so the
  shaft torque is Ta = Ti - Tloss sgn(w) (motoring Ta = Ti - Tloss, pumping |Ta| = |Ti| +
  Tloss: the hydraulic torque is "Ti - Tloss or Ti + Tloss", Sect. 2.2.2);
* displacement control mechanism, eq. (7) in normalised form: tau beta' + beta = Kb w_dz,
  Kb = Ksv / Dmax, with |beta| <= 1 a hard limit of the state (the rate is cut at the limit
  and the state projected after each substep);
* input dead-zone of the DCM voltage, eq. (14): w_dz = m (u - bp) above bp, m (u - bn) below
  bn, 0 between;
* HP accumulator, eqs. (8)-(9): p V^n = p0 V0^n, V' = -(q1 - q2 - qr), ps = gas pressure;
  past V0 (accumulator empty, not in the paper) the line's own oil stiffness takes over,
  ps = p0 - K (V - V0), floored at pr;
* charging pump P1: q1 = u1 eta_v1 D1 n1, u1 from the on/off hysteresis of Sect. 4.2 (on until
  ps reaches 150 bar, off until it falls to 125 bar) or a command override;
* relief valve (200 bar, Sect. 4.1): qr = Kr max(ps - p_relief, 0), a steep linear
  characteristic;
* flywheel friction, eq. (10): Tfr = [Tc + (Ts - Tc) exp(-|w|/a)] sgn w + C w;
* flywheel, eq. (11): J w' = Ta - Tfr - Tex, with Tex = T_brake sgn(w) - tau_ext (the brake
  opposes the rotation; tau_ext is a signed external torque along +w).

Effects catalogue (:mod:`hydro_plants.pressure_coupling_drive.effects`): every effect parameter
is an entry of the flat vector, added to (or, relative, multiplying) the base entry it changes,
so that at its neutral value the model is the nominal one bit for bit (x + 0.0 and x (1 + 0.0)
are x): ``coulomb_friction``, ``stribeck_friction``, ``viscous_friction`` in
:func:`friction_torque`; ``torque_loss`` in :func:`loss_torque`; ``volumetric_leakage`` in
:func:`secondary_flow`; ``dcm_deadzone`` in :func:`deadzone`; ``accumulator_precharge`` in
:func:`precharge`; ``brake_torque_offset`` in :func:`brake_torque`; ``dcm_delay`` through the
command history of :func:`rk4_period_history` (the dead-zone output of each substep taken Td
earlier, the substep's mean where the delayed command changes within it); ``sensor_bias``
acts on the readings only (``sensors.py``).

Every sgn(w) of a torque that opposes the motion is the smooth tanh(w / w_eps), so the
right-hand side is continuous and a fixed-step integrator needs no event handling: a braked
or stalled flywheel creeps at |w| of the order of w_eps instead of sticking.

State ``[theta, w, beta, V_gas, pump_on, E_pump, E_drawn, E_recovered, E_relief]`` (rad, rad/s,
1, m^3, 0/1, J, J, J, J): the energies are integrals of ps q (P1's delivery, what PM2 draws
from the HP line when q2 > 0, what it returns when q2 < 0, what the relief valve spills).
Inputs per period ``[u, pump, brake, tau_ext]`` (V; < 0 automatic hysteresis, 0 off, 1 on;
N m >= 0; N m), held over the period. The parameter vector is in ``params.VECTOR_FIELDS``
order, the index constants taken from ``params.SPEC``.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from hydro_plants.paramspec import refresh_stale_numba_cache
from hydro_plants.pressure_coupling_drive.params import INDEX, SPEC, VECTOR_FIELDS

# parameter indices (module-level ints: numba compiles them as constants)
DMAX, CS = INDEX['max_displacement'], INDEX['leakage']
T0, CV, CF = INDEX['loss_torque'], INDEX['loss_viscous'], INDEX['loss_torque_ratio']
TAU, KSV = INDEX['dcm_time_constant'], INDEX['dcm_gain']
BP, BN, MDZ = INDEX['deadzone_positive'], INDEX['deadzone_negative'], INDEX['deadzone_slope']
UMAX = INDEX['command_range']
J = INDEX['inertia']
TC, TS, ASTR = INDEX['coulomb'], INDEX['static_friction'], INDEX['stribeck_speed']
CVISC, WEPS = INDEX['viscous'], INDEX['smoothing_speed']
V0, P0, NPOLY = INDEX['gas_volume'], INDEX['precharge'], INDEX['polytropic_exponent']
KLINE = INDEX['line_stiffness']
PRELIEF, KRELIEF = INDEX['relief_pressure'], INDEX['relief_conductance']
PR = INDEX['low_pressure']
Q1, POFF, PON = INDEX['pump_flow'], INDEX['pump_off_pressure'], INDEX['pump_on_pressure']
# effects catalogue (hydro_plants.pressure_coupling_drive.effects), neutral = nominal model
E_COULOMB, E_STATIC = INDEX['coulomb_friction.torque'], INDEX['stribeck_friction.peak']
E_VISCOUS = INDEX['viscous_friction.coefficient']
E_DEADZONE, E_DELAY = INDEX['dcm_deadzone.width'], INDEX['dcm_delay.delay']
E_LEAKAGE, E_T0 = INDEX['volumetric_leakage.coefficient'], INDEX['torque_loss.torque']
E_BRAKE_OFFSET, E_BRAKE_GAIN = (INDEX['brake_torque_offset.offset'],
                                INDEX['brake_torque_offset.gain'])
E_BIAS_SPEED, E_BIAS_TORQUE = INDEX['sensor_bias.speed'], INDEX['sensor_bias.torque']
E_BIAS_PRESSURE = INDEX['sensor_bias.pressure']
E_PRECHARGE = INDEX['accumulator_precharge.change']
N_PARAMS = len(VECTOR_FIELDS)
LAYOUT_KEY = SPEC.layout_key

# state layout
THETA, W, BETA, VGAS, PUMP = 0, 1, 2, 3, 4
E_PUMP, E_DRAWN, E_RECOVERED, E_RELIEF = 5, 6, 7, 8
N_STATES = 9
# input layout
IN_U, IN_PUMP, IN_BRAKE, IN_TAU = 0, 1, 2, 3
N_INPUTS = 4
PUMP_AUTO = -1.0            # pump input: the hysteresis decides (0.0 off, 1.0 on)
# output layout (output_vector)
OUT_SPEED, OUT_ANGLE, OUT_TA, OUT_TI, OUT_PS, OUT_PR = 0, 1, 2, 3, 4, 5
OUT_Q1, OUT_Q2, OUT_QR, OUT_PUMP, OUT_BETA, OUT_EACC = 6, 7, 8, 9, 10, 11
OUT_E_PUMP, OUT_E_DRAWN, OUT_E_RECOVERED, OUT_E_RELIEF = 12, 13, 14, 15
N_OUTPUTS = 16


@njit(cache=True)
def deadzone(u, p):
    """w_dz of Ahn et al. 2011, eq. (14): m (u - bp) for u >= bp, m (u - bn) for u <= bn,
    0 between (V); the ``dcm_deadzone`` effect widens both sides (bp + width, bn - width)."""
    bp = p[BP] + p[E_DEADZONE]
    bn = p[BN] - p[E_DEADZONE]
    if u >= bp:
        return p[MDZ] * (u - bp)
    if u <= bn:
        return p[MDZ] * (u - bn)
    return 0.0


@njit(cache=True)
def precharge(p):
    """p0 of Ahn et al. 2011, eq. (8), with the ``accumulator_precharge`` effect's relative
    change, Pa."""
    return p[P0] * (1.0 + p[E_PRECHARGE])


@njit(cache=True)
def brake_torque(brake, p):
    """The brake's torque magnitude for the command ``brake`` >= 0 (N m), eq. (11) of Ahn et al.
    2011, with the ``brake_torque_offset`` effect: max(0, (1 + gain) brake + offset) while the
    brake is commanded (brake > 0), 0 when it is not."""
    if brake <= 0.0:
        return 0.0
    t = (1.0 + p[E_BRAKE_GAIN]) * brake + p[E_BRAKE_OFFSET]
    return t if t > 0.0 else 0.0


@njit(cache=True)
def smooth_sign(w, p):
    """sgn(w) of Ahn et al. 2011, eqs. (6), (10), (11), as tanh(w / w_eps): continuous, so RK4
    needs no event at w = 0 (the torques it multiplies vanish linearly through zero speed)."""
    return math.tanh(w / p[WEPS])


@njit(cache=True)
def hp_pressure(v, p):
    """ps (Pa) of the HP line at gas volume ``v``: the polytropic gas of Ahn et al. 2011, eq. (8),
    p0 (V0 / v)^n, while v <= V0; past V0 (accumulator empty) p0 - K (v - V0), floored at pr."""
    p0 = precharge(p)
    if v <= p[V0]:
        return p0 * (p[V0] / v) ** p[NPOLY]
    ps = p0 - p[KLINE] * (v - p[V0])
    return ps if ps > p[PR] else p[PR]


@njit(cache=True)
def max_gas_volume(p):
    """The gas volume at which hp_pressure reaches pr (the projection's upper bound), m^3."""
    return p[V0] + (precharge(p) - p[PR]) / p[KLINE]


@njit(cache=True)
def stored_energy(v, p):
    """Energy stored in the HP accumulator relative to the precharge state (J): the work done on
    the gas, -int p dV from V0 to v, = (p v - p0 V0) / (n - 1) for the polytropic gas of Ahn et al.
    2011, eq. (8) (p0 V0 ln(V0 / v) for n = 1); past V0 the line branch, -(p0 x - K x^2 / 2),
    x = v - V0."""
    n = p[NPOLY]
    p0 = precharge(p)
    if v <= p[V0]:
        if abs(n - 1.0) < 1e-12:
            return p0 * p[V0] * math.log(p[V0] / v)
        return (hp_pressure(v, p) * v - p0 * p[V0]) / (n - 1.0)
    x = v - p[V0]
    return -(p0 * x - 0.5 * p[KLINE] * x * x)


@njit(cache=True)
def ideal_torque(beta, ps, p):
    """Ti of Ahn et al. 2011, eq. (2): beta Dmax (ps - pr), N m."""
    return beta * p[DMAX] * (ps - p[PR])


@njit(cache=True)
def loss_torque(w, ti, p):
    """Tloss = T0 + Cv |w| + Cf |Ti| (>= 0), the torque loss of Ahn et al. 2011,
    eqs. (4), (6), N m."""
    return (p[T0] + p[E_T0]) + p[CV] * abs(w) + p[CF] * abs(ti)


@njit(cache=True)
def shaft_torque(w, beta, ps, p):
    """Ta of Ahn et al. 2011, eqs. (4), (6): Ti - Tloss sgn(w), the torque PM2 puts on the flywheel
    shaft (the torque sensor's reading), N m. Motoring (Ti w > 0): Ta = Ti - Tloss; pumping (Ti w <
    0): |Ta| = |Ti| + Tloss."""
    ti = ideal_torque(beta, ps, p)
    return ti - loss_torque(w, ti, p) * smooth_sign(w, p)


@njit(cache=True)
def secondary_flow(w, beta, ps, p):
    """q2 of Ahn et al. 2011, eq. (9): the flow PM2 takes out of the HP line, Qi + Qloss of eqs.
    (1), (3), (5) (Qi = beta Dmax w, Qloss = Cs dp always from HP), m^3/s; negative when pumping
    back."""
    return beta * p[DMAX] * w + (p[CS] + p[E_LEAKAGE]) * (ps - p[PR])


@njit(cache=True)
def relief_flow(ps, p):
    """Flow spilled by the 200 bar relief valve (Ahn et al. 2011, Sect. 4.1), Kr max(ps - p_relief,
    0), m^3/s."""
    d = ps - p[PRELIEF]
    return p[KRELIEF] * d if d > 0.0 else 0.0


@njit(cache=True)
def friction_torque(w, p):
    """Tfr of Ahn et al. 2011, eq. (10): [Tc + (Ts - Tc) exp(-|w|/a)] sgn(w) + C w, with the smooth
    signum."""
    tc = p[TC] + p[E_COULOMB]
    ts = p[TS] + p[E_STATIC] + p[E_COULOMB]    # a Coulomb rise lifts the break-away level too
    level = tc + (ts - tc) * math.exp(-abs(w) / p[ASTR])
    return level * smooth_sign(w, p) + (p[CVISC] + p[E_VISCOUS]) * w


@njit(cache=True)
def dcm_rate(beta, wdz, p):
    """beta' of Ahn et al. 2011, eq. (7), (Kb w_dz - beta) / tau, cut to 0 where it points out of
    |beta| <= 1 at the stops; it depends on beta and w_dz only, so the DCM can be replayed
    alone from a command history (:func:`replay_displacement`)."""
    rate = (p[KSV] / p[DMAX] * wdz - beta) / p[TAU]
    if (beta >= 1.0 and rate > 0.0) or (beta <= -1.0 and rate < 0.0):
        rate = 0.0
    return rate


@njit(cache=True)
def rhs(s, wdz, pump_on, brake, tau_ext, p, out):
    """Time derivative of state ``s`` into ``out``: Ahn et al. 2011, eqs. (1)-(11) with the pump
    state ``pump_on`` (0/1), the dead-zone output ``wdz`` (V), brake torque ``brake`` (N m, >= 0)
    and external torque ``tau_ext`` (N m along +w) held; ``brake`` is the brake's torque
    magnitude (:func:`brake_torque` of the command)."""
    w = s[W]
    beta = s[BETA]
    ps = hp_pressure(s[VGAS], p)
    ta = shaft_torque(w, beta, ps, p)
    tex = brake * smooth_sign(w, p) - tau_ext                              # eq. (11)
    q1 = pump_on * p[Q1]
    q2 = secondary_flow(w, beta, ps, p)
    qr = relief_flow(ps, p)
    out[THETA] = w
    out[W] = (ta - friction_torque(w, p) - tex) / p[J]                     # eq. (11)
    out[BETA] = dcm_rate(beta, wdz, p)                                     # eq. (7)
    out[VGAS] = -(q1 - q2 - qr)                                            # eq. (9)
    out[PUMP] = 0.0
    out[E_PUMP] = ps * q1
    out[E_DRAWN] = ps * q2 if q2 > 0.0 else 0.0
    out[E_RECOVERED] = -ps * q2 if q2 < 0.0 else 0.0
    out[E_RELIEF] = ps * qr


@njit(cache=True)
def _hysteresis(s, p):
    """The on/off rule of P1 (Ahn et al. 2011, Sect. 4.2): a running pump stops when ps reaches the
    off pressure, a stopped one starts when ps falls to the on pressure."""
    ps = hp_pressure(s[VGAS], p)
    if s[PUMP] > 0.5:
        if ps >= p[POFF]:
            s[PUMP] = 0.0
    elif ps <= p[PON]:
        s[PUMP] = 1.0


@njit(cache=True)
def _project(s, p):
    """|beta| <= 1 (eq. (7)'s limit) and pr <= ps (the gas volume's bound)."""
    if s[BETA] > 1.0:
        s[BETA] = 1.0
    elif s[BETA] < -1.0:
        s[BETA] = -1.0
    vmax = max_gas_volume(p)
    if s[VGAS] > vmax:
        s[VGAS] = vmax


@njit(cache=True)
def clean_inputs(inp, p):
    """(u, pump, brake, tau_ext) made safe: a non-finite value becomes the neutral one
    (u = 0 V, pump automatic, no brake, no torque); u is clipped to the command range, the
    brake to >= 0; the pump command reads < 0 automatic, [0, 0.5) off, >= 0.5 on."""
    u = inp[IN_U]
    if not math.isfinite(u):
        u = 0.0
    umax = p[UMAX]
    if u > umax:
        u = umax
    elif u < -umax:
        u = -umax
    pump = inp[IN_PUMP]
    if not math.isfinite(pump) or pump < 0.0:
        pump = PUMP_AUTO
    elif pump < 0.5:
        pump = 0.0
    else:
        pump = 1.0
    brake = inp[IN_BRAKE]
    if not math.isfinite(brake) or brake < 0.0:
        brake = 0.0
    tau = inp[IN_TAU]
    if not math.isfinite(tau):
        tau = 0.0
    return u, pump, brake, tau


@njit(cache=True)
def _integrate(s, wdz, pump, brake, tau, p, h, nsub):
    """nsub RK4 substeps of length h of state ``s`` in place, substep i with the dead-zone
    output wdz[i] (V), the cleaned pump command, the brake's torque magnitude ``brake`` and
    ``tau`` held. The pump state is a latch: set by an override at the start, else updated by
    the hysteresis at the start and after every substep; constant within a substep."""
    k1 = np.empty(N_STATES)
    k2 = np.empty(N_STATES)
    k3 = np.empty(N_STATES)
    k4 = np.empty(N_STATES)
    tmp = np.empty(N_STATES)
    auto = pump < 0.0
    if auto:
        _hysteresis(s, p)
    else:
        s[PUMP] = pump
    for j in range(nsub):
        on = s[PUMP]
        wz = wdz[j]
        rhs(s, wz, on, brake, tau, p, k1)
        for i in range(N_STATES):
            tmp[i] = s[i] + 0.5 * h * k1[i]
        rhs(tmp, wz, on, brake, tau, p, k2)
        for i in range(N_STATES):
            tmp[i] = s[i] + 0.5 * h * k2[i]
        rhs(tmp, wz, on, brake, tau, p, k3)
        for i in range(N_STATES):
            tmp[i] = s[i] + h * k3[i]
        rhs(tmp, wz, on, brake, tau, p, k4)
        for i in range(N_STATES):
            s[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        _project(s, p)
        if auto:
            _hysteresis(s, p)


@njit(cache=True)
def rk4_period(s, inp, p, dt, nsub):
    """Advance state ``s`` in place over one control period dt with nsub RK4 substeps, inputs
    ``inp`` = [u, pump, brake, tau_ext] held (zero-order hold, :func:`clean_inputs`). The pump
    state is a latch: set by an override at the start of the period, else updated by the
    hysteresis at the start and after every substep (so it switches within one substep of
    the threshold crossing); constant within a substep. No command history: the ``dcm_delay``
    effect needs :func:`rk4_period_history`."""
    u, pump, brake, tau = clean_inputs(inp, p)
    wdz = np.full(nsub, deadzone(u, p))
    _integrate(s, wdz, pump, brake_torque(brake, p), tau, p, dt / nsub, nsub)


@njit(cache=True)
def delay_substeps(p, h):
    """The ``dcm_delay`` dead time in substeps of length h (>= 0; 0 without the effect)."""
    d = p[E_DELAY]
    return d / h if d > 0.0 else 0.0


@njit(cache=True)
def _command_at(uhist, m, nsub):
    """The voltage of substep ``m`` of the history (its period's; the first before it)."""
    return uhist[m // nsub] if m >= 0 else uhist[0]


@njit(cache=True)
def delayed_deadzone(uhist, kcur, j, nsub, dsub, p):
    """w_dz of eq. (14) in substep j of period ``kcur`` of the command history ``uhist`` (one
    cleaned voltage per period) delayed by ``dsub`` substeps (a real number): the delayed
    substep overlaps two substeps of the history, and w_dz is their mean weighted by the
    overlap (the substep's mean of the delayed w_dz, continuous in the delay); the plain w_dz
    where both carry the same voltage. Before the history's first period its first command."""
    x = kcur * nsub + j - dsub
    a = int(math.floor(x))
    f = x - a
    ua = _command_at(uhist, a, nsub)
    ub = _command_at(uhist, a + 1, nsub)
    if ua == ub or f == 0.0:
        return deadzone(ua, p)
    return (1.0 - f) * deadzone(ua, p) + f * deadzone(ub, p)


@njit(cache=True)
def rk4_period_history(s, inp, p, dt, nsub, uhist, kcur):
    """:func:`rk4_period` with the ``dcm_delay`` dead time: ``uhist`` holds the cleaned DCM
    voltages of the periods (``uhist[kcur]`` this period's, the clipped u of ``inp``), and
    substep j is driven by the voltage Td earlier (:func:`delayed_deadzone`).
    With no delay it is :func:`rk4_period`."""
    u, pump, brake, tau = clean_inputs(inp, p)
    h = dt / nsub
    dsub = delay_substeps(p, h)
    wdz = np.empty(nsub)
    for j in range(nsub):
        wdz[j] = (deadzone(u, p) if dsub == 0.0 else
                  delayed_deadzone(uhist, kcur, j, nsub, dsub, p))
    _integrate(s, wdz, pump, brake_torque(brake, p), tau, p, h, nsub)


@njit(cache=True)
def clean_command(u, p):
    """The DCM voltage as :func:`clean_inputs` makes it (non-finite -> 0, clipped)."""
    if not math.isfinite(u):
        return 0.0
    umax = p[UMAX]
    return umax if u > umax else (-umax if u < -umax else u)


@njit(cache=True)
def push_command(ubuf, u, p, first):
    """Shift the command history ``ubuf`` (CAP,) by one period and put the cleaned ``u`` last
    (``first``: fill it, the first command held before the start)."""
    c = clean_command(u, p)
    n = ubuf.shape[0]
    if first:
        for i in range(n):
            ubuf[i] = c
        return
    for i in range(n - 1):
        ubuf[i] = ubuf[i + 1]
    ubuf[n - 1] = c


@njit(cache=True)
def step_batch_history(states, inputs, params, dt, nsub, ubuf, first):
    """:func:`step_batch` with the ``dcm_delay`` dead time: ``ubuf`` (B, CAP) the rows' command
    histories (the model object keeps them), pushed with this period's voltage first."""
    for b in range(states.shape[0]):
        push_command(ubuf[b], inputs[b, IN_U], params[b], first)
        rk4_period_history(states[b], inputs[b], params[b], dt, nsub, ubuf[b],
                           ubuf.shape[1] - 1)


#: periods before a window's start that :func:`replay_displacement` integrates with the model's
#: own substeps (before them: one RK4 step a period, whose error on the DCM's 3.3 1/s is
#: (h / tau)^5 / 120 = 1e-13 a period, and which the lag forgets by exp(-1 s / tau) before
#: the window)
REPLAY_FINE_PERIODS = 500


@njit(cache=True)
def replay_displacement(uhist, n, p, dt, nsub):
    """beta after the first ``n`` periods of the command history ``uhist`` (cleaned voltages,
    one a period), started at 0 with the first command held before: eq. (7) alone, with the
    same dead-zone, ``dcm_delay`` and stop projection as the full model (the DCM's rate depends
    on beta and the command only), RK4 with the model's substeps over the last
    :data:`REPLAY_FINE_PERIODS` periods and one step a period before them."""
    beta = 0.0
    fine = n - REPLAY_FINE_PERIODS
    for k in range(n):
        ns = nsub if k >= fine else 1
        h = dt / ns
        dsub = delay_substeps(p, h)
        for j in range(ns):
            wz = (deadzone(uhist[k], p) if dsub == 0.0 else
                  delayed_deadzone(uhist, k, j, ns, dsub, p))
            k1 = dcm_rate(beta, wz, p)
            k2 = dcm_rate(beta + 0.5 * h * k1, wz, p)
            k3 = dcm_rate(beta + 0.5 * h * k2, wz, p)
            k4 = dcm_rate(beta + h * k3, wz, p)
            beta += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if beta > 1.0:
                beta = 1.0
            elif beta < -1.0:
                beta = -1.0
    return beta


# window states of simulate_windows: the columns identification reads
WIN_THETA, WIN_W, WIN_BETA, WIN_PS, WIN_PUMP, WIN_TA = 0, 1, 2, 3, 4, 5
N_WIN = 6


@njit(cache=True)
def simulate_windows(x0, before, window, inputs, params, dt, nsub):
    """Windows of a record for identification: x0 (B, N_WIN) the start of each window
    [theta, w, -, ps, pump, -] (speed, HP pressure and the pump latch from the measurement),
    ``before`` (B, H) and ``window`` (B, N) the sample numbers (into ``inputs``, (M,
    N_INPUTS), the record's inputs) of the H periods before each window and of the window's
    N periods, params (B, N_PARAMS). The displacement beta at the start is replayed from the
    commands before the window through each row's own DCM (:func:`replay_displacement`), the
    gas volume is that of the measured ps with each row's accumulator. Returns (B, N + 1,
    N_WIN): [theta, w, beta, ps, pump, Ta] (Ta the shaft torque of eqs. (4), (6) with the
    row's parameters)."""
    nb, nh, n = window.shape[0], before.shape[1], window.shape[1]
    out = np.empty((nb, n + 1, N_WIN))
    uhist = np.empty(nh + n)
    s = np.zeros(N_STATES)
    for b in range(nb):
        p = params[b]
        for k in range(nh):
            uhist[k] = clean_command(inputs[before[b, k], IN_U], p)
        for k in range(n):
            uhist[nh + k] = clean_command(inputs[window[b, k], IN_U], p)
        for i in range(N_STATES):
            s[i] = 0.0
        s[THETA] = x0[b, WIN_THETA]
        s[W] = x0[b, WIN_W]
        s[BETA] = replay_displacement(uhist, nh, p, dt, nsub)
        ps0 = x0[b, WIN_PS]
        s[VGAS] = gas_volume_at(ps0 if ps0 > p[PR] else p[PR], p)
        s[PUMP] = 1.0 if x0[b, WIN_PUMP] > 0.5 else 0.0
        _window_row(s, p, out[b, 0])
        for k in range(n):
            rk4_period_history(s, inputs[window[b, k]], p, dt, nsub, uhist, nh + k)
            _window_row(s, p, out[b, k + 1])
    return out


@njit(cache=True)
def _window_row(s, p, row):
    ps = hp_pressure(s[VGAS], p)
    row[WIN_THETA] = s[THETA]
    row[WIN_W] = s[W]
    row[WIN_BETA] = s[BETA]
    row[WIN_PS] = ps
    row[WIN_PUMP] = s[PUMP]
    row[WIN_TA] = shaft_torque(s[W], s[BETA], ps, p)


@njit(cache=True)
def step_batch(states, inputs, params, dt, nsub):
    """One control period for a batch: states (B, N_STATES) in place, inputs (B, N_INPUTS),
    params (B, N_PARAMS)."""
    for b in range(states.shape[0]):
        rk4_period(states[b], inputs[b], params[b], dt, nsub)


@njit(cache=True)
def simulate_inputs(x0, inputs, params, dt, nsub):
    """B trajectories over N periods: x0 (B, N_STATES), inputs (B, N, N_INPUTS), params
    (B, N_PARAMS) -> states (B, N + 1, N_STATES), states[:, k] at the start of period k. The
    ``dcm_delay`` dead time plays the series' own voltages (the first held before it)."""
    nb = x0.shape[0]
    n = inputs.shape[1]
    out = np.empty((nb, n + 1, N_STATES))
    uhist = np.empty(n)
    for b in range(nb):
        p = params[b]
        s = x0[b].copy()
        out[b, 0] = s
        delayed = p[E_DELAY] > 0.0
        if delayed:
            for k in range(n):
                uhist[k] = clean_command(inputs[b, k, IN_U], p)
        for k in range(n):
            if delayed:
                rk4_period_history(s, inputs[b, k], p, dt, nsub, uhist, k)
            else:
                rk4_period(s, inputs[b, k], p, dt, nsub)
            out[b, k + 1] = s
    return out


@njit(cache=True)
def simulate_batch(x0, u, brake, params, dt, nsub):
    """:func:`simulate_inputs` with the signature of the identification's window simulator:
    u (B, N) DCM voltages, brake (B, N) brake torques (N m), the pump automatic and no
    external torque."""
    nb, n = u.shape
    inputs = np.zeros((nb, n, N_INPUTS))
    for b in range(nb):
        for k in range(n):
            inputs[b, k, IN_U] = u[b, k]
            inputs[b, k, IN_PUMP] = PUMP_AUTO
            inputs[b, k, IN_BRAKE] = brake[b, k]
    return simulate_inputs(x0, inputs, params, dt, nsub)


@njit(cache=True)
def output_vector(s, p, out):
    """The outputs of state ``s`` into ``out`` (N_OUTPUTS): speed, angle, Ta, Ti, ps, pr, q1,
    q2, relief flow, pump state, beta, stored energy, the four energy integrals."""
    ps = hp_pressure(s[VGAS], p)
    out[OUT_SPEED] = s[W]
    out[OUT_ANGLE] = s[THETA]
    out[OUT_TA] = shaft_torque(s[W], s[BETA], ps, p)
    out[OUT_TI] = ideal_torque(s[BETA], ps, p)
    out[OUT_PS] = ps
    out[OUT_PR] = p[PR]
    out[OUT_Q1] = s[PUMP] * p[Q1]
    out[OUT_Q2] = secondary_flow(s[W], s[BETA], ps, p)
    out[OUT_QR] = relief_flow(ps, p)
    out[OUT_PUMP] = s[PUMP]
    out[OUT_BETA] = s[BETA]
    out[OUT_EACC] = stored_energy(s[VGAS], p)
    out[OUT_E_PUMP] = s[E_PUMP]
    out[OUT_E_DRAWN] = s[E_DRAWN]
    out[OUT_E_RECOVERED] = s[E_RECOVERED]
    out[OUT_E_RELIEF] = s[E_RELIEF]


@njit(cache=True)
def outputs_batch(states, params):
    """Outputs of states (B, N, N_STATES) with params (B, N_PARAMS) -> (B, N, N_OUTPUTS)."""
    nb, n = states.shape[0], states.shape[1]
    out = np.empty((nb, n, N_OUTPUTS))
    for b in range(nb):
        for i in range(n):
            output_vector(states[b, i], params[b], out[b, i])
    return out


@njit(cache=True)
def gas_volume_at(ps, p):
    """The gas volume (m^3) at HP pressure ``ps`` (the inverse of :func:`hp_pressure`)."""
    p0 = precharge(p)
    if ps >= p0:
        return p[V0] * (p0 / ps) ** (1.0 / p[NPOLY])
    return p[V0] + (p0 - ps) / p[KLINE]


@njit(cache=True)
def _layout_key():
    """:data:`LAYOUT_KEY` as compiled (hydro_plants.paramspec.refresh_stale_numba_cache)."""
    return LAYOUT_KEY


refresh_stale_numba_cache(globals(), _layout_key, LAYOUT_KEY)
