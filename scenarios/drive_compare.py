#!/usr/bin/env python3
"""PID vs SMC vs AFSMC on the pressure-coupling drive: every family on every reference.

Seed 003 (Ahn, Ho & Do 2011, Sect. 4, Figs. 5-6): the three speed controllers on the Japanese
10-mode cycle, the multiple step, the sine and the triangle, the pump P1 on its 125/150 bar
on/off program, and on the multiple step with a 20 N m and a 50 N m brake step (35-50 s). Each
case runs the plant adapter and the family's law composed in one process
(hydro_scenarios.inprocess, what the lockstep node graph computes), then one case (the
multiple step with the 50 N m brake, AFSMC) runs through the ROS node graph in lockstep --
plant, reference, recorder, an AFSMC node on the DCM voltage and a bench node on the pump and
the brake, each its own process -- and must give the in-process samples. Writes into --out:

  report.md     the table (speed RMSE / max error in rpm, command activity, HP pressure range,
                energy drawn from and recovered into the accumulator, kJ), the paper's claims
                held / not held and why, the node-graph check
  report.json   {"cases": {case: {family: metrics}}, "claims": [...], "graph_case": {...}}
  references.png  speed and error of every family on the four references
  brake.png     the multiple step with the brake steps; pressure.png the accumulator pressure
  graph_case/   the node-graph run (bag/, logs/, params/)

Exit codes: 0 done, 1 a run failed or the node graph disagreed with the in-process run, 2 bad
arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from hydro_scenarios.orchestration import ScenarioError
from hydro_scenarios.pressure_coupling_drive import compare as dc
from hydro_scenarios.runs import prepare_out


def _table(results: dict) -> list[str]:
    lines = ['| case | family | RMSE [rpm] | max error [rpm] | brake window RMS / peak [rpm] '
             '| command activity [V/s] | HP [bar] | pump switchings | drawn / recovered '
             '[kJ] |', '|---|---|---|---|---|---|---|---|---|']
    for case, row in results.items():
        for fam, m in row.items():
            brake = (f"{m['brake_rms_rpm']:.1f} / {m['brake_peak_rpm']:.1f}"
                     if 'brake_rms_rpm' in m else '')
            lines.append(f"| {case} | {fam.upper()} | {m['rmse_rpm']:.2f} | "
                         f"{m['max_error_rpm']:.1f} | {brake} | "
                         f"{m['command_activity_v_per_s']:.1f} | {m['hp_min_bar']:.1f}-"
                         f"{m['hp_max_bar']:.1f} | {m['pump_switchings']} | "
                         f"{m['energy_drawn_kj']:.1f} / {m['energy_recovered_kj']:.1f} |")
    return lines


def _plots(out: Path, runs: dict) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    rpm = dc.RPM
    files = []
    fig, axes = plt.subplots(4, 2, figsize=(12, 11))
    for row, ref in enumerate(dc.REFERENCES):
        name = dc.Case(ref).name
        a1, a2 = axes[row]
        first = True
        for fam in dc.FAMILIES:
            r = runs.get((name, fam))
            if r is None:
                continue
            if first:
                a1.plot(r['t'], r['ref_velocity'] / rpm, 'k--', lw=0.8, label='reference')
                first = False
            a1.plot(r['t'], r['true_speed'] / rpm, lw=0.7, label=fam.upper())
            a2.plot(r['t'], (r['true_speed'] - r['ref_velocity']) / rpm, lw=0.6,
                    label=fam.upper())
        a1.set(ylabel='speed [rpm]', title=ref)
        a2.set(ylabel='error [rpm]', title=f'{ref}: error')
        for a in (a1, a2):
            a.grid(alpha=.3)
            a.legend(fontsize=7)
    for a in axes[-1]:
        a.set_xlabel('time [s]')
    fig.tight_layout()
    fig.savefig(out / 'references.png', dpi=100)
    plt.close(fig)
    files.append('references.png')
    fig, axes = plt.subplots(len(dc.BRAKES), 1, figsize=(10, 3.2 * len(dc.BRAKES)),
                             sharex=True)
    for ax, b in zip(axes, dc.BRAKES):
        name = dc.Case('multiple_step', b).name
        for fam in dc.FAMILIES:
            r = runs.get((name, fam))
            if r is not None:
                ax.plot(r['t'], (r['true_speed'] - r['ref_velocity']) / rpm, lw=0.6,
                        label=fam.upper())
        ax.axvspan(*dc.BRAKE_WINDOW, color='0.9')
        ax.set(ylabel='error [rpm]', title=f'multiple step, {b:g} N m brake 35-50 s')
        ax.grid(alpha=.3)
        ax.legend(fontsize=7)
    axes[-1].set_xlabel('time [s]')
    fig.tight_layout()
    fig.savefig(out / 'brake.png', dpi=100)
    plt.close(fig)
    files.append('brake.png')
    fig, ax = plt.subplots(figsize=(10, 3))
    for fam in dc.FAMILIES:
        r = runs.get((dc.Case('multiple_step').name, fam))
        if r is not None:
            ax.plot(r['t'], r['pressure_hp'] / 1e5, lw=0.6, label=fam.upper())
    ax.set(xlabel='time [s]', ylabel='HP pressure [bar]',
           title='accumulator pressure, multiple step (pump P1 on/off 125/150 bar)')
    ax.grid(alpha=.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / 'pressure.png', dpi=100)
    plt.close(fig)
    files.append('pressure.png')
    return files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--families', default=','.join(dc.FAMILIES),
                    help=f'comma-separated speed families (default {",".join(dc.FAMILIES)})')
    ap.add_argument('--cases', default='',
                    help='comma-separated cases (default all: ' +
                         ', '.join(c.name for c in dc.cases()) + ')')
    ap.add_argument('--seed', type=int, default=0, help='sensor-noise seed (default 0)')
    ap.add_argument('--plant-params', default='',
                    help='plant parameter file (default: the packaged one)')
    ap.add_argument('--no-graph', action='store_true',
                    help='skip the node-graph run of one case')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain id of the node-graph run (default: a free one)')
    ap.add_argument('--out', type=Path, default=None,
                    help='run folder (default runs/<date>-drive-compare); must not exist or be '
                         'empty')
    args = ap.parse_args(argv)
    fams = [f.strip() for f in args.families.split(',') if f.strip()]
    bad = [f for f in fams if f not in dc.FAMILIES]
    if bad or not fams:
        ap.error(f'unknown families {bad}; known: {", ".join(dc.FAMILIES)}')
    by_name = {c.name: c for c in dc.cases()}
    names = [c.strip() for c in args.cases.split(',') if c.strip()] or list(by_name)
    bad = [c for c in names if c not in by_name]
    if bad:
        ap.error(f'unknown cases {bad}; known: {", ".join(by_name)}')
    try:
        out = prepare_out(args.out, 'drive-compare')
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 2
    results: dict[str, dict] = {}
    runs = {}
    t0 = time.monotonic()
    try:
        for name in names:
            case = by_name[name]
            for fam in fams:
                r = dc.run_case(fam, case, args.seed, args.plant_params)
                results.setdefault(name, {})[fam] = r['metrics']
                runs[(name, fam)] = r['run']
                m = r['metrics']
                print(f"compare: {name:24s} {fam:5s} RMSE {m['rmse_rpm']:7.2f} rpm, max "
                      f"{m['max_error_rpm']:6.1f} rpm  ({time.monotonic() - t0:.0f} s)",
                      flush=True)
    except (ValueError, RuntimeError) as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    claims = dc.claims(results)
    graph = None
    rc = 0
    if not args.no_graph:
        print(f'compare: {dc.GRAPH_CASE.name} with {dc.GRAPH_FAMILY.upper()} through the ROS '
              'node graph (lockstep)', flush=True)
        try:
            graph = dc.run_case_graph(out / 'graph_case', seed=args.seed,
                                      plant_params=args.plant_params,
                                      domain_id=args.domain_id)
            graph.pop('plant_summary', None)
            if not graph['same_as_inprocess']:
                rc = 1
        except (ScenarioError, ValueError, OSError) as exc:
            print(f'compare: the node-graph run failed: {exc}', file=sys.stderr)
            graph = {'failed': str(exc)}
            rc = 1
    plots = _plots(out, runs)
    lines = [f'# Pressure-coupling drive: PID vs SMC vs AFSMC (seed {args.seed})', '',
             'Speed error = true shaft speed - reference, rpm; the pump on its 125/150 bar '
             'program; energies from the model\'s integrals of p q (drawn: PM2 motoring from '
             'the accumulator, recovered: PM2 pumping into it).', '', *_table(results), '',
             '## The paper\'s claims', '']
    for c in claims:
        lines.append(f"- **{'held' if c['held'] else 'not held'}**: {c['claim']} -- "
                     f"{c['reason']}")
    if graph is not None:
        lines += ['', '## Node graph', '']
        if 'failed' in graph:
            lines.append(f"the node-graph run failed: {graph['failed']}")
        else:
            d = graph['inprocess']
            lines.append(f"{graph['case']}, {graph['family'].upper()} + bench node: "
                         f"{graph['samples']} samples of {graph['periods']} periods, "
                         f"{graph['missed_periods']} missed; recorded angle / DCM voltage / "
                         f"brake vs in-process: max differences {d['angle_max_diff_rad']:.1e} "
                         f"rad, {d['dcm_voltage_max_diff_v']:.1e} V, "
                         f"{d['brake_max_diff_nm']:.1e} N m -> "
                         f"{'the same run' if graph['same_as_inprocess'] else 'DIFFERENT'}; "
                         f"speed RMSE from the speed sensor {graph['measured_rmse_rpm']:.2f} "
                         'rpm')
    lines += ['', 'Plots: ' + ', '.join(plots)]
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    (out / 'report.json').write_text(json.dumps({'seed': args.seed, 'cases': results,
                                                 'claims': claims, 'graph_case': graph},
                                                indent=1))
    print('\n'.join(lines))
    print(f'run folder: {out}')
    return rc


if __name__ == '__main__':
    sys.exit(main())
