#!/usr/bin/env python3
"""Diagnosis benchmark: verdicts on a generated set of records, and speed beside older code.

``set``: records made by the machines' own models with known truth, in-process (the plant
model stepped at the control rate and read through its sensor model, as the tests do), each
diagnosed as ``hydro-identify diagnose`` diagnoses (the same Diagnoser, candidates, windows):

* every effect of the machine's library hidden at its typical size, at the nominal transducer
  noise and at three times it (``--noise``; the pressure transducers' noise, and the drive's
  speed and torque sensors' too), over ``--seeds`` seeds. An effect that is
  exactly a change of base parameters (its ``same_as``) counts as found when that parameter
  is re-calibrated to the true machine's value and no effect is named;
* two effects hidden together;
* null records (no effect, a correct nominal file), ``--null`` seeds: any effect or
  re-calibration named is a false alarm;
* miscalibrated nominal files (each re-calibration group 20 % off, no effect): any effect
  named is a false positive, the group's parameters must come back within 5 %.

Prints one line per record and a markdown table per machine and category: right first, sizes
within 20 %, gap shrink (the largest before/after NRMSE ratio over the signals), records with
a false positive, seconds per record. ``--json`` keeps every record's result.

``speed``: records ``--duration`` s (60) at 1 kHz from the crane node set (lockstep, a hidden
0.06 valve dead-zone) and runs ``hydro-identify diagnose`` on it with this checkout's code and
with the code of git revision ``--baseline`` (a temporary worktree put first on the Python
path), alternately, ``--repeat`` times; prints the wall times, their ratio and both verdicts.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('hydro_msgs_py', 'hydro_plants', 'hydro_controllers', 'hydro_recording',
            'hydro_identification', 'hydro_scenarios')


# --- records ----------------------------------------------------------------------------------

def crane_record(true, seed: int, duration: float = 10.0):
    from hydro_controllers.excitation import (DEFAULT_SCHEDULE, ExcitationSegment,
                                              PeriodicExcitation)
    from hydro_plants.forestry_crane import ForestryCrane
    from hydro_plants.forestry_crane.sensors import CraneSensors
    schedule = [ExcitationSegment(s.amplitude, s.frequency, 10.0 / len(DEFAULT_SCHEDULE))
                for s in DEFAULT_SCHEDULE]
    m = ForestryCrane(true)
    m.reset(0.3)
    sens = CraneSensors.from_params(true, seed=seed)
    exc = PeriodicExcitation(schedule)
    n = int(duration * 1000)
    rec = {k: np.empty(n) for k in ('position', 'chamber_a_pressure', 'chamber_b_pressure',
                                    'command')}
    for k in range(n):
        q, pr = sens.measure(m.states[0], true.supply_pressure)
        u = exc.command(k * 1e-3, q)
        rec['position'][k], rec['command'][k] = q, u
        rec['chamber_a_pressure'][k] = pr['chamber_a']
        rec['chamber_b_pressure'][k] = pr['chamber_b']
        m.step_one(u)
    return SimpleNamespace(period=1e-3, t=np.arange(n) * 1e-3, values=rec)


def cylinder_record(true, seed: int, duration: float = 8.0):
    from hydro_controllers.excitation import make_experiment, packaged_experiment_file
    from hydro_controllers.trajectories import make_trajectory
    from hydro_plants.pneumatic_cylinder.adapter import PneumaticAdapter
    from hydro_scenarios.inprocess import run_lockstep
    from hydro_scenarios.pneumatic_cylinder import experiment as pn
    adapter = PneumaticAdapter(None, None, 1.0 / pn.RATE, seed=seed, params=true)
    run = run_lockstep(adapter, make_experiment(
        'excitation', str(packaged_experiment_file('pneumatic_cylinder'))),
        make_trajectory(pn.trajectory_spec('sine_0.5Hz')), duration, pn.RATE)
    return SimpleNamespace(period=1.0 / pn.RATE, t=np.asarray(run['t']), values={
        'position': np.asarray(run['position']), 'command': np.asarray(run['command']),
        'chamber_a_pressure': np.asarray(run['pressure_chamber_a']),
        'chamber_b_pressure': np.asarray(run['pressure_chamber_b'])})


def drive_record(true, seed: int, duration: float = 0.0):
    """The pressure-coupling drive under its identification family's packaged schedule
    (60.9 s: DCM steps, the speed grid, a coast-down, the accumulator phases, the break-away
    ramps), the model and its sensors stepped at 500 Hz as the plant adapter steps them."""
    from hydro_controllers.pressure_coupling_drive.identification import IdentificationExperiment
    from hydro_msgs_py.domain import Measurement, Reference
    from hydro_plants.pressure_coupling_drive.model import PressureCouplingDrive
    from hydro_plants.pressure_coupling_drive.sensors import DriveSensors
    period = 2e-3
    m = PressureCouplingDrive(true, control_period=period)
    m.reset()
    sens = DriveSensors(true, seed=seed)
    law = IdentificationExperiment()
    n = int(round((duration or law.period) / period))
    keys = ('velocity', 'force', 'hp_pressure', 'command_dcm_voltage', 'command_pump',
            'command_brake_torque')
    rec = {k: np.empty(n) for k in keys}
    ref = Reference(0, [0.0], [0.0], [0.0], [0.0])
    p = m.vector[0]
    for k in range(n):
        r = sens.measure(m.states[0], p)
        meas = Measurement(k, [float(m.states[0, 0])], [r['speed']], [r['torque']],
                           {'hp': r['hp_pressure'], 'lp': r['lp_pressure']})
        u, pump, brake = law.update(k * period, meas, ref)
        rec['velocity'][k], rec['force'][k] = r['speed'], r['torque']
        rec['hp_pressure'][k] = r['hp_pressure']
        rec['command_dcm_voltage'][k], rec['command_pump'][k] = u, pump
        rec['command_brake_torque'][k] = brake
        m.step_one(u, pump, brake)
    return SimpleNamespace(period=period, t=np.arange(n) * period, values=rec)


def drive_true_base(name: str, vals: dict, nominal, model) -> dict:
    """The true base values of a drive effect that is a change of base entries (its
    ``same_as``, effects.py): both dead-zone break points moved apart, a Coulomb rise lifting
    the break-away level with it, a precharge change as the gas volume of the same pressures
    (V0 (1 + c)^(1/n)), else the entry plus the size."""
    from hydro_plants.effects import effects_for
    d = vals[{'dcm_deadzone': 'width', 'coulomb_friction': 'torque',
              'accumulator_precharge': 'change'}.get(name, next(iter(vals)))]
    out = {}
    for base in effects_for('pressure_coupling_drive')[name].same_as:
        v = model.param_value(nominal, base)
        if name == 'dcm_deadzone':
            out[base] = v + d if base == 'deadzone_positive' else v - d
        elif name == 'accumulator_precharge':
            out[base] = v * (1.0 + d) ** (1.0 / nominal.polytropic_exponent)
        else:
            out[base] = v + d
    return out


MACHINES = {
    'forestry_crane': {'record': crane_record, 'window': 2.5,
                       'two': [{'valve_deadzone': {'width': 0.08},
                                'payload_mass': {'mass': 150.0}},
                               {'valve_hysteresis': {'width': 0.04},
                                'sensor_bias': {'offset': 0.01}}]},
    'pneumatic_cylinder': {'record': cylinder_record, 'window': 2.0,
                           'two': [{'valve_deadzone': {'width': 0.1},
                                    'payload_mass': {'mass': 2.0}},
                                   {'external_leakage': {'conductance': 5e-11},
                                    'position_sensor': {'offset': 0.005}}]},
    'pressure_coupling_drive': {'record': drive_record, 'window': 2.0,
                                'true_base': drive_true_base,
                                'noise': ('pressure_noise_std', 'speed_noise_std',
                                          'torque_noise_std'),
                                'two': [{'dcm_delay': {'delay': 0.02},
                                         'brake_torque_offset': {'offset': 2.0}},
                                        {'sensor_bias': {'torque': 1.0},
                                         'volumetric_leakage': {'coefficient': 1.5e-12}}]},
}


# --- one record -------------------------------------------------------------------------------

def diagnose(machine: str, uni, nominal) -> tuple[dict, float]:
    from hydro_identification.diagnosis import Diagnoser
    from hydro_identification.models import ident_model
    model = ident_model(machine)
    t = time.perf_counter()
    cond = model.condition(uni, nominal)
    sim = model.simulator(nominal, cond, uni.period, MACHINES[machine]['window'], burn_in_s=0.5)
    dg = Diagnoser(sim, cond['measured'], cond['u'], cond['qd'])
    res = dg.run(model.candidates(nominal), max_effects=3)
    return res, time.perf_counter() - t


def shrink(res: dict) -> float:
    b, a = res['gap_before'], res['gap_after']
    return max(b[k] / max(a[k], 1e-12) for k in b)


def judge(machine: str, res: dict, nominal, hidden: dict, recal: dict) -> dict:
    """right first / sizes / false positives of a result against the truth: ``hidden``
    effects {name: {param: value}} and ``recal`` {base parameter: true value}."""
    from hydro_identification.models import ident_model
    from hydro_plants.effects import effects_for
    model = ident_model(machine)
    lib = effects_for(machine)
    want_effects = {n: v for n, v in hidden.items() if not lib[n].same_as}
    want_recal = dict(recal)
    true_base = MACHINES[machine].get('true_base')
    for n, vals in hidden.items():
        e = lib[n]
        if e.same_as and true_base is not None:
            want_recal.update(true_base(n, vals, nominal, model))
        elif e.same_as:
            (base,) = e.same_as
            nom = model.param_value(nominal, base)
            unit = model.recalibration[base][0]
            size = vals[e.size.name]
            want_recal[base] = nom + size if e.size.unit == unit else nom * (1 + size)
    named = [c.name for c in res['effects']]
    sizes_ok = True
    for n, vals in want_effects.items():
        c = next((c for c in res['effects'] if c.name == n), None)
        if c is None:
            sizes_ok = False
            continue
        got = dict(zip(c.param_names, c.values))
        for p in lib[n].size_parameters:
            if p.name in vals:
                sizes_ok &= abs(got[p.name] - vals[p.name]) <= 0.2 * abs(vals[p.name])
    recal_ok = all(abs(res['fixed'].get(b, model.param_value(nominal, b)) - v) <= 0.05 * abs(v)
                   if b in recal else
                   abs(res['fixed'].get(b, model.param_value(nominal, b)) - v) <= 0.2 * abs(v)
                   for b, v in want_recal.items())
    if want_effects:     # one of the hidden effects first (which one is larger is not known)
        right_first = bool(named) and named[0] in want_effects
    else:
        right_first = not named and recal_ok
    false_pos = len([n for n in named if n not in want_effects])
    if not hidden and not recal:
        false_pos += len(res['recalibrations'])
    return {'right_first': right_first, 'sizes_ok': sizes_ok and recal_ok,
            'false_positives': false_pos, 'named': named,
            'recalibrated': {k: v for k, v in res['fixed'].items()
                             if k in model.recalibration},
            'shrink': shrink(res)}


def cmd_set(args) -> int:
    from hydro_identification.models import ident_model
    from hydro_msgs_py.plugins import machine as machine_plugin
    from hydro_plants.effects import effects_for
    rows = []
    for machine in args.machines:
        cfg = MACHINES[machine]
        load = machine_plugin(machine).params_loader()
        nominal = load(None)
        model = ident_model(machine)
        lib = effects_for(machine)
        cases = []
        for noise in args.noise:
            for name, e in lib.items():
                vals = {p.name: p.typical for p in e.size_parameters}
                for seed in range(args.seeds):
                    cases.append((f'effect x{noise:g} noise', {name: vals}, {}, noise, seed))
        for i, two in enumerate(cfg['two']):
            cases.append(('two effects', two, {}, 1.0, 100 + i))
        for seed in range(args.null):
            cases.append(('null', {}, {}, 1.0, 200 + seed))
        for group, members in model._groups().items():
            cases.append(('miscalibrated', {}, {m: model.param_value(nominal, m)
                                                  for m in members}, 1.0, 300))
        if args.only:
            cases = [c for c in cases if c[0].split()[0] in args.only]
        if args.quick:
            cases = cases[::args.quick]
        for cat, hidden, recal, noise, seed in cases:
            true = nominal.with_effects(hidden) if hidden else nominal
            if noise != 1.0:
                true = true.replace(**{f: noise * getattr(true, f)
                                       for f in cfg.get('noise', ('pressure_noise_std',))})
            uni = cfg['record'](true, seed)
            nom = model.with_values(nominal, {m: 0.8 * v for m, v in recal.items()}) \
                if recal else nominal
            res, secs = diagnose(machine, uni, nom)
            j = judge(machine, res, nom, hidden, recal)
            row = {'machine': machine, 'category': cat, 'hidden': hidden,
                   'miscalibrated': list(recal), 'seed': seed, 'seconds': secs, **j}
            rows.append(row)
            print(f"{machine} {cat} {hidden or list(recal) or 'none'} seed {seed}: named "
                  f"{j['named']} right {j['right_first']} sizes {j['sizes_ok']} false+ "
                  f"{j['false_positives']} shrink {j['shrink']:.2f} ({secs:.0f} s)",
                  file=sys.stderr, flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=str))
    print('| machine | records | n | right first | sizes within 20 % | median gap shrink | '
          'records with a false positive | s / record |')
    print('|---|---|---|---|---|---|---|---|')
    for machine in args.machines:
        for cat in dict.fromkeys(r['category'] for r in rows if r['machine'] == machine):
            rs = [r for r in rows if r['machine'] == machine and r['category'] == cat]
            print(f"| {machine} | {cat} | {len(rs)} | "
                  f"{sum(r['right_first'] for r in rs)}/{len(rs)} | "
                  f"{sum(r['sizes_ok'] for r in rs)}/{len(rs)} | "
                  f"{statistics.median(r['shrink'] for r in rs):.2f} | "
                  f"{sum(r['false_positives'] > 0 for r in rs)}/{len(rs)} | "
                  f"{statistics.mean(r['seconds'] for r in rs):.1f} |")
    return 0


# --- speed beside a baseline revision ------------------------------------------------------------

def cmd_speed(args) -> int:
    with tempfile.TemporaryDirectory(prefix='hydro-diagbench-') as d:
        d = Path(d)
        true = d / 'true.yaml'
        import yaml
        from hydro_plants.paramfile import load_yaml, packaged_params
        data = load_yaml(packaged_params('forestry_crane'))
        data['effects'] = {'valve_deadzone': {'width': 0.06}}
        true.write_text(yaml.safe_dump(data))
        print('benchmark: recording ...', file=sys.stderr, flush=True)
        proc = subprocess.run([sys.executable, str(ROOT / 'scenarios' / 'crane_tracking.py'),
                               '--controller', 'excitation', '--duration', str(args.duration),
                               '--plant-params', str(true), '--no-report',
                               '--out', str(d / 'run')], capture_output=True, text=True)
        if proc.returncode:
            sys.exit(f'benchmark: the recording failed:\n{proc.stderr[-3000:]}')
        base = d / 'baseline'
        subprocess.run(['git', '-C', str(ROOT), 'worktree', 'add', '--detach', str(base),
                        args.baseline], check=True, capture_output=True)
        try:
            envs = {'current': dict(os.environ),
                    'baseline': {**os.environ, 'PYTHONPATH': os.pathsep.join(
                        str(base / 'ros_ws' / 'src' / p) for p in PACKAGES)}}
            times: dict[str, list[float]] = {k: [] for k in envs}
            verdicts: dict[str, str] = {}
            for i in range(args.repeat):
                for label, env in envs.items():
                    out = d / f'{label}-{i}'
                    print(f'benchmark: diagnosing ({label}, {i + 1}/{args.repeat}) ...',
                          file=sys.stderr, flush=True)
                    t = time.perf_counter()
                    subprocess.run([sys.executable, '-m', 'hydro_identification.identify_cli',
                                    'diagnose', '--recording', str(d / 'run' / 'bag'),
                                    '--model', 'forestry_crane', '--out', str(out)],
                                   check=True, env=env, capture_output=True, cwd=str(d))
                    times[label].append(time.perf_counter() - t)
                    verdicts[label] = json.loads((out / 'report.json').read_text())['verdict']
        finally:
            subprocess.run(['git', '-C', str(ROOT), 'worktree', 'remove', '--force', str(base)],
                           capture_output=True)
    cur, old = statistics.median(times['current']), statistics.median(times['baseline'])
    print(f'record: {args.duration:g} s at 1 kHz (crane, hidden 0.06 dead-zone)')
    for label in ('baseline', 'current'):
        print(f'{label:9s} ({args.baseline if label == "baseline" else "this checkout"}): '
              f'{", ".join(f"{t:.0f}" for t in times[label])} s; verdict: {verdicts[label]}')
    print(f'ratio baseline / current: {old / cur:.2f}; current / record length: '
          f'{cur / args.duration:.2f}')
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    sub = ap.add_subparsers(dest='command', required=True)
    s = sub.add_parser('set', help='verdicts on the generated benchmark set')
    s.add_argument('--machines', nargs='+', default=list(MACHINES), choices=list(MACHINES))
    s.add_argument('--seeds', type=int, default=1, help='seeds per effect and noise level')
    s.add_argument('--null', type=int, default=10, help='null records per machine')
    s.add_argument('--noise', type=float, nargs='+', default=[1.0, 3.0],
                   help='transducer noise levels, multiples of the nominal (default 1 3)')
    s.add_argument('--quick', type=int, default=0, help='every n-th record only')
    s.add_argument('--only', nargs='+', default=[], choices=['effect', 'two', 'null',
                                                             'miscalibrated'],
                   help='these categories only (default: all)')
    s.add_argument('--json', default='', help='write every record\'s result here')
    s.set_defaults(func=cmd_set)
    p = sub.add_parser('speed', help='wall time of a diagnosis beside a baseline revision')
    p.add_argument('--baseline', default='5160755', help='git revision to compare with')
    p.add_argument('--duration', type=float, default=60.0)
    p.add_argument('--repeat', type=int, default=1)
    p.set_defaults(func=cmd_speed)
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == '__main__':
    sys.exit(main())
