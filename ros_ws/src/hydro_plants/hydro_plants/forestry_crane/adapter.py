"""The forestry crane behind the plant node (the plant adapter of its plug-in; the protocol is
described in :mod:`hydro_plants.machines`)."""
from __future__ import annotations

from typing import Any

from hydro_msgs_py.domain import Measurement
from hydro_msgs_py.interfaces import MachineInterface

from hydro_plants.loads import make_load
from hydro_plants.forestry_crane.interface import INTERFACE
from hydro_plants.forestry_crane.model import ForestryCrane
from hydro_plants.forestry_crane.params import load_crane_params
from hydro_plants.forestry_crane.sensors import CraneSensors


class CraneAdapter:
    """Forestry crane boom (seed 000) behind the plant node."""

    machine = 'forestry_crane'
    command_range = (-1.0, 1.0)
    neutral = 0.0

    def __init__(self, params_file: str | None, preset: str | None, control_period: float,
                 seed: int, load: Any = None, sensor_noise: bool = True):
        self.interface: MachineInterface = INTERFACE
        self.params = load_crane_params(params_file or None, preset or None)
        self.model = ForestryCrane(self.params, control_period=control_period)
        self.sensors = CraneSensors.from_params(self.params, seed=seed, noise=sensor_noise)
        self.load = make_load(load)
        self.model.reset()

    def reset(self, position: float) -> None:
        """At rest at ``position`` (rad), pressures in equilibrium (in-process runs)."""
        self.model.reset(position)

    def measure(self, stamp_ns: int) -> Measurement:
        state = self.model.states[0]
        q, pressures = self.sensors.measure(state, self.params.supply_pressure)
        force, torque = self.model.force_torque()
        return Measurement(stamp_ns=stamp_ns, position=[q], velocity=[], effort=[force],
                           pressures=pressures, torque=[torque])

    def step(self, t: float, command: list[float], elapsed: float | None = None) -> None:
        """Integrate one period (``elapsed`` s of wall time in realtime, else the period)."""
        tau = 0.0 if self.load is None else float(self.load(t, self.model.states)[0])
        self.model.step_one(command[0], tau, elapsed)

    def true_state(self) -> dict[str, float]:
        s = self.model.states[0]
        return {'position': float(s[0]), 'velocity': float(s[1]),
                'chamber_a_pressure': float(s[2]), 'chamber_b_pressure': float(s[3])}

    def finite(self) -> bool:
        import numpy as np
        return bool(np.all(np.isfinite(self.model.states)))


__all__ = ['CraneAdapter']
