#!/usr/bin/env python3
"""Lockstep speed of the crane node set beside bare rclpy graphs, measured in one run.

Prints, from one invocation on this machine:

(a) a bare rclpy ping-pong between two processes (round trips per second);
(b) a bare rclpy graph of the same processes as the crane scenario (plant, reference,
    controller, recorder) exchanging the same messages per period, with no physics and no
    control (periods per second);
(c) the crane scenario itself, lockstep, all its processes, recorder on (periods per second);
(d) in-process simulation speed of the crane model (simulated seconds per wall second), one
    parameter set and a batch of 64, open loop from a command series, and closed loop with a
    controller object in the same process;

and the ratios (c)/(b), (c)/(a) and (c)/1000 (real time at 1 kHz). (b) runs three times: as
the hydro nodes exchange messages (serialized CDR bytes out, raw takes in, lean spinner: the
ratios refer to this one), with rclpy message objects, and with rclpy message objects and
rclpy's SingleThreadedExecutor, to show what the codec and the spinner buy; (a) runs with
the lean spinner and with the executor. Speed figures come from
this script only, never from timed test assertions.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hydro_scenarios.orchestration import NodeSet

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def last_json(log: Path) -> dict:
    for line in reversed(log.read_text().splitlines()):
        if line.startswith('{'):
            return json.loads(line)
    raise RuntimeError(f'no result in {log}:\n{log.read_text()[-2000:]}')


def bench_pingpong(tmp: Path, periods: int, spinner: str) -> dict:
    run = tmp / f'pingpong-{spinner}'
    nodes = NodeSet(run)
    bare = [sys.executable, str(HERE / 'bare_graph.py'), '--spinner', spinner, '--codec',
            'rclpy']
    try:
        nodes.start_cmd('pong', bare + ['pong'])
        nodes.start_cmd('ping', bare + ['ping', '--periods', str(periods)], ends_run=True)
        nodes.wait(timeout=300)
    finally:
        nodes.stop()
    return last_json(run / 'logs' / 'ping.log')


def bench_bare_graph(tmp: Path, periods: int, spinner: str, codec: str) -> dict:
    run = tmp / f'bare-{spinner}-{codec}'
    nodes = NodeSet(run)
    bare = [sys.executable, str(HERE / 'bare_graph.py'), '--spinner', spinner, '--codec', codec]
    try:
        nodes.start('recorder', 'hydro_identification.recorder_node',
                    {'output': str(run / 'bag'), 'machine': 'forestry_crane'}, namespace='/crane')
        nodes.start_cmd('plant', bare + ['plant', '--periods', str(periods), '--state-subs', '2',
                                         '--clock-subs', '2', '--topic-subs', '1'], ends_run=True)
        nodes.start_cmd('reference', bare + ['reference', '--ref-subs', '2'])
        nodes.start_cmd('controller', bare + ['controller', '--cmd-subs', '2'])
        nodes.wait(timeout=300)
    finally:
        nodes.stop()
    return last_json(run / 'logs' / 'plant.log')


def bench_scenario(tmp: Path, duration: float) -> dict:
    out = tmp / 'scenario'
    cmd = [sys.executable, str(ROOT / 'scenarios' / 'crane_tracking.py'), '--duration',
           str(duration), '--no-report', '--out', str(out)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    s = json.loads((out / 'plant_summary.json').read_text())
    return {'periods_per_s': s['periods'] / s['wall_s'], 'missed': s['supervisor']['missed_periods']}


def bench_in_process(duration: float) -> dict:
    from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
    from hydro_plants.sensors import CraneSensors
    p = load_crane_params()
    n = int(duration * 1000)
    u = 0.4 * np.sin(2 * np.pi * 0.3 * np.arange(n) * 1e-3)
    one = ForestryCrane(p)
    one.simulate(u[:10])                     # compile outside the timing
    t = time.perf_counter()
    one.simulate(u)
    single = duration / (time.perf_counter() - t)
    batch = ForestryCrane([p] * 64)
    t = time.perf_counter()
    batch.simulate(u)
    batched = 64 * duration / (time.perf_counter() - t)
    out = {'open_loop_one_set_x_realtime': single, 'open_loop_batch64_x_realtime_per_set': batched}
    try:
        from hydro_controllers.closed_loop import run_closed_loop
        from hydro_controllers.registry import make_controller
        from hydro_controllers.trajectories import default_trajectory
        ctrl = make_controller('smc1_sd')
        t = time.perf_counter()
        run_closed_loop(ForestryCrane(p), CraneSensors.from_params(p), ctrl,
                        default_trajectory('forestry_crane'), duration)
        out['closed_loop_smc1_sd_x_realtime'] = duration / (time.perf_counter() - t)
    except ImportError as exc:
        out['closed_loop_smc1_sd_x_realtime'] = f'unavailable: {exc}'
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--periods', type=int, default=10000,
                    help='periods of (a) and (b); (c) runs periods/1000 simulated seconds')
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix='hydro-bench-') as d:
        tmp = Path(d)
        print('benchmark: (a) ping-pong ...', file=sys.stderr, flush=True)
        a = bench_pingpong(tmp, args.periods, 'lean')
        a_ex = bench_pingpong(tmp, args.periods, 'executor')
        print('benchmark: (b) bare graph ...', file=sys.stderr, flush=True)
        b = bench_bare_graph(tmp, args.periods, 'lean', 'cdr')
        b_msg = bench_bare_graph(tmp, args.periods, 'lean', 'rclpy')
        b_ex = bench_bare_graph(tmp, args.periods, 'executor', 'rclpy')
        print('benchmark: (c) crane scenario ...', file=sys.stderr, flush=True)
        c = bench_scenario(tmp, args.periods / 1000)
        print('benchmark: (d) in-process ...', file=sys.stderr, flush=True)
        d_ = bench_in_process(20.0)
    res = {'a_pingpong': a, 'a_pingpong_executor': a_ex, 'b_bare_graph': b,
           'b_bare_graph_rclpy_messages': b_msg, 'b_bare_graph_executor': b_ex, 'c_crane_scenario': c, 'd_in_process': d_,
           'ratios': {'c_over_b': c['periods_per_s'] / b['periods_per_s'],
                      'c_over_a': c['periods_per_s'] / a['round_trips_per_s'],
                      'c_x_realtime_at_1kHz': c['periods_per_s'] / 1000.0}}
    print(f"(a) ping-pong            {a['round_trips_per_s']:8.0f} round trips/s "
          f"(median {a['median_ms']:.2f} ms, p99 {a['p99_ms']:.2f} ms)")
    print(f"    same with rclpy's SingleThreadedExecutor {a_ex['round_trips_per_s']:8.0f} round trips/s")
    print(f"(b) bare graph           {b['periods_per_s']:8.0f} periods/s "
          "(CDR bytes and raw takes, lean spinner: as the hydro nodes)")
    print(f"    same with rclpy message objects          {b_msg['periods_per_s']:8.0f} periods/s")
    print(f"    rclpy messages and SingleThreadedExecutor {b_ex['periods_per_s']:8.0f} periods/s")
    print(f"(c) crane scenario       {c['periods_per_s']:8.0f} periods/s "
          f"(missed periods {c['missed']})")
    r = res['ratios']
    print(f"    (c)/(b) = {r['c_over_b']:.2f}   (c)/(a) = {r['c_over_a']:.2f}   "
          f"(c) = {r['c_x_realtime_at_1kHz']:.2f} x real time at 1 kHz")
    for k, v in d_.items():
        print(f"(d) {k:36s} {v if isinstance(v, str) else f'{v:10.0f}'}")
    print(json.dumps(res))
    return 0


if __name__ == '__main__':
    sys.exit(main())
