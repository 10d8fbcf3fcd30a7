"""Model-based sliding-mode control of the forestry crane boom: the four families of seed 000.

La Hera & Ortiz Morales, "Model-Based Development of Control Systems for Forestry Cranes",
J. Control Sci. Eng. 2015 (seed 000), Sect. 3.3-4.3; labels (A..) of docs/models/forestry_crane.md.

The boom has relative degree three from the valve command u to the joint angle q:
q''' = f + gu u (A19), with f and gu from the model (A17)-(A19), computed by
:func:`hydro_plants.forestry_crane.model.control_terms` on the controller's **own nominal
parameter file** (never the plant's true parameters). With e = q - q_d (A20):

* ``smc1``   first-order SMC, s = e'' + 2 lam e' + lam^2 e (A21);
  u = gu^-1 (-f + q_d''' - 2 lam e'' - lam^2 e') - gu^-1 k sat(s / phi)   (A23)-(A24),
  the boundary layer phi replacing sgn (seed Sect. 4.2: chattering);
* ``smc1_sd`` the same with the state-dependent switching gain of (A25) (seed eq. (47)):
  u_s = -gu^-1 (k |s| + delta) sat(s / phi);
* ``smc2``   second-order SMC on the integral surface s = e'' + c2 e' + c1 e + c0 Int e (A26),
  c2 = l1 + l2 + l3, c1 = l1 l2 + l1 l3 + l2 l3, c0 = l1 l2 l3, with the super-twisting law
  u = gu^-1 (-f + q_d''' - c2 e'' - c1 e' - c0 e) - gu^-1 [al |s|^(1/2) sgn s + be Int sgn s]
  (A27)-(A28);
* ``smc2_sd`` the same with al -> al0 + al1 |s|, be -> be0 + be1 |s| (A29) (seed eq. (48)).

The signals q, q', q'' come from
:class:`hydro_controllers.forestry_crane.estimators.BoomStateEstimator` (Kalman filter driven
by the model acceleration, seed Sect. 4). Practical points:

* gu depends on the valve direction (K+ or K-): the law computes the required
  ``w = gu u`` first and divides by gu+ if w >= 0, by gu- otherwise (seed 000 eqs. (17)-(20));
  gu is floored at ``gu_min`` so a vanishing orifice pressure drop cannot blow up u;
* chamber B of the crane is regenerative: it is connected to tank through a hose whose time
  constant RB CB is about 0.13 ms, far below the control period, so its pressure is
  quasi-static. The measured pB, differentiated inside (A17) through (A12), would turn the
  transducer noise into a huge pB' (0.2 bar noise -> 1.6e8 Pa/s). The model terms are
  therefore evaluated with pB at its quasi-steady value (A12 with pB' = 0), the singular
  perturbation of the fast chamber (``quasi_steady_chamber_b``);
* the sign of the Coulomb friction in (A18) is taken per direction of motion with a smoothed
  signum (seed Sect. 4.3);
* u is clipped to [-1, 1]; the integral states (Int e, Int sgn s) stop integrating in the
  direction that deepens saturation (anti-windup) and are bounded.

The per-step path is plain floats and ``math``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hydro_msgs_py.domain import Measurement, Reference
from hydro_plants.forestry_crane import kernels as _k
from hydro_plants.forestry_crane.model import acceleration as _acceleration
from hydro_plants.forestry_crane.model import control_terms as _control_terms
from hydro_plants.forestry_crane.params import CraneParams
from hydro_controllers.base import PeriodClock, sat
from hydro_controllers.forestry_crane.estimators import BoomStateEstimator


class NominalCraneModel:
    """The model-based terms a crane controller uses, on its nominal parameters.

    Parameters
    ----------
    params:
        The controller's nominal :class:`CraneParams` (its own parameter file).
    friction_smoothing_speed:
        rad/s, v_eps of the smoothed signum of the friction model used by the controller
        (None: the parameter file's value). A wider one keeps estimator noise near zero speed
        from toggling the Coulomb term.
    quasi_steady_chamber_b:
        Evaluate (A17)-(A19) with pB at its quasi-steady value (see module doc).
    """

    def __init__(self, params: CraneParams, friction_smoothing_speed: float | None = None,
                 quasi_steady_chamber_b: bool = True) -> None:
        p = np.array(params.vector(), dtype=np.float64)
        if friction_smoothing_speed is not None:
            p[_k.VEPS] = float(friction_smoothing_speed)
        self.p = p
        self.params = params
        self.quasi_steady = bool(quasi_steady_chamber_b)
        self._ab = float(p[_k.AB])
        self._cil = float(p[_k.CIL])
        self._rb = float(p[_k.RB])
        self._pt = float(p[_k.PT])
        self._pvap = float(p[_k.PVAP])

    @property
    def resolution(self) -> float:
        """rad, encoder resolution of the nominal sensor set."""
        n = self.params.encoder_counts_per_rev
        return 2.0 * math.pi / n if n > 0 else 0.0

    def acceleration(self, q: float, qd: float, pa: float, pb: float) -> float:
        """Model joint acceleration (A1) from pressures, rad/s^2."""
        return float(_acceleration(self.p, q, qd, pa, pb))

    def chamber_b_quasi_steady(self, q: float, qd: float, pa: float) -> float:
        """pB with pB' = 0 in (A12): (AB J q' + Cil pA + pT / RB) / (Cil + 1 / RB), Pa,
        floored at the vapour floor."""
        _, jac, _ = _k.geometry(q, self.p)
        g = 1.0 / self._rb
        pb = (self._ab * jac * qd + self._cil * pa + self._pt * g) / (self._cil + g)
        return pb if pb > self._pvap else self._pvap

    def terms(self, q: float, qd: float, qdd: float, pa: float, pb: float
              ) -> tuple[float, float, float]:
        """(f, gu+, gu-) of q''' = f + gu u (A19), rad/s^3 and rad/s^3 per unit command.

        gu+ uses K+ (u >= 0), gu- uses K- (u < 0); either may be <= 0 when the orifice sees no
        pressure drop (the caller guards).
        """
        if self.quasi_steady:
            pb = self.chamber_b_quasi_steady(q, qd, pa)
        f, gp = _control_terms(self.p, q, qd, qdd, pa, pb, 1.0)
        gap = _k.valve_gain(1.0, pa, self.p)
        gam = _k.valve_gain(-1.0, pa, self.p)
        if gap > 1e-12:
            gm = gp * gam / gap
        else:
            _, gm = _control_terms(self.p, q, qd, qdd, pa, pb, -1.0)
        return float(f), float(gp), float(gm)


@dataclass
class SmcLimits:
    """Guards shared by the sliding-mode families."""

    gu_min: float = 50.0          # rad/s^3 per unit command, floor of gu (guard near gA = 0)
    output_limit: float = 1.0     # |u| <= output_limit
    integral_limit: float = 1.0   # rad s, bound on |Int e| (smc2 families)
    twisting_limit: float = 2000.0  # rad/s^3, bound on |Int be sgn s| (smc2 families)


class SlidingModeController:
    """Common machinery of the four families: estimation, model terms, direction-dependent
    division by gu, clipping and bookkeeping. Subclasses implement :meth:`law`.

    Parameters
    ----------
    model:
        :class:`NominalCraneModel` (nominal parameters).
    estimator:
        :class:`BoomStateEstimator` giving q, q', q''.
    limits:
        :class:`SmcLimits`.
    control_period:
        s.
    joint:
        Index of the controlled joint in measurement and reference lists.
    """

    family = 'smc'

    def __init__(self, model: NominalCraneModel, estimator: BoomStateEstimator,
                 limits: SmcLimits | None = None, control_period: float = 1e-3,
                 joint: int = 0) -> None:
        self.model = model
        self.estimator = estimator
        self.limits = limits or SmcLimits()
        self.clock = PeriodClock(control_period)
        self.joint = joint
        self.reset()

    def reset(self) -> None:
        """Forget estimator, integral states and diagnostics."""
        self.clock.reset()
        self.estimator.reset()
        self.s = 0.0
        self.switching = 0.0
        self.f = 0.0
        self.gu = 0.0
        self.u_raw = 0.0
        self.u = 0.0
        self._reset_law()

    def _reset_law(self) -> None:
        """Reset the law's own states (subclasses)."""

    def law(self, e: float, e1: float, e2: float, jerk_ff: float, dt: float) -> float:
        """Required w = gu u (rad/s^3) from the errors e, e', e'' and q_d''' - f; sets
        ``self.s`` and ``self.switching``."""
        raise NotImplementedError

    def after(self, e: float, dt: float, saturated_high: bool, saturated_low: bool) -> None:
        """Integral updates after the command is known (anti-windup); subclasses."""

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        """Valve command for time ``t``.

        Parameters
        ----------
        t:
            s.
        meas:
            Measurement with ``position[joint]`` (encoder, rad) and ``pressures``
            'chamber_a', 'chamber_b' (Pa).
        ref:
            Reference with position, velocity, acceleration and jerk of the joint.

        Returns
        -------
        list of float
            [u], |u| <= output_limit.
        """
        j = self.joint
        dt = self.clock.step(t)
        pr = meas.pressures
        try:
            pa = pr['chamber_a']
            pb = pr['chamber_b']
        except KeyError:
            raise ValueError(f'{self.family}: the measurement needs pressures chamber_a and '
                             f'chamber_b (Pa), got {sorted(pr)}') from None
        q, v, a = self.estimator.update(meas.position[j], pa, pb, dt)
        f, gp, gm = self.model.terms(q, v, a, pa, pb)
        e = q - ref.position[j]
        e1 = v - ref.velocity[j]
        e2 = a - ref.acceleration[j]
        w = self.law(e, e1, e2, ref.jerk[j] - f, dt)
        lim = self.limits
        g = gp if w >= 0.0 else gm
        if g < lim.gu_min:
            g = lim.gu_min
        u_raw = w / g
        top = lim.output_limit
        u = top if u_raw > top else -top if u_raw < -top else u_raw
        self.after(e, dt, u_raw > top, u_raw < -top)
        self.f = f
        self.gu = g
        self.u_raw = u_raw
        self.u = u
        return [u]

    def diagnostics(self) -> dict[str, float]:
        """Estimates (q_hat, qd_hat, qdd_hat, bias), s, switching term (rad/s^3), f, gu,
        unclipped command."""
        est = self.estimator
        return {'q_hat': est.position, 'qd_hat': est.velocity, 'qdd_hat': est.acceleration,
                'accel_bias': est.bias, 's': self.s, 'switching': self.switching, 'f': self.f,
                'gu': self.gu, 'u_raw': self.u_raw}


class FirstOrderSmc(SlidingModeController):
    """``smc1``: first-order SMC (A20)-(A24) with boundary layer, seed 000 eqs. (28)-(36).

    s = e'' + 2 lam e' + lam^2 e ;  gu u = -f + q_d''' - 2 lam e'' - lam^2 e' - k sat(s/phi).

    Parameters
    ----------
    lam:
        1/s, double pole of the sliding dynamics e'' + 2 lam e' + lam^2 e = 0 (A21).
    k:
        rad/s^3, switching gain, larger than the uncertainty of s' (A24).
    phi:
        rad/s^2, boundary-layer width of sat(s/phi) (phi -> 0: sgn).
    model, estimator, limits, control_period, joint:
        See :class:`SlidingModeController`.
    """

    family = 'smc1'

    def __init__(self, lam: float, k: float, phi: float, model: NominalCraneModel,
                 estimator: BoomStateEstimator, limits: SmcLimits | None = None,
                 control_period: float = 1e-3, joint: int = 0) -> None:
        self.lam = float(lam)
        self.k = float(k)
        self.phi = float(phi)
        super().__init__(model, estimator, limits, control_period, joint)

    def gain(self, s: float) -> float:
        """Switching gain (rad/s^3) at sliding variable s."""
        return self.k

    def law(self, e: float, e1: float, e2: float, jerk_ff: float, dt: float) -> float:
        lam = self.lam
        s = e2 + 2.0 * lam * e1 + lam * lam * e
        us = self.gain(s) * sat(s / self.phi)
        self.s = s
        self.switching = us
        return jerk_ff - 2.0 * lam * e2 - lam * lam * e1 - us


class StateDependentFirstOrderSmc(FirstOrderSmc):
    """``smc1_sd``: first-order SMC with the state-dependent switching gain (A25), seed 000
    Sect. 4.2 eq. (47): gu u_s = -(k |s| + delta) sat(s/phi).

    Parameters
    ----------
    lam:
        1/s, as in :class:`FirstOrderSmc`.
    k:
        1/s, gain of the part proportional to |s|.
    delta:
        rad/s^3, small constant switching gain that remains at s = 0.
    phi:
        rad/s^2, boundary layer of the switching function (small: close to sgn).
    model, estimator, limits, control_period, joint:
        See :class:`SlidingModeController`.
    """

    family = 'smc1_sd'

    def __init__(self, lam: float, k: float, delta: float, phi: float, model: NominalCraneModel,
                 estimator: BoomStateEstimator, limits: SmcLimits | None = None,
                 control_period: float = 1e-3, joint: int = 0) -> None:
        self.delta = float(delta)
        super().__init__(lam, k, phi, model, estimator, limits, control_period, joint)

    def gain(self, s: float) -> float:
        return self.k * abs(s) + self.delta


class SuperTwistingSmc(SlidingModeController):
    """``smc2``: second-order SMC (A26)-(A28), seed 000 eqs. (37)-(40) (ref. [45]).

    s = e'' + c2 e' + c1 e + c0 Int e, the factored surface (d/dt + l1)(d/dt + l2)(d/dt + l3)
    Int e; gu u = -f + q_d''' - c2 e'' - c1 e' - c0 e - al |s|^(1/2) sgn s - be Int sgn s
    (super-twisting). With |d/dt of the uncertainty of s'| <= L: be > L, al >= 1.5 sqrt(L).

    Parameters
    ----------
    l1, l2, l3:
        1/s, the roots of the surface.
    alpha:
        sqrt(rad)/s^2 (rad^0.5 s^-2), gain of |s|^(1/2) sgn s.
    beta:
        rad/s^4, gain of the integral of sgn s.
    model, estimator, limits, control_period, joint:
        See :class:`SlidingModeController`.
    """

    family = 'smc2'

    def __init__(self, l1: float, l2: float, l3: float, alpha: float, beta: float,
                 model: NominalCraneModel, estimator: BoomStateEstimator,
                 limits: SmcLimits | None = None, control_period: float = 1e-3,
                 joint: int = 0) -> None:
        self.c2 = l1 + l2 + l3
        self.c1 = l1 * l2 + l1 * l3 + l2 * l3
        self.c0 = l1 * l2 * l3
        self.alpha = float(alpha)
        self.beta = float(beta)
        super().__init__(model, estimator, limits, control_period, joint)

    def _reset_law(self) -> None:
        self.int_e = 0.0
        self.twist = 0.0
        self._sign = 0.0

    def gains(self, s: float) -> tuple[float, float]:
        """(alpha, beta) at sliding variable s."""
        return self.alpha, self.beta

    def law(self, e: float, e1: float, e2: float, jerk_ff: float, dt: float) -> float:
        c2, c1, c0 = self.c2, self.c1, self.c0
        s = e2 + c2 * e1 + c1 * e + c0 * self.int_e
        al, be = self.gains(s)
        sg = 1.0 if s > 0.0 else -1.0 if s < 0.0 else 0.0
        us = al * math.sqrt(abs(s)) * sg + self.twist
        self.s = s
        self.switching = us
        self._sign = be * sg
        return jerk_ff - c2 * e2 - c1 * e1 - c0 * e - us

    def after(self, e: float, dt: float, saturated_high: bool, saturated_low: bool) -> None:
        lim = self.limits
        # w decreases with Int e (through s) and with the twisting integral: while u is
        # clipped high, do not let either fall; while clipped low, do not let either rise.
        if not ((saturated_high and e < 0.0) or (saturated_low and e > 0.0)):
            z = self.int_e + e * dt
            b = lim.integral_limit
            self.int_e = b if z > b else -b if z < -b else z
        rate = self._sign
        if not ((saturated_high and rate < 0.0) or (saturated_low and rate > 0.0)):
            z = self.twist + rate * dt
            b = lim.twisting_limit
            self.twist = b if z > b else -b if z < -b else z

    def diagnostics(self) -> dict[str, float]:
        d = super().diagnostics()
        d['int_e'] = self.int_e
        d['twist'] = self.twist
        return d


class StateDependentSuperTwistingSmc(SuperTwistingSmc):
    """``smc2_sd``: second-order SMC with state-dependent gains (A29), seed 000 Sect. 4.2
    eq. (48): al = al0 + al1 |s|, be = be0 + be1 |s|.

    Parameters
    ----------
    l1, l2, l3:
        1/s, as in :class:`SuperTwistingSmc`.
    alpha0, alpha1:
        Gains of |s|^(1/2) sgn s: constant part and the part per unit |s|.
    beta0, beta1:
        Gains of Int sgn s: constant part (rad/s^4) and the part per unit |s| (1/s^2).
    model, estimator, limits, control_period, joint:
        See :class:`SlidingModeController`.
    """

    family = 'smc2_sd'

    def __init__(self, l1: float, l2: float, l3: float, alpha0: float, alpha1: float,
                 beta0: float, beta1: float, model: NominalCraneModel,
                 estimator: BoomStateEstimator, limits: SmcLimits | None = None,
                 control_period: float = 1e-3, joint: int = 0) -> None:
        self.alpha1 = float(alpha1)
        self.beta1 = float(beta1)
        super().__init__(l1, l2, l3, alpha0, beta0, model, estimator, limits, control_period,
                         joint)

    def gains(self, s: float) -> tuple[float, float]:
        a = abs(s)
        return self.alpha + self.alpha1 * a, self.beta + self.beta1 * a


__all__ = ['NominalCraneModel', 'SmcLimits', 'SlidingModeController', 'FirstOrderSmc',
           'StateDependentFirstOrderSmc', 'SuperTwistingSmc', 'StateDependentSuperTwistingSmc']
