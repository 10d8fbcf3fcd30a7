"""In-process closed loop: plant, sensors, controller and trajectory composed without ROS.

It follows the plant node's lockstep protocol exactly: at t_k the sensors measure the plant
state, the reference is sampled at t_k, the controller computes the command answering that
stamp, and the plant integrates [t_k, t_k+1) with the command held (zero-order hold). The same
objects run in the ROS graph, so tuning sweeps and table reproductions here are what the
nodes would do.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from hydro_msgs_py.domain import Measurement, Reference
from hydro_plants.forestry_crane import ForestryCrane
from hydro_plants.sensors import CraneSensors
from hydro_controllers.base import Controller
from hydro_controllers.trajectories import Trajectory

# (t s, plant states (B, 4)) -> joint torque (N m), as ForestryCrane.simulate takes it
LoadFunction = Callable[[float, np.ndarray], object]


def run_closed_loop(plant: ForestryCrane, sensors: CraneSensors, controller: Controller,
                    trajectory: Trajectory, duration: float, control_period: float = 1e-3,
                    load: Optional[LoadFunction] = None, initial_position: float | None = None,
                    reset: bool = True, diagnostics: bool = True) -> dict[str, np.ndarray]:
    """Run ``controller`` against ``plant`` on ``trajectory`` for ``duration`` seconds.

    Parameters
    ----------
    plant:
        A single (batch 1) :class:`ForestryCrane`; its ``control_period`` should equal
        ``control_period``.
    sensors:
        :class:`CraneSensors` (encoder quantisation, pressure noise).
    controller:
        Any :class:`~hydro_controllers.base.Controller`; it is reset first when ``reset``.
    trajectory:
        Reference; ``sample(t)`` for the first joint.
    duration:
        s; ``round(duration / control_period)`` periods are run.
    control_period:
        s.
    load:
        Optional external joint torque ``load(t, states) -> N m``, evaluated at t_k and held
        over the period (the plant node's load interface).
    initial_position:
        rad; the plant is put at rest there when ``reset`` (default: the trajectory start).
    reset:
        Reset plant (at rest at ``initial_position``) and controller before the run.
    diagnostics:
        Record the controller's ``diagnostics()`` (if it has them) as ``diag_<name>``.

    Returns
    -------
    dict of numpy arrays, one entry per period k (at t_k):
        ``t``; true ``q``, ``qd``, ``pA``, ``pB`` (rad, rad/s, Pa); measured ``q_meas``,
        ``pA_meas``, ``pB_meas``; reference ``ref``, ``ref_vel``, ``ref_acc``, ``ref_jerk``;
        command ``u`` applied over [t_k, t_k+1); ``tau_ext`` (N m); ``error`` = q - ref;
        plus ``diag_*`` arrays.
    """
    if plant.batch != 1:
        raise ValueError(f'run_closed_loop needs a single plant, got a batch of {plant.batch}')
    n = int(round(duration / control_period))
    if n <= 0:
        raise ValueError(f'duration {duration} s is shorter than one control period')
    if reset:
        plant.reset(trajectory.start if initial_position is None else initial_position)
        controller.reset()
    supply = float(plant.param('supply_pressure')[0])
    cols = {name: np.empty(n) for name in (
        't', 'q', 'qd', 'pA', 'pB', 'q_meas', 'pA_meas', 'pB_meas', 'ref', 'ref_vel',
        'ref_acc', 'ref_jerk', 'u', 'tau_ext')}
    diag_fn = getattr(controller, 'diagnostics', None) if diagnostics else None
    diag: dict[str, list[float]] = {}
    t0 = plant.time if not reset else 0.0
    states = plant.states
    for k in range(n):
        t = t0 + k * control_period
        x = states[0]
        q_meas, pressures = sensors.measure(x, supply)
        stamp = int(round(t * 1e9))
        meas = Measurement(stamp_ns=stamp, position=[q_meas], pressures=pressures)
        pos, vel, acc, jerk = trajectory.sample(t)
        ref = Reference(stamp_ns=stamp, position=[pos], velocity=[vel], acceleration=[acc],
                        jerk=[jerk])
        u = float(controller.update(t, meas, ref)[0])
        tau = float(np.asarray(load(t, states)).reshape(-1)[0]) if load is not None else 0.0
        cols['t'][k] = t
        cols['q'][k] = x[0]
        cols['qd'][k] = x[1]
        cols['pA'][k] = x[2]
        cols['pB'][k] = x[3]
        cols['q_meas'][k] = q_meas
        cols['pA_meas'][k] = pressures['chamber_a']
        cols['pB_meas'][k] = pressures['chamber_b']
        cols['ref'][k] = pos
        cols['ref_vel'][k] = vel
        cols['ref_acc'][k] = acc
        cols['ref_jerk'][k] = jerk
        cols['u'][k] = u
        cols['tau_ext'][k] = tau
        if diag_fn is not None:
            for key, value in diag_fn().items():
                diag.setdefault(key, []).append(value)
        states = plant.step(u, tau)
    cols['u'] = np.clip(cols['u'], -1.0, 1.0)
    cols['error'] = cols['q'] - cols['ref']
    for key, values in diag.items():
        if len(values) == n:
            cols['diag_' + key] = np.asarray(values, dtype=float)
    return cols


__all__ = ['run_closed_loop', 'LoadFunction']
