"""Parameters of the test cylinder (a test fixture, not a model from the literature): one
declaration, :data:`SPECS`, from which everything else is derived.

The flat parameter vector the kernel reads is the specs in declaration order followed by the
effect fields of :data:`hydro_test_machine.effects.EFFECTS` (``'coulomb_friction.force'``);
:data:`INDEX` maps each name to its position. The parameter file is a flat mapping of the
same names (every one optional: the declared default), an ``effects:`` section
``{effect: {parameter: value}}`` and an optional ``presets:`` section ``{name: {field:
value, ...}}``. Reading reports every unknown key, non-number, non-finite, fractional
(``substeps``) or out-of-bounds value in one :class:`~hydro_plants.paramfile.ParameterError`
(a ``ValueError``) naming each field; :meth:`CylinderParams.to_dict` writes a file that reads
back to the same set.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from hydro_plants.paramfile import ParameterError, load_yaml

from hydro_test_machine.effects import EFFECTS

MACHINE = 'test_cylinder'
PACKAGED_FILE = Path(__file__).resolve().parent / 'params' / 'test_cylinder.yaml'


@dataclass(frozen=True)
class Spec:
    """One entry of the parameter vector and of the parameter file."""

    name: str
    unit: str
    default: float
    bounds: tuple[float, float]      # accepted range (inclusive)
    description: str
    identifiable: bool = False       # worth estimating from recordings
    integer: bool = False            # a whole number (substeps)


SPECS: tuple[Spec, ...] = (
    Spec('mass', 'kg', 20.0, (0.1, 1000.0), 'moving mass m (rod, piston and load)', True),
    Spec('piston_area', 'm^2', 2.0e-4, (1.0e-6, 1.0e-1), 'piston area A'),
    Spec('stroke', 'm', 0.3, (0.01, 5.0), 'stroke s (end stops at 0 and s)'),
    Spec('dead_volume', 'm^3', 5.0e-5, (1.0e-7, 1.0e-2),
         'chamber and hose volume V0 at x = 0', True),
    Spec('bulk_modulus', 'Pa', 1.0e9, (1.0e7, 3.0e9), 'effective bulk modulus beta', True),
    Spec('supply_pressure', 'Pa', 5.0e6, (1.0e5, 5.0e7), 'supply pressure ps (gauge)'),
    Spec('valve_gain', 'm^3/(s sqrt(Pa))', 3.0e-8, (1.0e-11, 1.0e-5),
         'valve flow gain K at full opening', True),
    Spec('laminar_pressure', 'Pa', 1.0e5, (1.0e2, 1.0e7),
         'p_lam: pressure drop below which the orifice flow turns laminar'),
    Spec('gravity', 'm/s^2', 9.81, (0.0, 20.0), 'gravity g along -x (vertical cylinder)'),
    Spec('spring_rate', 'N/m', 2000.0, (0.0, 1.0e7), 'return spring rate k (free at x = 0)',
         True),
    Spec('viscous_friction', 'N s/m', 800.0, (0.0, 1.0e6), 'viscous friction coefficient c',
         True),
    Spec('friction_smoothing_speed', 'm/s', 5.0e-3, (1.0e-5, 1.0),
         'v_eps of the smooth signum tanh(v / v_eps)'),
    Spec('end_stop_stiffness', 'N/m', 1.0e7, (0.0, 1.0e10), 'end-stop spring k_s'),
    Spec('end_stop_damping', 'N s/m', 1.0e4, (0.0, 1.0e8), 'end-stop damping d_s'),
    Spec('initial_position', 'm', 0.05, (0.0, 5.0),
         'rod position at the start of a run (at rest, the pressure holding it)'),
    Spec('encoder_resolution', 'm', 1.0e-5, (0.0, 1.0e-2),
         'position count (the reading is floored to it; 0 = exact)'),
    Spec('pressure_noise_std', 'Pa', 2.0e4, (0.0, 1.0e7),
         'standard deviation of the pressure transducer noise'),
    Spec('substeps', '1', 8, (1, 10000), 'RK4 steps per control period', integer=True),
)

EFFECT_PARAMETERS = tuple(p for e in EFFECTS for p in e.parameters)
FIELDS: tuple[str, ...] = tuple(s.name for s in SPECS) + tuple(p.field for p in EFFECT_PARAMETERS)
INDEX: dict[str, int] = {name: i for i, name in enumerate(FIELDS)}
SPEC: dict[str, Spec] = {s.name: s for s in SPECS}
BOUNDS: dict[str, tuple[float, float]] = {
    **{s.name: (float(s.bounds[0]), float(s.bounds[1])) for s in SPECS},
    **{p.field: p.bounds for p in EFFECT_PARAMETERS}}
UNITS: dict[str, str] = {**{s.name: s.unit for s in SPECS},
                         **{p.field: p.unit for p in EFFECT_PARAMETERS}}
NEUTRAL: dict[str, float] = {p.field: p.neutral for p in EFFECT_PARAMETERS}
_LIBRARY = {e.name: e for e in EFFECTS}
_SECTIONS = ('effects', 'presets', 'machine')


def _number(raw: Any, where: str, bounds: tuple[float, float], integer: bool,
            errors: list[str]) -> float | None:
    """``raw`` as a float within ``bounds`` (None and an error in ``errors`` otherwise)."""
    if isinstance(raw, bool):
        errors.append(f'{where}: {raw!r} is not a number')
        return None
    try:
        x = float(raw)
    except (TypeError, ValueError):
        errors.append(f'{where}: {raw!r} is not a number')
        return None
    lo, hi = bounds
    if not math.isfinite(x):
        errors.append(f'{where}: {raw!r} is not finite')
    elif integer and x != int(x):
        errors.append(f'{where}: {raw!r} must be a whole number')
    elif x < lo or x > hi:
        errors.append(f'{where}: {x:g} is outside [{lo:g}, {hi:g}]')
    else:
        return x
    return None


def read_effects(data: Any, errors: list[str]) -> dict[str, dict[str, float]]:
    """The ``effects:`` section validated against the catalogue: ``{effect: {parameter:
    value}}`` with every parameter of each named effect filled in (default: neutral)."""
    out: dict[str, dict[str, float]] = {}
    if data is None:
        return out
    if not isinstance(data, dict):
        errors.append('effects: must map effect names to {parameter: value}')
        return out
    for name, values in data.items():
        if name not in _LIBRARY:
            errors.append(f'effects.{name}: unknown effect; known: {", ".join(_LIBRARY)}')
            continue
        eff = _LIBRARY[name]
        known = {p.name: p for p in eff.parameters}
        vals = {p.name: p.neutral for p in eff.parameters}
        if values is None:
            values = {}
        if not isinstance(values, dict):
            errors.append(f'effects.{name}: must map parameter names ({", ".join(known)}) '
                          'to numbers')
            continue
        for key, raw in values.items():
            if key not in known:
                errors.append(f'effects.{name}.{key}: unknown parameter; known: '
                              f'{", ".join(known)}')
                continue
            x = _number(raw, f'effects.{name}.{key}', known[key].bounds, False, errors)
            if x is not None:
                vals[key] = x
        out[name] = vals
    return out


@dataclass(frozen=True)
class CylinderParams:
    """One parameter set of the test cylinder: ``values`` (every spec by name), ``effects``
    (``{effect: {parameter: value}}``, the file's form) and the file's ``presets``. Spec
    names read as attributes (``params.valve_gain``)."""

    values: Mapping[str, float]
    effects: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    presets: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    source: str = '<params>'

    def __getattr__(self, name: str) -> Any:
        if name.startswith('__') or name in ('values', 'effects', 'presets', 'source'):
            raise AttributeError(name)
        values = self.__dict__.get('values', {})
        if name in values:
            return values[name]
        raise AttributeError(f'{type(self).__name__} has no attribute {name!r}')

    @property
    def substeps(self) -> int:
        return int(self.values['substeps'])

    @property
    def encoder_resolution(self) -> float:
        return float(self.values['encoder_resolution'])

    @property
    def active_effects(self) -> dict[str, dict[str, float]]:
        """The effects that are on (size not neutral)."""
        return {n: dict(v) for n, v in self.effects.items() if _LIBRARY[n].is_on(v)}

    def effect_values(self) -> dict[str, float]:
        """field -> value of every effect parameter (neutral unless switched on)."""
        out = dict(NEUTRAL)
        for name, vals in self.effects.items():
            for k, v in vals.items():
                out[f'{name}.{k}'] = float(v)
        return out

    def vector(self) -> np.ndarray:
        """The kernel's flat parameter vector (float64, :data:`FIELDS` order)."""
        eff = self.effect_values()
        return np.array([float(self.values[n]) if n in self.values else eff[n]
                         for n in FIELDS], dtype=np.float64)

    def replace(self, **changes: Any) -> 'CylinderParams':
        """A copy with entries changed, by vector name: spec names and effect fields
        (``replace(**{'coulomb_friction.force': 40.0})``); validated like the file."""
        errors: list[str] = []
        values = dict(self.values)
        effects = {n: dict(v) for n, v in self.effects.items()}
        for name, raw in changes.items():
            if name in SPEC:
                s = SPEC[name]
                x = _number(raw, name, s.bounds, s.integer, errors)
                if x is not None:
                    values[name] = int(x) if s.integer else x
            elif name in NEUTRAL:
                eff, _, key = name.partition('.')
                par = _LIBRARY[eff].parameter(key)
                x = _number(raw, name, par.bounds, False, errors)
                if x is not None:
                    effects.setdefault(eff, {p.name: p.neutral
                                             for p in _LIBRARY[eff].parameters})[key] = x
            else:
                errors.append(f'{name}: unknown parameter; known: {", ".join(FIELDS)}')
        if errors:
            raise ParameterError('; '.join(errors))
        return CylinderParams(values, effects, self.presets, self.source)

    def with_effects(self, effects: Mapping[str, Mapping[str, float]]) -> 'CylinderParams':
        """A copy with these effects switched on (the file's form), validated."""
        errors: list[str] = []
        new = read_effects(dict(effects), errors)
        if errors:
            raise ParameterError('; '.join(errors))
        merged = {n: dict(v) for n, v in self.effects.items()}
        merged.update(new)
        return CylinderParams(self.values, merged, self.presets, self.source)

    def to_dict(self) -> dict[str, Any]:
        """The parameter file's form (reads back to this set)."""
        out: dict[str, Any] = {'machine': MACHINE}
        for s in SPECS:
            v = self.values[s.name]
            out[s.name] = int(v) if s.integer else float(v)
        active = self.active_effects
        if active:
            out['effects'] = {n: {k: float(x) for k, x in v.items()} for n, v in active.items()}
        if self.presets:
            out['presets'] = {n: dict(v) for n, v in self.presets.items()}
        return out


def from_dict(data: Mapping[str, Any], source: str = '<params>',
              preset: str | None = None) -> CylinderParams:
    """A parameter set from a file's mapping, with ``preset`` (a name of its ``presets:``
    section) applied over it; every problem in one :class:`ParameterError`."""
    errors: list[str] = []
    data = dict(data)
    presets = data.get('presets') or {}
    if not isinstance(presets, dict) or not all(isinstance(v, dict) for v in presets.values()):
        errors.append('presets: must map preset names to {field: value}')
        presets = {}
    if preset:
        if preset in presets:
            data.update(presets[preset])
        else:
            errors.append(f'preset {preset!r}: unknown; known: {", ".join(presets) or "none"}')
    for key in data:
        if key not in SPEC and key not in _SECTIONS:
            errors.append(f'{key}: unknown parameter; known: '
                          f'{", ".join([*SPEC, *_SECTIONS])}')
    if data.get('machine', MACHINE) != MACHINE:
        errors.append(f'machine: the file is for {data["machine"]!r}, not {MACHINE!r}')
    values: dict[str, float] = {}
    for s in SPECS:
        x = _number(data.get(s.name, s.default), s.name, s.bounds, s.integer, errors)
        if x is not None:
            values[s.name] = int(x) if s.integer else x
    effects = read_effects(data.get('effects'), errors)
    if errors:
        raise ParameterError(f'{source}: ' + '; '.join(errors))
    return CylinderParams(values, effects, presets, source)


def load_params(path: str | Path | None = None, preset: str | None = None) -> CylinderParams:
    """The parameter set of a file (None: the packaged ``params/test_cylinder.yaml``) with an
    optional preset of it."""
    p = Path(path) if path else PACKAGED_FILE
    return from_dict(load_yaml(p), str(p), preset or None)


__all__ = ['BOUNDS', 'CylinderParams', 'FIELDS', 'INDEX', 'MACHINE', 'PACKAGED_FILE', 'SPECS',
           'Spec', 'UNITS', 'from_dict', 'load_params', 'read_effects']
