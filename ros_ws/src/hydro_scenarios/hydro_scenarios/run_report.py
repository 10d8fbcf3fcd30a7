"""The report of one closed-loop run: metrics, plots, report.json and report.md.

Reads the run's recording (never the plant's internals: what a user of a real machine would
have) and the plant's summary (watchdog, bad-command and realtime counters), and writes:

* ``report.json``: the metrics a program reads;
* ``report.md``: what a person reads;
* ``tracking.png``, ``error.png``, ``command.png``, ``pressures.png``.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hydro_controllers import metrics
from hydro_recording.bag import open_recording
from hydro_msgs_py.interfaces import machine_interface

NS = 1_000_000_000


@dataclass
class RunData:
    """Time series of a run, joined on the measurement stamps (s)."""

    t: np.ndarray            # s
    position: np.ndarray     # measured joint position (encoder)
    reference: np.ndarray    # desired position at each measurement stamp (nan where unknown)
    command: np.ndarray      # command answering each stamp (nan where none was recorded)
    source: list[str]        # controller that sent each command ('' where none)
    pressures: dict[str, np.ndarray]
    topic_counts: dict[str, int]
    claims: list[dict]
    joint: str = 'joint'
    unit: str = 'rad'
    reference_join: str = 'exact'    # 'exact' (lockstep) or 'interpolated' (realtime)
    pressure_reference: str = 'gauge'
    t0_s: float = 0.0                # stamp of the first measurement (s): t = stamp - t0_s
    # every joint and command channel by the interface's names (the fields above are the
    # first joint's and the first channel's)
    positions: dict[str, np.ndarray] = field(default_factory=dict)
    references: dict[str, np.ndarray] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    commands: dict[str, np.ndarray] = field(default_factory=dict)
    oscillation_pressure: str | None = None   # the pressure whose oscillation is reported
    undecodable: dict[str, int] = field(default_factory=dict)  # topic -> messages skipped


def _stamp(msg) -> int:
    return int(msg.header.stamp.sec) * NS + int(msg.header.stamp.nanosec)


def join_reference(stamps: np.ndarray, ref_stamps: np.ndarray, ref_pos: np.ndarray,
                   max_gap_periods: float = 3.0) -> tuple[np.ndarray, str]:
    """The reference at each measurement stamp.

    In lockstep every reference is stamped with the period it is for, so the stamps match
    exactly. In realtime the reference node answers the joint state stamped s with the
    trajectory sampled at s + h and stamped s + h (one period of preview), while the plant's
    next measurement is stamped with the wall clock of its next tick, so no stamp matches;
    both are on the same time line, so the reference is interpolated linearly between the
    two reference samples around each measurement stamp. Where those two are further apart
    than ``max_gap_periods`` median reference periods (a gap), or outside the reference's
    span, the reference is unknown (nan). Returns (reference, 'exact' | 'interpolated').
    """
    n = len(stamps)
    out = np.full(n, np.nan)
    if n == 0 or len(ref_stamps) == 0:
        return out, 'exact'
    order = np.argsort(ref_stamps, kind='stable')
    rs, rp = ref_stamps[order], ref_pos[order]
    keep = np.concatenate(([True], np.diff(rs) > 0))      # first sample of a stamp wins
    rs, rp = rs[keep], rp[keep]
    pos = np.searchsorted(rs, stamps)
    exact = (pos < len(rs)) & (rs[np.minimum(pos, len(rs) - 1)] == stamps)
    out[exact] = rp[pos[exact]]
    if exact.all() or len(rs) < 2:
        return out, 'exact'
    period = float(np.median(np.diff(rs)))
    inside = (~exact) & (pos > 0) & (pos < len(rs))
    i = pos[inside]
    gap = rs[i] - rs[i - 1]
    ok = gap <= max_gap_periods * period
    w = (stamps[inside] - rs[i - 1]) / gap
    vals = rp[i - 1] + w * (rp[i] - rp[i - 1])
    idx = np.nonzero(inside)[0]
    out[idx[ok]] = vals[ok]
    return out, ('exact' if exact.sum() >= 0.5 * n else 'interpolated')


def _by_name(names, values, order) -> dict[str, float]:
    """name -> value of a message's arrays: by its ``name`` list when it has one, else by
    position in the interface's ``order``."""
    if names:
        return {n: float(v) for n, v in zip(names, values)}
    return {n: float(v) for n, v in zip(order, values)}


def load_run(bag_dir: Path, machine: str, namespace: str = '') -> RunData:
    """Read a run's recording into arrays joined on the joint-state stamps: every joint's
    position and reference, every command channel (by the names the messages carry, or in
    the interface's order), every pressure. ``namespace``: the machine's topics under it (one
    machine of several in one recording, ``/crane2``); default the machine's own."""
    mi = machine_interface(machine).in_namespace(namespace)
    rec = open_recording(bag_dir)
    js: dict[int, dict[str, float]] = {}
    bad: dict[str, list[int]] = {}      # topic -> log times of undecodable messages

    def read(topic: str):
        """The topic's messages; bytes that are no message of its type (a misbehaving
        publisher's, recorded as they came) are skipped and counted."""
        return rec.messages(topic, undecodable=bad.setdefault(topic, []))
    for _, _, msg in read(mi.joint_states):
        js.setdefault(_stamp(msg), _by_name(list(msg.name), msg.position, mi.joints))
    stamps = np.array(sorted(js), dtype=np.int64)
    idx = {s: i for i, s in enumerate(stamps)}
    n = len(stamps)
    rst: list[int] = []
    rpo: dict[str, list[float]] = {j: [] for j in mi.joints}
    for _, _, msg in read(mi.reference):
        if len(msg.points) and len(msg.points[0].positions):
            vals = _by_name(list(msg.joint_names), msg.points[0].positions, mi.joints)
            rst.append(_stamp(msg))
            for j in mi.joints:
                rpo[j].append(vals.get(j, np.nan))
    refs, join = {}, 'exact'
    for j in mi.joints:
        refs[j], jn = join_reference(stamps, np.array(rst, dtype=np.int64), np.array(rpo[j]))
        if j == mi.joints[0]:
            join = jn
    cmds = {c: np.full(n, np.nan) for c in mi.commands}
    src = [''] * n
    for _, _, msg in read(mi.command):
        i = idx.get(_stamp(msg))
        if i is None or not len(msg.position):
            continue
        for c, v in _by_name(list(msg.name), msg.position, mi.commands).items():
            if c in cmds and np.isnan(cmds[c][i]):    # the first answer of each channel
                cmds[c][i] = v
                if c == mi.commands[0]:
                    src[i] = msg.header.frame_id
    pressures = {}
    for name in mi.pressures:
        arr = np.full(n, np.nan)
        if mi.pressure(name) in rec.topics:
            for _, _, msg in read(mi.pressure(name)):
                i = idx.get(_stamp(msg))
                if i is not None:
                    arr[i] = float(msg.fluid_pressure)
        pressures[name] = arr
    claims = []
    if mi.active_controller in rec.topics:
        for _, _, msg in read(mi.active_controller):
            if len(msg.status):
                claims.append({'t': _stamp(msg) / NS, 'controller': msg.status[0].name,
                               'message': msg.status[0].message})
    # this machine's topics (a recording of several machines holds theirs too) and its clock
    counts = {name: info.count for name, info in rec.topics.items()
              if name.startswith(mi.namespace + '/') or name == mi.clock}
    t0 = stamps[0] if n else 0
    t = (stamps - t0) / NS
    for claim in claims:   # on the run's time line (s from the first measurement)
        claim['t'] = claim['t'] - t0 / NS
    positions = {j: np.array([js[s].get(j, np.nan) for s in stamps]) for j in mi.joints}
    units = dict(zip(mi.joints, mi.joint_units))
    first, channel = mi.joints[0], mi.commands[0]
    osc = (mi.control_pressures or mi.pressures or (None,))[0]
    return RunData(t, positions[first], refs[first], cmds[channel], src, pressures, counts,
                   claims, first, units.get(first, ''), join,
                   getattr(mi, 'pressure_reference', 'gauge'), t0 / NS, positions, refs, units,
                   cmds, osc, {t: len(v) for t, v in bad.items() if v})


def _tracking(position: np.ndarray, reference: np.ndarray, t: np.ndarray) -> dict[str, Any]:
    """RMSE, max error and settling of one joint where its reference is known."""
    ok = ~np.isnan(reference) & ~np.isnan(position)
    if ok.sum() < 2:
        return {'rmse': None, 'max_error': None, 'settling_band': None,
                'settling_time_s': None,
                'settling': {'verdict': 'no_reference', 'settle_from_s': None,
                             'settling_time_s': None, 'max_error_at_rest': None}}
    e = position[ok] - reference[ok]
    band = metrics.settling_band(reference[ok])
    if band > 0:
        st = metrics.settling_after_motion(t[ok], reference[ok], e, band)
    else:
        st = {'verdict': 'reference_never_moves', 'settle_from_s': None,
              'settling_time_s': None, 'max_error_at_rest': None}
    return {'rmse': metrics.rmse(e), 'max_error': metrics.max_abs_error(e),
            'settling_band': band, 'settling': st, 'settling_time_s': st['settling_time_s']}


def compute_metrics(d: RunData, unit: str = 'rad') -> dict[str, Any]:
    """Tracking metrics on the samples where the reference is known (module doc): of the
    first joint and command channel at the top level and, with several, of each under
    ``joints`` / ``channels``."""
    u_ok = ~np.isnan(d.command)
    span = float(d.t[-1] - d.t[0]) if len(d.t) > 1 else 1.0
    out: dict[str, Any] = {
        'samples': int(len(d.t)),
        'samples_with_reference': int((~np.isnan(d.reference)).sum()),
        'reference_join': d.reference_join,
        'unit': unit,
        'chattering_index_per_s': (metrics.chattering_index(d.command[u_ok], duration=span)
                                   if u_ok.sum() > 1 else None),
        'command_missing': int((~u_ok).sum()),
    }
    out.update(_tracking(d.position, d.reference, d.t))
    if out['rmse'] is None:
        out['note'] = ('no reference could be joined to the joint states: tracking metrics '
                       'are not available')
    if len(d.positions) > 1:
        out['joints'] = {j: {**_tracking(d.positions[j], d.references[j], d.t),
                             'unit': d.units.get(j, '')} for j in d.positions}
    if len(d.commands) > 1:
        chans = {}
        for c, u in d.commands.items():
            ok = ~np.isnan(u)
            chans[c] = {'chattering_index_per_s': (metrics.chattering_index(u[ok],
                                                                            duration=span)
                                                   if ok.sum() > 1 else None),
                        'command_missing': int((~ok).sum())}
        out['channels'] = chans
    name = d.oscillation_pressure
    p = d.pressures.get(name) if name else None
    if p is not None:
        okp = ~np.isnan(p)
        if okp.sum() >= 4:
            # 2-50 Hz: a hydraulic or pneumatic mode and chattering, not the transducer noise
            out['pressure_oscillation_pa'] = metrics.pressure_oscillation(
                d.t[okp], p[okp], f_low=2.0, f_high=50.0)
            out['pressure_oscillation_of'] = name
    return out


def _plots(d: RunData, out: Path, title: str, band: float | None = None) -> list[str]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    files = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        files.append(name)

    joints = list(d.positions) or [d.joint]
    fig, axes = plt.subplots(len(joints), 1, figsize=(8, 0.5 + 3.0 * len(joints)), sharex=True,
                             squeeze=False)
    for ax, j in zip(axes[:, 0], joints):
        ax.plot(d.t, d.references.get(j, d.reference), 'k--', lw=1, label='reference')
        ax.plot(d.t, d.positions.get(j, d.position), lw=1, label='measured (encoder)')
        ax.set_ylabel(f'{j} [{d.units.get(j, d.unit)}]')
        ax.legend()
        ax.grid(alpha=.3)
    axes[0, 0].set_title(f'{title}: tracking')
    axes[-1, 0].set_xlabel('time [s]')
    save(fig, 'tracking.png')
    fig, ax = plt.subplots(figsize=(8, 3.5))
    e = 1e3 * (d.position - d.reference)
    ok = ~np.isnan(e)
    if ok.any():
        te, ee = d.t[ok], e[ok]
        dt = float(np.median(np.diff(te))) if len(te) > 1 else 1e-3
        window = max(1, int(round(0.1 / max(dt, 1e-9))))
        rms_all = float(np.sqrt(np.mean(ee * ee)))
        ax.plot(te, ee, lw=0.5, color='0.65', label='error (encoder - reference)')
        ax.plot(te, metrics.moving_rms(ee, window), lw=1.6, color='C0',
                label='moving RMS, 0.1 s')
        ax.axhline(rms_all, color='C3', ls='--', lw=1, label=f'RMSE {rms_all:.3g} m{d.unit}')
        top = 1.15 * max(float(np.max(np.abs(ee))), rms_all, 1e-12)
        if band and 1e3 * band <= top:
            for sgn in (1, -1):
                ax.axhline(sgn * 1e3 * band, color='C2', ls=':', lw=1,
                           label='settling band (2 % of range)' if sgn > 0 else None)
        elif band:
            ax.text(0.01, 0.03, f'settling band +-{1e3 * band:.3g} m{d.unit}: outside the view',
                    transform=ax.transAxes, fontsize=8, color='C2')
        ax.set_ylim(-top, top)
    else:
        ax.text(0.5, 0.5, 'no reference joined to the joint states', ha='center',
                transform=ax.transAxes)
    ax.set(xlabel='time [s]', ylabel=f'error [m{d.unit}]', title=f'{title}: tracking error')
    ax.legend(fontsize=8, loc='upper right')
    ax.grid(alpha=.3)
    save(fig, 'error.png')
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for c, u in (d.commands or {'command': d.command}).items():
        ax.plot(d.t, u, lw=0.6, label=c)
    if len(d.commands) > 1:
        ax.legend(fontsize=8, loc='upper right')
    for claim in d.claims:
        ax.axvline(claim['t'], color='r', lw=0.8, ls=':')
        ax.text(claim['t'], 0.95, f" {claim['controller']}", color='r', fontsize=8,
                transform=ax.get_xaxis_transform())
    ax.set(xlabel='time [s]', ylabel='command', title=f'{title}: command')
    ax.grid(alpha=.3)
    save(fig, 'command.png')
    names = list(d.pressures)
    if names:
        # one panel each: a 200 bar supply beside 25-40 bar chambers on one axis would leave
        # the chambers as flat lines
        fig, axes = plt.subplots(len(names), 1, figsize=(8, 1.2 + 1.7 * len(names)),
                                 sharex=True, squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            ax.plot(d.t, d.pressures[name] / 1e5, lw=0.7)
            ax.set_ylabel(f'{name}\n[bar {d.pressure_reference}]', fontsize=9)
            ax.grid(alpha=.3)
        axes[0, 0].set_title(f'{title}: pressures ({d.pressure_reference})')
        axes[-1, 0].set_xlabel('time [s]')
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


def command_outages(d: RunData, min_periods: int = 10) -> list[dict]:
    """Stretches of at least ``min_periods`` consecutive measurements that no recorded command
    answered (a lost link, a stalled or crashed controller), on the run's time line: start
    and end (s, the first and the last measurement without a command) and their number."""
    out = []
    start = None
    missing = [not s for s in d.source] + [False]
    for i, m in enumerate(missing):
        if m and start is None:
            start = i
        elif not m and start is not None:
            if i - start >= min_periods:
                out.append({'start': float(d.t[start]), 'end': float(d.t[i - 1]),
                            'periods': i - start})
            start = None
    return out


def report_events(events: list[dict], per_kind: int = 5) -> list[dict]:
    """The first and last ``per_kind`` events of each kind, merged in time order: a long run
    of one kind (a flapping watchdog) never hides a rare kind (a rejected NaN)."""
    by_kind: dict[str, list[dict]] = {}
    for e in events:
        by_kind.setdefault(e.get('event', '?'), []).append(e)
    keep = []
    for evs in by_kind.values():
        evs = sorted(evs, key=lambda e: e.get('t', 0.0))
        keep += evs if len(evs) <= 2 * per_kind else evs[:per_kind] + evs[-per_kind:]
    return sorted(keep, key=lambda e: e.get('t', 0.0))


def write_run_report(run_dir: Path, scenario: dict[str, Any], machine: str,
                     plots: bool = True, namespace: str = '',
                     bag: Path | None = None) -> dict[str, Any]:
    """Write report.json, report.md and plots for the run in ``run_dir`` (its
    ``plant_summary.json`` and recording ``bag``, default ``run_dir/bag``); return the report.
    ``namespace``: that of the machine in the recording (default the machine's own)."""
    run_dir = Path(run_dir)
    d = load_run(Path(bag) if bag is not None else run_dir / 'bag', machine, namespace)
    plant = json.loads((run_dir / 'plant_summary.json').read_text())
    sup = plant['supervisor']
    report: dict[str, Any] = {
        'scenario': scenario,
        'machine': machine,
        'metrics': compute_metrics(d, d.unit),
        'controllers': sorted({s for s in d.source if s}),
        'swaps': swaps(d),
        'claims': d.claims,
        # stretches as long as the watchdog's trip time or longer
        'command_outages': command_outages(d, int(plant.get('watchdog_periods') or 10)),
        'plant': {
            'mode': plant.get('mode'),
            'periods': plant['periods'], 'simulated_s': plant['simulated_s'],
            'wall_s': plant.get('wall_s'),
            'watchdog_trips': sup['watchdog_trips'], 'missed_periods': sup['missed_periods'],
            'rejected_nonfinite_commands': sup['rejected_nonfinite'],
            'clamped_commands': sup['clamped'], 'late_commands': plant['late_commands'],
            'stale_commands': sup.get('stale', plant.get('stale_commands')),
            'malformed_commands': plant.get('malformed_commands'),
            'event_counts': sup.get('event_counts'),
            # event times on the run's time line (s from the first measurement), as the plots
            'events': [{**e, 't': e['t'] - d.t0_s} if 't' in e else e
                       for e in report_events(sup['events'])],
            'realtime': plant['realtime'],
        },
        'recording': {'path': os.path.relpath(bag, run_dir) if bag is not None else 'bag',
                      'messages': d.topic_counts,
                      # bytes that were no message of the topic's type (skipped)
                      'undecodable': d.undecodable,
                      'published_by_plant': plant['published']},
    }
    if plots:
        report['plots'] = _plots(d, run_dir, scenario.get('title', machine),
                                 report['metrics'].get('settling_band'))
    (run_dir / 'report.json').write_text(json.dumps(report, indent=1, default=float))
    (run_dir / 'report.md').write_text(render_markdown(report))
    return report


def fmt(value: float | None, scale: float = 1.0, digits: int = 3) -> str:
    """``value * scale`` with ``digits`` decimals; 'n/a' for a metric that is not available."""
    return 'n/a' if value is None else f'{scale * value:.{digits}f}'


def _milli(v: float | None, unit: str) -> str:
    return 'n/a' if v is None else f'{1e3 * v:.3f} m{unit}'


def settling_text(m: dict[str, Any]) -> str:
    """The settling result in words (what the number means in this run)."""
    st = m.get('settling') or {}
    verdict = st.get('verdict')
    unit = m['unit']
    if verdict == 'never_left_band':
        return (f"stayed within the band from the end of the last move (t = "
                f"{st['settle_from_s']:.3f} s) on: max error at rest "
                f"{_milli(st['max_error_at_rest'], unit)}, nothing to settle")
    if verdict == 'settled':
        return (f"{st['settling_time_s']:.3f} s after the end of the last move "
                f"(t = {st['settle_from_s']:.3f} s)")
    if verdict == 'not_settled':
        return (f"not settled: still outside the band at the end of the run (last move "
                f"ended at t = {st['settle_from_s']:.3f} s)")
    if verdict == 'reference_never_rests':
        return 'not applicable: the reference moves until the end of the run'
    if verdict == 'reference_never_moves':
        return 'not applicable: the reference never moves'
    return 'not available: no reference joined to the joint states'


def render_markdown(r: dict[str, Any]) -> str:
    m = r['metrics']
    p = r['plant']
    sc = r['scenario']
    unit = m['unit']
    lines = [f"# Run report: {sc.get('title', r['machine'])}", '',
             '| setting | value |', '|---|---|']
    lines += [f'| {k} | {v} |' for k, v in sc.items() if k != 'title']
    band = m.get('settling_band')
    chat = m.get('chattering_index_per_s')
    lines += ['', '## Tracking', '']
    if m.get('note'):
        lines += [f"**{m['note']}**", '']
    lines += ['| metric | value |', '|---|---|',
              f"| RMSE | {_milli(m.get('rmse'), unit)} |",
              f"| max error | {_milli(m.get('max_error'), unit)} |",
              f"| settling (2 % band, +-{_milli(band, unit)}) | {settling_text(m)} |",
              f"| chattering index (command total variation) | "
              f"{'n/a' if chat is None else f'{chat:.3f} 1/s'} |"]
    if 'pressure_oscillation_pa' in m:
        lines.append(f"| {m.get('pressure_oscillation_of', 'pressure')} pressure oscillation "
                     f"(2-50 Hz RMS) | {m['pressure_oscillation_pa'] / 1e5:.3f} bar |")
    lines += [f"| joint-state samples without a recorded command | {m['command_missing']} of "
              f"{m['samples']} |"]
    for j, jm in (m.get('joints') or {}).items():
        lines += [f"| {j}: RMSE / max error | {_milli(jm.get('rmse'), jm['unit'])} / "
                  f"{_milli(jm.get('max_error'), jm['unit'])} |"]
    for c, cm in (m.get('channels') or {}).items():
        ch = cm.get('chattering_index_per_s')
        lines += [f"| {c}: chattering index / samples without a command | "
                  f"{'n/a' if ch is None else f'{ch:.3f} 1/s'} / {cm['command_missing']} |"]
    if m.get('reference_join') == 'interpolated':
        lines += ['', 'Realtime: the reference is stamped one period ahead of the measurement '
                  'it answers and the plant stamps its ticks with the wall clock, so the '
                  'reference is interpolated at each measurement stamp (same time line).']
    wall = p.get('wall_s')
    lines += ['', '## Plant supervision', '', '| counter | value | what it counts |',
              '|---|---|---|',
              f"| periods simulated | {p['periods']} ({p['simulated_s']:.3f} s"
              + (f", {wall:.2f} s wall" if wall else '') + ') | |',
              f"| periods without a valid command | {p['missed_periods']} | periods integrated "
              "with the last valid command held (neutral once the watchdog tripped) because no "
              "valid command answered them in time |",
              f"| watchdog trips | {p['watchdog_trips']} | times the valve was put in neutral "
              "after the configured periods without a valid command |",
              f"| non-finite commands rejected | {p['rejected_nonfinite_commands']} | NaN/inf "
              "commands, never integrated |",
              f"| out-of-range commands clamped | {p['clamped_commands']} | commands outside the "
              "actuator range, clamped to it |",
              f"| late commands | {p['late_commands']} | commands that arrived after the plant "
              "had passed their period (lockstep), ignored |"]
    if p.get('stale_commands') is not None:
        lines += [f"| stale commands | {p['stale_commands']} | commands whose stamp answers no "
                  "recent measurement (zero, far-stale or future stamps), ignored |"]
    if p.get('malformed_commands'):
        lines += [f"| malformed command messages | {p['malformed_commands']} | undecodable "
                  "CDR, ignored |"]
    if p.get('realtime'):
        rt = p['realtime']
        lines += ['', '## Realtime', '', '| figure | value |', '|---|---|',
                  f"| deadline misses (tick later than one period) | {rt['deadline_misses']} of "
                  f"{p['periods']} periods |",
                  f"| max lateness | {1e3 * rt.get('max_lateness_s', 0.0):.2f} ms |"]
        if rt.get('skipped_slots') is not None:
            lines += [f"| periods skipped by late ticks (not made up) | {rt['skipped_slots']} |"]
        if 'command_age_mean_s' in rt:
            ages = [('mean', rt.get('command_age_mean_s')), ('p50', rt.get('command_age_p50_s')),
                    ('p99', rt.get('command_age_p99_s')), ('max', rt.get('command_age_max_s'))]
            ages = [(k, v) for k, v in ages if v is not None]
            lines += [f"| command age {' / '.join(k for k, _ in ages)} | "
                      f"{' / '.join(f'{1e3 * v:.2f}' for _, v in ages)} ms |"]
    if r.get('command_outages'):
        outs = r['command_outages']
        lines += ['', '## Command outages', '',
                  f"{len(outs)} stretch(es) of measurements that no recorded command answered, "
                  "each as long as the watchdog's trip time or longer:", '']
        lines += [f"- t = {o['start']:.3f} .. {o['end']:.3f} s: {o['periods']} periods"
                  for o in outs[:20]]
        if len(outs) > 20:
            lines.append(f'- ... and {len(outs) - 20} more')
    if r['swaps']:
        lines += ['', '## Controller swaps', '']
        lines += [f"- t = {s['t']:.3f} s: {s['from']} -> {s['to']}" for s in r['swaps']]
    if p.get('event_counts'):
        lines += ['', '## Plant events by kind', '', '| event | count |', '|---|---|']
        lines += [f'| {k} | {v} |' for k, v in p['event_counts'].items()]
    if p['events']:
        lines += ['', '## Plant events (the first and last 5 of each kind)', '']
        lines += [f"- t = {e['t']:.3f} s: {e['event']}" for e in p['events']]
    lines += ['', '## Recording', '', '| topic | messages recorded | published by plant |',
              '|---|---|---|']
    pub = r['recording']['published_by_plant']
    lines += [f'| {t} | {c} | {pub.get(t, "")} |' for t, c in r['recording']['messages'].items()]
    if r.get('plots'):
        lines += ['', '## Plots', ''] + [f'![{f}]({f})' for f in r['plots']]
    return '\n'.join(lines) + '\n'
