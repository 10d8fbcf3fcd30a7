"""PID on the joint angle: the model-free baseline the sliding-mode families are compared with.

    e = q_d - q_meas                            (rad; positive error -> positive command)
    u = Kp e + Ki Int e + D ,  D = Kd s / (1 + Tf s) e   (filtered derivative)
    u_out = clip(u, -u_max, u_max)

The derivative is the error's backward difference through a first-order low-pass (time
constant Tf), discretised by backward Euler: D_k = (Tf D_{k-1} + Kd (e_k - e_{k-1})) /
(Tf + T). With a 1.57 mrad encoder at 1 kHz an unfiltered difference is useless, so Tf must
be several periods. Anti-windup by conditional integration: while the output is clipped the
integrator only integrates errors that drive the output back into range, and it is bounded by
``integral_limit`` (rad s).
"""
from __future__ import annotations

from dataclasses import dataclass

from hydro_msgs_py.domain import Measurement, Reference
from hydro_controllers.base import PeriodClock


@dataclass
class PidGains:
    """PID gains on the joint angle."""

    kp: float = 5.0               # 1/rad, proportional gain (valve command per rad of error)
    ki: float = 2.0               # 1/(rad s), integral gain
    kd: float = 0.2               # s/rad, derivative gain
    derivative_filter: float = 0.02   # s, Tf of the derivative low-pass
    integral_limit: float = 0.5   # rad s, bound on |Int e|
    output_limit: float = 1.0     # command clip |u| <= output_limit (<= 1)


class PidController:
    """PID on one joint angle (see module doc).

    Parameters
    ----------
    gains:
        :class:`PidGains`.
    control_period:
        s, nominal period (used when update times are not usable).
    joint:
        Index of the controlled joint in the measurement and reference lists.
    """

    family = 'pid'

    def __init__(self, gains: PidGains, control_period: float = 1e-3, joint: int = 0) -> None:
        self.gains = gains
        self.joint = joint
        self.clock = PeriodClock(control_period)
        self.reset()

    def reset(self) -> None:
        """Zero the integrator and the derivative filter."""
        self.clock.reset()
        self.integral = 0.0
        self.derivative = 0.0
        self.e_prev: float | None = None
        self.error = 0.0
        self.u_raw = 0.0
        self.u = 0.0

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        """Valve command for time ``t``.

        Parameters
        ----------
        t:
            s.
        meas:
            Measurement; ``position[joint]`` is used.
        ref:
            Reference; ``position[joint]`` is used.

        Returns
        -------
        list of float
            [u] with |u| <= output_limit.
        """
        g = self.gains
        j = self.joint
        dt = self.clock.step(t)
        e = ref.position[j] - meas.position[j]
        if self.e_prev is None:
            self.e_prev = e
        self.derivative = (g.derivative_filter * self.derivative + g.kd * (e - self.e_prev)) \
            / (g.derivative_filter + dt)
        self.e_prev = e
        u_raw = g.kp * e + g.ki * self.integral + self.derivative
        lim = g.output_limit
        if not ((u_raw >= lim and e > 0.0) or (u_raw <= -lim and e < 0.0)):
            z = self.integral + e * dt
            self.integral = g.integral_limit if z > g.integral_limit else \
                -g.integral_limit if z < -g.integral_limit else z
        u = lim if u_raw > lim else -lim if u_raw < -lim else u_raw
        self.error = e
        self.u_raw = u_raw
        self.u = u
        return [u]

    def diagnostics(self) -> dict[str, float]:
        """Error (rad), integral state (rad s), derivative term, unclipped command."""
        return {'error': self.error, 'integral': self.integral, 'derivative': self.derivative,
                'u_raw': self.u_raw}


__all__ = ['PidGains', 'PidController']
