"""Machine adapters: everything the plant node needs of one machine, without ROS.

An adapter owns the model object, the sensors and the external load, and turns the model's
state into a :class:`~hydro_msgs_py.domain.Measurement`. The plant node is generic over
adapters; adding a machine means adding an adapter here.
"""
from __future__ import annotations

from typing import Any

from hydro_msgs_py.domain import Measurement
from hydro_msgs_py.interfaces import MachineInterface, machine_interface

from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
from hydro_plants.loads import make_load
from hydro_plants.pneumatic_cylinder import PneumaticCylinder, load_pneumatic_params
from hydro_plants.sensors import CraneSensors, PneumaticSensors


class CraneAdapter:
    """Forestry crane boom (seed 000) behind the plant node."""

    machine = 'forestry_crane'
    command_range = (-1.0, 1.0)
    neutral = 0.0

    def __init__(self, params_file: str | None, preset: str | None, control_period: float,
                 seed: int, load: Any = None, sensor_noise: bool = True):
        self.interface: MachineInterface = machine_interface(self.machine)
        self.params = load_crane_params(params_file or None, preset or None)
        self.model = ForestryCrane(self.params, control_period=control_period)
        self.sensors = CraneSensors.from_params(self.params, seed=seed, noise=sensor_noise)
        self.load = make_load(load)
        self.model.reset()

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


class PneumaticAdapter:
    """Pneumatic rodless cylinder (seed 001) behind the plant node.

    The command is the valve voltage u (V, +-2.5); ``effort`` is the piston force
    pa Aa - pb Ab (N); the external load's value is a force along the slide (N). When the
    parameter file sets ``friction.test_to_test_std``, the run's friction factor is drawn from
    ``seed`` (one "test" of the paper's repetitions); ``seed`` also seeds the pressure noise.
    """

    machine = 'pneumatic_cylinder'
    neutral = 0.0

    def __init__(self, params_file: str | None, preset: str | None, control_period: float,
                 seed: int, load: Any = None, sensor_noise: bool = True, params: Any = None):
        self.interface: MachineInterface = machine_interface(self.machine)
        base = params if params is not None else load_pneumatic_params(params_file or None,
                                                                       preset or None)
        self.params = base.with_friction_factor(seed)
        self.model = PneumaticCylinder(self.params, control_period=control_period)
        umax = self.params.command_range
        self.command_range = (-umax, umax)
        self.sensors = PneumaticSensors.from_params(self.params, seed=seed, noise=sensor_noise)
        self.load = make_load(load)
        self.model.reset()

    def reset(self, position: float) -> None:
        """At rest at ``position`` (m), held by the valve (in-process runs start here)."""
        self.model.reset(position)

    def measure(self, stamp_ns: int) -> Measurement:
        y, pressures = self.sensors.measure(self.model.states[0])
        return Measurement(stamp_ns=stamp_ns, position=[y], velocity=[],
                           effort=[self.model.piston_force()], pressures=pressures)

    def step(self, t: float, command: list[float], elapsed: float | None = None) -> None:
        """Integrate one period (``elapsed`` s of wall time in realtime, else the period)."""
        f = 0.0 if self.load is None else float(self.load(t, self.model.states)[0])
        self.model.step_one(command[0], f, elapsed)

    def true_state(self) -> dict[str, float]:
        s = self.model.states[0]
        return {'position': float(s[0]), 'velocity': float(s[1]),
                'chamber_a_pressure': float(s[2]), 'chamber_b_pressure': float(s[3])}

    def finite(self) -> bool:
        import numpy as np
        return bool(np.all(np.isfinite(self.model.states)))


ADAPTERS = {'forestry_crane': CraneAdapter, 'pneumatic_cylinder': PneumaticAdapter}


def make_adapter(machine: str, **kwargs) -> CraneAdapter | PneumaticAdapter:
    if machine not in ADAPTERS:
        raise ValueError(f'unknown machine {machine!r}; known: {sorted(ADAPTERS)}')
    return ADAPTERS[machine](**kwargs)
