"""Sensor models: what a machine's transducers report of its true state.

Used by the plant node and by in-process simulations alike, so a recording from the node and
an in-process run see the same quantisation and noise for the same seed.
"""
from __future__ import annotations

import math

import numpy as np

from hydro_plants.forestry_crane.kernels import READING as _READING


def quantise(value: float, resolution: float) -> float:
    """An incremental encoder's reading: the true value floored to whole counts."""
    if resolution <= 0:
        return value
    return math.floor(value / resolution) * resolution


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
        pre-sliding deflection, see :class:`hydro_plants.machines.PneumaticAdapter`)."""
        y = quantise(float(state[0]) + offset, self.resolution)
        return y, {'chamber_a': self.pressure(float(state[2])),
                   'chamber_b': self.pressure(float(state[3]))}
