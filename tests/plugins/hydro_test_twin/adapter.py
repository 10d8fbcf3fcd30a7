"""The twin behind the plant node (a test fixture, not a model from the literature): two
test cylinders (:mod:`hydro_test_machine`) stepped by the cylinder's own kernel, side by
side and independent, with the protocol of the library's adapters."""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from hydro_msgs_py.domain import Measurement
from hydro_msgs_py.interfaces import MachineInterface

from hydro_test_machine import model as _model
from hydro_test_machine.adapter import CylinderSensors
from hydro_test_twin.interface import INTERFACE
from hydro_test_twin.params import SIDES, TwinParams, load_params


class TestTwinAdapter:
    """Two masses on two vertical single-acting cylinders, one valve each.

    Joint j (``left``, ``right``) is driven by channel j (``left_valve``, ``right_valve``),
    u in [-1, 1]; ``effort`` and ``torque`` (both torque frames) are the actuator force
    p A (N) of each rod's true chamber pressure. Sensors per side as the test cylinder's:
    the left side's noise is drawn from ``seed``, the right side's from ``seed + 1``. The
    external load (:mod:`hydro_plants.loads`) acts on both rods alike (N, + extends).
    """

    __test__ = False            # not a pytest test class
    machine = 'test_twin'
    command_range = (-1.0, 1.0)
    neutral = 0.0

    def __init__(self, params_file: str | None, preset: str | None, control_period: float,
                 seed: int, load: Any = None, sensor_noise: bool = True,
                 params: TwinParams | None = None):
        from hydro_plants.loads import make_load
        self.interface: MachineInterface = INTERFACE
        self.params = params if params is not None else load_params(params_file or None,
                                                                    preset or None)
        self.control_period = float(control_period)
        self.vectors = [p.vector() for p in self.params.sides]
        self.substeps = [p.substeps for p in self.params.sides]
        self.sensors = [CylinderSensors(p.encoder_resolution, p.pressure_noise_std, seed + i,
                                        sensor_noise)
                        for i, p in enumerate(self.params.sides)]
        self.area = [float(v[_model.AREA]) for v in self.vectors]
        self.load = make_load(load)
        self.time = 0.0
        self.reset([p.initial_position for p in self.params.sides])

    def reset(self, position: float | Sequence[float]) -> None:
        """Both rods at rest at ``position`` (m; one value for both, or one per side)."""
        pos = [position] * 2 if isinstance(position, (int, float)) else list(position)
        self.states = np.stack([_model.rest_state(float(x), v)
                                for x, v in zip(pos, self.vectors)])     # (2, 3)

    def measure(self, stamp_ns: int) -> Measurement:
        s = self.states
        force = [float(s[i, 2]) * self.area[i] for i in range(2)]
        return Measurement(
            stamp_ns=stamp_ns,
            position=[self.sensors[i].position(float(s[i, 0])) for i in range(2)],
            velocity=[], effort=force,
            pressures={f'{side}_chamber': self.sensors[i].pressure(float(s[i, 2]))
                       for i, side in enumerate(SIDES)},
            torque=list(force))

    def step(self, t: float, command: list[float], elapsed: float | None = None) -> None:
        """Integrate one control period (``elapsed`` s of wall time in realtime, else the
        period) with ``command[j]`` held on side j."""
        tau = np.zeros(2) if self.load is None else self.load(t, self.states)
        dt = self.control_period if elapsed is None else float(elapsed)
        if dt <= 0.0:
            return
        for i in range(2):
            nsub = self.substeps[i] if elapsed is None else \
                max(1, int(math.ceil(self.substeps[i] * dt / self.control_period)))
            row = self.states[i]          # a view: the kernel integrates it in place
            _model.rk4_period(row, float(command[i]), float(tau[i]), self.vectors[i], dt,
                              nsub)
        self.time += dt

    def true_state(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for i, side in enumerate(SIDES):
            x, v, p = self.states[i]
            out.update({f'{side}_position': float(x), f'{side}_velocity': float(v),
                        f'{side}_chamber_pressure': float(p)})
        return out

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.states)))


__all__ = ['TestTwinAdapter']
