#!/usr/bin/env python3
"""Speed of the pressure-coupling drive, in process and as a lockstep node graph beside the
crane's, measured in one run.

Prints, from one invocation on this machine:

(a) in-process simulation speed of the drive model (simulated seconds per wall second): one
    parameter set and a batch of 64, open loop from an input series (``simulate``), and the
    plant adapter stepped period by period (``step_one``, what the plant node calls);
(b) the closed loop in process (adapter + each speed family's law, the bench program
    included: :func:`hydro_scenarios.inprocess.run_lockstep`), simulated s per wall s;
(c) lockstep node graphs, all their processes, recorder on, periods per second and the
    real-time factor (periods/s over the control rate): the crane scenario (PID, 1 kHz) and
    the drive with one AFSMC node and with an AFSMC node beside a bench node (500 Hz), run
    alternately ``--rounds`` times; the medians and the ratio drive/crane.

Speed figures come from this script only, never from timed test assertions.
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MACHINE = 'pressure_coupling_drive'


def in_process(duration: float) -> dict:
    from hydro_plants.machines import make_adapter
    from hydro_plants.pressure_coupling_drive import PressureCouplingDrive, load_drive_params
    p = load_drive_params()
    n = int(duration * 500)
    u = 2.0 + 1.5 * np.sin(2 * np.pi * 0.1 * np.arange(n) * 2e-3)
    one = PressureCouplingDrive(p)
    one.simulate(u[:10])                     # compile outside the timing
    t = time.perf_counter()
    one.simulate(u)
    single = duration / (time.perf_counter() - t)
    batch = PressureCouplingDrive([p] * 64)
    batch.simulate(u[:10])
    t = time.perf_counter()
    batch.simulate(u)
    batched = 64 * duration / (time.perf_counter() - t)
    a = make_adapter(MACHINE, params_file='', preset='', control_period=2e-3, seed=0)
    a.step(0.0, [0.0, -1.0, 0.0])
    t = time.perf_counter()
    for k in range(n):
        a.step(k * 2e-3, [float(u[k]), -1.0, 0.0])
        a.measure(k)
    stepped = duration / (time.perf_counter() - t)
    return {'open_loop_one_set_x_realtime': single,
            'open_loop_batch64_x_realtime_per_set': batched,
            'adapter_step_and_measure_x_realtime': stepped}


def closed_loop(duration: float) -> dict:
    from hydro_scenarios.pressure_coupling_drive import compare as dc
    case = dc.Case('multiple_step')
    out = {}
    for fam in dc.FAMILIES:
        dc.run_case(fam, case, duration_s=0.1)           # first calls outside the timing
        t = time.perf_counter()
        dc.run_case(fam, case, duration_s=duration)
        out[f'closed_loop_{fam}_x_realtime'] = duration / (time.perf_counter() - t)
    return out


def crane_graph(tmp: Path, duration: float, tag: str) -> dict:
    out = tmp / f'crane-{tag}'
    subprocess.run([sys.executable, str(ROOT / 'scenarios' / 'crane_tracking.py'),
                    '--duration', str(duration), '--no-report', '--out', str(out)],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    s = json.loads((out / 'plant_summary.json').read_text())
    return {'periods_per_s': s['periods'] / s['wall_s'], 'rate_hz': s['control_rate_hz'],
            'missed': s['supervisor']['missed_periods']}


def drive_graph(tmp: Path, duration: float, tag: str, bench_node: bool) -> dict:
    from hydro_scenarios.runs import run_machine
    args = SimpleNamespace(mode='lockstep', rate=500.0, duration=duration, seed=0,
                           plant_params='', preset='', load='', watchdog_periods=10,
                           trajectory='', domain_id=None)
    ctrl = ([{'family': 'afsmc', 'id': 'afsmc', 'channels': ['dcm_voltage']},
             {'family': 'bench', 'id': 'bench', 'channels': ['pump', 'brake_torque']}]
            if bench_node else [{'family': 'afsmc', 'id': 'afsmc'}])
    s = run_machine(args, tmp / f'drive-{tag}', ctrl, MACHINE, quiet=True)
    return {'periods_per_s': s['periods'] / s['wall_s'], 'rate_hz': s['control_rate_hz'],
            'missed': s['supervisor']['missed_periods']}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--duration', type=float, default=20.0,
                    help='simulated seconds of each in-process run (default 20)')
    ap.add_argument('--graph-duration', type=float, default=10.0,
                    help='simulated seconds of each node-graph run (default 10)')
    ap.add_argument('--rounds', type=int, default=2, help='node-graph rounds (default 2)')
    ap.add_argument('--no-graph', action='store_true', help='in-process parts only')
    args = ap.parse_args()
    a = in_process(args.duration)
    print('(a) in process, open loop and the adapter (simulated s per wall s):')
    for k, v in a.items():
        print(f'    {k:42s} {v:10.1f}')
    b = closed_loop(args.duration)
    print('(b) closed loop in process, adapter + law (simulated s per wall s):')
    for k, v in b.items():
        print(f'    {k:42s} {v:10.1f}')
    result = {'in_process': a, 'closed_loop': b}
    if not args.no_graph:
        runs: dict[str, list[dict]] = {'crane_pid_1khz': [], 'drive_afsmc_500hz': [],
                                       'drive_afsmc_bench_500hz': []}
        with tempfile.TemporaryDirectory() as tmp:
            for r in range(args.rounds):
                runs['crane_pid_1khz'].append(crane_graph(Path(tmp), args.graph_duration,
                                                          str(r)))
                runs['drive_afsmc_500hz'].append(drive_graph(Path(tmp), args.graph_duration,
                                                             f'{r}a', False))
                runs['drive_afsmc_bench_500hz'].append(drive_graph(
                    Path(tmp), args.graph_duration, f'{r}b', True))
        print(f'(c) lockstep node graphs, recorder on, {args.rounds} rounds alternating '
              '(periods per s; x real time):')
        med = {}
        for k, rs in runs.items():
            pps = [x['periods_per_s'] for x in rs]
            med[k] = statistics.median(pps)
            rt = med[k] / rs[0]['rate_hz']
            print(f'    {k:26s} median {med[k]:8.0f} periods/s  ({rt:.2f} x real time; runs '
                  f'{", ".join(f"{x:.0f}" for x in pps)}; missed '
                  f'{max(x["missed"] for x in rs)})')
        for k in ('drive_afsmc_500hz', 'drive_afsmc_bench_500hz'):
            ratio = med[k] / med['crane_pid_1khz']
            print(f'    ratio {k} / crane_pid_1khz periods/s: {ratio:.2f}')
        result['graph'] = runs
    print(json.dumps(result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
