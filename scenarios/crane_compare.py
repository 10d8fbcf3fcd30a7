#!/usr/bin/env python3
"""Run every crane controller family on the same manoeuvre and compare them.

Each family gets a full closed-loop run over ROS 2 (its own node set, recording and report in
OUT/<family>/); then one table (OUT/comparison.md, OUT/report.json) and one plot
(OUT/comparison.png: tracking error and command of every family) are written.

Exit codes: 0 done, 1 a run failed, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import json
import sys

from hydro_scenarios.forestry_crane import MACHINE, run_crane
from hydro_scenarios.runs import add_common_args, prepare_out
from crane_tracking import FAMILIES
from hydro_scenarios.orchestration import ScenarioError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--families', default=','.join(FAMILIES),
                    help=f'comma-separated families (default: all of {",".join(FAMILIES)})')
    add_common_args(ap, MACHINE)
    args = ap.parse_args(argv)
    fams = [f.strip() for f in args.families.split(',') if f.strip()]
    bad = [f for f in fams if f not in FAMILIES]
    if bad or not fams:
        ap.error(f'unknown families {bad}; known: {FAMILIES}')
    from hydro_scenarios.run_report import fmt, load_run, write_run_report
    try:
        out = prepare_out(args.out, 'crane-compare')
        rows = {}
        for fam in fams:
            print(f'scenario: --- {fam} ---', flush=True)
            sub = out / fam
            sub.mkdir()
            run_crane(args, sub, [{'family': fam, 'id': fam}])
            rep = write_run_report(sub, {'title': f'forestry crane, {fam}', 'controller': fam,
                                         'mode': args.mode, 'duration_s': args.duration,
                                         'preset': args.preset, 'seed': args.seed},
                                   MACHINE)
            rows[fam] = rep['metrics']
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    lines = [f'# Crane controller comparison ({args.preset}, {args.mode}, {args.duration:g} s, '
             f'seed {args.seed})', '',
             '| family | RMSE [mrad] | max error [mrad] | settling [s] | chattering [1/s] | '
             'pA oscillation [bar] |', '|---|---|---|---|---|---|']
    for fam, m in rows.items():
        lines.append(f"| {fam} | {fmt(m['rmse'], 1e3)} | {fmt(m['max_error'], 1e3)} | "
                     f"{fmt(m['settling_time_s'])} | {fmt(m['chattering_index_per_s'])} | "
                     f"{fmt(m.get('pressure_oscillation_pa'), 1e-5)} |")
    (out / 'comparison.md').write_text('\n'.join(lines) + '\n')
    (out / 'report.json').write_text(json.dumps({'preset': args.preset, 'mode': args.mode,
                                                 'duration_s': args.duration,
                                                 'families': rows}, indent=1))
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for fam in rows:
        d = load_run(out / fam / 'bag', MACHINE)
        a1.plot(d.t, 1e3 * (d.position - d.reference), lw=0.7, label=fam)
        a2.plot(d.t, d.command, lw=0.6, label=fam)
    a1.set(ylabel='error [mrad]', title=f'crane controllers, {args.preset}')
    a2.set(xlabel='time [s]', ylabel='valve command [-]')
    for a in (a1, a2):
        a.grid(alpha=.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / 'comparison.png', dpi=110)
    print('\n'.join(lines))
    print(f'run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
