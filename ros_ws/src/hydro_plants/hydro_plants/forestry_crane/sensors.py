"""Forestry crane sensors (seed 000 Sect. 4): used by the plant adapter and by in-process
simulations alike, so a recording from the node and an in-process run see the same
quantisation and noise for the same seed."""
from __future__ import annotations

import math

import numpy as np

from hydro_plants.forestry_crane.kernels import READING as _READING
from hydro_plants.sensors import quantise


class CraneSensors:
    """Forestry crane sensors (seed 000 Sect. 4): a 4000 pulse/rev joint encoder and
    pressure transducers on chambers A, B and supply with Gaussian noise, clipped to the
    transducer range. No velocity sensor: ``velocity`` is left empty, as on the crane (the
    controller estimates it)."""

    def __init__(self, counts_per_rev: float, pressure_noise_std: float,
                 pressure_range: tuple[float, float], seed: int = 0, noise: bool = True):
        self.resolution = 2 * math.pi / counts_per_rev if counts_per_rev > 0 else 0.0
        self.noise_std = pressure_noise_std if noise else 0.0
        self.lo, self.hi = pressure_range
        self.rng = np.random.default_rng(seed)

    @classmethod
    def from_params(cls, params, seed: int = 0, noise: bool = True) -> 'CraneSensors':
        return cls(params.encoder_counts_per_rev, params.pressure_noise_std,
                   params.pressure_range, seed=seed, noise=noise)

    def pressure(self, value: float) -> float:
        if self.noise_std > 0:
            value = value + self.noise_std * float(self.rng.standard_normal())
        return min(self.hi, max(self.lo, value))

    def measure(self, state, supply_pressure: float) -> tuple[float, dict[str, float]]:
        """(encoder angle rad, {'chamber_a', 'chamber_b', 'supply'} in Pa) of one state.

        The encoder quantises the model's position reading (``state[READING]``: the joint
        angle after the effects ``backlash`` and ``sensor_bias``, :mod:`hydro_plants.effects`)
        when the state carries it, else the joint angle ``state[0]``."""
        q = quantise(float(state[_READING] if len(state) > _READING else state[0]),
                     self.resolution)
        return q, {'chamber_a': self.pressure(float(state[2])),
                   'chamber_b': self.pressure(float(state[3])),
                   'supply': self.pressure(float(supply_pressure))}


__all__ = ['CraneSensors']
