"""Every crane controller family on the default manoeuvre, nominal and perturbed plant.

Runs the in-process closed loop (:func:`hydro_scenarios.inprocess.run_lockstep`, the
lockstep protocol of the plant node, with the plant node's adapter) for each family with its
packaged parameter file; the controller always uses the nominal model, the plant is the
nominal parameter set or its 'perturbed' preset (telescope 70 % out, outer boom moved, 130 kg
logs: seed 000 Sect. 5).
Prints a markdown table (means over the pressure-noise seeds) that the README quotes:

    .venv/bin/python benchmarks/crane_controller_figures.py [--seeds 0 1 2] [--offsets 0 0.05]

One table per initial offset: 0 starts the boom at rest on the reference; 0.05 rad starts it
above the reference, "positioned away from the desired trajectory" as in the paper's
Figs. 11-14, so the settling time means something.
Columns: RMSE and maximum of e = q - q_d (mrad); settling time (s) -- when |e| last leaves the
band of 2 % of the reference range (8 mrad), counted from the start of the run;
chattering index = total variation of the valve command per second (1/s); pressure oscillation
= RMS of the chamber-A pressure above 2 Hz (kPa). See :mod:`hydro_controllers.metrics`.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from hydro_plants.machines import make_adapter
from hydro_controllers.metrics import tracking_metrics
from hydro_controllers.registry import families, make_controller
from hydro_controllers.trajectories import default_spec, default_trajectory
from hydro_scenarios.inprocess import run_lockstep

M = 'forestry_crane'
FAMILIES = families(M)


def run_family(family: str, preset: str, seed: int, offset: float = 0.0) -> dict[str, float]:
    """Metrics of one run of ``family`` on the ``preset`` plant with noise ``seed``.

    Parameters
    ----------
    family:
        Controller family (packaged parameter file).
    preset:
        Plant configuration preset ('nominal' or 'perturbed').
    seed:
        Pressure-noise seed of the sensors.
    offset:
        rad, initial position minus the reference's start.

    Returns
    -------
    dict
        :func:`hydro_controllers.metrics.tracking_metrics` of the run.
    """
    traj = default_trajectory(M)
    adapter = make_adapter(M, params_file=None, preset=preset, control_period=1e-3, seed=seed)
    run = run_lockstep(adapter, make_controller(family, machine=M), traj, traj.duration, 1000.0,
                       initial_position=traj.start + offset)
    return tracking_metrics(run)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seeds', type=int, nargs='+', default=[0, 1, 2],
                    help='pressure-noise seeds to average over (default 0 1 2)')
    ap.add_argument('--offsets', type=float, nargs='+', default=[0.0, 0.05],
                    help='initial position offsets from the reference start, rad, one table '
                         'each (default 0 0.05)')
    ap.add_argument('--families', nargs='+', default=list(FAMILIES), choices=FAMILIES)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    print(f'Default manoeuvre: {default_spec(M)}; means over pressure-noise '
          f'seeds {args.seeds}; controllers on the nominal model.')
    for offset in args.offsets:
        print(f'\nInitial offset {offset:+.3f} rad:\n')
        print('| family | plant | RMSE (mrad) | max error (mrad) | settling (s) | '
              'chattering (1/s) | pressure osc. (kPa) |')
        print('|---|---|---:|---:|---:|---:|---:|')
        for preset in ('nominal', 'perturbed'):
            for family in args.families:
                ms = [run_family(family, preset, s, offset) for s in args.seeds]
                m = {k: float(np.mean([x[k] for x in ms])) for k in ms[0]}
                print(f'| {family} | {preset} | {m["rmse"] * 1e3:.2f} '
                      f'| {m["max_error"] * 1e3:.2f} | {m["settling_time"]:.2f} '
                      f'| {m["chattering"]:.2f} | {m["pressure_oscillation"] / 1e3:.1f} |',
                      flush=True)
    print(f'\n({len(args.families) * 2 * len(args.seeds) * len(args.offsets)} closed-loop runs of '
          f'{default_trajectory(M).duration:.0f} s at 1 kHz in {time.perf_counter() - t0:.1f} s)',
          file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
