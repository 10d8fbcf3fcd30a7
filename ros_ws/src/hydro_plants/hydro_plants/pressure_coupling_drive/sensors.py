"""Pressure-coupling drive sensors (seed 003, Sect. 4.1, Fig. 4a): the speed and torque
sensor on the PM2 shaft, pressure transducers on the HP and LP lines, and a flow meter on
PM2's HP port, all read through the bench's 12-bit A/D board (Advantech PCI-1711) [S]. Used
by in-process simulations and, later, by the plant adapter.

Each reading is the true value plus Gaussian white noise, clipped to the sensor's span and
quantised to the A/D's steps over it (2^bits steps over the span; 0 bits = exact). The spans
and noise levels are assumptions (the paper names the sensors, not their data). The
flywheel angle is not measured on the bench (no encoder) and is not read here.

The ``sensor_bias`` effect of the catalogue (:mod:`hydro_plants.pressure_coupling_drive.
effects`) adds its zero offsets to the true speed, shaft torque and HP pressure before the
noise and the A/D (read from the parameter vector ``p``; + 0.0 at neutral leaves the readings
bit for bit).
"""
from __future__ import annotations

import math

import numpy as np

from hydro_plants.pressure_coupling_drive import kernels as k
from hydro_plants.pressure_coupling_drive.params import DriveParams


class DriveSensors:
    """The bench's sensors: ``measure(state, p)`` -> readings by name (SI units)."""

    def __init__(self, params: DriveParams, seed: int = 0, noise: bool = True):
        self.bits = int(params.adc_bits)
        self.rng = np.random.default_rng(seed)
        self._buffer: list[float] = []
        self._next = 0
        self._out = np.empty(k.N_OUTPUTS)
        scale = 1.0 if noise else 0.0
        # name -> (low, high, noise std)
        self.channels = {
            'speed': (-params.speed_range, params.speed_range,
                      scale * params.speed_noise_std),
            'torque': (-params.torque_range, params.torque_range,
                       scale * params.torque_noise_std),
            'hp_pressure': (0.0, params.pressure_range, scale * params.pressure_noise_std),
            'lp_pressure': (0.0, params.pressure_range, scale * params.pressure_noise_std),
            'flow': (-params.flow_range, params.flow_range, scale * params.flow_noise_std),
        }

    #: standard normals drawn per refill of the noise buffer (the same stream as one draw per
    #: reading: numpy's Generator fills an array with its successive scalar draws)
    BLOCK = 4096

    def _normal(self) -> float:
        i = self._next
        if i >= len(self._buffer):
            self._buffer = self.rng.standard_normal(self.BLOCK).tolist()
            i = 0
        self._next = i + 1
        return self._buffer[i]

    def read(self, name: str, value: float) -> float:
        """The reading of channel ``name`` for the true ``value``: noise, span, A/D step."""
        lo, hi, std = self.channels[name]
        if std > 0.0:
            value = value + std * self._normal()
        value = min(hi, max(lo, value))
        if self.bits > 0:
            step = (hi - lo) / 2 ** self.bits
            value = lo + math.floor((value - lo) / step + 0.5) * step
        return value

    def measure(self, state: np.ndarray, p: np.ndarray) -> dict[str, float]:
        """Readings of one state with kernel parameter vector ``p``: shaft speed (rad/s),
        shaft torque Ta (N m), HP and LP pressures (Pa), PM2 flow q2 (m^3/s); the first three
        with the ``sensor_bias`` offsets of ``p``."""
        out = self._out
        k.output_vector(np.ascontiguousarray(state, dtype=np.float64), p, out)
        return {'speed': self.read('speed', out[k.OUT_SPEED] + p[k.E_BIAS_SPEED]),
                'torque': self.read('torque', out[k.OUT_TA] + p[k.E_BIAS_TORQUE]),
                'hp_pressure': self.read('hp_pressure', out[k.OUT_PS] + p[k.E_BIAS_PRESSURE]),
                'lp_pressure': self.read('lp_pressure', out[k.OUT_PR]),
                'flow': self.read('flow', out[k.OUT_Q2])}


__all__ = ['DriveSensors']
