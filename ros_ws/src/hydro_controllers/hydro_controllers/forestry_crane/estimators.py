"""State estimation for the controllers: joint angle, rate and acceleration from a quantised
encoder and the chamber pressures.

The forestry crane measures only the joint angle (incremental encoder, 4000 pulses/rev =
1.57 mrad) and the chamber pressures; at 1 kHz one encoder count in a backward difference is
1.57 rad/s, so the rate and acceleration the sliding-mode laws need must be estimated. Seed
000 (La Hera & Ortiz Morales 2015, Sect. 4 / 4.1.1) estimates q' and q'' by Kalman
filtering; this module does the same with a discrete Kalman filter on the kinematic chain

    q_{k+1} = q_k + T v_k + T^2/2 (a_k + d_k)
    v_{k+1} = v_k + T (a_k + d_k)
    d_{k+1} = d_k + w_d,k

whose input ``a_k`` is the model-based joint acceleration computed from the measured
pressures, (A1) (seed 000 eq. (1)): a = (J(q) (pA AA - pB AB) - G(q) - Ff(q')) / M (function
:func:`hydro_plants.forestry_crane.model.acceleration` on the controller's *nominal*
parameters). Pressure noise is small (0.2 bar gives about 0.03 rad/s^2), so this input is far
better than anything differentiated from the encoder. The third state ``d`` is an
unmodelled-acceleration (bias) state, a random walk: it absorbs what the nominal model gets
wrong (a different payload, outer-boom angle or telescope change G and M; friction), so the
rate estimate stays unbiased when the plant is not the nominal one. Estimates:
q_hat, q'_hat = v, q''_hat = a_k + d.

The encoder reading is floored to whole counts, so half a count is added before it enters
the filter (mid-point of the count) and the measurement noise variance is the uniform
quantisation variance res^2 / 12.

The hot path is plain float arithmetic (3x3 symmetric covariance written out), no numpy.
"""
from __future__ import annotations

import math
from typing import Callable


class KinematicKalmanFilter:
    """Discrete Kalman filter on [q, q', d] with a known acceleration input (see module doc).

    Parameters
    ----------
    period:
        s, nominal sampling period T.
    measurement_std:
        Standard deviation of the position measurement noise (rad); for an encoder of
        resolution ``res`` use ``res / sqrt(12)``.
    acceleration_noise:
        rad/s^2, standard deviation of the error of the acceleration input over one period
        (white, piecewise constant over the period).
    bias_noise:
        rad/s^2/sqrt(s), random-walk intensity of the unmodelled-acceleration state d; 0
        disables the bias state's motion (d stays at its initial value 0).
    initial_velocity_std:
        rad/s, initial uncertainty of q' (the filter starts with q' = 0).
    initial_bias_std:
        rad/s^2, initial uncertainty of d.
    """

    def __init__(self, period: float, measurement_std: float, acceleration_noise: float,
                 bias_noise: float, initial_velocity_std: float = 0.02,
                 initial_bias_std: float = 0.5) -> None:
        if not period > 0 or not measurement_std > 0:
            raise ValueError('period and measurement_std must be > 0')
        self.period = float(period)
        self.r = float(measurement_std) ** 2
        self.qa = float(acceleration_noise) ** 2
        self.qd = float(bias_noise) ** 2
        self.v0 = float(initial_velocity_std) ** 2
        self.d0 = float(initial_bias_std) ** 2
        self.reset()

    def reset(self) -> None:
        """Forget the state; the next :meth:`update` initialises from its measurement."""
        self.initialised = False
        self.q = self.v = self.d = 0.0
        self.p00 = self.p01 = self.p02 = self.p11 = self.p12 = self.p22 = 0.0
        self.innovation = 0.0

    def initialise(self, position: float, velocity: float = 0.0) -> None:
        """Start at ``position`` (rad) and ``velocity`` (rad/s) with the initial covariance."""
        self.q = float(position)
        self.v = float(velocity)
        self.d = 0.0
        self.p00, self.p01, self.p02 = self.r, 0.0, 0.0
        self.p11, self.p12, self.p22 = self.v0, 0.0, self.d0
        self.initialised = True

    def predict(self, acceleration: float, dt: float) -> None:
        """Time update over ``dt`` with the acceleration input held over the interval."""
        T = dt
        h = 0.5 * T * T
        acc = acceleration + self.d
        self.q += T * self.v + h * acc
        self.v += T * acc
        p00, p01, p02, p11, p12, p22 = (self.p00, self.p01, self.p02, self.p11, self.p12,
                                        self.p22)
        # F P F^T, F = [[1, T, h], [0, 1, T], [0, 0, 1]]
        a0 = p00 + T * p01 + h * p02
        a1 = p01 + T * p11 + h * p12
        a2 = p02 + T * p12 + h * p22
        b1 = p11 + T * p12
        b2 = p12 + T * p22
        qa = self.qa
        self.p00 = a0 + T * a1 + h * a2 + h * h * qa
        self.p01 = a1 + T * a2 + h * T * qa
        self.p02 = a2
        self.p11 = b1 + T * b2 + T * T * qa
        self.p12 = b2
        self.p22 = p22 + self.qd * T

    def correct(self, position: float) -> None:
        """Measurement update with a position measurement (rad)."""
        nu = position - self.q
        s = self.p00 + self.r
        k0 = self.p00 / s
        k1 = self.p01 / s
        k2 = self.p02 / s
        self.q += k0 * nu
        self.v += k1 * nu
        self.d += k2 * nu
        p00, p01, p02 = self.p00, self.p01, self.p02
        self.p00 = p00 - k0 * p00
        self.p01 = p01 - k0 * p01
        self.p02 = p02 - k0 * p02
        self.p11 -= k1 * p01
        self.p12 -= k1 * p02
        self.p22 -= k2 * p02
        self.innovation = nu

    @property
    def velocity_std(self) -> float:
        """rad/s, the filter's own standard deviation of q'."""
        return math.sqrt(max(self.p11, 0.0))


# acceleration model: (q, q', pA, pB) -> q'' (rad/s^2)
AccelerationModel = Callable[[float, float, float, float], float]


class BoomStateEstimator:
    """q, q', q'' of a hydraulic boom from a quantised encoder and chamber pressures: the
    :class:`KinematicKalmanFilter` driven by a model-based acceleration (module doc; seed 000
    Sect. 4).

    Parameters
    ----------
    acceleration_model:
        (q, q', pA, pB) -> q'' of the *nominal* model, e.g. ``lambda q, v, pa, pb:
        acceleration(p_nominal, q, v, pa, pb)``.
    period:
        s, control period.
    resolution:
        rad, encoder resolution (2 pi / counts per rev); the reading is taken as floored to
        whole counts, half a count is added.
    acceleration_noise, bias_noise, initial_velocity_std, initial_bias_std:
        See :class:`KinematicKalmanFilter`.
    floored:
        True if the encoder reading is floored to counts (then half a count is added).
    """

    def __init__(self, acceleration_model: AccelerationModel, period: float, resolution: float,
                 acceleration_noise: float = 0.3, bias_noise: float = 2.0,
                 initial_velocity_std: float = 0.02, initial_bias_std: float = 0.5,
                 floored: bool = True) -> None:
        self.model = acceleration_model
        self.period = float(period)
        self.offset = 0.5 * resolution if floored else 0.0
        std = resolution / math.sqrt(12.0) if resolution > 0 else 1e-5
        self.kf = KinematicKalmanFilter(period, std, acceleration_noise, bias_noise,
                                        initial_velocity_std, initial_bias_std)
        self.reset()

    def reset(self) -> None:
        """Forget the state (the next update initialises from its measurement)."""
        self.kf.reset()
        self.a_in = 0.0
        self.position = self.velocity = self.acceleration = 0.0

    def update(self, encoder: float, pa: float, pb: float, dt: float | None = None
               ) -> tuple[float, float, float]:
        """Take one period's measurements; return the estimates (q, q', q'') at their time.

        Parameters
        ----------
        encoder:
            rad, encoder reading.
        pa, pb:
            Pa, measured chamber pressures.
        dt:
            s since the previous update (default: the period).

        Returns
        -------
        tuple of float
            (q rad, q' rad/s, q'' rad/s^2).
        """
        kf = self.kf
        y = encoder + self.offset
        if not kf.initialised:
            kf.initialise(y)
        else:
            kf.predict(self.a_in, self.period if dt is None else dt)
            kf.correct(y)
        a = self.model(kf.q, kf.v, pa, pb)
        self.a_in = a
        self.position = kf.q
        self.velocity = kf.v
        self.acceleration = a + kf.d
        return self.position, self.velocity, self.acceleration

    @property
    def bias(self) -> float:
        """rad/s^2, the estimated unmodelled acceleration d."""
        return self.kf.d


__all__ = ['KinematicKalmanFilter', 'BoomStateEstimator', 'AccelerationModel']
