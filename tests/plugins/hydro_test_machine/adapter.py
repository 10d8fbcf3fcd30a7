"""The test cylinder behind the plant node (a test fixture, not a model from the literature):
the plant adapter of the ``test_cylinder`` plug-in, with the protocol of the library's
adapters (``hydro_plants/<machine>/adapter.py``): ``measure``, ``step``, ``true_state``,
``finite`` and the attributes ``machine``, ``interface``, ``command_range``, ``neutral``,
``params``."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from hydro_msgs_py.domain import Measurement
from hydro_msgs_py.interfaces import MachineInterface

from hydro_test_machine import model as _model
from hydro_test_machine.interface import INTERFACE
from hydro_test_machine.params import CylinderParams, load_params


class CylinderSensors:
    """Encoder (position floored to ``encoder_resolution``) and a pressure transducer with
    Gaussian noise (``pressure_noise_std``, drawn from ``seed``); no velocity sensor."""

    def __init__(self, resolution: float, noise_std: float, seed: int, noise: bool = True):
        self.resolution = float(resolution)
        self.noise_std = float(noise_std) if noise else 0.0
        self.rng = np.random.default_rng(seed)

    def position(self, x: float) -> float:
        r = self.resolution
        return math.floor(x / r) * r if r > 0.0 else x

    def pressure(self, p: float) -> float:
        if self.noise_std <= 0.0:
            return p
        return p + self.noise_std * float(self.rng.standard_normal())


class TestCylinderAdapter:
    """A mass on a vertical single-acting cylinder (:mod:`hydro_test_machine`).

    The command is the valve opening u in [-1, 1] (> 0 fills the chamber from the supply);
    ``effort`` is the actuator force p A (N) of the true chamber pressure; the external load's
    value (:mod:`hydro_plants.loads`) is a force along the rod (N, + extends). The run starts
    at rest at the file's ``initial_position``, held by the sealed chamber.
    """

    __test__ = False            # not a pytest test class
    machine = 'test_cylinder'
    command_range = (-1.0, 1.0)
    neutral = 0.0

    def __init__(self, params_file: str | None, preset: str | None, control_period: float,
                 seed: int, load: Any = None, sensor_noise: bool = True,
                 params: CylinderParams | None = None):
        from hydro_plants.loads import make_load
        self.interface: MachineInterface = INTERFACE
        self.params = params if params is not None else load_params(params_file or None,
                                                                    preset or None)
        self.control_period = float(control_period)
        self.substeps = self.params.substeps
        self.vector = self.params.vector()
        self.sensors = CylinderSensors(self.params.encoder_resolution,
                                       self.params.pressure_noise_std, seed, sensor_noise)
        self.load = make_load(load)
        self.time = 0.0
        self.reset(self.params.initial_position)

    def reset(self, position: float) -> None:
        """At rest at ``position`` (m), held by the sealed chamber."""
        self.state = _model.rest_state(float(position), self.vector)
        self.states = self.state[None, :]           # (1, 3) view, what loads read

    def measure(self, stamp_ns: int) -> Measurement:
        x, _, p = self.state
        return Measurement(stamp_ns=stamp_ns, position=[self.sensors.position(float(x))],
                           velocity=[], effort=[float(p) * float(self.vector[_model.AREA])],
                           pressures={'chamber': self.sensors.pressure(float(p))})

    def step(self, t: float, command: list[float], elapsed: float | None = None) -> None:
        """Integrate one control period (``elapsed`` s of wall time in realtime, else the
        period) with ``command[0]`` held."""
        tau = 0.0 if self.load is None else float(self.load(t, self.states)[0])
        if elapsed is None:
            dt, nsub = self.control_period, self.substeps
        else:
            dt = float(elapsed)
            nsub = max(1, int(math.ceil(self.substeps * dt / self.control_period)))
        if dt > 0.0:
            _model.rk4_period(self.state, float(command[0]), tau, self.vector, dt, nsub)
            self.time += dt

    def true_state(self) -> dict[str, float]:
        x, v, p = self.state
        return {'position': float(x), 'velocity': float(v), 'chamber_pressure': float(p)}

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.state)))


__all__ = ['CylinderSensors', 'TestCylinderAdapter']
