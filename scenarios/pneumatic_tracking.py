#!/usr/bin/env python3
"""Pneumatic cylinder (seed 001) closed-loop tracking run over ROS 2.

Starts the recorder, the pneumatic plant, the reference and one controller (SMCL or SMCN, or
the identification experiment ``excitation``: periodic valve inputs, no tracking) as
separate processes on a reserved ROS domain (localhost discovery; the reference and controller
on another host with --remote, see README "Two hosts"), runs one of the paper's
references in one of its six test conditions and writes the run folder: bag/ (rosbag2, MCAP),
report.json, report.md, plots, logs/, params/ (the exact parameters every node ran with,
including the plant parameter file of the condition), plant_summary.json. The report adds the
paper's metric (RMSE, eq. 27, in mm over the evaluation window of
hydro_scenarios.pneumatic_cylinder.experiment).

Exit codes: 0 done, 1 a node failed or the run was interrupted, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from hydro_scenarios.pneumatic_cylinder import experiment as pn
from hydro_scenarios.runs import (DURATION_HELP, add_host_args, host_args, positive_seconds,
                                  prepare_out, run_machine)
from hydro_scenarios.orchestration import ScenarioError

CONDITIONS = ('horizontal_5.8kg', 'horizontal_10.8kg', 'horizontal_1.9kg', 'vertical_5.8kg',
              'vertical_10.8kg', 'vertical_1.9kg')


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('--controller', choices=pn.CONTROLLERS + ('excitation',), default='smcn',
                    help='smcl (linearised model, eqs. 8-12) or smcn (nonlinear model with the '
                         'valve table, eqs. 13-22; default); excitation: periodic valve inputs '
                         'for identification (hydro-identify), the reference is not tracked')
    ap.add_argument('--controller-params', default='',
                    help='controller parameter file (default: the packaged one of the family; '
                         'excitation: params/pneumatic_cylinder_excitation.yaml of '
                         'hydro_controllers)')
    ap.add_argument('--condition', choices=CONDITIONS, default='horizontal_5.8kg',
                    help='orientation and payload (the paper\'s Tables I-VI; default '
                         'horizontal_5.8kg, the nominal)')
    ap.add_argument('--trajectory', default='sine_0.5Hz',
                    help=f'one of {", ".join(pn.TRAJECTORIES)} (default sine_0.5Hz), or a '
                         'trajectory spec (YAML/JSON text or file)')
    ap.add_argument('--duration', type=positive_seconds, default=None,
                    help=DURATION_HELP + ' (default: the trajectory\'s length)')
    ap.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep',
                    help='lockstep: plant owns time, deterministic (default); realtime: '
                         'wall-clock loop at the control rate')
    ap.add_argument('--rate', type=float, default=pn.RATE,
                    help=f'control rate in Hz (default {pn.RATE:g}, as the rig)')
    ap.add_argument('--seed', type=int, default=0,
                    help='seed of the pressure noise (and of the friction factor when '
                         '--friction-spread > 0; default 0)')
    ap.add_argument('--friction-spread', type=float, default=0.0,
                    help='relative std of a per-run friction factor drawn from --seed (the '
                         'paper\'s test-to-test variation; default 0)')
    ap.add_argument('--rig-effects', action='store_true',
                    help='switch on the rig effects outside eqs. (1)-(7) of the plant file '
                         '(valve command chain, pre-sliding), as the Tables I-VI scenario '
                         'does; default: as the file\'s rig_effects says (the packaged file: '
                         'off, the nominal model)')
    ap.add_argument('--plant-params', default='',
                    help='plant parameter file (default: the packaged pneumatic_cylinder.yaml)')
    ap.add_argument('--load', default='',
                    help="external force on the slide in N, e.g. 'step:torque=-20,start=3' "
                         "(the load spec's 'torque' is the generalised force, N here)")
    ap.add_argument('--watchdog-periods', type=int, default=10,
                    help='periods without a valid command before the valve goes neutral')
    ap.add_argument('--domain-id', type=int, default=None,
                    help='ROS domain id (default: a free one reserved for this run)')
    ap.add_argument('--out', type=Path, default=None,
                    help='run folder (default runs/<date>-<kind>); must not exist or be empty')
    ap.add_argument('--no-report', action='store_true', help='record only, skip report/plots')
    add_host_args(ap)
    args = ap.parse_args(argv)
    if args.friction_spread < 0:
        ap.error('--friction-spread must be >= 0')
    from hydro_controllers.reference_node import load_trajectory_spec
    from hydro_controllers.trajectories import make_trajectory
    from hydro_plants.paramfile import ParameterError
    from hydro_plants.pneumatic_cylinder.adapter import (command_chain_of_file,
                                                         presliding_stiffness_of_file,
                                                         rig_effects_on)
    from hydro_plants.pneumatic_cylinder import load_pneumatic_params
    named = args.trajectory in pn.TRAJECTORIES
    try:
        spec = pn.trajectory_spec(args.trajectory) if named else \
            load_trajectory_spec(args.trajectory)
        traj = make_trajectory(spec)
    except (ValueError, OSError, yaml.YAMLError) as exc:
        ap.error(f'--trajectory: {exc}')
    duration = traj.duration if args.duration is None else args.duration
    if named and not args.no_report and args.controller != 'excitation':
        window = pn.evaluation_window(args.trajectory, np.arange(0.0, duration, 1.0 / args.rate))
        if not window.any():
            ap.error(f'--duration {duration:g} s ends before the evaluation window of '
                     f'{args.trajectory} starts (the sine\'s one-period start-up ramp); '
                     'give a longer --duration or --no-report')
    try:
        base = load_pneumatic_params(args.plant_params or None, preset=args.condition)
        chain = command_chain_of_file(args.plant_params or None)
        sigma0 = presliding_stiffness_of_file(args.plant_params or None)
        rig_on = args.rig_effects or rig_effects_on(args.plant_params or None)
    except (ParameterError, ValueError) as exc:
        ap.error(f'--plant-params: {exc}')
    try:
        out = prepare_out(args.out, f'pneumatic-{args.controller}')
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 2
    if args.controller == 'excitation' and not args.controller_params:
        from hydro_controllers.excitation import packaged_experiment_file
        args.controller_params = str(packaged_experiment_file(pn.MACHINE))
    params = base.replace(initial_position=traj.start, test_to_test_std=args.friction_spread)
    (out / 'params').mkdir(parents=True, exist_ok=True)
    pfile = out / 'params' / 'pneumatic_cylinder_plant.yaml'
    # the model's parameters, the rig's valve command chain and pre-sliding of the same file
    pfile.write_text(yaml.safe_dump(pn.case_params_file_dict(params, chain, sigma0, rig_on),
                                    sort_keys=False))
    run_args = argparse.Namespace(
        mode=args.mode, rate=args.rate,
        duration=duration, seed=args.seed,
        plant_params=str(pfile), preset='', load=args.load,
        watchdog_periods=args.watchdog_periods, trajectory=json.dumps(spec),
        domain_id=args.domain_id, **host_args(args))
    try:
        run_machine(run_args, out, [{'family': args.controller, 'id': args.controller,
                                     'params_file': args.controller_params}], pn.MACHINE)
        if not args.no_report:
            from hydro_scenarios.run_report import load_run, write_run_report
            rep = write_run_report(out, {
                'title': f'pneumatic cylinder, {args.controller}', 'controller': args.controller,
                'condition': args.condition, 'trajectory': args.trajectory if named else 'spec',
                'mode': args.mode, 'duration_s': run_args.duration, 'seed': args.seed,
                'load': args.load or 'none', 'rate_hz': args.rate}, machine=pn.MACHINE)
            if args.controller == 'excitation':     # nothing tracked: no tracking metric
                print(f'run folder: {out}')
                return 0
            d = load_run(out / 'bag', pn.MACHINE)
            window = args.trajectory if named else 'cycloidal'   # whole run for a custom spec
            m = pn.case_metrics(window, d.t, d.position - d.reference, d.command,
                                params.command_range)
            rep['paper_metrics'] = {'note': 'seed 001 eq. (27) over the evaluation window; '
                                            'metrics.* of this report are in m (linear joint)',
                                    **m}
            (out / 'report.json').write_text(json.dumps(rep, indent=1, default=float))
            with open(out / 'report.md', 'a') as f:
                f.write(f"\n## Seed 001 metric\n\nRMSE (eq. 27) {m['rmse_mm']:.3f} mm, max |e| "
                        f"{m['max_abs_error_mm']:.3f} mm, valve saturated "
                        f"{100 * m['saturated_fraction']:.1f} % of the time"
                        + ("; errors at the dwell ends "
                           f"{', '.join(f'{e:+.3f}' for e in m['steady_state_errors_mm'])} mm"
                           if 'steady_state_errors_mm' in m else '') + '.\n')
            print(f"scenario: RMSE {m['rmse_mm']:.3f} mm, max {m['max_abs_error_mm']:.3f} mm")
    except ScenarioError as exc:
        print(f'scenario failed: {exc}', file=sys.stderr)
        return 1
    print(f'run folder: {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
