"""The pressure-coupling drive's controller families as plug-ins (entry points
``pressure_coupling_drive.<family>`` of ``hydro.controller_families``; seed 003, Ahn, Ho & Do
2011): the speed laws of :mod:`.laws`, each with the bench program of :mod:`.bench` for the
pump and the brake, the bench program alone, and the identification experiments (written in
:mod:`.identification`).

* ``pid`` -- the paper's PID (Sect. 4) + the bench program;
* ``smc`` -- traditional sliding mode (D15) on the nominal model + the bench program;
* ``afsmc`` -- adaptive fuzzy sliding mode (D17)-(D24) + the bench program;
* ``bench`` -- the bench program alone (channels ``pump`` and ``brake_torque``), so that a
  scenario can run one bench node and swap speed controllers beside it.

File layout (sections per family; every key with a default may be left out)::

    family: smc
    machine: pressure_coupling_drive
    gains: {c1: 3.75, eta: 1000.0, phi: 50.0}        # per family, below
    nominal_model:                                     # smc only
      params_file: null          # plant parameter file (relative to this file), null = packaged
      pressure_difference: 1.4e7 # Pa, the fixed nominal dp
      measured_pressure: false   # true: dp = measured hp - lp
      min_pressure_difference: 2.0e6   # Pa, floor of a measured dp
    filter: {bandwidth: 60.0}    # rad/s, speed-derivative filter (smc, afsmc)
    law: {s_unit: rad/s^2, reaching_sign: sat}        # afsmc only
    fuzzy:                                             # afsmc only
      speed_centres: [0, 250, 500, 750, 1000]          # rpm
      speed_width: 250.0
      torque_centres: [-150, -75, 0, 75, 150]          # N m
      torque_width: 75.0
      reaching_singletons: [0.25, 0.6, 0.8, 0.92, 1.0]
      theta0: {seed: 0, low: -1.0, high: 1.0}
    limits: {u_max: 10.0}        # V (speed families)
    bench:
      pump: {mode: hysteresis, initial: first_reading, on_pressure: 1.25e7,
             off_pressure: 1.5e7}
      brake: [{torque: 50.0, start: 35.0, stop: 50.0}]  # default: none

Every problem of a file is reported in one :class:`ValueError`; ``overrides`` (a nested
mapping merged over the file) lets a scenario set e.g. ``{'bench': {'brake': [...]}}``.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hydro_msgs_py.plugins import ControllerFamily

from hydro_controllers.registry import _numbers, read_controller_file
from hydro_controllers.pressure_coupling_drive.bench import (PUMP_INITIAL, PUMP_MODES,
                                                             BenchProgram, BrakeStep)

MACHINE = 'pressure_coupling_drive'
FAMILIES = ('pid', 'smc', 'afsmc', 'bench')
SPEED_FAMILIES = ('pid', 'smc', 'afsmc')

_POS = (0.0, True)      # > 0
_NONNEG = (0.0, False)  # >= 0
GAINS: dict[str, dict[str, tuple[float | None, tuple[float, bool]]]] = {
    'pid': {'kp': (None, _NONNEG), 'ki': (None, _NONNEG), 'kd': (None, _NONNEG),
            'derivative_filter': (0.02, _POS)},
    'smc': {'c1': (None, _POS), 'eta': (None, _NONNEG), 'phi': (None, _POS)},
    'afsmc': {'c1': (None, _POS), 'gamma1': (None, _NONNEG), 'gamma2': (None, _NONNEG),
              'phi': (None, _POS), 's0': (None, _NONNEG), 'e_hat0': (0.0, _NONNEG),
              'e_hat_max': (10.0, _POS), 'theta_max': (10.0, _POS)},
}
LIMITS = {'u_max': (10.0, _POS)}
FILTER = {'bandwidth': (60.0, _POS)}
NOMINAL = {'pressure_difference': (1.4e7, _POS), 'min_pressure_difference': (2.0e6, _POS)}
PUMP = {'on_pressure': (1.25e7, _POS), 'off_pressure': (1.5e7, _POS)}
S_UNITS = {'rpm/s': 1.0, 'rad/s^2': 2.0 * math.pi / 60.0}
REACHING_SIGNS = ('sat', 'sgn')
MAX_BRAKE = 200.0            # N m, the brake channel's range
SECTIONS = {
    'pid': ('family', 'machine', 'gains', 'limits', 'bench'),
    'smc': ('family', 'machine', 'gains', 'nominal_model', 'filter', 'limits', 'bench'),
    'afsmc': ('family', 'machine', 'gains', 'law', 'fuzzy', 'filter', 'limits', 'bench'),
    'bench': ('family', 'machine', 'bench'),
}
FUZZY_DEFAULTS: dict[str, Any] = {
    'speed_centres': [0.0, 250.0, 500.0, 750.0, 1000.0],
    'speed_width': 250.0,
    'torque_centres': [-150.0, -75.0, 0.0, 75.0, 150.0],
    'torque_width': 75.0,
    'reaching_singletons': [0.25, 0.6, 0.8, 0.92, 1.0],
    'theta0': {'seed': 0, 'low': -1.0, 'high': 1.0},
}


def _is_number(x: Any) -> bool:
    if isinstance(x, bool):
        return False
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def _mapping(section: Any, where: str, keys: tuple[str, ...], errors: list[str]) -> dict:
    if section is None:
        return {}
    if not isinstance(section, dict):
        errors.append(f'{where}: must be a mapping')
        return {}
    for key in sorted(set(section) - set(keys)):
        errors.append(f'{where}.{key}: unknown (known: {", ".join(keys)})')
    return section


def _choice(section: dict, key: str, choices: tuple[str, ...], default: str, where: str,
            errors: list[str]) -> str:
    value = section.get(key, default)
    if value not in choices:
        errors.append(f'{where}.{key}: {value!r} is not one of {", ".join(choices)}')
        return default
    return str(value)


def _bench(section: Any, errors: list[str]) -> dict[str, Any]:
    """The bench section: pump settings and the brake schedule."""
    sec = _mapping(section, 'bench', ('pump', 'brake'), errors)
    pump_sec = _mapping(sec.get('pump'), 'bench.pump', ('mode', 'initial', *PUMP), errors)
    pump: dict[str, Any] = _numbers({k: v for k, v in pump_sec.items() if k in PUMP}, PUMP,
                                    'bench.pump', errors)
    pump['mode'] = _choice(pump_sec, 'mode', PUMP_MODES, 'hysteresis', 'bench.pump', errors)
    pump['initial'] = _choice(pump_sec, 'initial', PUMP_INITIAL, 'first_reading',
                              'bench.pump', errors)
    if 'on_pressure' in pump and 'off_pressure' in pump \
            and not pump['on_pressure'] < pump['off_pressure']:
        errors.append('bench.pump: on_pressure must be below off_pressure')
    brake = sec.get('brake') or []
    steps: list[dict[str, float]] = []
    if not isinstance(brake, list):
        errors.append('bench.brake: must be a list of {torque, start, stop} steps')
        brake = []
    for i, step in enumerate(brake):
        where = f'bench.brake[{i}]'
        if not isinstance(step, dict):
            errors.append(f'{where}: must be a mapping {{torque, start, stop}}')
            continue
        for key in sorted(set(step) - {'torque', 'start', 'stop'}):
            errors.append(f'{where}.{key}: unknown (known: torque, start, stop)')
        ok = True
        for key in ('torque', 'start'):
            if key not in step:
                errors.append(f'{where}.{key}: missing')
                ok = False
            elif not _is_number(step[key]):
                errors.append(f'{where}.{key}: {step[key]!r} is not a number')
                ok = False
        stop = step.get('stop')
        if stop is not None and not _is_number(stop):
            errors.append(f'{where}.stop: {stop!r} is not a number (null = never released)')
            ok = False
        if not ok:
            continue
        torque, start = float(step['torque']), float(step['start'])
        end = math.inf if stop is None else float(stop)
        if not 0.0 <= torque <= MAX_BRAKE:
            errors.append(f'{where}.torque: {torque} N m must lie in [0, {MAX_BRAKE:g}]')
        if start < 0.0:
            errors.append(f'{where}.start: {start} s must be >= 0')
        if not end > start:
            errors.append(f'{where}.stop: {end} s must be after start ({start} s)')
        steps.append({'torque': torque, 'start': start, 'stop': end})
    ordered = sorted(steps, key=lambda s: s['start'])
    for a, b in zip(ordered, ordered[1:]):
        if b['start'] < a['stop']:
            errors.append(f'bench.brake: the steps starting at {a["start"]} s and '
                          f'{b["start"]} s overlap')
    return {'pump': pump, 'brake': ordered}


def _nominal(section: Any, base: Path, errors: list[str]) -> dict[str, Any]:
    sec = _mapping(section, 'nominal_model',
                   ('params_file', 'measured_pressure', *NOMINAL), errors)
    out: dict[str, Any] = _numbers({k: v for k, v in sec.items() if k in NOMINAL}, NOMINAL,
                                   'nominal_model', errors)
    pf = sec.get('params_file')
    out['params_file'] = None
    if pf is not None:
        p = Path(str(pf))
        p = p if p.is_absolute() else base / p
        if not p.is_file():
            errors.append(f'nominal_model.params_file: {p} does not exist')
        out['params_file'] = p
    measured = sec.get('measured_pressure', False)
    if not isinstance(measured, bool):
        errors.append('nominal_model.measured_pressure: must be true or false')
        measured = False
    out['measured_pressure'] = measured
    return out


def _number_list(value: Any, where: str, errors: list[str], n: int | None = None,
                 increasing: bool = False) -> list[float]:
    if not isinstance(value, list) or not value:
        errors.append(f'{where}: must be a non-empty list of numbers')
        return []
    bad = [x for x in value if not _is_number(x)]
    if bad:
        errors.append(f'{where}: {bad[0]!r} is not a number')
        return []
    out = [float(x) for x in value]
    if n is not None and len(out) != n:
        errors.append(f'{where}: {len(out)} values, {n} expected')
    if increasing and any(b <= a for a, b in zip(out, out[1:])):
        errors.append(f'{where}: must be increasing')
    return out


def _fuzzy(section: Any, errors: list[str]) -> dict[str, Any]:
    sec = _mapping(section, 'fuzzy', tuple(FUZZY_DEFAULTS), errors)
    merged = {**FUZZY_DEFAULTS, **sec}
    out: dict[str, Any] = {}
    for key in ('speed_centres', 'torque_centres'):
        out[key] = _number_list(merged[key], f'fuzzy.{key}', errors, increasing=True)
    out['reaching_singletons'] = _number_list(merged['reaching_singletons'],
                                              'fuzzy.reaching_singletons', errors, n=5)
    widths = _numbers({k: merged[k] for k in ('speed_width', 'torque_width')},
                      {'speed_width': (None, _POS), 'torque_width': (None, _POS)},
                      'fuzzy', errors)
    out.update(widths)
    t0 = _mapping(merged['theta0'], 'fuzzy.theta0', ('seed', 'low', 'high'), errors)
    nums = _numbers(t0, {'seed': (0.0, _NONNEG), 'low': (-1.0, (-math.inf, False)),
                         'high': (1.0, (-math.inf, False))}, 'fuzzy.theta0', errors)
    if 'seed' in nums and nums['seed'] != int(nums['seed']):
        errors.append('fuzzy.theta0.seed: must be an integer')
    if nums.get('low', 0.0) > nums.get('high', 0.0):
        errors.append('fuzzy.theta0: low must not exceed high')
    out['theta0'] = {'seed': int(nums.get('seed', 0)), 'low': nums.get('low', -1.0),
                     'high': nums.get('high', 1.0)}
    return out


def load_config(family: str, path: Path,
                overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Read and validate a drive controller parameter file (see the module docstring)."""
    if family not in FAMILIES:
        raise ValueError(f'unknown controller family {family!r}; known families for '
                         f'{MACHINE}: {", ".join(FAMILIES)}')
    path = Path(path)
    data, errors = read_controller_file(path, family, MACHINE, SECTIONS[family], overrides)
    cfg: dict[str, Any] = {'family': family, 'machine': MACHINE, 'source': str(path),
                           'gains': {}}
    if family in SPEED_FAMILIES:
        cfg['gains'] = _numbers(data.get('gains'), GAINS[family], 'gains', errors)
        cfg['limits'] = _numbers(data.get('limits'), LIMITS, 'limits', errors)
    if family in ('smc', 'afsmc'):
        cfg['filter'] = _numbers(data.get('filter'), FILTER, 'filter', errors)
    if family == 'smc':
        cfg['nominal_model'] = _nominal(data.get('nominal_model'), path.parent, errors)
    if family == 'afsmc':
        law = _mapping(data.get('law'), 'law', ('s_unit', 'reaching_sign'), errors)
        cfg['law'] = {'s_unit': _choice(law, 's_unit', tuple(S_UNITS), 'rad/s^2', 'law',
                                        errors),
                      'reaching_sign': _choice(law, 'reaching_sign', REACHING_SIGNS, 'sat',
                                               'law', errors)}
        cfg['fuzzy'] = _fuzzy(data.get('fuzzy'), errors)
    cfg['bench'] = _bench(data.get('bench'), errors)
    if errors:
        raise ValueError(f'{path}: ' + '; '.join(errors))
    return cfg


def bench_program(cfg: dict[str, Any]) -> BenchProgram:
    """The bench program of a validated configuration."""
    b = cfg['bench']
    pump = b['pump']
    return BenchProgram(pump['on_pressure'], pump['off_pressure'], pump['mode'],
                        pump['initial'], tuple(BrakeStep(**s) for s in b['brake']))


def make(cfg: dict[str, Any], control_period: float):
    """The controller of a validated configuration (:func:`load_config`): a
    :class:`~hydro_controllers.pressure_coupling_drive.laws.DriveController`."""
    from hydro_controllers.pressure_coupling_drive import laws
    family, g = cfg['family'], cfg['gains']
    bench = bench_program(cfg)
    if family == 'bench':
        return laws.DriveController('bench', None, bench)
    u_max = cfg['limits']['u_max']
    speed: Any
    if family == 'pid':
        speed = laws.SpeedPid(laws.PidGains(**g), control_period, u_max)
    elif family == 'smc':
        nm = cfg['nominal_model']
        from hydro_plants.pressure_coupling_drive.params import load_drive_params
        try:
            p = load_drive_params(nm['params_file'])
        except ValueError as exc:
            raise ValueError(f'{cfg["source"]}: nominal_model: {exc}') from None
        model = laws.NominalDrive(p.inertia, p.viscous, p.dcm_time_constant, p.dcm_gain,
                                  p.deadzone_slope, nm['pressure_difference'],
                                  nm['measured_pressure'], nm['min_pressure_difference'])
        speed = laws.SpeedSmc(g['c1'], g['eta'], g['phi'], model,
                              cfg['filter']['bandwidth'], control_period, u_max)
    else:
        fz = cfg['fuzzy']
        gains = laws.AfsmcGains(**g, s_scale=S_UNITS[cfg['law']['s_unit']],
                                boundary_layer=cfg['law']['reaching_sign'] == 'sat')
        basis = laws.FuzzyBasis([fz['speed_centres'], fz['torque_centres']],
                                [fz['speed_width'], fz['torque_width']])
        t0 = fz['theta0']
        theta0 = laws.initial_consequents(basis.size, t0['seed'], t0['low'], t0['high'])
        speed = laws.SpeedAfsmc(gains, basis, fz['reaching_singletons'], theta0,
                                cfg['filter']['bandwidth'], control_period, u_max)
    return laws.DriveController(family, speed, bench)


_DESCRIPTIONS = {
    'pid': "the paper's PID speed control (seed 003 Sect. 4) with the bench program",
    'smc': 'traditional sliding-mode speed control on the nominal model (seed 003 eq. (15)) '
           'with the bench program',
    'afsmc': 'adaptive fuzzy sliding-mode speed control (seed 003 Sect. 3) with the bench '
             'program',
    'bench': 'the bench program alone: pump P1 on/off at 125/150 bar and the brake schedule',
}


def _family(name: str) -> ControllerFamily:
    return ControllerFamily(
        machine=MACHINE, family=name,
        make='hydro_controllers.pressure_coupling_drive.families:make',
        load_config='hydro_controllers.pressure_coupling_drive.families:load_config',
        params_file=f'hydro_controllers.pressure_coupling_drive:params/{name}.yaml',
        description=_DESCRIPTIONS[name])


PID, SMC, AFSMC, BENCH = (_family(f) for f in FAMILIES)

IDENTIFICATION = ControllerFamily(
    machine='pressure_coupling_drive', family='identification',
    make='hydro_controllers.pressure_coupling_drive.identification:make',
    load_config='hydro_controllers.pressure_coupling_drive.identification:load_config',
    params_file='hydro_controllers.pressure_coupling_drive:params/identification.yaml',
    description='the identification experiments of the drive (steady-speed grid, coast-down, '
                'DCM voltage steps, accumulator charge)')

__all__ = ['AFSMC', 'BENCH', 'FAMILIES', 'GAINS', 'IDENTIFICATION', 'PID', 'SMC',
           'bench_program', 'load_config', 'make']
