#!/usr/bin/env python3
"""Forestry crane run with a controller swap mid-run.

The first controller runs from t = 0; the second is started as its own process while the
crane is running, computes in shadow for --warmup periods and takes over at --swap-at
simulated seconds (it claims /crane/controller/active; the first stops publishing). The
plant never misses a period; the report lists the swap as recorded (command header.frame_id
changes) and the claim on /crane/controller/active.

Exit codes: 0 done, 1 a node failed or the run was interrupted, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import sys

from hydro_scenarios.forestry_crane import MACHINE, run_crane
from hydro_scenarios.runs import add_common_args, prepare_out
from crane_tracking import FAMILIES
from hydro_scenarios.orchestration import ScenarioError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--first', choices=FAMILIES, default='pid', help='controller from t = 0')
    ap.add_argument('--second', choices=FAMILIES, default='smc1_sd', help='controller taking over')
    ap.add_argument('--swap-at', type=float, default=5.0,
                    help='simulated time of the takeover, s (default 5)')
    ap.add_argument('--warmup', type=int, default=50,
                    help='periods the second controller computes in shadow first (default 50)')
    ap.add_argument('--start-delay', type=float, default=0.01,
                    help='wall seconds after the start before the second process is launched')
    add_common_args(ap, MACHINE)
    args = ap.parse_args(argv)
    if args.first == args.second:
        ap.error('--first and --second must differ (the swap is told apart by controller id)')
    if not 0 < args.swap_at < args.duration:
        ap.error('--swap-at must lie inside (0, --duration)')
    try:
        out = prepare_out(args.out, f'crane-swap-{args.first}-{args.second}')
        summary = run_crane(args, out, [
            {'family': args.first, 'id': args.first},
            {'family': args.second, 'id': args.second, 'activate_at': args.swap_at,
             'warmup': args.warmup, 'start_delay_s': args.start_delay}])
        from hydro_scenarios.run_report import write_run_report
        rep = write_run_report(out, {
            'title': f'forestry crane, swap {args.first} -> {args.second}',
            'first': args.first, 'second': args.second, 'swap_at_s': args.swap_at,
            'mode': args.mode, 'duration_s': args.duration, 'preset': args.preset,
            'seed': args.seed}, MACHINE)
        if not rep['swaps']:
            print('scenario failed: the second controller never took over (see logs/)',
                  file=sys.stderr)
            return 1
        for s in rep['swaps']:
            print(f"scenario: swap at t={s['t']:.3f} s: {s['from']} -> {s['to']}; "
                  f"periods without a command: {summary['supervisor']['missed_periods']}")
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    print(f'run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
