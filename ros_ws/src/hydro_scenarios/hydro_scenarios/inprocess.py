"""The lockstep node graph composed in one process: machine adapter, reference, controller.

For batch work (tuning sweeps, table reproductions) a scenario runs the very objects the nodes
run, in the order the lockstep protocol runs them, without DDS:

* plant node: at period k, t_k = k h (integer nanoseconds), ``adapter.measure(t_k)``; after
  the command, ``CommandSupervisor.command_for_period`` (clamp, reject, watchdog) and
  ``adapter.step(t_k, command)``;
* reference node: the trajectory sampled at t_k and t_k + h; the controller node reads the
  jerk from that two-point message as (a(t_k + h) - a(t_k)) / h
  (:func:`hydro_msgs_py.convert.reference_from_points`), so the same is done here;
* controller node: ``controller.update(t_k, measurement, reference)``; a failing or non-finite
  law answers neutral.

With the same parameter file, seed, trajectory and controller file, a run here and a lockstep
run of the node graph give the same samples (tests/pneumatic_cylinder/test_pneumatic_graph.py
checks it). This is the one in-process loop of every machine.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from hydro_msgs_py.domain import Reference
from hydro_plants.supervision import CommandSupervisor

NS = 1_000_000_000


def preview_reference(trajectory: Any, stamp_ns: int, preview_ns: int) -> Reference:
    """The reference the controller node builds from the reference node's two-point message
    for ``stamp_ns``: position, velocity and acceleration at the stamp, jerk as the difference
    of the accelerations one period later over the period (hydro_msgs_py.convert)."""
    pos, vel, acc, _ = trajectory.sample_joints(stamp_ns / NS)
    acc1 = trajectory.sample_joints((stamp_ns + preview_ns) / NS)[2]
    h = preview_ns / NS
    return Reference(stamp_ns=stamp_ns, position=pos, velocity=vel, acceleration=acc,
                     jerk=[(a1 - a0) / h for a0, a1 in zip(acc, acc1)])


def run_lockstep(adapter: Any, controller: Any, trajectory: Any, duration: float,
                 control_rate: float, watchdog_periods: int = 10,
                 diagnostics: bool = False,
                 initial_position: float | None = None) -> dict[str, np.ndarray]:
    """Run ``controller`` against ``adapter`` on ``trajectory`` as the lockstep graph would.

    Parameters
    ----------
    adapter:
        A machine adapter of :mod:`hydro_plants.machines` (freshly made: its state is where
        the plant node would start).
    controller:
        A controller of :mod:`hydro_controllers.registry` (reset first), commanding every
        channel; or a list of ``(controller, channels)`` pairs, one per controller node of a
        machine commanded by several (one per hoist): each commands the channels named (by
        the interface's command names; a law with ``use_channels`` is told them first, as the
        controller node does), and the period's command is merged channel by channel, as
        the plant node merges the messages of a stamp. A failing or non-finite law, or one
        giving another number of values, answers neutral on its channels.
    trajectory:
        The reference node's trajectory.
    duration:
        s of simulated time; ``round(duration * control_rate)`` periods, as the plant node.
    control_rate:
        Hz.
    watchdog_periods:
        As the plant node's parameter.
    diagnostics:
        Record the controller's ``diagnostics()`` as ``diag_<name>``.
    initial_position:
        When given, the machine starts at rest there (``adapter.reset``), else where its
        parameter file puts it (as the plant node).

    Returns
    -------
    dict of arrays, one entry per period (at t_k): ``t`` (s), ``position`` (measured, first
    joint), ``reference``, ``ref_velocity``, ``command`` (first channel, as integrated),
    ``true_<state>`` of the adapter's ``true_state()``, ``pressure_<name>`` (measured),
    ``error`` = measured position - reference (what a recording of the graph gives); with
    several joints or command channels also ``position_<joint>``, ``reference_<joint>`` and
    ``command_<channel>`` for each (by the interface's names).
    """
    period_ns = int(round(NS / control_rate))
    n = int(round(duration * control_rate))
    if n <= 0:
        raise ValueError(f'duration {duration} s is shorter than one control period')
    if initial_position is not None:
        adapter.reset(initial_position)
    lo, hi = adapter.command_range
    mi = adapter.interface
    n_cmd = len(mi.commands)
    multi_j, multi_c = len(mi.joints) > 1, n_cmd > 1
    sup = CommandSupervisor(n_cmd, lo, hi, adapter.neutral, watchdog_periods)
    neutral = [0.0] * n_cmd
    laws: list[tuple[Any, list[int]]] | None = None
    if isinstance(controller, (list, tuple)):
        laws = []
        for law, channels in controller:
            idx = [mi.commands.index(c) for c in channels]
            if hasattr(law, 'use_channels'):
                law.use_channels(tuple(channels))
            law.reset()
            laws.append((law, idx))
        controller = laws[0][0]      # its diagnostics are recorded
    else:
        controller.reset()
    cols: dict[str, list[float]] = {k: [] for k in ('t', 'position', 'reference',
                                                    'ref_velocity', 'command')}
    true_cols: dict[str, list[float]] = {}
    press: dict[str, list[float]] = {}
    diag: dict[str, list[float]] = {}
    diag_fn = getattr(controller, 'diagnostics', None) if diagnostics else None
    for k in range(n):
        t_ns = k * period_ns
        t = t_ns / NS
        for key, value in adapter.true_state().items():
            true_cols.setdefault(key, []).append(value)
        meas = adapter.measure(t_ns)
        ref = preview_reference(trajectory, t_ns, period_ns)
        if laws is None:
            try:
                values = [float(v) for v in controller.update(t, meas, ref)]
                if not all(math.isfinite(v) for v in values):
                    values = neutral
            except Exception:  # noqa: BLE001 -- the controller node answers neutral, so do we
                values = neutral
        else:
            values = list(neutral)
            for law, idx in laws:
                try:
                    answer = [float(v) for v in law.update(t, meas, ref)]
                    if len(answer) != len(idx) or not all(math.isfinite(v) for v in answer):
                        continue
                except Exception:  # noqa: BLE001 -- neutral on this law's channels
                    continue
                for i, v in zip(idx, answer):
                    values[i] = v
        command = sup.command_for_period(t, values)
        cols['t'].append(t)
        cols['position'].append(meas.position[0])
        cols['reference'].append(ref.position[0])
        cols['ref_velocity'].append(ref.velocity[0])
        cols['command'].append(command[0])
        if multi_j:
            for j, name in enumerate(mi.joints):
                cols.setdefault(f'position_{name}', []).append(meas.position[j])
                cols.setdefault(f'reference_{name}', []).append(ref.position[j])
        if multi_c:
            for c, name in enumerate(mi.commands):
                cols.setdefault(f'command_{name}', []).append(command[c])
        for name, value in meas.pressures.items():
            press.setdefault(name, []).append(value)
        if diag_fn is not None:
            for key, value in diag_fn().items():
                diag.setdefault(key, []).append(value)
        adapter.step(t, command)
    out = {key: np.asarray(v, dtype=float) for key, v in cols.items()}
    out.update({f'true_{key}': np.asarray(v, dtype=float) for key, v in true_cols.items()})
    out.update({f'pressure_{key}': np.asarray(v, dtype=float) for key, v in press.items()})
    out.update({f'diag_{key}': np.asarray(v, dtype=float) for key, v in diag.items()
                if len(v) == n})
    out['error'] = out['position'] - out['reference']
    out['supervisor_clamped'] = np.asarray(sup.report.clamped)
    return out


__all__ = ['run_lockstep', 'preview_reference']
