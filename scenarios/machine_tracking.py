#!/usr/bin/env python3
"""Closed-loop run of any installed machine over ROS 2 (the machine found by name).

Starts the recorder, the plant, the reference and one controller of --machine as separate
processes on a reserved ROS domain (localhost discovery; the reference and controller
on another host with --remote, see README "Two hosts"), runs the machine's default
manoeuvre (or --trajectory) for --duration seconds (simulated in lockstep, wall-clock in
realtime) and writes the run folder: bag/ (rosbag2, MCAP), report.json, report.md, plots,
logs/, params/, plant_summary.json. --count K runs K machines of the kind in one domain
(namespaces /crane1 .. /craneK for the crane, each with its own plant, reference,
controller, simulation clock <ns>/clock and noise seed --seed + i - 1) with one recorder for
all (bag/, wall-clock log times) and a report per machine in <out>/<ns>/. Every default
(control rate, duration, controller family, trajectory, parameter file) is the machine
plug-in's; a machine added as a plug-in runs here without a script of its own. --list
prints the installed machines and their families.

Exit codes: 0 done, 1 a node failed or the run was interrupted, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import sys

from hydro_msgs_py import plugins
from hydro_scenarios.orchestration import ScenarioError
from hydro_scenarios.runs import (add_common_args, fleet_folder, fleet_namespaces, prepare_out,
                                  run_fleet, run_machine)

EXPERIMENTS = ('excitation',)   # open-loop identification input (periodic valve commands)


def parser(machine: str | None) -> argparse.ArgumentParser:
    names = plugins.machine_names()
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--machine', choices=names, required=machine is None,
                    default=machine, help='installed machine (one of: ' + ', '.join(names) + ')')
    ap.add_argument('--list', action='store_true',
                    help='print the installed machines and their controller families, exit')
    families = plugins.family_names(machine) if machine else ()
    default = plugins.machine(machine).default_family if machine else None
    ap.add_argument('--controller', default=default,
                    choices=(tuple(families) + EXPERIMENTS) if machine else None,
                    help="controller family of the machine (default: the machine's), or "
                         "'excitation' (periodic valve inputs for identification)")
    ap.add_argument('--controller-params', default='',
                    help='controller parameter file (default: the packaged one of the family)')
    ap.add_argument('--no-report', action='store_true', help='record only, skip report/plots')
    ap.add_argument('--count', type=int, default=0, metavar='K',
                    help="K machines of the kind, each under its own namespace (the machine's "
                         'namespace numbered: /crane1 .. /craneK) with its own controller, one '
                         'recorder for all (default: one machine in its own namespace)')
    if machine:
        add_common_args(ap, machine)
    return ap


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if '--list' in argv:
        for name in plugins.machine_names():
            p = plugins.machine(name)
            print(f'{name}: {p.description} (namespace {p.interface.namespace}; families: '
                  f'{", ".join(plugins.family_names(name))}; default {p.default_family})')
        return 0
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument('--machine', choices=plugins.machine_names())
    known, _ = pre.parse_known_args(argv)
    ap = parser(known.machine)
    args = ap.parse_args(argv)
    if args.count < 0:
        ap.error(f'--count must be at least 1 (or 0: one machine in its own namespace), '
                 f'not {args.count}')
    try:
        out = prepare_out(args.out, f'{args.machine}-{args.controller}'
                          + (f'-x{args.count}' if args.count else ''))
        controllers = [{'family': args.controller, 'id': args.controller,
                        'params_file': args.controller_params}]
        if args.count:
            summaries = run_fleet(args, out, controllers, args.machine, args.count)
        else:
            summaries = [run_machine(args, out, controllers, args.machine)]
        namespaces = fleet_namespaces(args.machine, args.count) if args.count else ['']
        for i, (ns, plant) in enumerate(zip(namespaces, summaries)):
            who = f'scenario: {ns}: ' if ns else 'scenario: '
            wall = plant.get('wall_s') or 0.0
            if args.count:
                print(f"{who}{plant['periods']} periods in {wall:.1f} s wall "
                      f"({plant['periods'] / wall if wall else float('nan'):.0f} periods/s), "
                      f"missed {plant['supervisor']['missed_periods']}")
            if args.no_report:
                continue
            from hydro_scenarios.run_report import fmt, write_run_report
            run_dir = out / fleet_folder(ns) if ns else out
            rep = write_run_report(run_dir, {
                'title': f'{args.machine}{" " + ns if ns else ""}, {args.controller}',
                'controller': args.controller, 'mode': args.mode, 'duration_s': args.duration,
                'preset': args.preset, 'seed': args.seed + i, 'load': args.load or 'none',
                'rate_hz': args.rate}, args.machine, namespace=ns, bag=out / 'bag')
            m = rep['metrics']
            unit = m['unit']
            print(f"{who}RMSE {fmt(m['rmse'], 1e3, 3)} m{unit}, max "
                  f"{fmt(m['max_error'], 1e3, 3)} m{unit}, chattering "
                  f"{fmt(m['chattering_index_per_s'], 1.0, 2)} 1/s")
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    print(f'run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
