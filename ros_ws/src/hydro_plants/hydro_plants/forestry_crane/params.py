"""Parameter set of the forestry crane boom and its flat vector layout for the kernels.

:class:`CraneParams` holds the physical parameters (SI units) of docs/models/forestry_crane.md
(section 6); the rigid-body constants th1..th4 of eqs. (A2)-(A3) are computed from link masses
and lengths and the configuration (outer-boom angle q3, telescope opening, payload), so the
paper's perturbed test is a configuration preset rather than a second parameter set.

The ``effects:`` section switches terms of the effects library on (:mod:`hydro_plants.effects`):
``{effect name: {parameter: value}}``; every effect parameter is an entry of the flat vector
(field ``'<effect>.<parameter>'``), at its neutral value when the effect is not named.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hydro_plants.effects import EffectsMixin, read_effects
from hydro_plants.forestry_crane.effects import EFFECTS as _EFFECTS
from hydro_plants.paramfile import ParameterError, Reader, load_yaml

MACHINE = 'forestry_crane'
PACKAGED_FILE = Path(__file__).with_name('forestry_crane.yaml')   # the packaged parameter file
# flat-vector fields of the effect parameters, in catalogue order
_EFFECT_FIELDS = tuple(p.field for e in _EFFECTS for p in e.parameters)

# Order of the flat parameter vector used by the numba kernels (see model.py).
VECTOR_FIELDS = (
    'th1', 'th2', 'th3', 'th4', 'q3', 'gravity',
    'a', 'b', 'phi0', 'l_min', 'stroke',
    'piston_area', 'annulus_area', 'dead_volume_a', 'bulk_modulus',
    'supply_pressure', 'tank_pressure',
    'flow_gain_extend', 'flow_gain_retract', 'internal_leakage', 'external_leakage',
    'chamber_b_capacitance', 'chamber_b_resistance',
    'coulomb', 'coulomb_asymmetry', 'viscous', 'viscous_asymmetry', 'smoothing_speed',
    'laminar_pressure', 'relief_pressure', 'relief_conductance', 'vapour_floor',
    'end_stop_stiffness', 'end_stop_damping',
    # levers of a tip point mass (derived from links + telescope; used by payload_mass)
    'payload_lever_inner', 'payload_lever_outer',
) + _EFFECT_FIELDS
EFFECT_FIELDS = _EFFECT_FIELDS
INDEX = {name: i for i, name in enumerate(VECTOR_FIELDS)}


@dataclass
class Links:
    """Link masses and lengths of the boom (kg, m)."""

    m2: float = 250.0
    l2: float = 2.8
    lc2: float = 1.408
    m3: float = 280.0
    l3: float = 3.0
    lc3: float = 1.607
    m_tip: float = 180.0
    telescope_max: float = 2.0
    telescope_mass: float = 90.0


@dataclass
class Configuration:
    """Crane configuration: outer-boom angle (rad), telescope opening (0..1), payload (kg)."""

    q3: float = -2.6
    telescope: float = 0.0
    payload: float = 0.0


def rigid_body_constants(links: Links, cfg: Configuration) -> tuple[float, float, float, float]:
    """th1..th4 of (A2)-(A3) (seed 000 eqs. (2)-(3), docs/models/forestry_crane.md) for a
    configuration.

    The telescope moves ``telescope_mass`` out by ``telescope * telescope_max`` and lengthens
    the tip lever; the payload adds to the tip mass. Slender-rod inertias ``m l^2 / 12``.
    """
    ext = cfg.telescope * links.telescope_max
    m_t = links.m_tip + cfg.payload
    l3 = links.l3 + ext
    lc3 = links.lc3 + links.telescope_mass * ext / links.m3
    i2 = links.m2 * links.l2 ** 2 / 12.0
    i3 = links.m3 * l3 ** 2 / 12.0
    th1 = (i2 + links.m2 * links.lc2 ** 2 + i3 + links.m3 * lc3 ** 2 + m_t * l3 ** 2
           + (links.m3 + m_t) * links.l2 ** 2)
    th2 = links.m2 * links.lc2 + (links.m3 + m_t) * links.l2
    th3 = links.m3 * lc3 + m_t * l3
    th4 = th3 * links.l2
    return th1, th2, th3, th4


@dataclass
class CraneParams(EffectsMixin):
    """Physical parameters of the crane boom (SI units; pressures gauge)."""

    EFFECTS_MACHINE = MACHINE

    links: Links = field(default_factory=Links)
    configuration: Configuration = field(default_factory=Configuration)
    presets: dict[str, dict[str, float]] = field(default_factory=dict)
    gravity: float = 9.81                 # m/s^2
    a: float = 0.40                       # m
    b: float = 1.10                       # m
    phi0: float = 0.90                    # rad
    stroke: float = 0.57                  # m
    piston_area: float = 7.85e-3          # m^2, AA
    annulus_area: float = 5.39e-3         # m^2, AB
    dead_volume_a: float = 1.5e-3         # m^3, VA0
    end_stop_stiffness: float = 2.0e9     # N/m
    end_stop_damping: float = 5.0e6       # N s/m
    bulk_modulus: float = 1.2e9           # Pa
    supply_pressure: float = 20.0e6       # Pa
    tank_pressure: float = 0.0            # Pa
    relief_pressure: float = 23.0e6       # Pa
    relief_conductance: float = 1.0e-9    # m^3/(s Pa)
    vapour_floor: float = -91.3e3         # Pa
    internal_leakage: float = 2.0e-13     # m^3/(s Pa)
    external_leakage: float = 1.0e-14     # m^3/(s Pa)
    chamber_b_capacitance: float = 1.8e-12  # m^3/Pa
    chamber_b_resistance: float = 7.0e7   # Pa s/m^3
    flow_gain_extend: float = 5.3e-7      # m^3/(s sqrt(Pa))
    flow_gain_retract: float = 4.5e-7     # m^3/(s sqrt(Pa))
    laminar_pressure: float = 1.0e4       # Pa
    coulomb: float = 600.0                # N m
    coulomb_asymmetry: float = 100.0      # N m
    viscous: float = 3000.0               # N m s/rad
    viscous_asymmetry: float = 500.0      # N m s/rad
    smoothing_speed: float = 0.002        # rad/s
    encoder_counts_per_rev: float = 4000.0
    pressure_noise_std: float = 2.0e4     # Pa
    pressure_range: tuple[float, float] = (-1.0e5, 25.0e6)  # Pa
    initial_position: float = 0.0         # rad
    substeps: int = 10
    # Identified rigid-body constants (kg m^2, kg m, kg m, kg m^2) that replace the ones
    # computed from links + configuration (a calibrated parameter file sets them).
    rigid_body: dict[str, float] | None = None
    # Effects switched on: {effect name: {parameter: value}} (hydro_plants.effects).
    effects: dict[str, dict[str, float]] = field(default_factory=dict)

    # --- derived ----------------------------------------------------------------------
    @property
    def l_min(self) -> float:
        """Cylinder length at zero stroke: the length at the lower end of q (A6)."""
        return math.sqrt(self.a ** 2 + self.b ** 2 - 2 * self.a * self.b * math.cos(
            self.q_min + self.phi0))

    q_min: float = -0.4                   # rad, joint angle at zero stroke [A]

    @property
    def theta(self) -> tuple[float, float, float, float]:
        if self.rigid_body:
            rb = self.rigid_body
            return rb['th1'], rb['th2'], rb['th3'], rb['th4']
        return rigid_body_constants(self.links, self.configuration)

    def with_preset(self, name: str) -> 'CraneParams':
        """A copy in the configuration of preset ``name`` ('nominal', 'perturbed', ...)."""
        if name not in self.presets:
            raise ParameterError(f'unknown preset {name!r}; known: {sorted(self.presets)}')
        cfg = dataclasses.replace(self.configuration, **self.presets[name])
        return dataclasses.replace(self, configuration=cfg)

    def vector(self) -> np.ndarray:
        """Flat float64 vector in :data:`VECTOR_FIELDS` order (kernel input)."""
        th1, th2, th3, th4 = self.theta
        values = dict(th1=th1, th2=th2, th3=th3, th4=th4, q3=self.configuration.q3,
                      l_min=self.l_min, payload_lever_inner=self.links.l2,
                      payload_lever_outer=self.links.l3 + self.configuration.telescope
                      * self.links.telescope_max)
        values.update(self.effect_values())
        return np.array([values[n] if n in values else getattr(self, n)
                         for n in VECTOR_FIELDS], dtype=np.float64)

    # --- file I/O ---------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = '<params>') -> 'CraneParams':
        if data.get('model', 'forestry_crane') != 'forestry_crane':
            raise ParameterError(f'{source}: model is {data.get("model")!r}, expected '
                                 "'forestry_crane'")
        r = Reader(data, source)
        d = Links()
        links = Links(**{f.name: r.get(f'links.{f.name}', getattr(d, f.name), positive=True)
                         for f in dataclasses.fields(Links) if f.name != 'telescope_mass'},
                      telescope_mass=r.get('links.telescope_mass', d.telescope_mass, lo=0))
        c = Configuration()
        cfg = Configuration(q3=r.get('configuration.q3', c.q3, lo=-math.pi, hi=math.pi),
                            telescope=r.get('configuration.telescope', c.telescope, lo=0, hi=1),
                            payload=r.get('configuration.payload', c.payload, lo=0))
        presets = data.get('presets') or {}
        if not isinstance(presets, dict) or not all(isinstance(v, dict) for v in presets.values()):
            r.errors.append('presets: must map names to {q3, telescope, payload}')
            presets = {}
        p = cls()
        kw: dict[str, Any] = dict(
            links=links, configuration=cfg,
            presets={k: {kk: float(vv) for kk, vv in v.items()} for k, v in presets.items()},
            gravity=r.get('gravity', p.gravity, positive=True))
        pos = dict(positive=True)
        for key, path in [('a', 'cylinder.a'), ('b', 'cylinder.b'), ('stroke', 'cylinder.stroke'),
                          ('piston_area', 'cylinder.piston_area'),
                          ('annulus_area', 'cylinder.annulus_area'),
                          ('dead_volume_a', 'cylinder.dead_volume_a'),
                          ('end_stop_stiffness', 'cylinder.end_stop_stiffness'),
                          ('end_stop_damping', 'cylinder.end_stop_damping'),
                          ('bulk_modulus', 'hydraulics.bulk_modulus'),
                          ('supply_pressure', 'hydraulics.supply_pressure'),
                          ('relief_pressure', 'hydraulics.relief_pressure'),
                          ('relief_conductance', 'hydraulics.relief_conductance'),
                          ('chamber_b_capacitance', 'hydraulics.chamber_b_capacitance'),
                          ('chamber_b_resistance', 'hydraulics.chamber_b_resistance'),
                          ('flow_gain_extend', 'valve.flow_gain_extend'),
                          ('flow_gain_retract', 'valve.flow_gain_retract'),
                          ('laminar_pressure', 'valve.laminar_pressure'),
                          ('smoothing_speed', 'friction.smoothing_speed'),
                          ('encoder_counts_per_rev', 'sensors.encoder_counts_per_rev')]:
            kw[key] = r.get(path, getattr(p, key), **pos)
        for key, path in [('phi0', 'cylinder.phi0'), ('tank_pressure', 'hydraulics.tank_pressure'),
                          ('vapour_floor', 'hydraulics.vapour_floor'),
                          ('initial_position', 'initial.position')]:
            kw[key] = r.get(path, getattr(p, key))
        for key, path in [('internal_leakage', 'hydraulics.internal_leakage'),
                          ('external_leakage', 'hydraulics.external_leakage'),
                          ('coulomb', 'friction.coulomb'), ('viscous', 'friction.viscous'),
                          ('pressure_noise_std', 'sensors.pressure_noise_std')]:
            kw[key] = r.get(path, getattr(p, key), lo=0.0)
        for key, path in [('coulomb_asymmetry', 'friction.coulomb_asymmetry'),
                          ('viscous_asymmetry', 'friction.viscous_asymmetry')]:
            kw[key] = r.get(path, getattr(p, key))
        kw['substeps'] = int(r.get('simulation.substeps', p.substeps, lo=1, hi=1000))
        if data.get('rigid_body') is not None:
            if not isinstance(data['rigid_body'], dict):
                r.errors.append('rigid_body: must map th1..th4 to numbers')
            else:
                kw['rigid_body'] = {k: r.get(f'rigid_body.{k}', positive=True)
                                    for k in ('th1', 'th2', 'th3', 'th4')}
        effects, errors = read_effects(data.get('effects'), MACHINE)
        r.errors.extend(errors)
        kw['effects'] = effects
        rng = (data.get('sensors') or {}).get('pressure_range', list(p.pressure_range))
        try:
            kw['pressure_range'] = (float(rng[0]), float(rng[1]))
        except (TypeError, ValueError, IndexError):
            r.errors.append('sensors.pressure_range: must be [low, high] in Pa')
        r.check()
        out = cls(**kw)
        if not out.q_min <= out.initial_position <= out.q_max:
            raise ParameterError(f'{source}: initial.position {out.initial_position} is outside '
                                 f'the stroke [{out.q_min:.3f}, {out.q_max:.3f}] rad')
        if out.supply_pressure <= out.tank_pressure:
            raise ParameterError(f'{source}: supply_pressure must exceed tank_pressure')
        return out

    @property
    def q_max(self) -> float:
        """Joint angle at full stroke (inverse of A6)."""
        length = self.l_min + self.stroke
        c = (self.a ** 2 + self.b ** 2 - length ** 2) / (2 * self.a * self.b)
        return math.acos(max(-1.0, min(1.0, c))) - self.phi0

    def to_dict(self) -> dict[str, Any]:
        """The parameter-file form (what :meth:`from_dict` reads), plain Python types."""
        return _plain({
            'model': 'forestry_crane',
            'links': dataclasses.asdict(self.links),
            'configuration': dataclasses.asdict(self.configuration),
            'presets': self.presets,
            'gravity': self.gravity,
            'cylinder': {k: getattr(self, k) for k in (
                'a', 'b', 'phi0', 'stroke', 'piston_area', 'annulus_area', 'dead_volume_a',
                'end_stop_stiffness', 'end_stop_damping')},
            'hydraulics': {k: getattr(self, k) for k in (
                'bulk_modulus', 'supply_pressure', 'tank_pressure', 'relief_pressure',
                'relief_conductance', 'vapour_floor', 'internal_leakage', 'external_leakage',
                'chamber_b_capacitance', 'chamber_b_resistance')},
            'valve': {k: getattr(self, k) for k in (
                'flow_gain_extend', 'flow_gain_retract', 'laminar_pressure')},
            'friction': {'coulomb': self.coulomb, 'coulomb_asymmetry': self.coulomb_asymmetry,
                         'viscous': self.viscous, 'viscous_asymmetry': self.viscous_asymmetry,
                         'smoothing_speed': self.smoothing_speed},
            'sensors': {'encoder_counts_per_rev': self.encoder_counts_per_rev,
                        'pressure_noise_std': self.pressure_noise_std,
                        'pressure_range': list(self.pressure_range)},
            'initial': {'position': self.initial_position},
            'simulation': {'substeps': self.substeps},
            **({'rigid_body': dict(self.rigid_body)} if self.rigid_body else {}),
            **({'effects': self.active_effects} if self.active_effects else {}),
        })


def _plain(value: Any) -> Any:
    """Numpy scalars and tuples as plain floats and lists (for YAML)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def load_crane_params(path: str | Path | None = None, preset: str | None = None) -> CraneParams:
    """Load a crane parameter file (the packaged one when ``path`` is None), optionally in a
    configuration preset."""
    path = PACKAGED_FILE if path is None else Path(path)
    params = CraneParams.from_dict(load_yaml(path), source=str(path))
    return params.with_preset(preset) if preset else params
