"""The forestry crane's controller families (seed 000, La Hera & Ortiz Morales 2015): PID and
the four sliding-mode laws of Sect. 3 (:mod:`hydro_controllers.forestry_crane.smc`), each
registered as an entry point ``forestry_crane.<family>`` of ``hydro.controller_families``
(hydro_controllers' setup.py) and built from its YAML parameter file
(``hydro_controllers/forestry_crane/params/<family>.yaml``).

File layout (every section but ``gains`` optional, defaults below)::

    family: smc1                 # must match the requested family
    machine: forestry_crane
    nominal_model:               # model-based families only
      params_file: null          # plant parameter file (relative to this file), null = packaged
      preset: null               # configuration preset of that file, null = as written
      friction_smoothing_speed: 0.02   # rad/s, v_eps of the controller's friction signum
      quasi_steady_chamber_b: true
    estimator: {acceleration_noise: 0.3, bias_noise: 1.0, initial_velocity_std: 0.02,
                initial_bias_std: 0.5}
    gains: {lam: 10.0, k: 40.0, phi: 1.0}
    limits: {gu_min: 50.0, output_limit: 1.0, integral_limit: 1.0, twisting_limit: 2000.0}

The model-based terms use the **nominal plant parameter file**; the controller never sees the
plant's true parameters. Every problem of a file is reported in one :class:`ValueError`.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from hydro_msgs_py.plugins import ControllerFamily

from hydro_controllers.base import Controller
from hydro_controllers.pid import PidController, PidGains
from hydro_controllers.registry import _numbers, read_controller_file

MACHINE = 'forestry_crane'
FAMILIES = ('pid', 'smc1', 'smc1_sd', 'smc2', 'smc2_sd')

# gains per family: name -> (default or None if required, lower bound, strict)
_POS = (0.0, True)     # > 0
_NONNEG = (0.0, False)  # >= 0
GAINS: dict[str, dict[str, tuple[float | None, tuple[float, bool]]]] = {
    'pid': {'kp': (None, _NONNEG), 'ki': (None, _NONNEG), 'kd': (None, _NONNEG),
            'derivative_filter': (0.02, _POS), 'integral_limit': (0.5, _NONNEG),
            'output_limit': (1.0, _POS)},
    'smc1': {'lam': (None, _POS), 'k': (None, _NONNEG), 'phi': (None, _POS)},
    'smc1_sd': {'lam': (None, _POS), 'k': (None, _NONNEG), 'delta': (None, _NONNEG),
                'phi': (0.01, _POS)},
    'smc2': {'l1': (None, _POS), 'l2': (None, _POS), 'l3': (None, _POS),
             'alpha': (None, _NONNEG), 'beta': (None, _NONNEG)},
    'smc2_sd': {'l1': (None, _POS), 'l2': (None, _POS), 'l3': (None, _POS),
                'alpha0': (None, _NONNEG), 'alpha1': (None, _NONNEG),
                'beta0': (None, _NONNEG), 'beta1': (None, _NONNEG)},
}
ESTIMATOR = {'acceleration_noise': (0.3, _POS), 'bias_noise': (1.0, _NONNEG),
             'initial_velocity_std': (0.02, _POS), 'initial_bias_std': (0.5, _POS)}
LIMITS = {'gu_min': (50.0, _POS), 'output_limit': (1.0, _POS), 'integral_limit': (1.0, _POS),
          'twisting_limit': (2000.0, _POS)}
NOMINAL_KEYS = ('params_file', 'preset', 'friction_smoothing_speed', 'quasi_steady_chamber_b')
SECTIONS = ('family', 'machine', 'nominal_model', 'estimator', 'gains', 'limits')



def load_config(family: str, path: Path,
                overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Read and validate a crane controller parameter file (see the module docstring)."""
    data, errors = read_controller_file(path, family, MACHINE, SECTIONS, overrides)
    gains = _numbers(data.get('gains'), GAINS[family], 'gains', errors)
    cfg: dict[str, Any] = {'family': family, 'machine': MACHINE, 'source': str(path),
                           'gains': gains}
    if family != 'pid':
        cfg['estimator'] = _numbers(data.get('estimator'), ESTIMATOR, 'estimator', errors)
        cfg['limits'] = _numbers(data.get('limits'), LIMITS, 'limits', errors)
        cfg['nominal_model'] = _nominal(data.get('nominal_model'), path.parent, errors)
    else:
        for key in ('estimator', 'limits', 'nominal_model'):
            if data.get(key):
                errors.append(f'{key}: not used by the pid family')
    if errors:
        raise ValueError(f'{path}: ' + '; '.join(errors))
    return cfg


def _nominal(section: Any, base: Path, errors: list[str]) -> dict[str, Any]:
    if section is None:
        section = {}
    if not isinstance(section, dict):
        errors.append('nominal_model: must be a mapping')
        return {}
    for key in sorted(set(section) - set(NOMINAL_KEYS)):
        errors.append(f'nominal_model.{key}: unknown (known: {", ".join(NOMINAL_KEYS)})')
    out: dict[str, Any] = {'params_file': None, 'preset': section.get('preset'),
                           'friction_smoothing_speed': 0.02, 'quasi_steady_chamber_b': True}
    pf = section.get('params_file')
    if pf is not None:
        p = Path(str(pf))
        p = p if p.is_absolute() else base / p
        if not p.is_file():
            errors.append(f'nominal_model.params_file: {p} does not exist')
        out['params_file'] = p
    if out['preset'] is not None and not isinstance(out['preset'], str):
        errors.append('nominal_model.preset: must be a preset name or null')
    v = section.get('friction_smoothing_speed', 0.02)
    if v is not None:
        try:
            out['friction_smoothing_speed'] = float(v)
            if not out['friction_smoothing_speed'] > 0:
                errors.append('nominal_model.friction_smoothing_speed: must be > 0')
        except (TypeError, ValueError):
            errors.append(f'nominal_model.friction_smoothing_speed: {v!r} is not a number')
    else:
        out['friction_smoothing_speed'] = None
    qs = section.get('quasi_steady_chamber_b', True)
    if not isinstance(qs, bool):
        errors.append('nominal_model.quasi_steady_chamber_b: must be true or false')
    out['quasi_steady_chamber_b'] = bool(qs)
    return out


def make(cfg: dict[str, Any], control_period: float) -> Controller:
    """The controller of a validated configuration (:func:`load_config`)."""
    from hydro_controllers.forestry_crane.estimators import BoomStateEstimator
    from hydro_controllers.forestry_crane.smc import (FirstOrderSmc, NominalCraneModel,
                                                      SmcLimits, StateDependentFirstOrderSmc,
                                                      StateDependentSuperTwistingSmc,
                                                      SuperTwistingSmc)
    family, g = cfg['family'], cfg['gains']
    if family == 'pid':
        return PidController(PidGains(**g), control_period)
    nm = cfg['nominal_model']
    from hydro_plants.forestry_crane import load_crane_params
    try:
        params = load_crane_params(nm['params_file'], preset=nm['preset'])
    except ValueError as exc:
        raise ValueError(f'{cfg["source"]}: nominal_model: {exc}') from None
    model = NominalCraneModel(params, nm['friction_smoothing_speed'],
                              nm['quasi_steady_chamber_b'])
    est = BoomStateEstimator(model.acceleration, control_period, model.resolution,
                             **cfg['estimator'])
    lim = SmcLimits(**cfg['limits'])
    common = dict(model=model, estimator=est, limits=lim, control_period=control_period)
    if family == 'smc1':
        return FirstOrderSmc(g['lam'], g['k'], g['phi'], **common)
    if family == 'smc1_sd':
        return StateDependentFirstOrderSmc(g['lam'], g['k'], g['delta'], g['phi'], **common)
    if family == 'smc2':
        return SuperTwistingSmc(g['l1'], g['l2'], g['l3'], g['alpha'], g['beta'], **common)
    return StateDependentSuperTwistingSmc(g['l1'], g['l2'], g['l3'], g['alpha0'], g['alpha1'],
                                          g['beta0'], g['beta1'], **common)


_DESCRIPTIONS = {
    'pid': 'PID on the joint angle, the paper\'s baseline',
    'smc1': 'first-order sliding mode, boundary layer (seed 000 Sect. 3.1)',
    'smc1_sd': 'first-order sliding mode, state-dependent gain (seed 000 Sect. 3.1)',
    'smc2': 'super-twisting second-order sliding mode (seed 000 Sect. 3.2)',
    'smc2_sd': 'super-twisting, state-dependent gains (seed 000 Sect. 3.2)',
}


def _family(name: str) -> ControllerFamily:
    return ControllerFamily(
        machine=MACHINE, family=name,
        make='hydro_controllers.forestry_crane.families:make',
        load_config='hydro_controllers.forestry_crane.families:load_config',
        params_file=f'hydro_controllers.forestry_crane:params/{name}.yaml',
        description=_DESCRIPTIONS[name])


PID, SMC1, SMC1_SD, SMC2, SMC2_SD = (_family(f) for f in FAMILIES)

__all__ = ['ESTIMATOR', 'FAMILIES', 'GAINS', 'LIMITS', 'PID', 'SMC1', 'SMC1_SD', 'SMC2',
           'SMC2_SD', 'load_config', 'make']
