#!/usr/bin/env python3
"""How many machines one host runs in lockstep: periods per second against the machine count.

For each count K (``--counts``, default 1 2 3 4 6 8), ``scenarios/machine_tracking.py
--machine M --count K`` runs K independent closed loops of the machine in one ROS domain
(namespaces ``/crane1`` .. ``/craneK`` for the crane: each its plant, reference, controller
and simulation clock ``<ns>/clock``; one recorder for all) in lockstep at the control rate
``--rate`` (default 1000 Hz) for ``--duration`` simulated seconds (default 5). The machines'
time starts together (the scenario's start gate, once every machine's nodes are connected),
and the rates are measured while all K run: from the recording, whose log times are the wall
clock, each machine's ``<ns>/clock`` messages in the window from the last machine's first
period to the first machine's last. Printed per K:

* periods/s of each machine in that window: the slowest and the mean; a machine runs faster
  than real time when its periods/s exceed the control rate;
* periods/s of all machines together (the host's throughput), and the window's length;
* missed periods (lockstep: none expected) and messages lost by the recorder (published by
  the plants minus recorded, summed over the topics);
* the ratio of each K's slowest machine to K = 1.

Then the largest K whose slowest machine stays faster than real time, and, with ``--plot
FILE``, a PNG of periods/s against K (the README's figure). A figure of this script is of
this machine on this day: run it where the machines will run.

Exit codes: 0 done, 1 a run failed.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from realtime_benchmark import recorded_counts   # this folder's: the recording's counts

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def run_count(machine: str, count: int, rate: float, duration: float, work: Path) -> dict:
    """One run of ``count`` machines; the figures of the module's list."""
    from hydro_recording.bag import open_recording
    from hydro_scenarios.runs import fleet_folder, fleet_namespaces
    out = work / f'{machine}-x{count}'
    cmd = [sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'), '--machine',
           machine, '--count', str(count), '--rate', str(rate), '--duration', str(duration),
           '--mode', 'lockstep', '--no-report', '--out', str(out)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f'{count} x {machine} failed (exit {proc.returncode}):\n'
                           f'{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}')
    missed, lost, published = 0, 0, 0
    counts = recorded_counts(out / 'bag')
    rec = open_recording(out / 'bag')
    logs = {}
    for ns in fleet_namespaces(machine, count):
        s = json.loads((out / fleet_folder(ns) / 'plant_summary.json').read_text())
        missed += s['supervisor']['missed_periods']
        for topic, n in s['published'].items():
            published += n
            lost += max(0, n - counts.get(topic, 0))
        logs[ns] = [log for log, _, _ in rec.messages(f'{ns}/clock')]
    # the window in which every machine runs: from the last one's first period to the first
    # one's last
    lo = max(t[0] for t in logs.values())
    hi = min(t[-1] for t in logs.values())
    window = (hi - lo) / 1e9
    if window < 0.5:
        raise RuntimeError(f'{count} x {machine}: the machines ran together for only '
                           f'{window:.2f} s; give a longer --duration')
    rates = [sum(1 for t in ts if lo <= t <= hi) / window for ts in logs.values()]
    shutil.rmtree(out, ignore_errors=True)
    return {'count': count, 'slowest': min(rates), 'mean': sum(rates) / len(rates),
            'total': sum(rates), 'window_s': window, 'missed': missed, 'lost': lost,
            'published': published, 'run_wall_s': wall}


def plot(rows: list[dict], rate: float, machine: str, path: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    ks = [r['count'] for r in rows]
    ax.plot(ks, [r['slowest'] for r in rows], 'o-', color='C0', label='slowest machine')
    ax.plot(ks, [r['mean'] for r in rows], '^--', color='C0', alpha=0.6, label='mean machine')
    ax.plot(ks, [r['total'] for r in rows], 's-', color='C1', label='all machines together')
    ax.axhline(rate, color='k', lw=0.8, ls=':', label=f'real time ({rate:g} Hz)')
    ax.set_xlabel('machines K (each: plant, reference, controller; one recorder for all)')
    ax.set_ylabel('lockstep periods / s')
    ax.set_title(f'{machine}: K machines in lockstep on one host ({os.cpu_count()} cores)',
                 fontsize=10)
    ax.set_ylim(bottom=0)
    ax.set_xticks(ks)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--machine', default='forestry_crane', help='installed machine')
    ap.add_argument('--counts', type=int, nargs='+', default=[1, 2, 3, 4, 6, 8],
                    help='machine counts K to run (default 1 2 3 4 6 8)')
    ap.add_argument('--rate', type=float, default=1000.0, help='control rate, Hz (1000)')
    ap.add_argument('--duration', type=float, default=5.0,
                    help='simulated seconds per run (default 5)')
    ap.add_argument('--plot', type=Path, default=None, metavar='FILE.png',
                    help='write periods/s against K as a PNG')
    args = ap.parse_args(argv)
    if any(k < 1 for k in args.counts):
        ap.error('--counts: every count must be at least 1')
    rows = []
    with tempfile.TemporaryDirectory(prefix='hydro-scale-') as tmp:
        for k in args.counts:
            try:
                r = run_count(args.machine, k, args.rate, args.duration, Path(tmp))
            except RuntimeError as exc:
                print(f'scale benchmark: {exc}', file=sys.stderr)
                return 1
            rows.append(r)
            print(f"K={k:2d}: slowest {r['slowest']:6.0f} periods/s, mean {r['mean']:6.0f}, "
                  f"all {r['total']:6.0f} (over {r['window_s']:.1f} s together); missed "
                  f"{r['missed']}, lost by the recorder {r['lost']} of {r['published']}; run "
                  f"{r['run_wall_s']:.0f} s", flush=True)
    print()
    print(f'{args.machine}, lockstep at {args.rate:g} Hz, {args.duration:g} simulated s per '
          f'machine, one recorder, {os.cpu_count()} cores')
    print('| K | slowest machine, periods/s | x real time | mean machine | all machines | '
          'slowest / K=1 | missed periods | lost by the recorder |')
    print('|---|---|---|---|---|---|---|---|')
    one = next((r for r in rows if r['count'] == 1), None)
    for r in rows:
        ratio = f"{r['slowest'] / one['slowest']:.2f}" if one else 'n/a'
        print(f"| {r['count']} | {r['slowest']:.0f} | {r['slowest'] / args.rate:.2f} | "
              f"{r['mean']:.0f} | {r['total']:.0f} | {ratio} | {r['missed']} | "
              f"{r['lost']} of {r['published']} |")
    fast = [r['count'] for r in rows if r['slowest'] > args.rate]
    best = str(max(fast)) if fast else 'none (not even K = 1)'
    if fast and max(fast) == max(r['count'] for r in rows):
        best += ' (the largest K run: try larger ones)'
    print(f'largest K faster than real time at {args.rate:g} Hz: {best}')
    if args.plot:
        plot(rows, args.rate, args.machine, args.plot)
        print(f'plot: {args.plot}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
