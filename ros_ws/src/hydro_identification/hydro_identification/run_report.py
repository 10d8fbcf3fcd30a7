"""The report of one closed-loop run: metrics, plots, report.json and report.md.

Reads the run's recording (never the plant's internals: what a user of a real machine would
have) and the plant's summary (watchdog, bad-command and realtime counters), and writes:

* ``report.json``: the metrics a program reads;
* ``report.md``: what a person reads;
* ``tracking.png``, ``error.png``, ``command.png``, ``pressures.png``.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydro_controllers import metrics
from hydro_identification.bag import open_recording
from hydro_msgs_py.interfaces import machine_interface

NS = 1_000_000_000


@dataclass
class RunData:
    """Time series of a run, joined on the measurement stamps (s)."""

    t: np.ndarray            # s
    position: np.ndarray     # measured joint position (encoder)
    reference: np.ndarray
    command: np.ndarray      # command answering each stamp (nan where none was recorded)
    source: list[str]        # controller that sent each command ('' where none)
    pressures: dict[str, np.ndarray]
    topic_counts: dict[str, int]
    claims: list[dict]
    joint: str = 'joint'
    unit: str = 'rad'


def _stamp(msg) -> int:
    return int(msg.header.stamp.sec) * NS + int(msg.header.stamp.nanosec)


def load_run(bag_dir: Path, machine: str = 'forestry_crane') -> RunData:
    """Read a run's recording into aligned arrays."""
    mi = machine_interface(machine)
    rec = open_recording(bag_dir)
    js = {}
    for _, _, msg in rec.messages(mi.joint_states):
        js[_stamp(msg)] = float(msg.position[0])
    stamps = np.array(sorted(js), dtype=np.int64)
    idx = {s: i for i, s in enumerate(stamps)}
    n = len(stamps)
    ref = np.full(n, np.nan)
    for _, _, msg in rec.messages(mi.reference):
        i = idx.get(_stamp(msg))
        if i is not None and len(msg.points):
            ref[i] = float(msg.points[0].positions[0])
    cmd = np.full(n, np.nan)
    src = [''] * n
    for _, _, msg in rec.messages(mi.command):
        i = idx.get(_stamp(msg))
        if i is not None and np.isnan(cmd[i]):
            cmd[i] = float(msg.position[0])
            src[i] = msg.header.frame_id
    pressures = {}
    for name in mi.pressures:
        arr = np.full(n, np.nan)
        for _, _, msg in rec.messages(mi.pressure(name)):
            i = idx.get(_stamp(msg))
            if i is not None:
                arr[i] = float(msg.fluid_pressure)
        pressures[name] = arr
    claims = []
    if mi.active_controller in rec.topics:
        for _, _, msg in rec.messages(mi.active_controller):
            if len(msg.status):
                claims.append({'t': _stamp(msg) / NS, 'controller': msg.status[0].name,
                               'message': msg.status[0].message})
    counts = {name: info.count for name, info in rec.topics.items()}
    t = (stamps - (stamps[0] if n else 0)) / NS
    return RunData(t, np.array([js[s] for s in stamps]), ref, cmd, src, pressures, counts,
                   claims, mi.joints[0], mi.joint_units[0])


def compute_metrics(d: RunData, unit: str = 'rad') -> dict[str, Any]:
    ok = ~np.isnan(d.reference)
    e = d.position[ok] - d.reference[ok]
    t = d.t[ok]
    band = metrics.settling_band(d.reference[ok]) if ok.any() else 0.0
    u_ok = ~np.isnan(d.command)
    span = float(d.t[-1] - d.t[0]) if len(d.t) > 1 else 1.0
    out: dict[str, Any] = {
        'samples': int(len(d.t)),
        'unit': unit,
        'rmse': metrics.rmse(e),
        'max_error': metrics.max_abs_error(e),
        'settling_band': band,
        'settling_time_s': metrics.settling_time(t, e, band) if band > 0 else 0.0,
        'chattering_index_per_s': metrics.chattering_index(d.command[u_ok], duration=span),
        'command_missing': int((~u_ok).sum()),
    }
    pa = d.pressures.get('chamber_a')
    if pa is not None:
        okp = ~np.isnan(pa)
        # 2-50 Hz: the hydraulic mode (~6 Hz) and chattering, not the transducer's white noise
        out['pressure_oscillation_pa'] = metrics.pressure_oscillation(d.t[okp], pa[okp],
                                                                      f_low=2.0, f_high=50.0)
    return out


def _plots(d: RunData, out: Path, title: str) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    files = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        files.append(name)

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(d.t, d.reference, 'k--', lw=1, label='reference')
    ax.plot(d.t, d.position, lw=1, label='measured (encoder)')
    ax.set(xlabel='time [s]', ylabel=f'{d.joint} [{d.unit}]', title=f'{title}: tracking')
    ax.legend()
    ax.grid(alpha=.3)
    save(fig, 'tracking.png')
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(d.t, 1e3 * (d.position - d.reference), lw=0.8)
    ax.set(xlabel='time [s]', ylabel=f'error [m{d.unit}]', title=f'{title}: tracking error')
    ax.grid(alpha=.3)
    save(fig, 'error.png')
    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(d.t, d.command, lw=0.6)
    for c in d.claims:
        ax.axvline(c['t'], color='r', lw=0.8, ls=':')
        ax.text(c['t'], 0.95, f" {c['controller']}", color='r', fontsize=8,
                transform=ax.get_xaxis_transform())
    ax.set(xlabel='time [s]', ylabel='valve command [-]', title=f'{title}: command')
    ax.grid(alpha=.3)
    save(fig, 'command.png')
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for name, arr in d.pressures.items():
        ax.plot(d.t, arr / 1e5, lw=0.7, label=name)
    ax.set(xlabel='time [s]', ylabel='pressure [bar]', title=f'{title}: pressures')
    ax.legend()
    ax.grid(alpha=.3)
    save(fig, 'pressures.png')
    return files


def swaps(d: RunData) -> list[dict]:
    """Changes of the commanding controller along the recorded commands."""
    out = []
    prev = None
    for t, s in zip(d.t, d.source):
        if s and s != prev:
            if prev is not None:
                out.append({'t': float(t), 'from': prev, 'to': s})
            prev = s
    return out


def write_run_report(run_dir: Path, scenario: dict[str, Any], machine: str = 'forestry_crane',
                     plots: bool = True) -> dict[str, Any]:
    """Write report.json, report.md and plots for the run in ``run_dir``; return the report."""
    run_dir = Path(run_dir)
    d = load_run(run_dir / 'bag', machine)
    plant = json.loads((run_dir / 'plant_summary.json').read_text())
    sup = plant['supervisor']
    report = {
        'scenario': scenario,
        'machine': machine,
        'metrics': compute_metrics(d, d.unit),
        'controllers': sorted({s for s in d.source if s}),
        'swaps': swaps(d),
        'claims': d.claims,
        'plant': {
            'periods': plant['periods'], 'simulated_s': plant['simulated_s'],
            'watchdog_trips': sup['watchdog_trips'], 'missed_periods': sup['missed_periods'],
            'rejected_nonfinite_commands': sup['rejected_nonfinite'],
            'clamped_commands': sup['clamped'], 'late_commands': plant['late_commands'],
            'events': sup['events'][:50], 'realtime': plant['realtime'],
        },
        'recording': {'path': 'bag', 'messages': d.topic_counts,
                      'published_by_plant': plant['published']},
    }
    if plots:
        report['plots'] = _plots(d, run_dir, scenario.get('title', machine))
    (run_dir / 'report.json').write_text(json.dumps(report, indent=1, default=float))
    (run_dir / 'report.md').write_text(render_markdown(report))
    return report


def render_markdown(r: dict[str, Any]) -> str:
    m = r['metrics']
    p = r['plant']
    sc = r['scenario']
    lines = [f"# Run report: {sc.get('title', r['machine'])}", '',
             '| setting | value |', '|---|---|']
    lines += [f'| {k} | {v} |' for k, v in sc.items() if k != 'title']
    lines += ['', '## Tracking', '', '| metric | value |', '|---|---|',
              f"| RMSE | {1e3 * m['rmse']:.3f} m{m['unit']} |",
              f"| max error | {1e3 * m['max_error']:.3f} m{m['unit']} |",
              f"| settling time (2 % band, {1e3 * m['settling_band']:.1f} m{m['unit']}) | "
              f"{m['settling_time_s']:.3f} s |",
              f"| chattering index (command total variation) | {m['chattering_index_per_s']:.3f} 1/s |"]
    if 'pressure_oscillation_pa' in m:
        lines.append(f"| chamber A pressure oscillation | {m['pressure_oscillation_pa'] / 1e5:.3f} bar |")
    lines += [f"| periods without a recorded command | {m['command_missing']} |", '',
              '## Plant supervision', '', '| counter | value |', '|---|---|',
              f"| periods simulated | {p['periods']} ({p['simulated_s']:.3f} s) |",
              f"| watchdog trips | {p['watchdog_trips']} |",
              f"| periods without a valid command | {p['missed_periods']} |",
              f"| non-finite commands rejected | {p['rejected_nonfinite_commands']} |",
              f"| out-of-range commands clamped | {p['clamped_commands']} |",
              f"| late commands | {p['late_commands']} |"]
    if p.get('realtime'):
        rt = p['realtime']
        lines += [f"| realtime deadline misses | {rt['deadline_misses']} |"]
        if 'command_age_mean_s' in rt:
            lines += [f"| command age mean / p99 / max | {1e3 * rt['command_age_mean_s']:.2f} / "
                      f"{1e3 * rt['command_age_p99_s']:.2f} / {1e3 * rt['command_age_max_s']:.2f} ms |"]
    if r['swaps']:
        lines += ['', '## Controller swaps', '']
        lines += [f"- t = {s['t']:.3f} s: {s['from']} -> {s['to']}" for s in r['swaps']]
    if p['events']:
        lines += ['', '## Plant events (first 50)', '']
        lines += [f"- t = {e['t']:.3f} s: {e['event']}" for e in p['events']]
    lines += ['', '## Recording', '', '| topic | messages recorded | published by plant |',
              '|---|---|---|']
    pub = r['recording']['published_by_plant']
    lines += [f'| {t} | {c} | {pub.get(t, "")} |' for t, c in r['recording']['messages'].items()]
    if r.get('plots'):
        lines += ['', '## Plots', ''] + [f'![{f}]({f})' for f in r['plots']]
    return '\n'.join(lines) + '\n'
