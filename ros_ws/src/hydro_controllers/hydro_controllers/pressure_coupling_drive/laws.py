"""Speed control of the pressure-coupling drive: the three laws of Ahn, Ho & Do, "Investigation
of speed control of a pressure coupling energy saving hydraulic system", FPM 2011 (seed 003,
Sect. 3-4; equation numbers are the paper's as docs/models/pressure_coupling_drive.md reads
them, the controller part labelled (D9)-(D24)), and the composite controller that adds the
bench program (:mod:`.bench`) for the pump and the brake.

The paper works in rpm: the errors, the sliding variable s and the gains are in rpm here too
(the measurement and the reference are in rad/s and converted on entry). With y = w the shaft
speed and e = y - y_d (SMC, AFSMC) the plant seen by the laws is the reduced plant of
Sect. 2.3,

    (D9)   w' = (dp/J) D2 - (C/J) w - d/J ,   D2' = (Ksv w_dz - D2) / tau
    (D10)  y'' = f + g w_dz + D ,  f = -(C/(J tau)) w - (1/tau + C/J) w' ,  g = dp Ksv/(J tau)
    (D13)  y'' = f + g' u + D' ,   g' = g m     (the dead-zone (D11) folded into D')

relative degree 2 from the DCM voltage u to w. w' is not measured: it is the derivative
output of a second-order state-variable filter of the speed reading
(:class:`SpeedDerivative`, bandwidth from the file) [assumed: the speed sensor's noise and
12-bit step, 1.5 rpm, differentiated at 500 Hz would be 700 rpm/s].

Every law returns the DCM voltage clipped to +-u_max (10 V) and, on a non-finite speed, torque,
pressure or reference, the neutral 0 V with its states untouched (``measurement_ok`` = 0 in the
diagnostics, ``nonfinite`` counts the periods).
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Sequence

from hydro_msgs_py.domain import Measurement, Reference
from hydro_controllers.base import PeriodClock, sat, sgn
from hydro_controllers.pressure_coupling_drive.bench import BenchProgram

RPM = 2.0 * math.pi / 60.0          # rad/s per rpm
CHANNELS = ('dcm_voltage', 'pump', 'brake_torque')
BENCH_CHANNELS = ('pump', 'brake_torque')


def _finite(*values: float) -> bool:
    for v in values:
        if not math.isfinite(v):
            return False
    return True


def _first(values: Sequence[float], default: float = math.nan) -> float:
    return float(values[0]) if values else default


class SpeedDerivative:
    """w and w' of the sampled speed by a critically damped second-order state-variable
    filter, x1' = x2, x2' = wn^2 (w - x1) - 2 wn x2 (semi-implicit Euler per period); starts
    at the first sample with x2 = 0.

    Parameters
    ----------
    bandwidth:
        rad/s, wn.
    """

    def __init__(self, bandwidth: float) -> None:
        if not bandwidth > 0:
            raise ValueError(f'filter bandwidth must be > 0 rad/s, got {bandwidth}')
        self.wn = float(bandwidth)
        self.reset()

    def reset(self) -> None:
        self.x1: float | None = None
        self.x2 = 0.0

    def update(self, w: float, dt: float) -> tuple[float, float]:
        """(filtered w, filtered w') after the sample ``w``."""
        if self.x1 is None:
            self.x1 = w
            return w, 0.0
        wn = self.wn
        # semi-implicit (symplectic) Euler of the filter: stable for wn dt < 1
        self.x2 += dt * (wn * wn * (w - self.x1) - 2.0 * wn * self.x2)
        self.x1 += dt * self.x2
        return self.x1, self.x2


# --- PID ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class PidGains:
    """The paper's PID (Sect. 4, trial and error, one tuning for every reference)."""

    kp: float = 0.0045               # V/rpm
    ki: float = 0.0005               # V/(rpm s)
    kd: float = 0.00009              # V s/rpm
    derivative_filter: float = 0.02  # s, Tf of the derivative's low-pass [assumed]


class SpeedPid:
    """PID speed control (Ahn et al. 2011, Sect. 4, the baseline of Figs. 7-12):

        e = w_d - w  (rpm) ,   u = KP e + KI Int e + KD e'

    with the paper's KP = 0.0045 V/rpm, KI = 0.0005 V/(rpm s), KD = 0.00009 V s/rpm. The
    derivative is the error's backward difference through a first-order low-pass of time
    constant Tf, D_k = (Tf D_k-1 + KD (e_k - e_k-1)) / (Tf + dt) [assumed: the paper names no
    filter; unfiltered, the 1.5 rpm A/D step at 500 Hz is a 0.07 V spike]. Anti-windup by
    conditional integration: while u is at the +-u_max limit the integrator only takes errors
    that drive u back into range.

    Parameters
    ----------
    gains:
        :class:`PidGains`.
    control_period:
        s.
    u_max:
        V, the DCM command range.
    """

    family = 'pid'

    def __init__(self, gains: PidGains, control_period: float = 2e-3, u_max: float = 10.0):
        self.gains = gains
        self.u_max = float(u_max)
        self.clock = PeriodClock(control_period)
        self.reset()

    def reset(self) -> None:
        self.clock.reset()
        self.integral = 0.0
        self.derivative = 0.0
        self.e_prev: float | None = None
        self.nonfinite = 0
        self._diag: dict[str, float] = {'e': 0.0, 'integral': 0.0, 'derivative': 0.0,
                                        'u_raw': 0.0, 'u': 0.0, 'measurement_ok': 1.0}

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        """[u] (V) for time ``t``: ``meas.velocity[0]``, ``ref.velocity[0]`` (rad/s)."""
        dt = self.clock.step(t)
        w = _first(meas.velocity)
        wd = _first(ref.velocity)
        if not _finite(w, wd):
            self.nonfinite += 1
            self._diag.update(u=0.0, measurement_ok=0.0, nonfinite=float(self.nonfinite))
            return [0.0]
        g = self.gains
        e = (wd - w) / RPM
        if self.e_prev is None:
            self.e_prev = e
        self.derivative = (g.derivative_filter * self.derivative + g.kd * (e - self.e_prev)) \
            / (g.derivative_filter + dt)
        self.e_prev = e
        u_raw = g.kp * e + g.ki * self.integral + self.derivative
        lim = self.u_max
        if not ((u_raw >= lim and e > 0.0) or (u_raw <= -lim and e < 0.0)):
            self.integral += e * dt
        u = lim if u_raw > lim else -lim if u_raw < -lim else u_raw
        self._diag = {'e': e, 'integral': self.integral, 'derivative': self.derivative,
                      'u_raw': u_raw, 'u': u, 'measurement_ok': 1.0,
                      'nonfinite': float(self.nonfinite)}
        return [u]

    def diagnostics(self) -> dict[str, float]:
        """e (rpm, w_d - w), Int e (rpm s), the derivative term (V), u before and after the
        clip (V)."""
        return dict(self._diag)


# --- the nominal model of the sliding-mode laws -----------------------------------------------

@dataclass(frozen=True)
class NominalDrive:
    """The terms f and g' of (D10)/(D13) on the controller's nominal plant parameters, in rpm.

    Parameters
    ----------
    inertia:
        J, kg m^2.
    viscous:
        C, N m s/rad.
    time_constant:
        tau, s.
    dcm_gain:
        Ksv, m^3/(rad V).
    deadzone_slope:
        m of (D11).
    pressure_difference:
        dp, Pa: the fixed nominal value (used when ``measured_pressure`` is False, and as the
        fallback when a measured dp is not finite).
    measured_pressure:
        dp = measured hp - lp (floored at ``min_pressure_difference``) instead of the fixed
        value.
    min_pressure_difference:
        Pa, the floor of a measured dp (keeps g' away from 0).
    """

    inertia: float
    viscous: float
    time_constant: float
    dcm_gain: float
    deadzone_slope: float
    pressure_difference: float
    measured_pressure: bool = False
    min_pressure_difference: float = 20e5

    def f(self, w: float, w_dot: float) -> float:
        """f = -(C/(J tau)) w - (1/tau + C/J) w' (D10), rpm/s^2 for w (rpm), w' (rpm/s)."""
        c_j = self.viscous / self.inertia
        return -c_j / self.time_constant * w - (1.0 / self.time_constant + c_j) * w_dot

    def dp(self, meas: Measurement) -> float:
        """The dp the gain uses, Pa."""
        if not self.measured_pressure:
            return self.pressure_difference
        dp = meas.pressures.get('hp', math.nan) - meas.pressures.get('lp', 0.0)
        if not math.isfinite(dp):
            return self.pressure_difference
        return max(dp, self.min_pressure_difference)

    def g(self, dp: float) -> float:
        """g' = m dp Ksv / (J tau) (D10), (D13), rpm/s^2 per V."""
        return (self.deadzone_slope * dp * self.dcm_gain
                / (self.inertia * self.time_constant) / RPM)


class _SlidingSpeedLaw:
    """The parts SMC and AFSMC share: e = w - w_d and e' (rpm, rpm/s) from the filtered
    speed, the surface s = e' + c1 e (D14), the clip, the non-finite guard."""

    family = ''

    def __init__(self, c1: float, bandwidth: float, control_period: float, u_max: float):
        self.c1 = float(c1)
        self.u_max = float(u_max)
        self.clock = PeriodClock(control_period)
        self.filter = SpeedDerivative(bandwidth)
        self.filtered_error = True
        self.nonfinite = 0
        self._diag: dict[str, float] = {}

    def reset(self) -> None:
        self.clock.reset()
        self.filter.reset()
        self.nonfinite = 0
        self._diag = {}

    def _signals(self, t: float, meas: Measurement, ref: Reference
                 ) -> tuple[float, float, float, float, float, float] | None:
        """(dt, w, w', e, e', y_d'') in rpm units, or None (and the neutral bookkeeping) when
        an input is not finite."""
        dt = self.clock.step(t)
        w = _first(meas.velocity)
        wd, wd1, wd2 = _first(ref.velocity), _first(ref.acceleration, 0.0), \
            _first(ref.jerk, 0.0)
        if not _finite(w, wd, wd1, wd2, *self._extra_inputs(meas)):
            self.nonfinite += 1
            self._diag.update(u=0.0, measurement_ok=0.0, nonfinite=float(self.nonfinite))
            return None
        wf, w_dot = self.filter.update(w / RPM, dt)
        wr = wf if self.filtered_error else w / RPM
        e = wr - wd / RPM                       # (D14): e = y - y_d
        e_dot = w_dot - wd1 / RPM
        return dt, wr, w_dot, e, e_dot, wd2 / RPM

    def _extra_inputs(self, meas: Measurement) -> tuple[float, ...]:
        return ()

    def _clip(self, u: float) -> float:
        lim = self.u_max
        return lim if u > lim else -lim if u < -lim else u

    def diagnostics(self) -> dict[str, float]:
        return dict(self._diag)


# --- SMC ------------------------------------------------------------------------------------

class SpeedSmc(_SlidingSpeedLaw):
    """Traditional sliding-mode speed control (Ahn et al. 2011, Sect. 3 and the comparison of
    Sect. 4): the law (D15) on the nominal model with D' = 0 and sat(s/Phi) for sgn s,

        s = e' + c1 e                                           (D14)
        u = (1/g') (-f - c1 e' + y_d'') - (eta/g') sat(s/Phi)   (D15)

    f and g' from (D10), (D13) on the nominal plant (:class:`NominalDrive`).

    Parameters
    ----------
    c1:
        1/s.
    eta:
        rpm/s^2, the switching gain (above the bound of |D'|).
    phi:
        rpm/s, the boundary layer.
    model:
        :class:`NominalDrive`.
    bandwidth:
        rad/s, the speed-derivative filter.
    control_period, u_max:
        s; V.
    """

    family = 'smc'

    def __init__(self, c1: float, eta: float, phi: float, model: NominalDrive,
                 bandwidth: float, control_period: float = 2e-3, u_max: float = 10.0):
        super().__init__(c1, bandwidth, control_period, u_max)
        self.eta = float(eta)
        self.phi = float(phi)
        self.model = model

    def _extra_inputs(self, meas: Measurement) -> tuple[float, ...]:
        return (self.model.dp(meas),)

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        """[u] (V): ``meas.velocity[0]`` (rad/s; and the pressures with a measured dp),
        ``ref.velocity``, ``acceleration``, ``jerk`` (w_d, w_d', w_d'')."""
        sig = self._signals(t, meas, ref)
        if sig is None:
            return [0.0]
        _, w, w_dot, e, e_dot, yd2 = sig
        m = self.model
        dp = m.dp(meas)
        gp = m.g(dp)
        f = m.f(w, w_dot)
        s = e_dot + self.c1 * e                                   # (D14)
        u_eq = (-f - self.c1 * e_dot + yd2) / gp                  # (D15), D' = 0
        u_s = -self.eta / gp * sat(s / self.phi)                  # (D15), sat for sgn
        u = self._clip(u_eq + u_s)
        self._diag = {'s': s, 'e': e, 'e_dot': e_dot, 'f': f, 'g': gp, 'dp': dp,
                      'u_eq': u_eq, 'u_s': u_s, 'u': u, 'measurement_ok': 1.0,
                      'nonfinite': float(self.nonfinite)}
        return [u]


# --- AFSMC ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class AfsmcGains:
    """The adaptive fuzzy sliding-mode law's gains (Sect. 3.2-3.3 and 4; units rpm)."""

    c1: float = 3.75           # 1/s, (D14)
    gamma1: float = 16.0       # (D23)
    gamma2: float = 0.2        # (D24)
    phi: float = 50.0          # rpm/s, normalisation of |s| in (D20)-(D21)
    s0: float = 5.0            # rpm/s, dead-zone of (D24)
    e_hat0: float = 0.0        # V, E_hat(0)
    s_scale: float = 1.0       # the unit of s in (D23)-(D24) per rpm/s (RPM: rad/s^2)
    boundary_layer: bool = True  # sat(s/Phi) for sgn s in (D20)
    e_hat_max: float = 10.0    # V, projection bound of E_hat
    theta_max: float = 10.0    # V, projection bound of every theta_i


class FuzzyBasis:
    """The fuzzy basis functions xi(X) of (D18): Gaussian memberships
    mu(x) = exp(-((x - m)/sig)^2) (D17) on each input, one rule per combination of
    memberships (product inference), normalised to sum 1.

    Parameters
    ----------
    centres:
        Per input, the centres of its membership functions.
    widths:
        Per input, the sig of its membership functions (one value per input).
    """

    def __init__(self, centres: Sequence[Sequence[float]], widths: Sequence[float]) -> None:
        if len(centres) != 2 or len(widths) != 2:
            raise ValueError('the fuzzy basis has two inputs (speed, torque)')
        self.centres = tuple(tuple(float(c) for c in cs) for cs in centres)
        self.widths = tuple(float(w) for w in widths)
        if any(not w > 0 for w in self.widths) or any(not cs for cs in self.centres):
            raise ValueError('fuzzy basis: widths must be > 0 and centres non-empty')
        self.size = len(self.centres[0]) * len(self.centres[1])

    def __call__(self, x1: float, x2: float) -> list[float]:
        """xi (rule i = i1 * n2 + i2) at X = (x1, x2)."""
        s1, s2 = self.widths
        mu1 = [math.exp(-((x1 - c) / s1) ** 2) for c in self.centres[0]]
        mu2 = [math.exp(-((x2 - c) / s2) ** 2) for c in self.centres[1]]
        prod = [a * b for a in mu1 for b in mu2]
        total = sum(prod)
        if not total > 1e-300:        # far outside every set: the nearest rule fires
            d1 = [abs(x1 - c) / s1 for c in self.centres[0]]
            d2 = [abs(x2 - c) / s2 for c in self.centres[1]]
            i = d1.index(min(d1)) * len(mu2) + d2.index(min(d2))
            return [1.0 if k == i else 0.0 for k in range(self.size)]
        return [p / total for p in prod]


REACHING_CENTRES = (0.0, 0.25, 0.5, 0.75, 1.0)      # Z, PS, PM, PNB, PB on |s|/Phi


def reaching_fuzzy(z: float, alpha: Sequence[float]) -> float:
    """u_rfz(z) of (D21): five triangular sets Z, PS, PM, PNB, PB evenly spread on [0, 1]
    (PB saturates above 1) with the singletons ``alpha``, centre-of-gravity defuzzification
    (the sets overlap by half, so at most two fire and their grades sum to 1)."""
    if z <= 0.0:
        return alpha[0]
    if z >= 1.0:
        return alpha[-1]
    x = z * (len(REACHING_CENTRES) - 1)
    i = int(x)
    r = x - i
    return (1.0 - r) * alpha[i] + r * alpha[i + 1]


class SpeedAfsmc(_SlidingSpeedLaw):
    """Adaptive fuzzy sliding-mode speed control (Ahn et al. 2011, Sect. 3.2-3.3): a direct
    adaptive fuzzy equivalent controller plus a fuzzy reaching controller,

        s = e' + c1 e                                           (D14)
        u_fz = theta^T xi(X) ,  X = (w [rpm], T [N m])          (D17)-(D18)
        u_r = -E_hat u_rfz(|s|/Phi) sgn s                       (D20)-(D21)
        u = u_fz(X | theta) + u_r(s, E_hat)                     (D22)
        theta' = -gamma1 s xi(X)                                (D23)
        E_hat' = gamma2 |s| u_rfz  if |s| >= s0, else 0         (D24)

    T is the measured shaft torque. No model term enters: the fuzzy system learns the
    equivalent control u* of (D15). Two readings are the parameter file's [assumed]: the unit
    of s in (D23)-(D24) (``s_scale`` per rpm/s; Phi and s0 are in rpm/s either way) and
    sat(s/Phi) for sgn s in (D20) (``boundary_layer``); the file's comments give the
    measurements behind them. The adaptation is integrated by explicit Euler per
    period; theta_i is projected onto [-theta_max, theta_max] and E_hat onto
    [0, E_hat_max], and while u is at the +-u_max limit theta does not adapt in the
    direction that deepens the saturation [assumed: the paper states none of these guards].

    Parameters
    ----------
    gains:
        :class:`AfsmcGains`.
    basis:
        :class:`FuzzyBasis` of (w, T).
    alpha:
        The five singletons of (D21).
    theta0:
        The initial consequents (len = basis.size).
    bandwidth:
        rad/s, the speed-derivative filter.
    control_period, u_max:
        s; V.
    """

    family = 'afsmc'

    def __init__(self, gains: AfsmcGains, basis: FuzzyBasis, alpha: Sequence[float],
                 theta0: Sequence[float], bandwidth: float, control_period: float = 2e-3,
                 u_max: float = 10.0):
        super().__init__(gains.c1, bandwidth, control_period, u_max)
        if len(theta0) != basis.size:
            raise ValueError(f'afsmc: {len(theta0)} initial consequents for {basis.size} rules')
        self.gains = gains
        self.basis = basis
        self.alpha = tuple(float(a) for a in alpha)
        self.theta0 = tuple(float(x) for x in theta0)
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.theta = list(self.theta0)
        self.e_hat = self.gains.e_hat0

    def _extra_inputs(self, meas: Measurement) -> tuple[float, ...]:
        return (_first(meas.effort, _first(meas.torque)),)

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        """[u] (V): ``meas.velocity[0]`` (rad/s), ``meas.effort[0]`` (the shaft torque, N m;
        ``meas.torque[0]`` when effort is empty), ``ref.velocity`` and ``acceleration``."""
        sig = self._signals(t, meas, ref)
        if sig is None:
            return [0.0]
        dt, w, _, e, e_dot, _ = sig
        torque = _first(meas.effort, _first(meas.torque))
        g = self.gains
        s_rpm = e_dot + self.c1 * e                                # (D14), rpm/s
        s = s_rpm * g.s_scale                                      # in the laws' unit
        xi = self.basis(w, torque)                                 # (D18)
        theta = self.theta
        u_fz = sum(a * b for a, b in zip(theta, xi))               # (D18)
        z = abs(s_rpm) / g.phi
        u_rfz = reaching_fuzzy(z, self.alpha)                      # (D21)
        sign = sat(s_rpm / g.phi) if g.boundary_layer else sgn(s_rpm)
        u_r = -self.e_hat * u_rfz * sign                           # (D20)
        u_raw = u_fz + u_r                                         # (D22)
        u = self._clip(u_raw)
        # (D23), with projection and no adaptation deeper into the command limit
        deepen = (u_raw >= self.u_max and s < 0.0) or (u_raw <= -self.u_max and s > 0.0)
        if not deepen:
            k = -g.gamma1 * s * dt
            lim = g.theta_max
            for i, x in enumerate(xi):
                v = theta[i] + k * x
                theta[i] = lim if v > lim else -lim if v < -lim else v
        grew = abs(s_rpm) >= g.s0
        if grew:                                                   # (D24)
            self.e_hat = min(g.e_hat_max, self.e_hat + g.gamma2 * abs(s) * u_rfz * dt)
        self._diag = {'s': s_rpm, 'e': e, 'e_dot': e_dot, 'u_fz': u_fz, 'u_r': u_r,
                      'u_rfz': u_rfz, 'E_hat': self.e_hat,
                      'theta_norm': math.sqrt(sum(x * x for x in theta)),
                      'adapting_E_hat': 1.0 if grew else 0.0, 'u': u, 'measurement_ok': 1.0,
                      'nonfinite': float(self.nonfinite)}
        return [u]


def initial_consequents(n: int, seed: int, low: float = -1.0, high: float = 1.0) -> list[float]:
    """theta(0): ``n`` values drawn uniformly in [low, high] with ``seed`` (the paper: random
    in [-1, 1])."""
    rng = random.Random(seed)
    return [rng.uniform(low, high) for _ in range(n)]


# --- the composite controller --------------------------------------------------------------

class DriveController:
    """A speed law for ``dcm_voltage`` plus the bench program for ``pump`` and
    ``brake_torque``: what the paper's bench PC ran (Sect. 4.1). :meth:`use_channels` picks
    the channels and their order (the controller node's ``channels``); the speed law runs
    only when ``dcm_voltage`` is among them. Without a call: all three, in the machine's order.

    Parameters
    ----------
    family:
        The family name.
    speed:
        The speed law (None: the bench program alone, family ``bench``).
    bench:
        :class:`BenchProgram`.
    """

    def __init__(self, family: str, speed, bench: BenchProgram) -> None:
        self.family = family
        self.speed = speed
        self.bench = bench
        self.allowed = CHANNELS if speed is not None else BENCH_CHANNELS
        self.use_channels(self.allowed)

    def use_channels(self, channels: Sequence[str]) -> None:
        """Command ``channels`` (names of the drive's command channels), in this order."""
        channels = tuple(channels)
        unknown = [c for c in channels if c not in self.allowed]
        twice = sorted({c for c in channels if channels.count(c) > 1})
        if unknown or twice or not channels:
            raise ValueError(
                f'the {self.family} family commands {", ".join(self.allowed)}; '
                + (f'unknown channel(s) {", ".join(unknown)}; ' if unknown else '')
                + (f'named twice: {", ".join(twice)}; ' if twice else '')
                + ('no channel given' if not channels else '').rstrip('; '))
        self.channels = channels
        self._speed_on = 'dcm_voltage' in channels
        self._bench_on = any(c in BENCH_CHANNELS for c in channels)

    def reset(self) -> None:
        if self.speed is not None:
            self.speed.reset()
        self.bench.reset()

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        """One value per channel of :meth:`use_channels`, in that order."""
        values = {}
        if self._speed_on:
            values['dcm_voltage'] = self.speed.update(t, meas, ref)[0]
        if self._bench_on:
            values['pump'], values['brake_torque'] = self.bench.update(t, meas)
        return [values[c] for c in self.channels]

    def diagnostics(self) -> dict[str, float]:
        """The speed law's signals (s, e, u_eq, theta_norm, E_hat, ...) and the bench's
        (pump latch, brake torque, ...)."""
        out = {}
        if self._speed_on:
            out.update(self.speed.diagnostics())
        if self._bench_on:
            out.update(self.bench.diagnostics())
        return out


__all__ = ['AfsmcGains', 'CHANNELS', 'DriveController', 'FuzzyBasis', 'NominalDrive',
           'PidGains', 'RPM', 'SpeedAfsmc', 'SpeedDerivative', 'SpeedPid', 'SpeedSmc',
           'initial_consequents', 'reaching_fuzzy']
