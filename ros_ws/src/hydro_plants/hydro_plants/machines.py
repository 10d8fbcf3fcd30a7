"""Machine adapters: everything the plant node needs of one machine, without ROS.

An adapter owns the model object, the sensors and the external load, and turns the model's
state into a :class:`~hydro_msgs_py.domain.Measurement`. The plant node (and the in-process
lockstep loop, :mod:`hydro_scenarios.inprocess`) is generic over adapters; a machine's adapter
lives in its plug-in (``hydro_plants/<machine>/adapter.py``), named by its entry point of
``hydro.machines`` (:mod:`hydro_msgs_py.plugins`).

What an adapter provides (constructor ``(params_file, preset, control_period, seed, load=None,
sensor_noise=True)``, ``params_file``/``preset`` empty or None for the packaged file as
written):

* ``machine`` (its id), ``interface`` (its :class:`~hydro_msgs_py.interfaces.MachineInterface`),
  ``command_range`` ``(low, high)`` of every command channel, ``neutral`` (the safe command),
  ``params`` (the parameter set) and ``model``;
* ``measure(stamp_ns) -> Measurement``: what the sensors report now (position per joint,
  effort per joint, pressures by the interface's names, torque per torque frame);
* ``step(t, command, elapsed=None)``: integrate one control period (``elapsed`` s of wall
  time in realtime) with ``command`` (one value per command channel) held;
* ``true_state() -> dict[str, float]`` (the model's state by name, for tests and in-process
  runs) and ``finite() -> bool``;
* optionally ``reset(position)``: at rest at ``position`` (in-process runs).
"""
from __future__ import annotations

from typing import Any

from hydro_msgs_py.plugins import machine as _machine, machine_names


def adapter_class(machine: str) -> Any:
    """The adapter class of the installed machine ``machine``."""
    return _machine(machine).adapter_class()


def make_adapter(machine: str, **kwargs: Any) -> Any:
    """A ready adapter of ``machine`` (a ValueError naming the installed machines when it is
    not one)."""
    return adapter_class(machine)(**kwargs)


__all__ = ['adapter_class', 'machine_names', 'make_adapter']
