"""Pneumatic cylinder sensors (seed 001 Sect. II): used by the plant adapter and by in-process
simulations alike."""
from __future__ import annotations

import numpy as np

from hydro_plants.sensors import quantise


class PneumaticSensors:
    """Pneumatic cylinder sensors (seed 001 Sect. II): a linear incremental encoder of 0.01 mm
    resolution (quantised) and two pressure sensors (Omega PX139-100D4V) on chambers A and B
    with Gaussian noise, clipped to the transducer range (absolute Pa). No velocity sensor:
    the controllers difference the encoder backwards, as the paper does."""

    def __init__(self, resolution: float, pressure_noise_std: float,
                 pressure_range: tuple[float, float], seed: int = 0, noise: bool = True):
        self.resolution = float(resolution)
        self.noise_std = pressure_noise_std if noise else 0.0
        self.lo, self.hi = pressure_range
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_params(cls, params, seed: int = 0, noise: bool = True) -> 'PneumaticSensors':
        return cls(params.encoder_resolution, params.pressure_noise_std, params.pressure_range,
                   seed=seed, noise=noise)

    def pressure(self, value: float) -> float:
        if self.noise_std > 0:
            value = value + self.noise_std * float(self.rng.standard_normal())
        return min(self.hi, max(self.lo, value))

    def measure(self, state, offset: float = 0.0) -> tuple[float, dict[str, float]]:
        """(encoder position m, {'chamber_a', 'chamber_b'} in Pa abs) of one state; ``offset``
        (m) is where the encoded payload sits relative to the state's position (the slide's
        pre-sliding deflection, see
        :class:`hydro_plants.pneumatic_cylinder.adapter.PneumaticAdapter`)."""
        y = quantise(float(state[0]) + offset, self.resolution)
        return y, {'chamber_a': self.pressure(float(state[2])),
                   'chamber_b': self.pressure(float(state[3]))}


__all__ = ['PneumaticSensors']
