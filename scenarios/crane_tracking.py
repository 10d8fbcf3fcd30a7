#!/usr/bin/env python3
"""Forestry crane closed-loop tracking run over ROS 2.

Starts the recorder, the crane plant, the reference and one controller as separate processes
on a reserved ROS domain (localhost discovery), runs the manoeuvre for --duration seconds
(simulated in lockstep, wall-clock in realtime) and writes the run folder: bag/ (rosbag2,
MCAP), report.json, report.md, plots, logs/, params/ (the exact parameters every node ran
with), plant_summary.json.

Exit codes: 0 done, 1 a node failed or the run was interrupted, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import sys

from hydro_scenarios.forestry_crane import MACHINE, run_crane
from hydro_scenarios.runs import add_common_args, prepare_out
from hydro_scenarios.orchestration import ScenarioError

FAMILIES = ('pid', 'smc1', 'smc1_sd', 'smc2', 'smc2_sd')
EXPERIMENTS = ('excitation',)   # open-loop identification input (periodic valve commands)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--controller', choices=FAMILIES + EXPERIMENTS, default='smc1_sd',
                    help='controller family (default smc1_sd: 1st-order SMC with '
                         'state-dependent gain, the paper\'s recommendation), or '
                         "'excitation': periodic valve inputs of several amplitudes for "
                         'identification (seed 000 Sect. 4.1)')
    ap.add_argument('--controller-params', default='',
                    help='controller parameter file (default: the packaged one of the family)')
    ap.add_argument('--no-report', action='store_true', help='record only, skip report/plots')
    add_common_args(ap, MACHINE)
    args = ap.parse_args(argv)
    try:
        out = prepare_out(args.out, f'crane-{args.controller}')
        run_crane(args, out, [{'family': args.controller, 'id': args.controller,
                               'params_file': args.controller_params}])
        if not args.no_report:
            from hydro_scenarios.run_report import fmt, write_run_report
            rep = write_run_report(out, {
                'title': f'forestry crane, {args.controller}', 'controller': args.controller,
                'mode': args.mode, 'duration_s': args.duration, 'preset': args.preset,
                'seed': args.seed, 'load': args.load or 'none', 'rate_hz': args.rate}, MACHINE)
            m = rep['metrics']
            print(f"scenario: RMSE {fmt(m['rmse'], 1e3, 2)} mrad, max "
                  f"{fmt(m['max_error'], 1e3, 2)} mrad, chattering "
                  f"{fmt(m['chattering_index_per_s'], 1.0, 2)} 1/s")
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    print(f'run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
