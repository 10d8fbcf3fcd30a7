"""``hydro-identify``: calibrate machine models from recordings, validate them.

    hydro-identify fit --recording RUN_DIR [--map topics.yaml] --model MACHINE \\
        --params nominal.yaml --out OUT_DIR
    hydro-identify validate --recording OTHER_RUN --model MACHINE \\
        --params OUT_DIR/params.yaml --out OUT_DIR2
    hydro-identify diagnose --recording RUN_DIR --model MACHINE --out OUT_DIR3

Models: every installed machine with an identification model (plug-ins, ``--model`` lists
them); a model's own procedure (``--method paper``, e.g. the crane's seed 000 Sect. 4.1) is
the default where it has one, output error otherwise. The procedure ends with an output-error
refinement of its estimates (``--refinement``: the paper's equation-error steps on filtered
derivatives are biased; the refined values are kept only when the simulation error falls,
the procedure's own estimates stay in the report).

``fit`` writes ``OUT_DIR/params.yaml`` (a parameter file the plant node starts from:
``-p params_file:=OUT_DIR/params.yaml``), ``report.json``, ``report.md`` and plots of measured
vs simulated signals on the estimation and the validation part of the record.

``diagnose`` ranks the machine's effects and the re-calibrations of its identifiable base
parameters (alone and in their natural groups) by evidence, names the missing effect (never
one a re-calibration explains as well), adds it and repeats; it prints a line per candidate,
and after every round writes ``OUT_DIR3/report.json``, ``report.md`` and
``augmented_params.yaml``, so a killed run leaves its finished rounds. Exit codes: 0 done,
2 bad input (named in one line), 3 data that do not excite the parameters.
"""
from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from hydro_identification import ident_report as rep
from hydro_identification.models import delay_signal, ident_model, model_names

EXIT_OK, EXIT_FAILED, EXIT_INPUT, EXIT_NOT_EXCITING = 0, 1, 2, 3


class UserError(Exception):
    """A problem with the command line, the files or the data, told in one line."""


def say(msg: str) -> None:
    print(f'hydro-identify: {msg}', file=sys.stderr, flush=True)


MIN_SAMPLES = 2000     # samples a fit's estimation part and a diagnosis need at least


def _prepare_out(path: Path) -> Path:
    if path.exists() and any(path.iterdir()):
        raise UserError(f'output folder {path} exists and is not empty; choose another --out')
    path.mkdir(parents=True, exist_ok=True)
    return path


def load_uniform(recording: Path, map_file: Path | None, model, period: float | None = None,
                 namespace: str = ''):
    """The model's signals of ``recording``, resampled: by the topic map ``map_file``, else by
    the machine's own map with its topics under ``namespace`` (default the machine's)."""
    from hydro_identification.signals import TopicMap, default_map, load_signals
    if map_file:
        tmap = TopicMap.load(map_file)
    else:
        from hydro_msgs_py.interfaces import machine_interface
        try:
            mi = machine_interface(model.name).in_namespace(namespace)
        except KeyError as exc:
            raise UserError(str(exc.args[0])) from None
        tmap = default_map(mi)
    sigset = load_signals(recording, tmap, signals=list(model.signals))
    return sigset.resample(period=period)


def shift_input(u: np.ndarray, delay: int) -> np.ndarray:
    """The command applied at sample k is the one recorded ``delay`` samples earlier."""
    if delay <= 0:
        return u
    return np.concatenate([np.full(delay, u[0]), u[:-delay]])


def estimate_input_delay(model, params, cond, period, window, max_delay: int = 4) -> int:
    """Samples between a recorded command's stamp and its effect on the machine.

    In lockstep the plant applies the command answering stamp k over period k (delay 0); in
    realtime, and on real machines, it takes effect one or more periods later. The delay is
    the shift of the recorded command that best explains the model's delay signal (a chamber
    pressure: :func:`hydro_identification.models.delay_signal`) with the given parameters
    (simulation error over windows), tried from 0 to ``max_delay`` periods.
    """
    signal = delay_signal(model)
    costs = []
    for d in range(max_delay + 1):
        c = dict(cond, u=shift_input(cond['u'], d))
        sim = model.simulator(params, c, period, window)
        out = sim.simulate([], np.zeros((1, 0)))
        meas = sim.measured(cond['measured'])
        costs.append(float(np.mean((out[signal][0] - meas[signal]) ** 2)))
    return int(np.argmin(costs))


def input_delay(recording, model, params, cond, period, window) -> int:
    """The command delay to compensate: 0 for a lockstep recording of our plant (the protocol
    applies the command answering stamp k over period k; an estimate with parameters that are
    still off can mistake a parameter error for a delay), else :func:`estimate_input_delay`."""
    if recorded_mode(recording, model) == 'lockstep':
        return 0
    return estimate_input_delay(model, params, cond, period, window)


def simulate_all(model, params, cond, period, window):
    sim = model.simulator(params, cond, period, window)
    out = sim.simulate([], np.zeros((1, 0)))
    measured = sim.measured(cond['measured'])
    return sim, measured, {k: v[0] for k, v in out.items()}


def _fit_section(model, params_nom, params_cal, cond, period, window):
    sim, meas, nominal = simulate_all(model, params_nom, cond, period, window)
    _, _, calibrated = simulate_all(model, params_cal, cond, period, window)
    return sim, meas, nominal, calibrated


# Seconds at the start of each window that the refinement simulates but does not compare:
# a window starts from measured (noisy, smoothed) states, whose inconsistency excites the
# lightly damped hydraulic mode for a few tenths of a second; fitted, that transient pulls
# the bulk modulus and the inertia off (as the diagnosis' burn-in, ``diagnose --burn-in``).
REFINE_BURN_IN_S = 0.5
REFINEMENT_METHOD = (
    'output error: local least squares (trust region, bounds) on the simulation error of '
    'every output over the estimation windows (each from the measured state, the first '
    '{burn:g} s of each simulated, not compared), each output weighted by its simulation '
    'error with the procedure\'s estimates, started from them; accepted only when that '
    'weighted error falls')


def _refinement_parameters(model, cal, names: list[str] | None = None
                           ) -> tuple[list[str], list[tuple[float, float]]]:
    """What the refinement moves: ``names`` or the procedure's own choice, with search
    ranges (``cal.refinement(names)``), else ``names`` or the model's output-error defaults,
    half to twice the procedure's values."""
    for n in names or ():
        try:
            model.param_value(cal.params, n)
        except KeyError:
            raise UserError(f'model {model.name} has no parameter {n!r}') from None
    if names:       # before the search: every estimate must be writable to the file
        try:
            model.with_values(cal.params, {n: model.param_value(cal.params, n) for n in names})
        except TypeError as exc:
            raise UserError(f'{", ".join(names)}: not all are entries of a parameter file '
                            f'({exc})') from None
    if hasattr(cal, 'refinement'):
        return cal.refinement(names)
    chosen, bounds = [], []
    for n in names or model.oe_defaults:
        v = model.param_value(cal.params, n)
        lo, hi = sorted((0.5 * v, 2.0 * v))
        if hi > lo:
            chosen.append(n)
            bounds.append((lo, hi))
    return chosen, bounds


def refine_procedure(model, cal, cond, period, window, progress=say,
                     names: list[str] | None = None):
    """The last step of a model's own procedure: output-error refinement of its estimates
    (:func:`hydro_identification.output_error.refine`) on the estimation part ``cond``, over
    ``names`` (default: the procedure's choice).

    Returns ``(params, parameters, step)``: the parameter set to write (the refined one when
    the estimation-part simulation error fell, else the procedure's), the report's parameter
    entries (each refined one with the procedure's own estimate under ``paper``) and the
    step's record (parameters before and after, the weighted error before and after,
    accepted or not; :func:`cmd_fit` adds the fit % before and after on both parts)."""
    from hydro_identification.output_error import refine
    names, bounds = _refinement_parameters(model, cal, names)
    parameters = {k: e.as_dict() for k, e in cal.estimates.items()}
    span = window or len(cond['u']) * period
    burn = min(REFINE_BURN_IN_S, 0.25 * span)
    step: dict = {'method': REFINEMENT_METHOD.format(burn=burn), 'burn_in_s': burn,
                  'window_s': window, 'accepted': False}
    if not names:
        step['note'] = 'the procedure identified no parameter the simulation has'
        return cal.params, parameters, step
    sim = model.simulator(cal.params, cond, period, window, burn_in_s=burn)
    meas = sim.measured(cond['measured'])
    x0 = np.array([model.param_value(cal.params, n) for n in names])
    progress(f'output-error refinement of {len(names)} parameters of the procedure')
    res = refine(sim, names, x0, bounds, meas, progress=progress)
    step.update({'accepted': res.accepted, 'cost_before': res.cost_before,
                 'cost_after': res.cost_after, 'weights': res.weights,
                 'simulations': res.fit.simulations, 'wall_time_s': res.wall_time_s,
                 'parameters': {n: {'paper': res.initial[n], 'refined': res.refined[n],
                                    'bounds': list(b)} for n, b in zip(names, bounds)}})
    if not res.accepted:
        step['note'] = ('the refined values did not lower the simulation error: the '
                        "procedure's estimates are kept")
        return cal.params, parameters, step
    # standard errors of the refined values: s^2 (J^T J)^-1 of the search (white residuals
    # assumed: optimistic where the simulation error is correlated over time)
    std = {e.name: e.std_error for e in res.fit.estimates}
    if hasattr(cal, 'refined'):   # the procedure ties its dependent parameters itself
        new_cal = cal.refined(res.refined, std)
        new_params = new_cal.params
        parameters = {k: e.as_dict() for k, e in new_cal.estimates.items()}
    else:
        new_params = model.with_values(cal.params, res.refined)
        for n in names:
            if n in parameters:
                d = parameters[n]
                d['paper'] = {k: d[k] for k in ('value', 'std_error', 'ci95')}
                d['value'], d['std_error'] = res.refined[n], std[n]
                d['ci95'] = [res.refined[n] - 1.96 * std[n], res.refined[n] + 1.96 * std[n]]
    for n in names:                      # the values written (after any tie)
        step['parameters'][n]['refined'] = model.param_value(new_params, n)
    return new_params, parameters, step


def refinement_markdown(step: dict, parameters: dict) -> str:
    """The report section of the refinement step: the procedure's estimates beside the
    refined ones, the fit before and after."""
    lines = ['', '## Output-error refinement of the procedure', '',
             f"{step['method']}. **{'Accepted' if step['accepted'] else 'Not accepted'}**"
             + (f": {step['note']}" if step.get('note') else '') + '.']
    if 'cost_before' in step:
        lines += ['', f"Weighted simulation error on the estimation part: "
                  f"{step['cost_before']:.4g} with the procedure's estimates (1 by the "
                  f"weighting), {step['cost_after']:.4g} refined ({step['simulations']} "
                  f"simulations, {step['wall_time_s']:.1f} s).", '',
                  '| parameter | paper procedure | refined | change |', '|---|---|---|---|']
        for n, v in step['parameters'].items():
            a, b = v['paper'], v['refined']
            ch = f'{100 * (b - a) / abs(a):+.2f} %' if a else f'{b - a:+.3g}'
            lines.append(f'| {n} | {a:.5g} | {b:.5g} | {ch} |')
        derived = [k for k, v in parameters.items()
                   if 'paper' in v and k not in step['parameters']]
        if derived:
            lines += ['', 'Following from them: ' + ', '.join(
                f"{k} {parameters[k]['paper']['value']:.5g} -> {parameters[k]['value']:.5g}"
                for k in derived) + '.']
    if step.get('fit_before'):
        lines += ['', '| part / signal | fit % before | fit % after |', '|---|---|---|']
        for part, before in step['fit_before'].items():
            for sig, f0 in before.items():
                lines.append(f"| {part} / {sig} | {f0:.2f} | "
                             f"{step['fit_after'][part][sig]:.2f} |")
    return '\n'.join(lines) + '\n'


def cmd_fit(args) -> int:
    t_start = time.perf_counter()
    model = ident_model(args.model)
    if args.method is None:      # the model's own procedure where it has one
        args.method = 'paper' if hasattr(model, 'procedure') else 'output-error'
    out = _prepare_out(args.out)
    params = model.load_params(args.params)
    say(f'reading {args.recording}')
    uni = load_uniform(args.recording, args.map, model, namespace=args.namespace)
    if not 0.0 <= args.validation_fraction < 0.9:
        raise UserError('--validation-fraction must be in [0, 0.9)')
    est, val = uni.split(1.0 - args.validation_fraction) if args.validation_fraction > 0 \
        else (uni, None)
    if len(est.t) < MIN_SAMPLES:
        raise UserError(f'the record is too short: {len(est.t)} samples for estimation '
                        f'({est.t[-1] if len(est.t) else 0:.2f} s); record at least '
                        f'{MIN_SAMPLES} samples ({MIN_SAMPLES * uni.period:.1f} s at '
                        f'{1 / uni.period:.0f} Hz) of periodic valve inputs for estimation')
    say(f'{len(uni.t)} samples at {1 / uni.period:.0f} Hz; conditioning ({args.smoother})')
    cond = model.condition(est, params, args.smoother)
    period = est.period
    delay = input_delay(args.recording, model, params, cond, period, args.window)
    cond['u'] = shift_input(cond['u'], delay)
    say(f'input delay: {delay} period(s) between a command\'s stamp and its effect')
    paper_params = params
    if args.method == 'paper':
        if not hasattr(model, 'procedure'):
            raise UserError(f'model {model.name} has no paper procedure; '
                            'use --method output-error')
        cal = model.procedure(params, cond, period, say)
        paper_params = cal.params
        steps = dict(cal.steps)
        if args.refinement == 'output-error':
            new_params, parameters, steps['output_error_refinement'] = refine_procedure(
                model, cal, cond, period, args.window, say,
                args.parameters.split(',') if args.parameters else None)
        else:
            new_params = cal.params
            parameters = {k: e.as_dict() for k, e in cal.estimates.items()}
        extra = {'steps': steps, 'refinement': args.refinement}
    else:
        from hydro_identification.output_error import OutputErrorProblem
        names = args.parameters.split(',') if args.parameters else list(model.oe_defaults)
        bounds = []
        for n in names:
            try:
                nom = model.param_value(params, n)
            except KeyError:
                raise UserError(f'model {model.name} has no parameter {n!r}') from None
            lo_f, hi_f = model.oe_defaults.get(n, (0.2, 5.0))
            lo, hi = sorted((lo_f * nom, hi_f * nom))
            bounds.append((lo, hi if hi > lo else lo + 1.0))
        # before the search: every estimate must be writable to the parameter file
        model.with_values(params, {n: model.param_value(params, n) for n in names})
        sim = model.simulator(params, cond, period, args.window)
        meas = sim.measured(cond['measured'])
        prob = OutputErrorProblem(sim, names, bounds, meas, progress=say)
        res = prob.fit(np.array([model.param_value(params, n) for n in names]),
                       popsize=args.popsize, maxiter=args.generations, seed=args.seed)
        new_params = model.with_values(params, res.values())
        parameters = res.as_dict()['parameters']
        extra = {'output_error': {k: v for k, v in res.as_dict().items() if k != 'parameters'}}
    say('simulating nominal and calibrated models')
    fits = {}
    plots = []
    for label, part in (('estimation', est), ('validation', val)):
        if part is None or len(part.t) < 100:
            continue
        if part is est:
            c = cond
        else:
            c = model.condition(part, params, args.smoother)
            c['u'] = shift_input(c['u'], delay)
        sim, meas, nominal, calibrated = _fit_section(model, params, new_params, c, period,
                                                      args.window)
        fits[label] = {'nominal': rep.fit_metrics(meas, nominal),
                       'calibrated': rep.fit_metrics(meas, calibrated)}
        refinement = extra.get('steps', {}).get('output_error_refinement')
        if refinement is not None:      # the fit before the refinement: the paper's estimates
            _, _, paper = simulate_all(model, paper_params, c, period, args.window)
            fits[label] = {'nominal': fits[label]['nominal'],
                           'paper procedure': rep.fit_metrics(meas, paper),
                           'calibrated': fits[label]['calibrated']}
            for key, which in (('fit_before', 'paper procedure'), ('fit_after', 'calibrated')):
                refinement.setdefault(key, {})[label] = {
                    k: v['fit_percent'] for k, v in fits[label][which].items()}
        t = part.t[sim.used]
        plots.append(rep.plot_signals(out, f'{label}.png', t, meas,
                                      {'nominal': nominal, 'calibrated': calibrated},
                                      model.units, f'{model.name}: {label} data'))
    flags = [f'{k}: {v["note"]}' for k, v in parameters.items() if not v.get('identifiable', True)]
    method = args.method + (' + output-error refinement' if args.method == 'paper'
                            and args.refinement == 'output-error' else '')
    header = (f'# Calibrated by hydro-identify fit ({method}) from {args.recording}\n'
              f'# on {datetime.now():%Y-%m-%d %H:%M}; nominal file: {args.params or "packaged"}.')
    model.write_params(new_params, out / 'params.yaml', header)
    report = {'model': model.name, 'recording': str(args.recording), 'method': args.method,
              'params_file': 'params.yaml', 'nominal_params': str(args.params or 'packaged'),
              'parameters': parameters, 'not_identifiable': flags, 'fit': fits,
              'window_s': args.window, 'smoother': args.smoother,
              'input_delay_periods': delay,
              'data_quality': uni.quality, 'samples': len(uni.t), 'period_s': uni.period,
              'plots': plots, 'wall_time_s': time.perf_counter() - t_start, **extra}
    markdown = fit_markdown(report)
    refinement = extra.get('steps', {}).get('output_error_refinement')
    if refinement is not None:
        markdown += refinement_markdown(refinement, parameters)
        for label, f in refinement.get('fit_before', {}).items():
            say(f'refinement, {label}: ' + ', '.join(
                f'{k} {v:.2f} -> {refinement["fit_after"][label][k]:.2f} %'
                for k, v in f.items()))
    rep.write_report(out, report, markdown)
    say(f'done in {report["wall_time_s"]:.1f} s: {out / "params.yaml"}')
    for label, f in fits.items():
        say(f'{label}: ' + ', '.join(f'{k} {v["fit_percent"]:.1f} %' for k, v in
                                      f['calibrated'].items()))
    return EXIT_OK


def fit_markdown(r: dict) -> str:
    lines = [f"# Calibration of {r['model']}", '',
             f"Recording `{r['recording']}`, method `{r['method']}`, {r['samples']} samples at "
             f"{1 / r['period_s']:.0f} Hz, simulation windows of {r['window_s']} s started from "
             f"the measured state, smoother `{r['smoother']}`, recorded command shifted by "
             f"{r['input_delay_periods']} period(s) to when it acted. Wall time "
             f"{r['wall_time_s']:.1f} s.",
             '', '## Parameters', '',
             '| parameter | estimate | std. error | 95 % interval | nominal | identifiable |',
             '|---|---|---|---|---|---|']
    for k, v in r['parameters'].items():
        nominal = v.get('nominal', v.get('initial'))
        lines.append(f"| {k} | {v['value']:.5g} | {v['std_error']:.3g} | "
                     f"[{v['ci95'][0]:.4g}, {v['ci95'][1]:.4g}] | {nominal:.5g} | "
                     f"{'yes' if v.get('identifiable', True) else 'no'} |")
    if r['not_identifiable']:
        lines += ['', '## Not identifiable from these data', '']
        lines += [f'- {f}' for f in r['not_identifiable']]
    lines += ['', '## Fit (simulation error, fit % = 100 (1 - NRMSE))', '']
    rows = {f'{part} / {m}': v for part, f in r['fit'].items() for m, v in f.items()}
    lines += rep.metrics_table(rows)
    lines += ['', '## Data quality', '']
    lines += quality_lines(r['data_quality'])
    lines += ['', '## Plots', ''] + [f'![{p}]({p})' for p in r['plots']]
    return '\n'.join(lines) + '\n'


def quality_lines(quality: dict) -> list[str]:
    """Data-quality bullets; gap lists summarised (count, total, longest)."""
    out = []
    for sig, q in quality.items():
        parts = []
        for k, v in q.items():
            if k == 'gaps' and isinstance(v, list):
                if v:
                    lengths = [b - a for a, b in v]
                    parts.append(f'{len(v)} gaps ({sum(lengths):.3f} s in all, longest '
                                 f'{max(lengths) * 1e3:.1f} ms at t = '
                                 f'{v[lengths.index(max(lengths))][0]:.3f} s)')
                else:
                    parts.append('no gaps')
            else:
                parts.append(f'{k} {v}')
        out.append(f'- {sig}: ' + ', '.join(parts))
    return out


def cmd_validate(args) -> int:
    model = ident_model(args.model)
    out = _prepare_out(args.out)
    params = model.load_params(args.params)
    say(f'reading {args.recording}')
    uni = load_uniform(args.recording, args.map, model, namespace=args.namespace)
    cond = model.condition(uni, params, args.smoother)
    delay = input_delay(args.recording, model, params, cond, uni.period, args.window)
    cond['u'] = shift_input(cond['u'], delay)
    sim, meas, simulated = simulate_all(model, params, cond, uni.period, args.window)
    metrics = rep.fit_metrics(meas, simulated)
    plot = rep.plot_signals(out, 'validation.png', uni.t[sim.used], meas,
                            {'model': simulated}, model.units, f'{model.name}: validation')
    report = {'model': model.name, 'recording': str(args.recording),
              'params_file': str(args.params), 'fit': metrics, 'window_s': args.window,
              'input_delay_periods': delay,
              'data_quality': uni.quality, 'samples': len(uni.t), 'plots': [plot]}
    md = [f"# Validation of {model.name}", '', f"Recording `{args.recording}`, parameters "
          f"`{args.params}`, windows of {args.window} s.", '']
    md += rep.metrics_table({'validation': metrics}) + ['', f'![{plot}]({plot})']
    rep.write_report(out, report, '\n'.join(md) + '\n')
    say('validation: ' + ', '.join(f'{k} {v["fit_percent"]:.1f} %' for k, v in metrics.items()))
    return EXIT_OK


def recorded_mode(recording: Path, model) -> str:
    """'lockstep'/'realtime' from our plant's status topic, '' for foreign recordings."""
    try:
        from hydro_recording.bag import open_recording
        from hydro_msgs_py.interfaces import machine_interface
        rec = open_recording(recording)
        topic = machine_interface(model.name).plant_status
        if topic not in rec.topics:
            return ''
        for _, _, msg in rec.messages(topic):
            for kv in msg.status[0].values:
                if kv.key == 'mode':
                    return kv.value
            break
    except Exception:   # a foreign or odd recording: no protocol knowledge
        return ''
    return ''


def _diagnosis_report(args, model, res: dict, meas, mode: str, delay: int,
                      t_start: float) -> tuple[dict, list[str]]:
    """report.json's content and report.md's lines of a diagnosis result (finished or not)."""
    from hydro_identification.diagnosis import describe
    found = res['effects']
    missing = [{'name': c.name, 'location': c.location,
                'parameters': {n: v for n, v in zip(c.param_names, c.values)},
                'units': dict(zip(c.param_names, c.units)),
                'evidence': {'delta_bic': c.delta_bic, 'criterion': 'BIC',
                             'significance': c.significance,
                             'effective_samples': dict(zip(meas, c.n_eff)),
                             'delta_bic_with_window_starts_moved': c.delta_bic_shifted},
                'gap_after_adding': c.gap, 'indistinguishable_from': c.alternatives,
                'sentence': describe(c)} for c in found]
    recal = [{'name': c.name, 'parameters': dict(zip(c.param_names, c.values)),
              'nominal': dict(zip(c.param_names, c.start)),
              'units': dict(zip(c.param_names, c.units)),
              'delta_bic': c.delta_bic, 'same_as_effects': c.equivalent,
              'sentence': describe(c)} for c in res['recalibrations']]
    if missing:
        verdict = '; '.join(m['sentence'] for m in missing)
    else:
        verdict = 'no significant missing effect'
        if recal:
            verdict += ' (the data are explained by re-calibrating base parameters: ' + \
                '; '.join(r['sentence'] for r in recal) + ')'
    report = {'model': model.name, 'recording': str(args.recording),
              'complete': res['complete'],
              'gap_before': res['gap_before'], 'gap_after': res['gap_after'],
              'missing_effects': missing, 'recalibrated': recal,
              'augmented_params': 'augmented_params.yaml', 'verdict': verdict,
              'rounds': res['rounds'], 'mode': mode or 'unknown', 'input_delay_periods': delay,
              'window_s': args.window, 'wall_time_s': time.perf_counter() - t_start}
    md = [f'# Diagnosis of {model.name}', '', f"Recording `{args.recording}` ({mode or 'foreign'} "
          f"recording), nominal parameters `{args.params or 'packaged'}`.", '']
    if not res['complete']:
        md += [f"*Unfinished: {len(res['rounds'])} round(s) done so far.*", '']
    md += [f"**Verdict: {report['verdict']}.**", '', '| signal | gap before (NRMSE) | gap after |',
           '|---|---|---|']
    md += [f"| {k} | {res['gap_before'][k]:.4f} | {res['gap_after'][k]:.4f} |" for k in meas]
    for i, rd in enumerate(res['rounds']):
        md += ['', f'## Round {i + 1}: candidates by evidence (delta BIC; > '
               f'{args.min_delta_bic:g} needed)', '', '| candidate | kind | delta BIC | '
               'estimated parameters | note |', '|---|---|---|---|---|']
        md += [f"| {c['name']} | {c['kind']} | {c['delta_bic']:.1f} | " + ', '.join(
            f'{k} = {v:.4g}' for k, v in c['parameters'].items()) + f" | {c.get('note', '')} |"
            for c in rd['ranking']]
    if recal:
        md += ['', '## Re-calibrated (not missing effects)', '']
        md += [f"- {r['sentence']}" for r in recal]
    return report, md


def cmd_diagnose(args) -> int:
    from hydro_identification.diagnosis import Diagnoser
    t_start = time.perf_counter()
    model = ident_model(args.model)
    out = _prepare_out(args.out)
    params = model.load_params(args.params)
    say(f'reading {args.recording}')
    uni = load_uniform(args.recording, args.map, model, namespace=args.namespace)
    if len(uni.t) < MIN_SAMPLES:
        raise UserError(f'the record is too short for a diagnosis: {len(uni.t)} samples; at '
                        f'least {MIN_SAMPLES} ({MIN_SAMPLES * uni.period:.1f} s at '
                        f'{1 / uni.period:.0f} Hz)')
    cond = model.condition(uni, params, args.smoother)
    mode = recorded_mode(args.recording, model)
    delay = 1 if mode == 'realtime' else 0   # the plant applies a realtime command one tick later
    cond['u'] = shift_input(cond['u'], delay)
    sim = model.simulator(params, cond, uni.period, args.window, burn_in_s=args.burn_in)
    series = {k: np.asarray(v) for k, v in cond['measured'].items() if k in model.outputs}
    if args.signals:
        keep = args.signals.split(',')
        unknown = [k for k in keep if k not in series]
        if unknown:
            raise UserError(f'--signals: {", ".join(unknown)} not an output of {model.name} '
                            f'({", ".join(series)})')
        series = {k: v for k, v in series.items() if k in keep}
    candidates = model.candidates(params)
    dg = Diagnoser(sim, series, cond['u'], cond['qd'], min_delta_bic=args.min_delta_bic,
                   progress=say)
    meas = dg.meas
    header = (f'# Augmented by hydro-identify diagnose from {args.recording} on '
              f'{datetime.now():%Y-%m-%d %H:%M}')

    def save(res: dict) -> dict:
        # after every round: what a killed run leaves is the report of its finished rounds
        # and the parameter file of what it has found so far
        model.write_params(model.with_values(params, res['fixed']),
                           out / 'augmented_params.yaml', header)
        report, md = _diagnosis_report(args, model, res, meas, mode, delay, t_start)
        rep.write_report(out, report, '\n'.join(md) + '\n')
        return report

    res = dg.run(candidates, max_effects=args.max_effects, on_round=save)
    report = save(res)
    # plots: measured vs simulated and residuals, before and after
    base = sim.simulate([], np.zeros((1, 0)))
    names = list(res['fixed'])
    after = sim.simulate(names, np.array([[res['fixed'][n] for n in names]])) if names else base
    t = np.asarray(uni.t)[sim.used]
    b1 = {k: base[k][0] for k in meas}
    a1 = {k: after[k][0] for k in meas}
    plots = [rep.plot_signals(out, 'measured_vs_simulated.png', t, meas,
                              {'before': b1, 'after': a1}, model.units,
                              f'{model.name}: measured vs simulated'),
             rep.plot_signals(out, 'residuals.png', t, {k: meas[k] - b1[k] for k in meas},
                              {'after': {k: meas[k] - a1[k] for k in meas}}, model.units,
                              f'{model.name}: residuals before (black) and after')]
    report, md = _diagnosis_report(args, model, res, meas, mode, delay, t_start)
    report['plots'] = plots
    md += ['', '## Plots', ''] + [f'![{p}]({p})' for p in plots]
    rep.write_report(out, report, '\n'.join(md) + '\n')
    say(f"verdict: {report['verdict']} ({report['wall_time_s']:.0f} s)")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='hydro-identify', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split('\n\n', 1)[1])
    sub = ap.add_subparsers(dest='command', required=True)

    def common(p):
        p.add_argument('--recording', type=Path, required=True,
                       help='rosbag2 directory or .mcap file')
        p.add_argument('--map', type=Path, default=None,
                       help='topic map YAML (which topic/field is which signal); our own '
                            'recordings need none')
        p.add_argument('--namespace', default='',
                       help="the machine's namespace in the recording when it is not the "
                            "machine's own: one machine of several recorded together, e.g. "
                            '/crane2 (default: the model\'s; ignored with --map)')
        p.add_argument('--model', required=True, choices=model_names(),
                       help='model id (an installed machine)')
        p.add_argument('--params', type=Path, default=None,
                       help='parameter file (fit: the nominal start; validate: the one to test; '
                            'diagnose: the nominal model; default: the packaged file of --model)')
        p.add_argument('--out', type=Path, required=True, help='output folder (new or empty)')
        p.add_argument('--window', type=float, default=2.0,
                       help='simulation window, s: each window starts from the measured state '
                            '(default 2; 0 = the whole record)')
        p.add_argument('--smoother', choices=('rts', 'savgol'), default='rts',
                       help='velocity/acceleration from position: Kalman RTS smoother '
                            '(default) or Savitzky-Golay')
    f = sub.add_parser('fit', help='calibrate parameters from a recording')
    common(f)
    f.add_argument('--method', choices=('paper', 'output-error'), default=None,
                   help="paper: the model's own procedure (crane: seed 000 Sect. 4.1), then "
                        'an output-error refinement of its estimates (see --refinement; '
                        'the default for a model that has a procedure); output-error: '
                        'generic simulation-error fit of --parameters, global search then '
                        'local least squares (the default otherwise)')
    f.add_argument('--refinement', choices=('output-error', 'none'), default='output-error',
                   help='the last step of --method paper: output-error (default: local least '
                        "squares on the simulation error over the estimation windows, from "
                        "the procedure's estimates and over the parameters it identified, "
                        'kept only when the simulation error falls; the report keeps the '
                        "procedure's own estimates beside the refined ones) or none (the "
                        "paper's procedure alone, e.g. to compare with the paper's tables)")
    f.add_argument('--parameters', default='',
                   help='comma-separated parameter names: what --method output-error fits '
                        "(default: the model's usual set) or what the refinement of --method "
                        "paper moves (default: the procedure's choice, e.g. the parameters of "
                        'its equation-error steps)')
    f.add_argument('--validation-fraction', type=float, default=0.3,
                   help='last part of the record kept for validation (default 0.3)')
    f.add_argument('--popsize', type=int, default=10, help='output-error population factor')
    f.add_argument('--generations', type=int, default=20, help='output-error generations')
    f.add_argument('--seed', type=int, default=0)
    f.set_defaults(func=cmd_fit)
    v = sub.add_parser('validate', help='compare a parameter file with another recording')
    common(v)
    v.set_defaults(func=cmd_validate)
    g = sub.add_parser('diagnose', help='find the effect the model is missing (or the base '
                                        'parameters to re-calibrate), add it, show the gap '
                                        'shrink; a report after every round')
    common(g)
    g.add_argument('--max-effects', type=int, default=3, help='effects to add at most')
    g.add_argument('--burn-in', type=float, default=0.5,
                   help='seconds at the start of each window simulated but not compared '
                        '(the transient of the measured start state; default 0.5)')
    g.add_argument('--min-delta-bic', type=float, default=10.0,
                   help='evidence an effect needs (BIC decrease, default 10)')
    g.add_argument('--signals', default='',
                   help='comma-separated signals to compare (default: all the model outputs)')
    g.set_defaults(func=cmd_diagnose)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if getattr(args, 'window', None) == 0:
        args.window = None
    from hydro_identification.models import NotExcitingError
    from hydro_identification.errors import RecordingError
    from hydro_plants.paramfile import ParameterError
    user_errors = (UserError, RecordingError, ParameterError, KeyError, FileNotFoundError)
    try:
        from hydro_identification import errors as _e
        user_errors += tuple(getattr(_e, n) for n in dir(_e)
                             if isinstance(getattr(_e, n), type)
                             and issubclass(getattr(_e, n), Exception))
    except ImportError:
        pass
    try:
        return args.func(args)
    except NotExcitingError as exc:
        print(f'hydro-identify: data not exciting enough: {exc}', file=sys.stderr)
        return EXIT_NOT_EXCITING
    except user_errors as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f'hydro-identify: error: {msg}', file=sys.stderr)
        return EXIT_INPUT


if __name__ == '__main__':
    sys.exit(main())
