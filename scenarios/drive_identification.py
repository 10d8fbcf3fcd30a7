#!/usr/bin/env python3
"""Identify the pressure-coupling drive from recordings, as a user would: record, fit, validate.

A "real" drive (--true-params, default: the packaged file with every identifiable parameter
moved by the factors of --perturb, written to OUT/params/true_drive.yaml) runs as the plant
node; the ROS node graph in lockstep records

  experiment/   the identification experiments (controller family ``identification``, all
                three channels: DCM voltage steps for tau, Ksv and the dead-zone, the
                steady-speed grid over displacement and pressure for the losses, a coast-down
                for the friction, the accumulator's charge and draw, slow shaft-torque ramps
                from rest for the static friction; the recommended
                experiments for the paper's drive, Ahn, Ho & Do 2011);
  validation/   another manoeuvre: AFSMC on the sine reference with a 20 N m brake step;

then runs the command-line tools on them as a user does:

  hydro-identify fit --recording experiment/bag --model pressure_coupling_drive --out fit
  hydro-identify validate --recording validation/bag --params fit/params.yaml --out validation_fit

and writes OUT/report.md and OUT/report.json: per parameter the nominal, the true and the
fitted value, the fitted value's error against the truth, whether the fit calls it
identifiable; the validation fit (percent, 100 (1 - NRMSE)) of each output with the nominal
and the calibrated file.

Exit codes: 0 done (whatever the figures), 1 a run or a tool failed, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

MACHINE = 'pressure_coupling_drive'
#: the "real" drive: identifiable parameters off the nominal file by these factors
PERTURB = {'leakage': 1.4, 'loss_torque': 1.25, 'loss_viscous': 0.8, 'loss_torque_ratio': 1.2,
           'dcm_time_constant': 1.2, 'dcm_gain': 0.9, 'deadzone_positive': 1.3,
           'deadzone_negative': 0.8, 'inertia': 1.1, 'coulomb': 1.3, 'static_friction': 1.5,
           'viscous': 0.8, 'gas_volume': 0.9}
VALIDATION_TRAJECTORY = {'type': 'speed_sine', 'offset': 500.0, 'amplitude': 300.0,
                         'frequency': 0.05, 'lead_in': 5.0, 'cycles': 2.0}


def _tool(name: str) -> list[str]:
    exe = Path(sys.executable).with_name(name)
    if exe.exists():
        return [str(exe)]
    return [sys.executable, '-m', 'hydro_identification.identify_cli']


def _perturbation(text: str) -> dict[str, float]:
    if not text:
        return dict(PERTURB)
    out = {}
    for item in text.split(','):
        name, eq, value = item.partition('=')
        if not eq:
            raise argparse.ArgumentTypeError(f'{item!r} is not name=factor')
        out[name.strip()] = float(value)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--true-params', default='',
                    help='parameter file of the "real" drive (default: the packaged file '
                         'perturbed by --perturb)')
    ap.add_argument('--perturb', type=_perturbation, default=dict(PERTURB),
                    help='name=factor,... applied to the packaged file for the "real" drive '
                         '(default: ' + ','.join(f'{k}={v:g}' for k, v in PERTURB.items())
                         + ')')
    ap.add_argument('--duration', type=float, default=61.0,
                    help='simulated seconds of the experiment recording (default 61: the '
                         'packaged schedule once)')
    ap.add_argument('--seed', type=int, default=0, help='sensor-noise seed (default 0)')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain id (default: a free one per run)')
    ap.add_argument('--out', type=Path, default=None,
                    help='run folder (default runs/<date>-drive-identification); must not '
                         'exist or be empty')
    args = ap.parse_args(argv)

    from hydro_identification.models import ident_model
    from hydro_scenarios.orchestration import ScenarioError
    from hydro_scenarios.runs import prepare_out, run_machine
    model = ident_model(MACHINE)
    nominal = model.load_params(None)
    try:
        out = prepare_out(args.out, 'drive-identification')
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 2
    (out / 'params').mkdir()
    if args.true_params:
        true_file = Path(args.true_params)
        true = model.load_params(str(true_file))
    else:
        unknown = sorted(set(args.perturb) - set(model.oe_defaults))
        if unknown:
            ap.error(f'--perturb: not identification parameters: {", ".join(unknown)} '
                     f'(known: {", ".join(model.oe_defaults)})')
        true = model.with_values(nominal, {n: f * model.param_value(nominal, n)
                                           for n, f in args.perturb.items()})
        true_file = out / 'params' / 'true_drive.yaml'
        model.write_params(true, true_file, '# the "real" drive of scenarios/'
                                            'drive_identification.py')
    try:
        for name, duration, ctrl, traj in (
                ('experiment', args.duration, [{'family': 'identification',
                                                 'id': 'identification'}], ''),
                ('validation', 47.0, [
                    {'family': 'afsmc', 'id': 'afsmc', 'channels': ['dcm_voltage']},
                    {'family': 'bench', 'id': 'bench', 'channels': ['pump', 'brake_torque'],
                     'params_file': str(_bench_file(out))}],
                 json.dumps(VALIDATION_TRAJECTORY))):
            print(f'identification: recording {name} ({duration:g} s simulated)', flush=True)
            run_args = SimpleNamespace(mode='lockstep', rate=500.0, duration=duration,
                                       seed=args.seed, plant_params=str(true_file), preset='',
                                       load='', watchdog_periods=10, trajectory=traj,
                                       domain_id=args.domain_id)
            run_machine(run_args, out / name, ctrl, MACHINE, quiet=True)
        tool = _tool('hydro-identify')
        for cmd in (['fit', '--recording', str(out / 'experiment' / 'bag'), '--model', MACHINE,
                     '--out', str(out / 'fit')],
                    ['validate', '--recording', str(out / 'validation' / 'bag'), '--model',
                     MACHINE, '--params', str(out / 'fit' / 'params.yaml'), '--out',
                     str(out / 'validation_fit')],
                    ['validate', '--recording', str(out / 'validation' / 'bag'), '--model',
                     MACHINE, '--out', str(out / 'validation_nominal')]):
            print('identification: hydro-identify ' + ' '.join(cmd), flush=True)
            r = subprocess.run(tool + cmd, capture_output=True, text=True)
            (out / f'{cmd[0]}-{Path(cmd[-1]).name}.log').write_text(r.stdout + r.stderr)
            if r.returncode != 0:
                raise ScenarioError(f'hydro-identify {cmd[0]} exited with {r.returncode}: '
                                    f'{(r.stderr or r.stdout).strip().splitlines()[-1:]}')
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    fit = json.loads((out / 'fit' / 'report.json').read_text())
    fitted = model.load_params(str(out / 'fit' / 'params.yaml'))
    rows = []
    for n in fit['parameters']:
        nv, tv, fv = (model.param_value(p, n) for p in (nominal, true, fitted))
        rows.append({'parameter': n, 'nominal': nv, 'true': tv, 'fitted': fv,
                     'error_percent': 100.0 * (fv - tv) / tv if tv else float('nan'),
                     'identifiable': fit['parameters'][n].get('identifiable', True),
                     'note': fit['parameters'][n].get('note', '')})
    val = {k: json.loads((out / k / 'report.json').read_text())['fit']
           for k in ('validation_nominal', 'validation_fit')}
    lines = ['# Pressure-coupling drive: identification from recordings', '',
             f'"Real" drive: {true_file}; experiment {args.duration:g} s, validation 47 s '
             '(AFSMC, sine, 20 N m brake 20-30 s); seed ' + str(args.seed) + '.', '',
             '| parameter | nominal | true | fitted | error vs true | identifiable |',
             '|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f"| {r['parameter']} | {r['nominal']:.4g} | {r['true']:.4g} | "
                     f"{r['fitted']:.4g} | {r['error_percent']:+.2f} % | "
                     f"{'yes' if r['identifiable'] else 'no: ' + r['note']} |")
    within = [r for r in rows if r['identifiable'] and abs(r['error_percent']) <= 5.0]
    ident = [r for r in rows if r['identifiable']]
    lines += ['', f'{len(within)} of {len(ident)} identifiable parameters within 5 % of the '
              'truth.', '', '| validation output | fit, nominal file [%] | fit, calibrated '
              'file [%] |', '|---|---|---|']
    for sig, m in val['validation_fit'].items():
        lines.append(f"| {sig} | {val['validation_nominal'][sig]['fit_percent']:.1f} | "
                     f"{m['fit_percent']:.1f} |")
    (out / 'report.md').write_text('\n'.join(lines) + '\n')
    (out / 'report.json').write_text(json.dumps({'parameters': rows, 'validation': val,
                                                 'true_params': str(true_file)}, indent=1))
    print('\n'.join(lines))
    print(f'run folder: {out}')
    return 0


def _bench_file(out: Path) -> Path:
    """The validation's bench program: the packaged one with a 20 N m brake from 20 to 30 s."""
    import yaml
    from hydro_controllers.registry import packaged_params_file
    f = out / 'params' / 'bench_validation.yaml'
    if not f.exists():
        data = yaml.safe_load(packaged_params_file('bench', machine=MACHINE).read_text())
        data['bench']['brake'] = [{'torque': 20.0, 'start': 20.0, 'stop': 30.0}]
        f.write_text(yaml.safe_dump(data, sort_keys=False))
    return f


if __name__ == '__main__':
    sys.exit(main())
