#!/usr/bin/env python3
"""Realtime timing of the node graph, quiet and under a parallel load, measured in one run.

For each machine (``--machines``, default the crane and the pneumatic cylinder) and control
rate (``--rates``, default 1000 and 500 Hz), the machine's closed-loop scenario
(``scenarios/machine_tracking.py``: recorder, plant, reference, controller as separate
processes, realtime mode, its default controller and manoeuvre) runs ``--duration`` wall
seconds (60) three times: on the machine as it is ("quiet"), with ``--load`` busy processes
beside it (default: one per CPU core, each a tight Python loop at normal priority: the
kind of load a diagnosis or a test suite puts on a shared machine), and under the same load
with the loop's two processes given realtime scheduling and a core each ("priority": the
scenario's ``--node-prefix plant='chrt -f 50 taskset -c 1'`` and
``controller='chrt -f 49 taskset -c 0'``; needs root or CAP_SYS_NICE, and two cores).
``--variants`` picks among them. Printed per run, from the plant's own summary and the
recording:

* deadline misses: ticks later than one period, and period slots skipped by late ticks (not
  made up), in per cent of the slots;
* periods without a valid command (the plant held the last one or, after the watchdog's
  periods, went neutral) and the watchdog's trips;
* command age p50 / p99 (from the measurement a command answers to the tick it is applied);
* messages lost by the recorder: per topic published by the plant minus recorded, the largest
  over the plant's topics (and the sum).

Then, per machine and rate, the ratios loaded / quiet and priority / quiet. A figure of this
script is of this machine on this day: run it where the graph will run. Speed and timing
figures come from this script only, never from timed test assertions.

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

# a busy loop that ends with the benchmark: it polls whether its parent is still this
# process, so a benchmark killed by any signal leaves no load behind
BURN = ('import os, sys\nparent = int(sys.argv[1])\nn = 0\nwhile True:\n    n += 1\n'
        '    if n % 1000000 == 0 and os.getppid() != parent:\n        break\n')


def recorded_counts(bag: Path) -> dict[str, int]:
    """Messages per topic in a rosbag2 folder's metadata.yaml."""
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: int(t['message_count'])
            for t in meta['topics_with_message_count']}


VARIANTS = ('quiet', 'loaded', 'priority')
PRIORITY = ['--node-prefix', 'plant=chrt -f 50 taskset -c 1',
            '--node-prefix', 'controller=chrt -f 49 taskset -c 0']


def one_run(tmp: Path, machine: str, rate: float, duration: float, load: int,
            domain: int | None, variant: str = '') -> dict:
    variant = variant or ('loaded' if load else 'quiet')
    out = tmp / f'{machine}-{rate:g}-{variant}'
    cmd = [sys.executable, str(ROOT / 'scenarios' / 'machine_tracking.py'), '--machine',
           machine, '--mode', 'realtime', '--rate', f'{rate:g}', '--duration',
           f'{duration:g}', '--no-report', '--out', str(out)]
    if variant == 'priority':
        cmd += PRIORITY
    if domain is not None:
        cmd += ['--domain-id', str(domain)]
    burners = [subprocess.Popen([sys.executable, '-c', BURN, str(os.getpid())])
               for _ in range(load)]
    try:
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              text=True)
        wall = time.perf_counter() - t0
    finally:
        for b in burners:
            b.kill()
            b.wait()
    if proc.returncode != 0:
        raise RuntimeError(f'{" ".join(cmd)} failed ({proc.returncode}): '
                           f'{proc.stderr.strip().splitlines()[-3:]}')
    s = json.loads((out / 'plant_summary.json').read_text())
    rt, sup = s.get('realtime') or {}, s['supervisor']
    skipped = int(rt.get('skipped_slots', 0))
    slots = max(int(s['periods']) + skipped, 1)
    rec = recorded_counts(out / 'bag')
    published = {k: int(v) for k, v in s.get('published', {}).items()}
    lost = {k: max(v - rec.get(k, 0), 0) for k, v in published.items()}
    # the plant waits (5 s at most) for its reliable subscribers to acknowledge its last
    # messages before it exits; a warning means the recorder was still behind then
    unacked = 'not every subscriber acknowledged' in (out / 'logs' / 'plant.log').read_text()
    return {'machine': machine, 'rate': rate, 'load': load, 'variant': variant,
            'periods': s['periods'],
            'slots': slots, 'deadline_misses': int(rt.get('deadline_misses', 0)),
            'skipped_slots': skipped, 'late_pct': 100.0 * (int(rt.get('deadline_misses', 0))
                                                          + skipped) / slots,
            'without_command': int(sup['missed_periods']),
            'without_command_pct': 100.0 * int(sup['missed_periods']) / slots,
            'watchdog_trips': int(sup['watchdog_trips']),
            'age_p50_ms': 1e3 * float(rt.get('command_age_p50_s') or 0.0),
            'age_p99_ms': 1e3 * float(rt.get('command_age_p99_s') or 0.0),
            'lost_max': max(lost.values(), default=0), 'lost_sum': sum(lost.values()),
            'published': published, 'recorded': rec, 'scenario_wall_s': wall,
            'recorder_behind_at_end': unacked}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--machines', nargs='+', default=['forestry_crane', 'pneumatic_cylinder'])
    ap.add_argument('--rates', type=float, nargs='+', default=[1000.0, 500.0])
    ap.add_argument('--duration', type=float, default=60.0,
                    help='wall seconds of each realtime run (default 60)')
    ap.add_argument('--load', type=int, default=os.cpu_count() or 2,
                    help='busy processes beside the loaded runs (default: one per core)')
    ap.add_argument('--variants', nargs='+', choices=VARIANTS, default=list(VARIANTS),
                    help='which runs per machine and rate (default all three)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain id of the runs (default: a free one per run)')
    ap.add_argument('--json', default='', help='write every run\'s figures here')
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix='hydro-rt-bench-') as tmp:
        for machine in args.machines:
            for rate in args.rates:
                for variant in args.variants:
                    load = 0 if variant == 'quiet' else args.load
                    try:
                        r = one_run(Path(tmp), machine, rate, args.duration, load,
                                    args.domain_id, variant)
                    except (RuntimeError, OSError, KeyError, ValueError) as exc:
                        print(f'run failed: {exc}', file=sys.stderr)
                        return 1
                    rows.append(r)
                    print(f"{machine} {rate:g} Hz {variant} (load {load}): "
                          f"late {r['late_pct']:.1f} % ({r['deadline_misses']} misses, "
                          f"{r['skipped_slots']} skipped of {r['slots']}), without command "
                          f"{r['without_command_pct']:.1f} %, trips {r['watchdog_trips']}, "
                          f"age p50/p99 {r['age_p50_ms']:.2f}/{r['age_p99_ms']:.2f} ms, "
                          f"recorder lost {r['lost_max']} (sum {r['lost_sum']})"
                          + (', recorder still behind when the plant ended'
                             if r['recorder_behind_at_end'] else ''),
                          file=sys.stderr, flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    print('| machine | rate | run | late (missed + skipped) | without command | watchdog '
          'trips | command age p50 / p99 | lost by the recorder (max per topic) |')
    print('|---|---|---|---|---|---|---|---|')
    for r in rows:
        what = r['variant'] + (f" ({r['load']} busy)" if r['load'] else '')
        print(f"| {r['machine']} | {r['rate']:g} Hz | {what} | "
              f"{r['late_pct']:.2f} % | {r['without_command_pct']:.2f} % | "
              f"{r['watchdog_trips']} | {r['age_p50_ms']:.2f} / {r['age_p99_ms']:.2f} ms | "
              f"{r['lost_max']} |")
    if 'quiet' in args.variants and len(args.variants) > 1:
        print('\nratios to quiet (late %, command age p99):')
    for machine in args.machines:
        for rate in args.rates:
            same = [r for r in rows if r['machine'] == machine and r['rate'] == rate]
            q = next((r for r in same if r['variant'] == 'quiet'), None)
            if q is None:
                continue
            for o in same:
                if o is q:
                    continue
                late = (o['late_pct'] / q['late_pct'] if q['late_pct'] > 0
                        else float('inf'))
                age = (o['age_p99_ms'] / q['age_p99_ms'] if q['age_p99_ms'] > 0
                       else float('inf'))
                print(f"  {machine} {rate:g} Hz {o['variant']} / quiet: late x{late:.2f}, "
                      f'age p99 x{age:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
