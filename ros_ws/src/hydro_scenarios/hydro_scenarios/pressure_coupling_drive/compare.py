"""PID vs SMC vs AFSMC on the pressure-coupling drive, as the paper's Sect. 4 compares them
(seed 003, Ahn, Ho & Do 2011, Figs. 5-6).

Cases: each speed family on each of the four references (10-mode, multiple step, sine,
triangle; :data:`~hydro_controllers.pressure_coupling_drive.references.PAPER_REFERENCES`)
without a brake, and on the multiple step with a brake step of 20 N m and of 50 N m applied at
35 s and released at 50 s (Fig. 6c); the pump P1 on its on/off program (125/150 bar) so the
accumulator pressure swings as in the paper. Each case runs the plant adapter and the family's
law (speed law + bench program, all three channels) composed in one process
(:func:`hydro_scenarios.inprocess.run_lockstep`: what the lockstep node graph computes).

Per run: speed error e = w - w_d in rpm (true shaft speed against the reference; RMSE, max,
RMS over the brake window and its peak), the command's activity, the HP pressure's range and
the pump's switchings, and the energy drawn from the accumulator by PM2 motoring, the energy
recovered into it by PM2 pumping (braking), the pump's and the relief's (J, the model's
integrals of p q).

No ROS import here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hydro_controllers.pressure_coupling_drive.references import PAPER_REFERENCES, RPM
from hydro_controllers.registry import make_controller
from hydro_controllers.trajectories import make_trajectory
from hydro_plants.machines import make_adapter
from hydro_scenarios.inprocess import run_lockstep

MACHINE = 'pressure_coupling_drive'
FAMILIES = ('pid', 'smc', 'afsmc')
REFERENCES = ('ten_mode', 'multiple_step', 'sine', 'triangle')
RATE = 500.0
BRAKE_WINDOW = (35.0, 50.0)          # s, the paper's 50 N m step (Fig. 6c)
BRAKES = (20.0, 50.0)                # N m


@dataclass(frozen=True)
class Case:
    reference: str
    brake: float = 0.0               # N m over brake_window, 0 = none
    brake_window: tuple[float, float] = BRAKE_WINDOW     # s

    @property
    def name(self) -> str:
        return self.reference + (f'+brake{self.brake:g}' if self.brake else '')


def cases() -> list[Case]:
    """The paper's cases: the four references without a brake, the multiple step with each
    brake step."""
    return [Case(r) for r in REFERENCES] + [Case('multiple_step', b) for b in BRAKES]


def brake_schedule(case: Case) -> list[dict[str, float]]:
    if not case.brake:
        return []
    return [{'torque': case.brake, 'start': case.brake_window[0],
             'stop': case.brake_window[1]}]


def trajectory(case: Case):
    return make_trajectory(PAPER_REFERENCES[case.reference])


def duration(case: Case) -> float:
    """The reference's length and 2 s after it (whole seconds)."""
    return float(math.ceil(trajectory(case).duration + 2.0))


def run_case(family: str, case: Case, seed: int = 0, plant_params: str = '',
             controller_params: str | None = None, diagnostics: bool = False,
             split_bench: bool = False, duration_s: float | None = None) -> dict[str, Any]:
    """One in-process closed loop; returns ``{'run': arrays, 'metrics': dict}``.
    ``duration_s``: simulate this long instead of the reference and 2 s.
    ``split_bench``: the bench program as a law of its own (family ``bench``, channels pump
    and brake_torque) beside the speed law (``dcm_voltage``), as a node graph with a bench
    node runs them."""
    adapter = make_adapter(MACHINE, params_file=plant_params, preset='',
                           control_period=1.0 / RATE, seed=seed)
    overrides = {'bench': {'brake': brake_schedule(case)}}
    law = make_controller(family, controller_params, machine=MACHINE,
                          control_period=1.0 / RATE, overrides=overrides)
    controller: Any = law
    if split_bench:
        bench = make_controller('bench', None, machine=MACHINE, control_period=1.0 / RATE,
                                overrides=overrides)
        controller = [(law, ('dcm_voltage',)), (bench, ('pump', 'brake_torque'))]
    run = run_lockstep(adapter, controller, trajectory(case),
                       duration(case) if duration_s is None else duration_s, RATE,
                       diagnostics=diagnostics)
    return {'run': run, 'metrics': metrics(run, case)}


def _at(p: np.ndarray, idx: np.ndarray) -> list[float]:
    """[lowest, highest] reading (bar) of ``p`` at the sample indices ``idx`` ([] if none)."""
    if not len(idx):
        return []
    v = p[idx] / 1e5
    return [float(np.min(v)), float(np.max(v))]


def metrics(run: dict[str, np.ndarray], case: Case) -> dict[str, Any]:
    """Speed-tracking, pressure and energy figures of one run (see the module docstring)."""
    t = run['t']
    w = run['true_speed']
    e = (w - run['ref_velocity']) / RPM                    # rpm
    dt = t[1] - t[0]
    u = run['command_dcm_voltage'] if 'command_dcm_voltage' in run else run['command']
    hp = run['pressure_hp']
    pump = run['true_pump_on']
    out: dict[str, Any] = {
        'rmse_rpm': float(np.sqrt(np.mean(e ** 2))),
        'max_error_rpm': float(np.max(np.abs(e))),
        'command_rms_v': float(np.sqrt(np.mean(u ** 2))),
        'command_activity_v_per_s': float(np.sum(np.abs(np.diff(u))) / (t[-1] - t[0])),
        'hp_min_bar': float(np.min(hp) / 1e5), 'hp_max_bar': float(np.max(hp) / 1e5),
        'pump_switchings': int(np.count_nonzero(np.diff(pump) != 0.0)),
        # the HP reading at which the pump was switched on / off (the bench program's band;
        # not the start-up latch of the first period)
        'pump_on_at_bar': _at(hp, np.flatnonzero(np.diff(pump[1:]) > 0.0) + 1),
        'pump_off_at_bar': _at(hp, np.flatnonzero(np.diff(pump[1:]) < 0.0) + 1),
        'energy_drawn_kj': float(run['true_energy_drawn'][-1] / 1e3),
        'energy_recovered_kj': float(run['true_energy_recovered'][-1] / 1e3),
        'energy_pump_kj': float(run['true_energy_pump'][-1] / 1e3),
        'energy_relief_kj': float(run['true_energy_relief'][-1] / 1e3),
        'duration_s': float(t[-1] + dt),
    }
    if case.brake:
        a, b = case.brake_window
        win = (t >= a) & (t < b + 5.0)          # the step and 5 s after its release
        out['brake_rms_rpm'] = float(np.sqrt(np.mean(e[win] ** 2)))
        out['brake_peak_rpm'] = float(np.max(np.abs(e[win])))
    if not all(np.isfinite(v) for v in out.values() if isinstance(v, float)):
        raise ValueError(f'{case.name}: non-finite figures (the run diverged)')
    return out


def claims(results: dict[str, dict[str, dict[str, Any]]]) -> list[dict[str, Any]]:
    """The paper's qualitative claims (Sect. 4, Figs. 5-6), held or not, with the numbers.
    ``results``: case name -> family -> metrics."""
    out = []
    for ref in REFERENCES:
        row = results.get(Case(ref).name)
        if not row or not all(f in row for f in FAMILIES):
            continue
        r = {f: row[f]['rmse_rpm'] for f in FAMILIES}
        held = r['afsmc'] < r['pid'] and r['afsmc'] < r['smc']
        out.append({'claim': f'AFSMC tracks the {ref} reference better than PID and SMC '
                             '(speed RMSE, no brake)',
                    'held': held,
                    'reason': ', '.join(f'{f.upper()} {r[f]:.2f} rpm' for f in FAMILIES)})
    base = results.get(Case('multiple_step').name, {})
    for b in BRAKES:
        row = results.get(Case('multiple_step', b).name)
        if not row or 'afsmc' not in row or 'afsmc' not in base:
            continue
        peaks = {f: row[f]['brake_peak_rpm'] for f in FAMILIES if f in row}
        rise = row['afsmc']['rmse_rpm'] / max(base['afsmc']['rmse_rpm'], 1e-12)
        smallest = min(peaks, key=lambda f: peaks[f]) == 'afsmc'
        held = smallest and rise < 1.5
        out.append({'claim': f'AFSMC is robust to the {b:g} N m brake step (35-50 s, '
                             'multiple step): the smallest speed deviation of the three and '
                             'its RMSE up by less than half',
                    'held': held,
                    'reason': 'peak deviation in the brake window: '
                              + ', '.join(f'{f.upper()} {v:.1f} rpm' for f, v in peaks.items())
                              + f'; AFSMC RMSE {row["afsmc"]["rmse_rpm"]:.2f} rpm with the '
                              f'brake vs {base["afsmc"]["rmse_rpm"]:.2f} without (x{rise:.2f})'})
    rows = [m for row in results.values() for m in row.values()]
    if rows:
        lo = min(m['hp_min_bar'] for m in rows)
        hi = max(m['hp_max_bar'] for m in rows)
        on = [x for m in rows for x in m['pump_on_at_bar']]
        off = [x for m in rows for x in m['pump_off_at_bar']]
        cycles = min(m['pump_switchings'] for m in rows)
        # the switch acts on the 12-bit, noisy reading: within 1 bar of its settings
        held = bool(on and off and 124.0 <= min(on) and max(on) <= 126.0
                    and 149.0 <= min(off) and max(off) <= 151.0 and cycles >= 2)
        out.append({'claim': 'the accumulator pressure swings between 125 and 150 bar with '
                             'the on/off pump',
                    'held': held,
                    'reason': (f'pump switched on at {min(on):.1f}-{max(on):.1f} bar and off at '
                               f'{min(off):.1f}-{max(off):.1f} bar (readings), at least '
                               f'{cycles} switchings per run; the HP pressure over all runs '
                               f'{lo:.1f}-{hi:.1f} bar (above 150 bar where PM2 brakes the '
                               'flywheel and pumps into the accumulator with P1 off)')
                    if on and off else 'the pump never switched'})
    return out


# --- one case through the node graph ------------------------------------------------------------

GRAPH_CASE = Case('multiple_step', 50.0)
GRAPH_FAMILY = 'afsmc'


def run_case_graph(out, family: str = GRAPH_FAMILY, case: Case = GRAPH_CASE, seed: int = 0,
                   plant_params: str = '', quiet: bool = True,
                   domain_id: int | None = None,
                   duration_s: float | None = None) -> dict[str, Any]:
    """``case`` through the ROS node graph in lockstep: recorder, plant, reference, a bench
    node (family ``bench``, channels pump and brake_torque, the case's brake in its file) and
    a speed node of ``family`` (channel dcm_voltage), each its own process. Returns the
    recording's samples and their comparison with the same case in process
    (``split_bench``): the recorded angle and commands must be the in-process ones."""
    import json
    from pathlib import Path
    from types import SimpleNamespace

    import yaml

    from hydro_controllers.registry import packaged_params_file
    from hydro_scenarios.runs import run_machine
    out = Path(out)
    (out / 'params').mkdir(parents=True, exist_ok=True)
    bench = yaml.safe_load(packaged_params_file('bench', machine=MACHINE).read_text())
    bench['bench']['brake'] = brake_schedule(case)
    bench_file = out / 'params' / 'bench_case.yaml'
    bench_file.write_text(yaml.safe_dump(bench, sort_keys=False))
    length = duration(case) if duration_s is None else duration_s
    args = SimpleNamespace(mode='lockstep', rate=RATE, duration=length, seed=seed,
                           plant_params=plant_params, preset='', load='',
                           watchdog_periods=10,
                           trajectory=json.dumps(PAPER_REFERENCES[case.reference]),
                           domain_id=domain_id)
    summary = run_machine(args, out, [
        {'family': family, 'id': family, 'channels': ['dcm_voltage']},
        {'family': 'bench', 'id': 'bench', 'channels': ['pump', 'brake_torque'],
         'params_file': str(bench_file)}], MACHINE, quiet=quiet)
    rec = read_recording(out / 'bag')
    ref = run_case(family, case, seed, plant_params, split_bench=True,
                   duration_s=length)['run']
    n = min(len(rec['t']), len(ref['t']))
    same = {
        'angle_max_diff_rad': float(np.max(np.abs(rec['angle'][:n] - ref['position'][:n]))),
        'dcm_voltage_max_diff_v': float(np.max(np.abs(rec['dcm_voltage'][:n]
                                                      - ref['command_dcm_voltage'][:n]))),
        'brake_max_diff_nm': float(np.max(np.abs(rec['brake_torque'][:n]
                                                 - ref['command_brake_torque'][:n]))),
    }
    e = (rec['speed'] - rec['ref_speed']) / RPM
    return {'case': case.name, 'family': family, 'samples': int(len(rec['t'])),
            'periods': int(summary['periods']),
            'missed_periods': int(summary['supervisor']['missed_periods']),
            'measured_rmse_rpm': float(np.sqrt(np.mean(e ** 2))),
            'inprocess': same,
            'same_as_inprocess': n == summary['periods'] and all(
                v < 1e-9 for v in same.values()),
            'plant_summary': summary}


def read_recording(bag_dir) -> dict[str, np.ndarray]:
    """A drive recording's samples joined on the joint-state stamps: ``t`` (s from the
    first), ``angle``, ``speed`` (the speed sensor), ``torque``, ``hp`` (Pa), ``ref_speed``
    (the reference's velocity at the stamp) and each command channel by name (the first
    answer of each channel for the stamp; nan where none)."""
    from hydro_msgs_py.plugins import interface
    from hydro_recording.bag import open_recording
    mi = interface(MACHINE)
    rec = open_recording(bag_dir)

    def stamp(msg) -> int:
        return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)

    js: dict[int, tuple[float, float, float]] = {}
    for _, _, msg in rec.messages(mi.joint_states):
        js.setdefault(stamp(msg), (float(msg.position[0]), float(msg.velocity[0]),
                                   float(msg.effort[0])))
    stamps = np.array(sorted(js), dtype=np.int64)
    idx = {int(s): i for i, s in enumerate(stamps)}
    n = len(stamps)
    out = {'t': (stamps - (stamps[0] if n else 0)) / 1e9,
           'angle': np.array([js[s][0] for s in stamps]),
           'speed': np.array([js[s][1] for s in stamps]),
           'torque': np.array([js[s][2] for s in stamps])}
    hp = np.full(n, np.nan)
    for _, _, msg in rec.messages(mi.pressure('hp')):
        i = idx.get(stamp(msg))
        if i is not None:
            hp[i] = float(msg.fluid_pressure)
    out['hp'] = hp
    ref = np.full(n, np.nan)
    for _, _, msg in rec.messages(mi.reference):
        i = idx.get(stamp(msg))
        if i is not None and len(msg.points) and len(msg.points[0].velocities):
            ref[i] = float(msg.points[0].velocities[0])
    out['ref_speed'] = ref
    for c in mi.commands:
        out[c] = np.full(n, np.nan)
    for _, _, msg in rec.messages(mi.command):
        i = idx.get(stamp(msg))
        if i is None:
            continue
        names = list(msg.name) or list(mi.commands)
        for name, v in zip(names, msg.position):
            if name in out and np.isnan(out[name][i]):
                out[name][i] = float(v)
    return out


__all__ = ['BRAKES', 'BRAKE_WINDOW', 'Case', 'FAMILIES', 'MACHINE', 'RATE', 'REFERENCES',
           'GRAPH_CASE', 'GRAPH_FAMILY', 'brake_schedule', 'cases', 'claims', 'duration',
           'metrics', 'read_recording', 'run_case', 'run_case_graph', 'trajectory']
