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
the lean spinner and with the executor.

(e) the cost of the standard parameter services the plant, controller and reference nodes
serve (``ros2 param``): the crane node set of (c) started as the scenario starts it, lockstep,
recorder on, with ``parameter_services`` true and false, alternating on/off/off/on in the same
invocation; printed as periods/s of each and the ratio on/off of the medians; and (e'), in
this process, the cost of one lean-spinner wait with and without the services. ``--only e``
runs this part alone. Speed figures come from this script only, never from timed test
assertions.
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
DOMAIN_ID: int | None = None     # --domain-id: the first node set's id (None: free ones)
_sets = [0]


def next_domain() -> int | None:
    """The domain id of the next node set: --domain-id, +1, +2, ... (each set keeps its
    reservation until the script exits), or None (a free one)."""
    if DOMAIN_ID is None:
        return None
    _sets[0] += 1
    return DOMAIN_ID + _sets[0] - 1


def last_json(log: Path) -> dict:
    for line in reversed(log.read_text().splitlines()):
        if line.startswith('{'):
            return json.loads(line)
    raise RuntimeError(f'no result in {log}:\n{log.read_text()[-2000:]}')


def bench_pingpong(tmp: Path, periods: int, spinner: str) -> dict:
    run = tmp / f'pingpong-{spinner}'
    nodes = NodeSet(run, domain_id=next_domain())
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
    nodes = NodeSet(run, domain_id=next_domain())
    bare = [sys.executable, str(HERE / 'bare_graph.py'), '--spinner', spinner, '--codec', codec]
    try:
        nodes.start('recorder', 'hydro_recording.recorder_node',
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
    dom = next_domain()
    if dom is not None:
        cmd += ['--domain-id', str(dom)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    s = json.loads((out / 'plant_summary.json').read_text())
    return {'periods_per_s': s['periods'] / s['wall_s'],
            'missed': s['supervisor']['missed_periods']}


def bench_node_set(tmp: Path, periods: int, services: bool, tag: str) -> dict:
    """The crane node set as ``hydro_scenarios.runs.run_machine`` starts it (recorder,
    plant, reference, smc1_sd; lockstep), with the nodes' parameter services on or off."""
    from types import SimpleNamespace
    from hydro_scenarios.runs import controller_params
    run = tmp / f'nodes-{tag}'
    nodes = NodeSet(run, domain_id=next_domain())
    args = SimpleNamespace(mode='lockstep', rate=1000.0)
    try:
        nodes.start('recorder', 'hydro_recording.recorder_node',
                    {'output': str(run / 'bag'), 'machine': 'forestry_crane'}, namespace='/crane')
        nodes.start('plant', 'hydro_plants.plant_node', {
            'machine': 'forestry_crane', 'mode': 'lockstep', 'control_rate': 1000.0,
            'duration': periods / 1000.0, 'seed': 0, 'preset': 'nominal',
            'summary_path': str(run / 'plant_summary.json'), 'min_state_subscribers': 2,
            'min_clock_subscribers': 2, 'min_topic_subscribers': 1,
            'parameter_services': services}, namespace='/crane', ends_run=True)
        nodes.start('reference', 'hydro_controllers.reference_node', {
            'machine': 'forestry_crane', 'mode': 'lockstep', 'control_rate': 1000.0,
            'min_subscribers': 2, 'parameter_services': services}, namespace='/crane')
        nodes.start('controller_smc1_sd', 'hydro_controllers.controller_node',
                    {**controller_params(args, 'smc1_sd', 'smc1_sd', machine='forestry_crane'),
                     'parameter_services': services},
                    namespace='/crane', node_name='controller_smc1_sd')
        nodes.wait(timeout=120 + periods / 100)
    finally:
        nodes.stop()
    s = json.loads((run / 'plant_summary.json').read_text())
    return {'periods_per_s': s['periods'] / s['wall_s'],
            'missed': s['supervisor']['missed_periods']}


def bench_parameter_services(tmp: Path, periods: int, rounds: int = 2) -> dict:
    """(e): the node set with parameter services on and off, alternating in the order
    on, off, off, on, ... (so that a drift of the machine or a run's effect on the next
    one falls on both alike)."""
    runs: dict[bool, list[float]] = {True: [], False: []}
    for i in range(rounds):
        for services in ((True, False) if i % 2 == 0 else (False, True)):
            tag = f"{'on' if services else 'off'}{i}"
            runs[services].append(bench_node_set(tmp, periods, services, tag)['periods_per_s'])
    on, off = runs[True], runs[False]
    med_on, med_off = float(np.median(on)), float(np.median(off))
    return {'on_periods_per_s': on, 'off_periods_per_s': off, 'median_on': med_on,
            'median_off': med_off, 'on_over_off': med_on / med_off,
            'spinner': bench_spinner_services()}


def bench_spinner_services(calls: int = 20000) -> dict:
    """(e'): in this process, the cost of one ``LeanSpinner.spin_once(0)`` of a node with six
    subscriptions (nothing published), without parameter services, with them (served at most
    every 10 ms, as the nodes do) and with them in every wait."""
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter_service import ParameterService
    from sensor_msgs.msg import JointState
    from hydro_msgs_py.spin import LeanSpinner
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    out = {}
    try:
        for key, services, poll in (('none', False, 0.01), ('gated', True, 0.01),
                                    ('every_wait', True, 0.0)):
            node = Node(f'spin_probe_{key}', context=ctx, start_parameter_services=False)
            if services:
                ParameterService(node)
            for i in range(6):
                node.create_subscription(JointState, f'/spin_probe/t{i}', lambda m: None, 10,
                                         raw=True)
            spinner = LeanSpinner(node, service_poll_s=poll)
            for _ in range(1000):
                spinner.spin_once(0.0)
            t = time.perf_counter()
            for _ in range(calls):
                spinner.spin_once(0.0)
            out[f'{key}_us'] = (time.perf_counter() - t) / calls * 1e6
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
    out['gated_over_none'] = out['gated_us'] / out['none_us']
    out['every_wait_over_none'] = out['every_wait_us'] / out['none_us']
    return out


def print_services(e: dict) -> None:
    def rates(key):
        return ' '.join(f'{v:6.0f}' for v in e[key])
    print(f"(e) node set, parameter services on  {rates('on_periods_per_s')}"
          f" periods/s (median {e['median_on']:.0f})")
    print(f"    node set, parameter services off {rates('off_periods_per_s')}"
          f" periods/s (median {e['median_off']:.0f})")
    print(f"    on/off = {e['on_over_off']:.3f}")
    sp = e['spinner']
    print(f"(e') spin_once(0), 6 subscriptions: {sp['none_us']:.1f} us without parameter "
          "services, "
          f"{sp['gated_us']:.1f} us with them served every 10 ms ({sp['gated_over_none']:.2f}), "
          f"{sp['every_wait_us']:.1f} us in every wait ({sp['every_wait_over_none']:.2f})")


def bench_in_process(duration: float) -> dict:
    from hydro_plants.forestry_crane import ForestryCrane, load_crane_params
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
        from hydro_controllers.registry import make_controller
        from hydro_controllers.trajectories import default_trajectory
        from hydro_plants.machines import make_adapter
        from hydro_scenarios.inprocess import run_lockstep
        m = 'forestry_crane'

        def adapter():
            return make_adapter(m, params_file=None, preset=None, control_period=1e-3, seed=0)
        ctrl = make_controller('smc1_sd', machine=m)
        # the law's first call loads its compiled model terms (0.5-1 s): outside the timing
        run_lockstep(adapter(), ctrl, default_trajectory(m), 0.01, 1000.0)
        t = time.perf_counter()
        run_lockstep(adapter(), ctrl, default_trajectory(m), duration, 1000.0)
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
    ap.add_argument('--only', choices=('e',), default=None,
                    help='run one part alone: e = parameter services on vs off')
    ap.add_argument('--rounds', type=int, default=2,
                    help='on/off alternations of (e) (default 2)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain id of the first node set, the next ones count up '
                         '(default: a free one per set)')
    args = ap.parse_args()
    global DOMAIN_ID
    DOMAIN_ID = args.domain_id
    if args.only == 'e':
        with tempfile.TemporaryDirectory(prefix='hydro-bench-') as d:
            print('benchmark: (e) parameter services on/off ...', file=sys.stderr, flush=True)
            e = bench_parameter_services(Path(d), args.periods, args.rounds)
        print_services(e)
        print(json.dumps({'e_parameter_services': e}))
        return 0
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
        print('benchmark: (e) parameter services on/off ...', file=sys.stderr, flush=True)
        e = bench_parameter_services(tmp, args.periods, args.rounds)
        print('benchmark: (d) in-process ...', file=sys.stderr, flush=True)
        d_ = bench_in_process(20.0)
    res = {'e_parameter_services': e, 'a_pingpong': a, 'a_pingpong_executor': a_ex,
           'b_bare_graph': b, 'b_bare_graph_rclpy_messages': b_msg, 'b_bare_graph_executor': b_ex,
           'c_crane_scenario': c, 'd_in_process': d_,
           'ratios': {'c_over_b': c['periods_per_s'] / b['periods_per_s'],
                      'c_over_a': c['periods_per_s'] / a['round_trips_per_s'],
                      'c_x_realtime_at_1kHz': c['periods_per_s'] / 1000.0}}
    print(f"(a) ping-pong            {a['round_trips_per_s']:8.0f} round trips/s "
          f"(median {a['median_ms']:.2f} ms, p99 {a['p99_ms']:.2f} ms)")
    print(f"    same with rclpy's SingleThreadedExecutor {a_ex['round_trips_per_s']:8.0f} "
          "round trips/s")
    print(f"(b) bare graph           {b['periods_per_s']:8.0f} periods/s "
          "(CDR bytes and raw takes, lean spinner: as the hydro nodes)")
    print(f"    same with rclpy message objects          {b_msg['periods_per_s']:8.0f} periods/s")
    print(f"    rclpy messages and SingleThreadedExecutor {b_ex['periods_per_s']:8.0f} periods/s")
    print(f"(c) crane scenario       {c['periods_per_s']:8.0f} periods/s "
          f"(missed periods {c['missed']})")
    r = res['ratios']
    print(f"    (c)/(b) = {r['c_over_b']:.2f}   (c)/(a) = {r['c_over_a']:.2f}   "
          f"(c) = {r['c_x_realtime_at_1kHz']:.2f} x real time at 1 kHz")
    print_services(e)
    for k, v in d_.items():
        print(f"(d) {k:36s} {v if isinstance(v, str) else f'{v:10.0f}'}")
    print(json.dumps(res))
    return 0


if __name__ == '__main__':
    sys.exit(main())
