"""The pneumatic cylinder experiment of seed 001 (Ning & Bone): cases, runs, tables, claims.

One *case* is a cell of the paper's experiment matrix: orientation x payload x trajectory x
controller (Tables I-VI). A case runs either in-process (:mod:`hydro_scenarios.inprocess`:
the plant node's adapter, the reference node's trajectory and the controller node's law in
lockstep order) or through the ROS node graph (:func:`run_case_graph`: the same objects in
separate processes, lockstep); both paths share every line of numerical code, so a case gives
the same tracking error either way.

Metric (paper eq. (27)): RMSE of the measured (encoder) position minus the reference over the
evaluation window -- the whole run for the cycloidal trajectory (dwells included), the
full-amplitude periods after the start-up ramp for the sines. The steady-state error of a
cycloidal run is the measured error at the end of each dwell.

Everything the tables print is computed from the runs; the paper's figures are data
(:data:`PAPER_TABLES`) printed beside them.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np
import yaml

MACHINE = 'pneumatic_cylinder'
RATE = 500.0                      # Hz, the rig's sampling rate [S]
TEST_TO_TEST_STD = 0.05           # relative friction spread between repetitions [A]

# --- the paper's data (seed 001, Tables I-VI, RMSE in mm, five tests and mean) --------------
_T = {
    'I': ('horizontal', 5.8, {
        ('sine_0.25Hz', 'smcl'): (0.364, 0.333, 0.334, 0.338, 0.340, 0.342),
        ('sine_0.25Hz', 'smcn'): (0.194, 0.190, 0.192, 0.192, 0.185, 0.191),
        ('sine_0.5Hz', 'smcl'): (0.358, 0.379, 0.399, 0.404, 0.401, 0.388),
        ('sine_0.5Hz', 'smcn'): (0.301, 0.283, 0.287, 0.301, 0.306, 0.296),
        ('sine_1.0Hz', 'smcl'): (0.776, 0.725, 0.710, 0.825, 0.733, 0.754),
        ('sine_1.0Hz', 'smcn'): (0.615, 0.606, 0.629, 0.621, 0.641, 0.622),
        ('cycloidal', 'smcl'): (0.312, 0.302, 0.305, 0.357, 0.356, 0.326),
        ('cycloidal', 'smcn'): (0.250, 0.225, 0.222, 0.270, 0.204, 0.234)}),
    'II': ('horizontal', 10.8, {
        ('sine_0.5Hz', 'smcl'): (0.366, 0.352, 0.408, 0.378, 0.372, 0.375),
        ('sine_0.5Hz', 'smcn'): (0.720, 0.725, 0.770, 0.717, 0.650, 0.716),
        ('cycloidal', 'smcl'): (0.259, 0.203, 0.217, 0.193, 0.194, 0.213),
        ('cycloidal', 'smcn'): (0.550, 0.591, 0.780, 0.696, 0.624, 0.648)}),
    'III': ('horizontal', 1.9, {
        ('sine_0.5Hz', 'smcl'): (0.989, 1.01, 1.04, 0.984, 1.086, 1.022),
        ('sine_0.5Hz', 'smcn'): (0.326, 0.325, 0.331, 0.327, 0.318, 0.325),
        ('cycloidal', 'smcl'): (0.682, 0.668, 0.653, 0.674, 0.644, 0.664),
        ('cycloidal', 'smcn'): (0.240, 0.233, 0.271, 0.261, 0.280, 0.257)}),
    'IV': ('vertical', 5.8, {
        ('sine_0.5Hz', 'smcl'): (0.301, 0.324, 0.313, 0.311, 0.334, 0.317),
        ('sine_0.5Hz', 'smcn'): (0.277, 0.305, 0.269, 0.253, 0.262, 0.273),
        ('cycloidal', 'smcl'): (0.239, 0.234, 0.237, 0.204, 0.191, 0.221),
        ('cycloidal', 'smcn'): (0.322, 0.361, 0.314, 0.357, 0.396, 0.350)}),
    'V': ('vertical', 10.8, {
        ('sine_0.5Hz', 'smcl'): (0.336, 0.428, 0.332, 0.365, 0.354, 0.363),
        ('sine_0.5Hz', 'smcn'): (0.884, 0.751, 0.799, 0.828, 0.791, 0.810),
        ('cycloidal', 'smcl'): (0.471, 0.414, 0.384, 0.352, 0.432, 0.411),
        ('cycloidal', 'smcn'): (0.602, 0.713, 0.606, 0.696, 0.599, 0.643)}),
    'VI': ('vertical', 1.9, {
        ('sine_0.5Hz', 'smcl'): (1.01, 0.987, 1.01, 0.989, 0.998, 0.999),
        ('sine_0.5Hz', 'smcn'): (0.267, 0.254, 0.268, 0.267, 0.280, 0.267),
        ('cycloidal', 'smcl'): (0.936, 0.641, 0.642, 0.659, 0.648, 0.705),
        ('cycloidal', 'smcn'): (0.210, 0.212, 0.216, 0.200, 0.226, 0.213)}),
}
TABLE_IDS = tuple(_T)
TITLES = {
    'I': 'horizontal moves, nominal payload (5.8 kg)',
    'II': 'horizontal moves, 10.8 kg payload (86 % more than nominal)',
    'III': 'horizontal moves, 1.9 kg payload (67 % less than nominal)',
    'IV': 'vertical moves, nominal payload (5.8 kg)',
    'V': 'vertical moves, 10.8 kg payload (86 % more than nominal)',
    'VI': 'vertical moves, 1.9 kg payload (67 % less than nominal)',
}
CONTROLLERS = ('smcl', 'smcn')
TRAJECTORIES = ('sine_0.25Hz', 'sine_0.5Hz', 'sine_1.0Hz', 'cycloidal')
# Fig. 3 / Fig. 4 and the abstract's figures (mm)
FIG3_BOUND = {'smcl': 0.75, 'smcn': 0.5}
FIG4_BOUND = 1.3
SSE_BOUND = 0.01
PAPER_AVERAGE = {'smcl': 0.51, 'smcn': 0.42}
# "degrades more": the one law's relative change must exceed the other's by this much (the
# paper's margins are 89 to 240 points; five repetitions scatter by ~10 points)
CLAIM_MARGIN = 0.20


@dataclass(frozen=True)
class Case:
    """One cell of the matrix."""

    table: str
    trajectory: str
    controller: str

    @property
    def orientation(self) -> str:
        return _T[self.table][0]

    @property
    def payload(self) -> float:
        return _T[self.table][1]

    @property
    def paper_tests(self) -> tuple[float, ...]:
        return _T[self.table][2][(self.trajectory, self.controller)][:5]

    @property
    def paper_mean(self) -> float:
        return _T[self.table][2][(self.trajectory, self.controller)][5]

    @property
    def label(self) -> str:
        return f'table{self.table}_{self.trajectory}_{self.controller}'


def all_cases(tables: tuple[str, ...] = TABLE_IDS) -> list[Case]:
    """Every case of the given tables, in the paper's order."""
    return [Case(t, traj, ctrl) for t in tables for (traj, ctrl) in _T[t][2]]


def trajectory_spec(name: str) -> dict[str, Any]:
    """The reference of a trajectory id: the paper's 70 mm sines (C3 ramp over the first
    period, then two periods) or its multiple cycloidal trajectory."""
    from hydro_controllers.trajectories import default_spec, paper_sine_spec
    if name == 'cycloidal':
        return default_spec(MACHINE)
    if name.startswith('sine_') and name.endswith('Hz'):
        return paper_sine_spec(float(name[5:-2]))
    raise ValueError(f'unknown trajectory {name!r}; known: {", ".join(TRAJECTORIES)}')


def evaluation_window(name: str, t: np.ndarray) -> np.ndarray:
    """Samples that count for the RMSE: all of a cycloidal run; the full-amplitude periods of
    a sine (after its one-period start-up ramp)."""
    if name == 'cycloidal':
        return np.ones_like(t, dtype=bool)
    f = float(name[5:-2])
    return t >= 1.0 / f - 1e-9


@dataclass(frozen=True)
class Rig:
    """The plant of the Tables experiment: the model's parameters (``params``, a
    :class:`~hydro_plants.pneumatic_cylinder.PneumaticParams`) and the rig's effects outside
    the model, on whatever the file's ``rig_effects`` switch says: the valve command chain
    (``chain``) and the pre-sliding stiffness (N/m), all from one plant parameter file
    (``source``). The controllers keep their own nominal models whatever the rig is."""

    params: Any
    chain: Any
    presliding_stiffness: float
    source: str


_RIGS: dict[str, Rig] = {}


def load_rig(plant_file: str | Path | None = None) -> Rig:
    """The rig of a plant parameter file (the packaged one when None), read once per file;
    a bad file raises ParameterError / ValueError naming it."""
    from hydro_plants.pneumatic_cylinder.adapter import (command_chain_of_file,
                                                         presliding_stiffness_of_file)
    from hydro_plants.paramfile import packaged_params
    from hydro_plants.pneumatic_cylinder import load_pneumatic_params
    path = str(plant_file) if plant_file else str(packaged_params(MACHINE))
    if path not in _RIGS:
        _RIGS[path] = Rig(load_pneumatic_params(path), command_chain_of_file(path),
                          presliding_stiffness_of_file(path), path)
    return _RIGS[path]


def case_params(case: Case, base: Any = None, test_to_test_std: float = TEST_TO_TEST_STD):
    """The plant parameters of a case: the packaged file's (or ``base``) in the case's payload
    and orientation, starting at rest at the reference's start, with the repetitions' friction
    spread."""
    from hydro_controllers.trajectories import make_trajectory
    p = load_rig().params if base is None else base
    start = make_trajectory(trajectory_spec(case.trajectory)).start
    return p.with_configuration(payload=case.payload, orientation=case.orientation).replace(
        initial_position=start, test_to_test_std=test_to_test_std)


def case_presliding_stiffness(value: float | None = None) -> float:
    """The slide's pre-sliding stiffness of a case (N/m): the packaged parameter file's
    ``friction.presliding_stiffness`` unless ``value`` is given. The Tables rig has it on
    whatever the file's ``rig_effects`` switch says (the packaged nominal model has it off)."""
    return load_rig().presliding_stiffness if value is None else float(value)


def case_command_chain(chain: Any = None):
    """The rig's valve command chain of a case (DAC, electrical noise, spool hysteresis,
    output latency): the packaged parameter file's ``valve_command`` section unless
    ``chain`` (a :class:`~hydro_plants.pneumatic_cylinder.valve.CommandChainConstants`) is
    given; on in the Tables rig whatever the file's ``rig_effects`` switch says."""
    return load_rig().chain if chain is None else chain


def case_params_file_dict(params: Any, chain: Any, presliding_stiffness: float,
                          rig_effects: bool = True) -> dict[str, Any]:
    """The parameter-file form of a case's plant (what the plant node loads): the model's
    parameters and the rig's effects, this command chain and pre-sliding stiffness, switched
    on (``rig_effects: true``; the Tables rig) or written but off."""
    data = params.to_dict()
    data['rig_effects'] = bool(rig_effects)
    data['valve_command'] = chain.to_dict()
    data['friction']['presliding_stiffness'] = float(presliding_stiffness)
    return data


def case_metrics(trajectory: str, t: np.ndarray, error: np.ndarray, command: np.ndarray,
                 command_limit: float = 2.5) -> dict[str, Any]:
    """RMSE (27), max |e| in the window, saturated share of the command, steady-state errors
    at the end of the cycloidal dwells (mm)."""
    w = evaluation_window(trajectory, t)
    e = error[w]
    out = {'rmse_mm': 1e3 * float(np.sqrt(np.mean(e * e))),
           'max_abs_error_mm': 1e3 * float(np.max(np.abs(e))),
           'saturated_fraction': float(np.mean(np.abs(command[w]) >= command_limit - 1e-9))}
    if trajectory == 'cycloidal':
        from hydro_controllers.trajectories import make_trajectory
        traj = make_trajectory(trajectory_spec(trajectory))
        ends = [seg[1] + dwell for seg, dwell in zip(traj.segments, _dwells(traj))]
        sse = []
        for te in ends:
            i = int(np.searchsorted(t, te - 1e-9)) - 1
            if 0 <= i < len(t):
                sse.append(1e3 * float(error[i]))
        out['steady_state_errors_mm'] = sse
    return out


def _dwells(traj) -> list[float]:
    segs = traj.segments
    starts = [s[0] for s in segs[1:]] + [traj.duration]
    return [nxt - s[1] for s, nxt in zip(segs, starts)]


def run_case_inprocess(case: Case, seed: int, rig: Rig | None = None, rate: float = RATE,
                       duration: float | None = None,
                       test_to_test_std: float = TEST_TO_TEST_STD) -> dict[str, Any]:
    """One repetition of a case in-process on ``rig`` (the packaged one when None); returns
    :func:`case_metrics` plus the run's arrays under ``'run'``."""
    from hydro_controllers.registry import make_controller
    from hydro_controllers.trajectories import make_trajectory
    from hydro_plants.pneumatic_cylinder.adapter import PneumaticAdapter
    from hydro_scenarios.inprocess import run_lockstep
    rig = rig or load_rig()
    params = case_params(case, rig.params, test_to_test_std)
    traj = make_trajectory(trajectory_spec(case.trajectory))
    adapter = PneumaticAdapter(None, None, 1.0 / rate, seed=seed, params=params,
                               command_chain=rig.chain,
                               presliding_stiffness=rig.presliding_stiffness)
    ctrl = make_controller(case.controller, machine=MACHINE, control_period=1.0 / rate)
    run = run_lockstep(adapter, ctrl, traj, traj.duration if duration is None else duration,
                       rate)
    out = case_metrics(case.trajectory, run['t'], run['error'], run['command'],
                       adapter.params.command_range)
    out['friction_factor'] = adapter.params.friction_factor
    out['run'] = run
    return out


def run_case_graph(case: Case, seed: int, out: Path, rig: Rig | None = None, rate: float = RATE,
                   duration: float | None = None, test_to_test_std: float = TEST_TO_TEST_STD,
                   quiet: bool = True, record: bool = True) -> dict[str, Any]:
    """The same repetition through the ROS node graph in lockstep (recorder, plant, reference
    and controller as processes); metrics from the recording. Writes the case's plant
    parameter file and trajectory spec into ``out/params``."""
    from hydro_scenarios.run_report import load_run
    from hydro_scenarios.runs import run_machine
    from hydro_controllers.trajectories import make_trajectory
    out = Path(out)
    (out / 'params').mkdir(parents=True, exist_ok=True)
    rig = rig or load_rig()
    params = case_params(case, rig.params, test_to_test_std)
    pfile = out / 'params' / 'pneumatic_cylinder_case.yaml'
    pfile.write_text(yaml.safe_dump(case_params_file_dict(
        params, rig.chain, rig.presliding_stiffness), sort_keys=False))
    spec = trajectory_spec(case.trajectory)
    traj = make_trajectory(spec)
    args = SimpleNamespace(mode='lockstep', rate=rate,
                           duration=traj.duration if duration is None else duration,
                           seed=seed, plant_params=str(pfile), preset='', load='',
                           watchdog_periods=10, trajectory=json.dumps(spec), domain_id=None)
    summary = run_machine(args, out, [{'family': case.controller, 'id': case.controller}],
                          MACHINE, record=record, quiet=quiet)
    result: dict[str, Any] = {'plant_summary': summary}
    if record:
        d = load_run(out / 'bag', MACHINE)
        result.update(case_metrics(case.trajectory, d.t, d.position - d.reference, d.command,
                                   params.command_range))
        result['samples'] = int(len(d.t))
        result['complete'] = result['samples'] == summary['periods']
    return result


# --- the matrix ------------------------------------------------------------------------------

def run_matrix(repetitions: int = 5, tables: tuple[str, ...] = TABLE_IDS, seed0: int = 0,
               progress: Callable[[int, int, Case], None] | None = None,
               rig: Rig | None = None) -> dict[Case, list[dict[str, Any]]]:
    """Every case of ``tables`` ``repetitions`` times on ``rig`` (the packaged one when None);
    repetition i uses seed ``seed0 + i`` for the pressure noise and the test's friction
    factor (the arrays are dropped)."""
    cases = all_cases(tables)
    results: dict[Case, list[dict[str, Any]]] = {}
    total = len(cases) * repetitions
    done = 0
    for case in cases:
        reps = []
        for i in range(repetitions):
            r = run_case_inprocess(case, seed0 + i, rig)
            r.pop('run')
            reps.append(r)
            done += 1
            if progress is not None:
                progress(done, total, case)
        results[case] = reps
    return results


def summarise(results: dict[Case, list[dict[str, Any]]]) -> dict[str, list[dict[str, Any]]]:
    """report.json's ``tables``: one row per case with the paper's and the simulated figures."""
    tables: dict[str, list[dict[str, Any]]] = {}
    for case, reps in results.items():
        rm = np.array([r['rmse_mm'] for r in reps])
        row = {'trajectory': case.trajectory, 'controller': case.controller,
               'payload_kg': case.payload, 'orientation': case.orientation,
               'paper_mean_mm': case.paper_mean, 'paper_tests_mm': list(case.paper_tests),
               'sim_mean_mm': float(rm.mean()),
               'sim_std_mm': float(rm.std(ddof=1)) if len(rm) > 1 else 0.0,
               'sim_tests_mm': [float(x) for x in rm],
               'ratio_sim_to_paper': float(rm.mean() / case.paper_mean),
               'sim_max_abs_error_mm': float(max(r['max_abs_error_mm'] for r in reps)),
               'sim_saturated_fraction': float(np.mean([r['saturated_fraction'] for r in reps]))}
        if case.trajectory == 'cycloidal':
            row['sim_max_abs_sse_mm'] = float(max(abs(e) for r in reps
                                                  for e in r['steady_state_errors_mm']))
        tables.setdefault(case.table, []).append(row)
    return tables


def _mean(tables, table, controller, trajectories=('sine_0.5Hz', 'cycloidal'), key='sim_mean_mm'):
    rows = [r for r in tables[table] if r['controller'] == controller
            and r['trajectory'] in trajectories]
    return float(np.mean([r[key] for r in rows]))


def _change(tables, new, ref, controller, key='sim_mean_mm') -> float:
    return _mean(tables, new, controller, key=key) / _mean(tables, ref, controller, key=key) - 1.0


def _pct(x: float) -> str:
    return f'{100 * x:+.0f} %'


def evaluate_claims(tables: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """The paper's qualitative claims, each held or not on the simulated means, with the
    reason. The first six are the ones issue 5 names; the rest are further claims of the
    paper's text, abstract and figures."""
    claims: list[dict[str, Any]] = []
    have = set(tables)

    def add(cid, claim, held, reason, issue=False):
        claims.append({'id': cid, 'claim': claim, 'held': bool(held), 'reason': reason,
                       'named_in_issue': issue})

    def rows(table, traj=None):
        return {(r['trajectory'], r['controller']): r for r in tables[table]
                if traj is None or r['trajectory'] == traj}

    if 'I' in have:
        t1 = rows('I')
        trajs = [tr for tr in TRAJECTORIES if (tr, 'smcl') in t1]
        red = [1 - t1[(tr, 'smcn')]['sim_mean_mm'] / t1[(tr, 'smcl')]['sim_mean_mm']
               for tr in trajs]
        held = all(r > 0 for r in red)
        add('smcn_better_nominal',
            'SMCN tracks better than SMCL at the nominal payload (Table I; 26 % lower RMSE on '
            'average)', held,
            'simulated SMCN vs SMCL per trajectory: '
            + ', '.join(f'{tr} {_pct(-r)}' for tr, r in zip(trajs, red))
            + f'; average {_pct(-float(np.mean(red)))} (paper -26 %). '
            + ('SMCN lower on every trajectory: its valve-table inversion follows the '
               'nonlinear flow of the open-centre valve that the fixed linear gain n0 of SMCL '
               'misses.' if held else 'not lower on every trajectory.'), issue=True)
    if {'I', 'II', 'IV', 'V'} <= have:
        ch = {(o, c): _change(tables, h, n, c) for h, n, o in (('II', 'I', 'h'), ('V', 'IV', 'v'))
              for c in CONTROLLERS}
        held = all(ch[(o, 'smcn')] - ch[(o, 'smcl')] >= CLAIM_MARGIN for o in 'hv')
        add('heavy_hurts_smcn_more',
            'With 10.8 kg (86 % over nominal) SMCN degrades more than SMCL (paper: horizontal '
            'SMCL -18 %, SMCN +157 %; vertical SMCL +44 %, SMCN +133 %)', held,
            f"simulated change of the mean RMSE (0.5 Hz sine and cycloidal; held if SMCN's "
            f"exceeds SMCL's by {100 * CLAIM_MARGIN:.0f} points in both orientations): "
            f"horizontal SMCL "
            f"{_pct(ch[('h', 'smcl')])}, SMCN {_pct(ch[('h', 'smcn')])}; vertical SMCL "
            f"{_pct(ch[('v', 'smcl')])}, SMCN {_pct(ch[('v', 'smcn')])}. "
            + ('' if held else
               'In eqs. (1)-(7) the payload only adds inertia (M y\'\' < 10 N here against '
               '34-83 N of friction) and scales both laws\' loop gain alike (r = 6.5 kg / M in '
               '(10) and (22)); which law suffers from a lower gain is set by how hard each '
               'drives the valve in motion. With this reconstructed valve (an underlapped '
               'centre whose null flow gain, the one n0 = 926.8 matches, is twice the gain of '
               'one open edge) SMCN\'s table inversion drives the valve about twice as hard '
               'as SMCL\'s fixed n0 once the spool is past the underlap, so SMCN is the '
               'stiffer law, and a heavier slide (a lower gain for both) does not hurt it '
               'more than SMCL. The rig\'s pattern '
               '(SMCL robust to a heavy, SMCN to a light payload) says its SMCL was the '
               'higher-gain law: a valve centre characteristic the paper\'s own flow '
               'functions (ref. [8]) would show. The fitted-table error of SMCN (a 3 % '
               'calibration error) is far too small to reverse it.'), issue=True)
    if {'I', 'III', 'IV', 'VI'} <= have:
        ch = {(o, c): _change(tables, l, n, c)
              for l, n, o in (('III', 'I', 'h'), ('VI', 'IV', 'v'))
              for c in CONTROLLERS}
        held = all(ch[(o, 'smcl')] - ch[(o, 'smcn')] >= CLAIM_MARGIN for o in 'hv')
        add('light_hurts_smcl_more',
            'With 1.9 kg (67 % under nominal) SMCL degrades more than SMCN (paper: horizontal '
            'SMCL +136 %, SMCN +10 %; vertical SMCL +217 %, SMCN -23 %)', held,
            f"simulated change (held if SMCL's exceeds SMCN's by {100 * CLAIM_MARGIN:.0f} points "
            f"in both orientations): horizontal SMCL {_pct(ch[('h', 'smcl')])}, SMCN "
            f"{_pct(ch[('h', 'smcn')])}; vertical SMCL {_pct(ch[('v', 'smcl')])}, SMCN "
            f"{_pct(ch[('v', 'smcn')])}. "
            + ('SMCL\'s fixed n0 (designed for 6.5 kg) is 2.5x too low for the 2.6 kg '
               'slide, so its equivalent control overdrives the valve; SMCN\'s H and U terms '
               'scale with the measured pressures.' if held else
               'A lighter slide raises both laws\' loop gain by the same 2.5x; with this '
               'valve SMCN is already the higher-gain law (its table inversion drives the '
               'open valve about twice as hard as SMCL\'s n0, see the 10.8 kg claim), so it '
               'is SMCN that reaches the limit of the sampled loop (two-sample '
               'backward-difference acceleration, 120 Hz spool, 0.1 ms output latency): its '
               'command chatters rail to rail and the slide hunts. On the rig it was SMCL.'),
            issue=True)
    if {'I', 'IV'} <= have:
        cyc = {ctrl: rows('IV', 'cycloidal')[('cycloidal', ctrl)]['sim_mean_mm']
               / rows('I', 'cycloidal')[('cycloidal', ctrl)]['sim_mean_mm'] - 1
               for ctrl in CONTROLLERS}
        held = cyc['smcl'] < 0 < cyc['smcn']
        add('vertical_cycloidal_anomaly',
            'Vertical cycloidal anomaly: moving vertically, SMCL\'s cycloidal RMSE improves while '
            'SMCN\'s worsens (paper: -32 % and +50 %), because the slide\'s lower friction '
            'outweighs gravity', held,
            f"simulated vertical vs horizontal cycloidal: SMCL {_pct(cyc['smcl'])}, SMCN "
            f"{_pct(cyc['smcn'])}. "
            + ('' if held else
               ('SMCN\'s part is reproduced, SMCL\'s is not: ' if cyc['smcn'] > 0 else
                'SMCL\'s part is reproduced, SMCN\'s is not: ' if cyc['smcl'] < 0 else '')
               + 'the paper explains the anomaly by the slide\'s friction dropping when '
               'vertical, by an amount it does not give; here all three friction terms are '
               'scaled by an assumed 0.8 (friction.vertical_scale), and the laws\' '
               'sensitivity to friction on the cycloidal moves follows from their loop gains '
               '(see the payload claims), not from the rig\'s.'),
            issue=True)
    cyc_rows = [r for t in tables.values() for r in t if r['trajectory'] == 'cycloidal']
    if cyc_rows:
        worst = max(r['sim_max_abs_sse_mm'] for r in cyc_rows)
        n_ok = sum(r['sim_max_abs_sse_mm'] <= SSE_BOUND + 1e-9 for r in cyc_rows)
        held = n_ok == len(cyc_rows)
        add('sse_cycloidal',
            'Steady-state error within +-0.01 mm at the end of every dwell of every cycloidal '
            'test', held,
            f'{n_ok} of {len(cyc_rows)} cycloidal cases stay within 0.01 mm (one encoder count) '
            f'at every dwell end in every repetition; worst |SSE| {worst:.3f} mm. '
            + ('The switching term keeps pushing until the stuck slide is within a count.'
               if held else
               'Worst |SSE| per payload: ' + ', '.join(
                   f'{kg:g} kg '
                   + format(max(r['sim_max_abs_sse_mm'] for r in cyc_rows
                                if r['payload_kg'] == kg), '.3f') + ' mm'
                   for kg in sorted({r['payload_kg'] for r in cyc_rows}))
               + '. With pre-sliding (the seals deflect up to 20 um before they break away) '
               'the nominal and heavy slides mostly stop a few counts from the target '
               'instead of hunting, but at rest the loop closes the last counts slowly: the '
               'switching term gives ks lambda^2 e / phi = 0.009 V per count, and the '
               'blocked chambers answer a small valve offset with a time constant of about '
               '1.2 s (A (ya0 + y) / (k R T cp) at the null, cp the leakage flow\'s pressure '
               'gain), against 2 s dwells; the light slide\'s higher loop gain makes it hunt '
               'through break-away and slip. The rig\'s chatter dithered the slide (the '
               'paper says so); chatter at rest needs noise the simulation does not have in '
               'that amount (a stuck slide gives a constant encoder reading).'), issue=True)
    if len(have) == len(TABLE_IDS):
        avg = {c: float(np.mean([r['sim_mean_mm'] for t in tables.values() for r in t
                                 if r['controller'] == c])) for c in CONTROLLERS}
        red = 1 - avg['smcn'] / avg['smcl']
        held = avg['smcn'] < avg['smcl']
        add('overall_average',
            'Averaged over all tests SMCN is better: 0.42 mm against 0.51 mm for SMCL (18 % '
            'lower)', held,
            f"simulated averages over the 14 cases (70 tests) of each law: "
            f"SMCL {avg['smcl']:.3f} mm, SMCN "
            f"{avg['smcn']:.3f} mm ({_pct(-red)}; paper -18 %)."
            + ('' if held else ' SMCN is not lower overall.'), issue=True)
        claims[-1]['sim_average_mm'] = avg
    if {'I', 'IV'} <= have:
        s = {c: rows('IV', 'sine_0.5Hz')[('sine_0.5Hz', c)]['sim_mean_mm']
             / rows('I', 'sine_0.5Hz')[('sine_0.5Hz', c)]['sim_mean_mm'] - 1 for c in CONTROLLERS}
        held = s['smcl'] < 0 and s['smcn'] < 0
        add('vertical_sine_better',
            'Gravity has no significant adverse effect: the 0.5 Hz sine is tracked better '
            'vertically than horizontally by both laws (paper: -18 % SMCL, -8 % SMCN)', held,
            f"simulated vertical vs horizontal 0.5 Hz sine: SMCL {_pct(s['smcl'])}, SMCN "
            f"{_pct(s['smcn'])}. The vertical slide friction is scaled by "
            'friction.vertical_scale (an assumption: the paper gives no number); gravity is a '
            'constant load both laws reject' + ('.' if held else
                                                 ', but here it did not outweigh gravity.'))
    if 'I' in have:
        t1 = rows('I')
        sines = ['sine_0.25Hz', 'sine_0.5Hz', 'sine_1.0Hz']
        if all((s, 'smcl') in t1 for s in sines):
            mono = all(t1[(a, c)]['sim_mean_mm'] < t1[(b, c)]['sim_mean_mm']
                       for c in CONTROLLERS for a, b in zip(sines, sines[1:]))
            sat = {c: t1[('sine_1.0Hz', c)]['sim_saturated_fraction'] for c in CONTROLLERS}
            add('frequency_degrades',
                'Tracking worsens as the sine frequency rises, mainly by saturation of the '
                'valve input (Table I)', mono,
                'simulated RMSE 0.25/0.5/1.0 Hz: ' + '; '.join(
                    f"{c.upper()} " + '/'.join(f"{t1[(s, c)]['sim_mean_mm']:.3f}" for s in sines)
                    for c in CONTROLLERS)
                + f" mm; at 1 Hz the command is saturated {100 * sat['smcl']:.1f} % (SMCL) and "
                f"{100 * sat['smcn']:.1f} % (SMCN) of the time"
                + (', so here the rise comes mostly from the larger accelerations and jerks '
                   '(stick-slip at the faster reversals, lambda-weighted differencing noise), '
                   'less from saturation.' if max(sat.values()) < 0.05 else '.'))
    if {'I', 'IV'} <= have:
        v = {(t, c): rows(t, 'sine_0.5Hz')[('sine_0.5Hz', c)]['sim_mean_mm']
             for t in ('I', 'IV') for c in CONTROLLERS}
        held = v[('I', 'smcn')] < 0.4 and v[('IV', 'smcn')] < 0.4
        add('abstract_0p4mm',
            'SMCN\'s RMSE is below 0.4 mm for the 0.5 Hz, 70 mm sine with 5.8 kg, horizontal '
            'and vertical (abstract)', held,
            f"simulated SMCN {v[('I', 'smcn')]:.3f} mm horizontal, {v[('IV', 'smcn')]:.3f} mm "
            'vertical.')
    if 'I' in have:
        dev = max(max(abs(x - r['sim_mean_mm']) for x in r['sim_tests_mm'])
                  for r in tables['I'])
        add('repeatable',
            'Repeatable: for the same law and reference the five tests deviate from their mean '
            'by at most 0.12 mm (Table I)', dev <= 0.12,
            f'simulated largest deviation from the mean in Table I: {dev:.3f} mm (repetitions '
            f'differ by the pressure noise and a test-to-test friction factor of '
            f'{100 * TEST_TO_TEST_STD:.0f} % std, the paper\'s explanation of its spread).')
        t1 = rows('I')
        if ('sine_0.25Hz', 'smcl') in t1:
            mx = {c: t1[('sine_0.25Hz', c)]['sim_max_abs_error_mm'] for c in CONTROLLERS}
            held = all(mx[c] <= FIG3_BOUND[c] for c in CONTROLLERS)
            add('fig3_bounds',
                'Fig. 3 (0.25 Hz, horizontal, 5.8 kg): tracking error within +-0.75 mm (SMCL) '
                'and +-0.5 mm (SMCN)', held,
                f"simulated largest |e| over the five tests: SMCL {mx['smcl']:.3f} mm, SMCN "
                f"{mx['smcn']:.3f} mm" + ('.' if held else
                                          '; the peaks are the stick-slip jumps at the '
                                          'reversals (83 N break-away against 34 N sliding).'))
    if 'V' in have:
        mx = {c: rows('V', 'cycloidal')[('cycloidal', c)]['sim_max_abs_error_mm']
              for c in CONTROLLERS}
        held = all(m <= FIG4_BOUND for m in mx.values())
        add('fig4_bounds',
            'Fig. 4 (vertical cycloidal, 10.8 kg): tracking error within +-1.3 mm for both laws',
            held, f"simulated largest |e|: SMCL {mx['smcl']:.3f} mm, SMCN {mx['smcn']:.3f} mm.")
    return claims


def render_markdown(tables: dict[str, list[dict[str, Any]]], claims: list[dict[str, Any]],
                    meta: dict[str, Any]) -> str:
    """report.md: one table per paper table, the claims, and what the runs were."""
    lines = ['# Seed 001 (Ning & Bone) Tables I-VI in simulation', '',
             f"{meta['repetitions']} repetitions per case (seeds {meta['seeds']}), "
             f"{meta['rate_hz']:g} Hz lockstep, in-process composition of the plant node's "
             'adapter, the reference and the controller node\'s law. RMSE (eq. 27) of the '
             'encoder position minus the reference, mm; sines over the two full-amplitude '
             'periods after a one-period start-up ramp, cycloidal over the whole run.', '']
    for tid, rows in tables.items():
        lines += [f'## Table {tid}: {TITLES[tid]}', '',
                  '| trajectory | law | paper mean | paper tests | sim mean | sim std | '
                  'sim / paper | max abs e | within 2x |', '|---|---|---|---|---|---|---|---|---|']
        for r in rows:
            ok = 0.5 <= r['ratio_sim_to_paper'] <= 2.0
            lines.append(
                f"| {r['trajectory']} | {r['controller'].upper()} | {r['paper_mean_mm']:.3f} | "
                f"{min(r['paper_tests_mm']):.3f}-{max(r['paper_tests_mm']):.3f} | "
                f"{r['sim_mean_mm']:.3f} | {r['sim_std_mm']:.3f} | "
                f"{r['ratio_sim_to_paper']:.2f} | {r['sim_max_abs_error_mm']:.2f} | "
                f"{'yes' if ok else 'no'} |")
        lines.append('')
    n_in = sum(0.5 <= r['ratio_sim_to_paper'] <= 2 for t in tables.values() for r in t)
    n_all = sum(len(t) for t in tables.values())
    held = sum(c['held'] for c in claims)
    issue = [c for c in claims if c['named_in_issue']]
    lines += ['## Summary', '',
              f'- simulated means within a factor of two of the paper: {n_in} of {n_all}',
              f'- claims held: {held} of {len(claims)} '
              f"({sum(c['held'] for c in issue)} of {len(issue)} of those issue 5 names)", '',
              '## The paper\'s claims', '', '| claim | held | why |', '|---|---|---|']
    for c in claims:
        lines.append(f"| {c['claim']} | {'held' if c['held'] else 'NOT held'} | {c['reason']} |")
    if meta.get('graph_case'):
        g = meta['graph_case']
        lines += ['', '## One case through the ROS node graph', '',
                  f"{g['case']} (seed {g['seed']}): RMSE {g['graph_rmse_mm']:.4f} mm through "
                  f"the node graph (lockstep, {g['samples']} recorded samples) against "
                  f"{g['inprocess_rmse_mm']:.4f} mm in-process; difference "
                  f"{g['difference_mm']:.2e} mm."]
    lines += ['', '## Model', '', meta.get('model_note', '')]
    return '\n'.join(lines) + '\n'


__all__ = ['Case', 'all_cases', 'trajectory_spec', 'evaluation_window', 'case_params',
           'case_command_chain', 'case_presliding_stiffness', 'case_params_file_dict',
           'Rig', 'load_rig',
           'case_metrics', 'run_case_inprocess', 'run_case_graph', 'run_matrix', 'summarise',
           'evaluate_claims', 'render_markdown', 'TABLE_IDS', 'TRAJECTORIES', 'CONTROLLERS',
           'MACHINE', 'RATE', 'TEST_TO_TEST_STD']
