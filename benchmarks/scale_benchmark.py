#!/usr/bin/env python3
"""How many machines one host runs in lockstep: periods per second against the machine count.

For each count K (``--counts``, default 1 2 3 4 6 8), ``scenarios/machine_tracking.py
--machine M --count K`` runs K independent closed loops of the machine in one ROS domain
(namespaces ``/crane1`` .. ``/craneK`` for the crane: each its plant, reference, controller
and simulation clock; one recorder for all, unless ``--no-record``) in lockstep at the control
rate ``--rate`` (default 1000 Hz) for ``--duration`` simulated seconds (default 5). Printed
per K, from the plants' own summaries (periods over each plant's wall time from its first
period to its last) and the recording:

* periods/s of each machine: the slowest and the mean; a machine runs faster than real time
  when its periods/s exceed the control rate;
* periods/s of all machines together (the host's throughput);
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
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def recorded_counts(bag: Path) -> dict[str, int]:
    """Messages per topic in a rosbag2 folder's metadata.yaml."""
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: int(t['message_count'])
            for t in meta['topics_with_message_count']}


def run_count(machine: str, count: int, rate: float, duration: float, record: bool,
              work: Path) -> dict:
    """One run of ``count`` machines; the figures of the module's list."""
    from hydro_scenarios.runs import fleet_namespaces
    out = work / f'{machine}-x{count}-{"rec" if record else "norec"}'
    cmd = [sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'), '--machine',
           machine, '--count', str(count), '--rate', str(rate), '--duration', str(duration),
           '--mode', 'lockstep', '--no-report', '--out', str(out)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f'{count} x {machine} failed (exit {proc.returncode}):\n'
                           f'{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}')
    rates, periods, missed, lost, published = [], 0, 0, 0, 0
    counts = recorded_counts(out / 'bag') if record else {}
    for ns in fleet_namespaces(machine, count):
        s = json.loads((out / ns.strip('/') / 'plant_summary.json').read_text())
        rates.append(s['periods'] / s['wall_s'])
        periods += s['periods']
        missed += s['supervisor']['missed_periods']
        for topic, n in s['published'].items():
            published += n
            if record:
                lost += max(0, n - counts.get(topic, 0))
    return {'count': count, 'record': record, 'slowest': min(rates),
            'mean': sum(rates) / len(rates), 'total': sum(rates), 'periods': periods,
            'missed': missed, 'lost': lost if record else None, 'published': published,
            'run_wall_s': wall}


def plot(rows: list[dict], rate: float, machine: str, path: Path) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    for record, style in ((True, '-'), (False, '--')):
        rs = [r for r in rows if r['record'] is record]
        if not rs:
            continue
        label = 'one recorder' if record else 'no recorder'
        ks = [r['count'] for r in rs]
        ax.plot(ks, [r['slowest'] for r in rs], 'o' + style, color='C0',
                label=f'slowest machine ({label})')
        ax.plot(ks, [r['total'] for r in rs], 's' + style, color='C1',
                label=f'all machines together ({label})')
    ax.axhline(rate, color='k', lw=0.8, ls=':', label=f'real time ({rate:g} Hz)')
    ax.set_xlabel('machines K (each plant + reference + controller)')
    ax.set_ylabel('lockstep periods / s')
    ax.set_title(f'{machine}: K machines in lockstep on one host ({os.cpu_count()} cores)')
    ax.set_ylim(bottom=0)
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
    ap.add_argument('--no-record', action='store_true',
                    help='also run each K without the recorder (its share of the cost)')
    ap.add_argument('--plot', type=Path, default=None, metavar='FILE.png',
                    help='write periods/s against K as a PNG')
    args = ap.parse_args(argv)
    if any(k < 1 for k in args.counts):
        ap.error('--counts: every count must be at least 1')
    rows = []
    with tempfile.TemporaryDirectory(prefix='hydro-scale-') as tmp:
        for k in args.counts:
            for record in (True, False) if args.no_record else (True,):
                try:
                    r = run_count(args.machine, k, args.rate, args.duration, record, Path(tmp))
                except RuntimeError as exc:
                    print(f'scale benchmark: {exc}', file=sys.stderr)
                    return 1
                rows.append(r)
                print(f"K={k:2d} {'recorder' if record else 'no recorder':11s} slowest "
                      f"{r['slowest']:7.0f} periods/s, mean {r['mean']:7.0f}, all "
                      f"{r['total']:7.0f}; missed {r['missed']}, lost by the recorder "
                      f"{r['lost'] if record else '-'} of {r['published']}; run "
                      f"{r['run_wall_s']:.0f} s", flush=True)
    print()
    print(f'{args.machine}, lockstep at {args.rate:g} Hz, {args.duration:g} simulated s per '
          f'machine, {os.cpu_count()} cores')
    print('| K | recorder | slowest machine periods/s | x real time | mean | all machines '
          '| slowest / K=1 | missed | lost by the recorder |')
    print('|---|---|---|---|---|---|---|---|---|')
    for record in (True, False):
        rs = [r for r in rows if r['record'] is record]
        one = next((r for r in rs if r['count'] == 1), None)
        for r in rs:
            ratio = f"{r['slowest'] / one['slowest']:.2f}" if one else 'n/a'
            print(f"| {r['count']} | {'one' if record else 'none'} | {r['slowest']:.0f} | "
                  f"{r['slowest'] / args.rate:.2f} | {r['mean']:.0f} | {r['total']:.0f} | "
                  f"{ratio} | {r['missed']} | {r['lost'] if record else '-'} |")
    for record in (True, False):
        rs = [r for r in rows if r['record'] is record]
        if not rs:
            continue
        fast = [r['count'] for r in rs if r['slowest'] > args.rate]
        what = 'with one recorder' if record else 'without a recorder'
        best = str(max(fast)) if fast else 'none (not even K = 1)'
        if fast and max(fast) == max(r['count'] for r in rs):
            best += ' (the largest K run: try larger ones)'
        print(f'largest K faster than real time at {args.rate:g} Hz {what}: {best}')
    if args.plot:
        plot(rows, args.rate, args.machine, args.plot)
        print(f'plot: {args.plot}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
