"""The pressure-coupling drive behind the plant node (the plant adapter of its plug-in; the
protocol is described in :mod:`hydro_plants.machines`). Seed 003, Ahn, Ho & Do 2011."""
from __future__ import annotations

from typing import Any

import numpy as np

from hydro_msgs_py.domain import Measurement
from hydro_msgs_py.interfaces import MachineInterface

from hydro_plants.loads import make_load
from hydro_plants.pressure_coupling_drive.interface import INTERFACE
from hydro_plants.pressure_coupling_drive.model import PressureCouplingDrive
from hydro_plants.pressure_coupling_drive.params import load_drive_params
from hydro_plants.pressure_coupling_drive.sensors import DriveSensors

#: the brake's range (N m), the command channel ``brake_torque`` [A: the paper's tests use
#: 20 and 50 N m]
BRAKE_MAX = 200.0


def pump_command(value: float) -> float:
    """The pump channel's value as the model's command: -1 (the pump's pressure switch) below
    -0.5, 1 (on) above 0.5, else 0 (off)."""
    return -1.0 if value < -0.5 else (1.0 if value > 0.5 else 0.0)


class DriveAdapter:
    """Hydraulic pressure-coupling drive (seed 003) behind the plant node.

    Commands, one value per channel of the interface (``dcm_voltage``, ``pump``,
    ``brake_torque``): the DCM voltage (V; clipped to the parameter file's
    ``dcm.command_range``), the pump P1 command (:func:`pump_command`: -1 lets the plant's own
    pressure switch run the pump between ``pump.on_pressure`` and ``pump.off_pressure``, 0
    off, 1 on) and the brake torque (N m, clipped to 0..:data:`BRAKE_MAX`, a magnitude
    opposing the rotation). The plant node's supervisor clamps every channel to one common
    range (:attr:`command_range`, the widest: +-200); the per-channel ranges are applied here.
    Neutral (watchdog, start-up) is 0 on every channel: PM2 at zero displacement, P1 off,
    brake released -- the flywheel coasts down on its friction, the accumulator holds.

    The external load of the plant node (``load``, :mod:`hydro_plants.loads`) is a signed
    torque on the shaft (N m along +w), beside the brake.

    Measurement: the shaft angle (the model's, noise-free: the bench has no encoder), the
    speed sensor (rad/s), the torque sensor (shaft torque Ta, N m; as effort and as the
    joint torque) and the HP/LP pressure transducers (gauge, Pa), through
    :class:`~hydro_plants.pressure_coupling_drive.sensors.DriveSensors` (noise seeded by
    ``seed``, 12-bit A/D).
    """

    machine = 'pressure_coupling_drive'
    neutral = 0.0

    def __init__(self, params_file: str | None, preset: str | None, control_period: float,
                 seed: int, load: Any = None, sensor_noise: bool = True, params: Any = None):
        if preset:
            raise ValueError(f'the pressure-coupling drive has no presets (got {preset!r}); '
                             'give a parameter file')
        self.interface: MachineInterface = INTERFACE
        self.params = params if params is not None else load_drive_params(params_file or None)
        self.model = PressureCouplingDrive(self.params, control_period=control_period)
        self.umax = float(self.params.command_range)
        self.command_range = (-BRAKE_MAX, BRAKE_MAX)
        self.sensors = DriveSensors(self.params, seed=seed, noise=sensor_noise)
        self.load = make_load(load)
        self.model.reset()

    def reset(self, position: float = 0.0) -> None:
        """At rest, the shaft at angle ``position`` (rad), the accumulator at the file's
        initial pressure."""
        self.model.reset()
        self.model.states[0, 0] = float(position)

    def measure(self, stamp_ns: int) -> Measurement:
        s = self.model.states[0]
        r = self.sensors.measure(s, self.model.vector[0])
        return Measurement(stamp_ns=stamp_ns, position=[float(s[0])], velocity=[r['speed']],
                           effort=[r['torque']],
                           pressures={'hp': r['hp_pressure'], 'lp': r['lp_pressure']},
                           torque=[r['torque']])

    def channels(self, command: list[float]) -> tuple[float, float, float]:
        """(u V, pump command, brake N m) of a command as the model takes them."""
        u = min(self.umax, max(-self.umax, float(command[0])))
        pump = pump_command(float(command[1])) if len(command) > 1 else 0.0
        brake = min(BRAKE_MAX, max(0.0, float(command[2]))) if len(command) > 2 else 0.0
        return u, pump, brake

    def step(self, t: float, command: list[float], elapsed: float | None = None) -> None:
        """Integrate one period (``elapsed`` s of wall time in realtime, else the period)."""
        u, pump, brake = self.channels(command)
        tau = 0.0 if self.load is None else float(self.load(t, self.model.states)[0])
        self.model.step_one(u, pump, brake, tau, elapsed)

    def true_state(self) -> dict[str, float]:
        out = self.model.outputs()
        keys = ('speed', 'angle', 'displacement_ratio', 'hp_pressure', 'shaft_torque',
                'pump_on', 'stored_energy', 'energy_pump', 'energy_drawn', 'energy_recovered',
                'energy_relief')
        return {k: float(out[k][0]) for k in keys}

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.model.states)))



def load_params(path: str | None = None, preset: str | None = None):
    """The plug-in's parameter loader, ``(path | None, preset | None)``: the drive's file
    (the packaged one when ``path`` is empty); the drive has no presets."""
    if preset:
        raise ValueError(f'the pressure-coupling drive has no presets (got {preset!r})')
    return load_drive_params(path or None)


__all__ = ['BRAKE_MAX', 'DriveAdapter', 'load_params', 'pump_command']
