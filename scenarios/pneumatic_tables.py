#!/usr/bin/env python3
"""Tables I-VI of seed 001 (Ning & Bone, SMCL vs SMCN on a pneumatic cylinder) in simulation.

Runs the paper's experiment matrix -- orientation x payload x trajectory x controller, 28
cases -- each --repetitions times with different seeds (pressure and valve-input noise, the
test's friction factor) on the rig (the packaged plant file, or --plant-params, with its rig
effects switched on: valve command chain, pre-sliding), composing the plant node's adapter,
the reference and the controller node's law in one process (hydro_scenarios.inprocess), then
one case through the ROS node graph in lockstep to show that it gives the same tracking
error. Writes into --out:

  report.md        one table per paper table (paper mean and range beside the simulated mean,
                   std and ratio), the summary and the paper's claims held / not held, why
  report.json      {"tables": {"I": [{"trajectory", "controller", "payload_kg",
                   "orientation", "paper_mean_mm", "sim_mean_mm", "sim_std_mm", ...}, ...],
                   ...}, "claims": [{"claim", "held", "reason", ...}, ...], "graph_case": ...}
  tables/table_<I..VI>.md, tables.png (paper vs simulated means), errors.png (Fig. 3 and
  Fig. 4 conditions), graph_case/ (the node graph run: bag, logs, params)

Exit codes: 0 done, 1 the graph run failed or disagreed with the in-process run, 2 bad
arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from hydro_scenarios.pneumatic_cylinder import experiment as pn
from hydro_scenarios.orchestration import ScenarioError

GRAPH_CASE = pn.Case('I', 'sine_0.5Hz', 'smcn')


def _plots(out: Path, tables: dict, seed0: int, rig: pn.Rig) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    files = []
    rows = [(tid, r) for tid, t in tables.items() for r in t]
    fig, ax = plt.subplots(figsize=(11, 4))
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r['paper_mean_mm'] for _, r in rows], 0.4, label='paper (mean of 5)')
    ax.bar(x + 0.2, [r['sim_mean_mm'] for _, r in rows], 0.4,
           yerr=[r['sim_std_mm'] for _, r in rows], label='simulation (mean, std)')
    ax.set_xticks(x, [f"{tid} {r['trajectory'].replace('sine_', '')} {r['controller']}"
                      for tid, r in rows], rotation=75, fontsize=7)
    ax.set(ylabel='RMSE [mm]', title='Seed 001 Tables I-VI: paper vs simulation')
    ax.legend()
    ax.grid(alpha=.3, axis='y')
    fig.tight_layout()
    fig.savefig(out / 'tables.png', dpi=110)
    plt.close(fig)
    files.append('tables.png')
    fig, axes = plt.subplots(2, 1, figsize=(9, 6))
    for ax, table, traj, title in ((axes[0], 'I', 'sine_0.25Hz', 'Fig. 3 condition: horizontal, '
                                    '5.8 kg, 0.25 Hz sine'),
                                   (axes[1], 'V', 'cycloidal', 'Fig. 4 condition: vertical, '
                                    '10.8 kg, multiple cycloidal')):
        if table not in tables:
            continue
        for ctrl in pn.CONTROLLERS:
            r = pn.run_case_inprocess(pn.Case(table, traj, ctrl), seed0, rig)['run']
            ax.plot(r['t'], 1e3 * r['error'], lw=0.6, label=ctrl.upper())
        ax.set(xlabel='time [s]', ylabel='error [mm]', title=title)
        ax.legend()
        ax.grid(alpha=.3)
    fig.tight_layout()
    fig.savefig(out / 'errors.png', dpi=110)
    plt.close(fig)
    files.append('errors.png')
    return files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--out', type=Path, required=True,
                    help='output folder (must not exist or be empty)')
    ap.add_argument('--repetitions', type=int, default=5,
                    help='repetitions per case, each with its own seed (default 5, as the paper)')
    ap.add_argument('--seed', type=int, default=0,
                    help='seed of the first repetition; repetition i uses seed + i (default 0)')
    ap.add_argument('--tables', default=','.join(pn.TABLE_IDS),
                    help='comma-separated paper tables to run (default all: I,II,III,IV,V,VI)')
    ap.add_argument('--plant-params', type=Path, default=None, metavar='FILE',
                    help='plant parameter file of the rig (default: the packaged '
                         'pneumatic_cylinder.yaml); its payload and orientation are set per case, '
                         'its valve_command section and friction.presliding_stiffness are '
                         'applied; the controllers keep their nominal models')
    ap.add_argument('--no-graph', action='store_true',
                    help='skip the node-graph run of one case (Table I, 0.5 Hz sine, SMCN)')
    ap.add_argument('--no-plots', action='store_true', help='skip the PNG plots')
    args = ap.parse_args(argv)
    tables_req = tuple(t.strip() for t in args.tables.split(',') if t.strip())
    bad = [t for t in tables_req if t not in pn.TABLE_IDS]
    if bad or not tables_req:
        ap.error(f'unknown tables {bad}; known: {",".join(pn.TABLE_IDS)}')
    if args.repetitions < 1:
        ap.error('--repetitions must be >= 1')
    if args.plant_params is not None and not args.plant_params.is_file():
        ap.error(f'--plant-params: {args.plant_params} is not a file')
    try:
        rig = pn.load_rig(args.plant_params)
    except ValueError as exc:        # ParameterError included: one line, nothing started
        ap.error(f'--plant-params: {exc}')
    out = args.out
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        ap.error(f'output folder {out} exists and is not empty; choose another --out')
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()

    tty = sys.stderr.isatty()

    def progress(done, total, case):
        if tty:
            print(f'\rtables: {done}/{total} runs ({case.label})' + ' ' * 10, end='',
                  file=sys.stderr, flush=True)
        elif done % args.repetitions == 0:   # one line per case when not on a terminal
            print(f'tables: {done}/{total} runs ({case.label})', file=sys.stderr, flush=True)
    results = pn.run_matrix(args.repetitions, tables_req, args.seed, progress=progress, rig=rig)
    if tty:
        print(file=sys.stderr)
    tables = pn.summarise(results)
    claims = pn.evaluate_claims(tables)
    meta = {'repetitions': args.repetitions,
            'seeds': list(range(args.seed, args.seed + args.repetitions)),
            'rate_hz': pn.RATE, 'tables_run': list(tables_req),
            'test_to_test_friction_std': pn.TEST_TO_TEST_STD,
            'plant_params': 'packaged' if args.plant_params is None else str(args.plant_params),
            'rig_effects': {'valve_command': rig.chain.to_dict(),
                            'presliding_stiffness_n_per_m': rig.presliding_stiffness},
            'in_process_wall_s': round(time.monotonic() - t0, 2),
            'model_note': MODEL_NOTE if args.plant_params is None else (
                f'Plant parameter file {args.plant_params} (not the packaged one; the claims\' '
                'explanations are written for the packaged rig). The packaged rig: ' + MODEL_NOTE)}
    code = 0
    graph = None
    if not args.no_graph and GRAPH_CASE.table in tables_req:
        print(f'tables: running {GRAPH_CASE.label} through the ROS node graph (lockstep)',
              file=sys.stderr, flush=True)
        try:
            g = pn.run_case_graph(GRAPH_CASE, args.seed, out / 'graph_case', rig)
            ref = next(r for r in results[GRAPH_CASE])
            diff = abs(g['rmse_mm'] - ref['rmse_mm'])
            graph = {'case': GRAPH_CASE.label, 'seed': args.seed, 'graph_rmse_mm': g['rmse_mm'],
                     'inprocess_rmse_mm': ref['rmse_mm'], 'difference_mm': diff,
                     'samples': g['samples'], 'complete_recording': g['complete'],
                     'same': diff <= 1e-9}
            if not graph['same']:
                print(f'tables: node graph RMSE {g["rmse_mm"]:.6f} mm differs from in-process '
                      f'{ref["rmse_mm"]:.6f} mm', file=sys.stderr)
                code = 1
        except ScenarioError as exc:
            print(f'tables: the node-graph run failed: {exc}', file=sys.stderr)
            graph = {'case': GRAPH_CASE.label, 'failed': str(exc)}
            code = 1
    meta['graph_case'] = graph if graph and 'failed' not in graph else None
    plots = [] if args.no_plots else _plots(out, tables, args.seed, rig)
    report = {'tables': tables, 'claims': claims, 'graph_case': graph, 'meta': meta,
              'plots': plots}
    (out / 'report.json').write_text(json.dumps(report, indent=1))
    md = pn.render_markdown(tables, claims, meta)
    if plots:
        md += '\n## Plots\n\n' + ''.join(f'![{p}]({p})\n' for p in plots)
    (out / 'report.md').write_text(md)
    (out / 'tables').mkdir(exist_ok=True)
    for tid in tables:
        part = md.split(f'## Table {tid}:', 1)[1].split('\n## ', 1)[0]
        (out / 'tables' / f'table_{tid}.md').write_text(f'## Table {tid}:{part}')
    n_in = sum(0.5 <= r['ratio_sim_to_paper'] <= 2 for t in tables.values() for r in t)
    n_all = sum(len(t) for t in tables.values())
    print(f'tables: {n_in} of {n_all} simulated means within a factor of two of the paper; '
          f'{sum(c["held"] for c in claims)} of {len(claims)} claims held')
    if graph and 'graph_rmse_mm' in graph:
        print(f"tables: node graph {graph['graph_rmse_mm']:.4f} mm vs in-process "
              f"{graph['inprocess_rmse_mm']:.4f} mm ({graph['case']})")
    print(f'report: {out / "report.md"}')
    return code


MODEL_NOTE = (
    'Plant: eqs. (1)-(7) of the paper with the ISO 6358 open-centre valve of '
    'docs/models/pneumatic_cylinder.md (B8)-(B9) (Cmax 1.5e-8 m^3/(s Pa), underlap 3 %, '
    'b = 0.3; linearised through (B11) it '
    'gives n0 = 889, d1 = 386, d2 = 12.9 against the paper\'s 926.8 / 405.8 / 17.27), a 120 Hz '
    'first-order spool lag, stick-slip / Coulomb / viscous friction 83 N / 34 N / 78 N s/m '
    'with a 1e-4 m/s Karnopp band, friction x 0.8 when vertical [A], a 5 % test-to-test '
    'friction spread [A], M = payload + 0.7 kg [A], 0.01 mm encoder, 1 kPa pressure noise [A]. '
    'Rig effects outside eqs. (1)-(7), from the parameter files: the valve command chain '
    '(12-bit D/A, 1 mV electrical noise, a 0.4 % spool hysteresis, 0.1 ms output latency) '
    'and pre-sliding of the slide (20 um at break-away) in the plant; SMCN\'s valve table '
    'built from a fitted valve (an emulated flow test with a 3 % calibration error and 2 % '
    'scatter). The simulated error is concentrated in the reversals and the moves; with this '
    'valve SMCN drives the open valve about twice as hard as SMCL (its table follows the '
    'open-edge gain, SMCL\'s n0 the underlapped null\'s, twice as large), the opposite of '
    'what the paper\'s payload results imply for its rig.')


if __name__ == '__main__':
    sys.exit(main())
