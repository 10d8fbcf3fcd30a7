"""Parameter set of the pneumatic rodless cylinder servo and its flat vector for the kernels.

Ning & Bone (seed 001); values and sources in docs/models/pneumatic_cylinder.md.
:class:`PneumaticParams` holds the physical parameters (SI units, absolute pressures); the
configuration (payload, orientation) selects the moving mass, the gravity load ``F_l`` of eq.
(5) and the friction of the slide, so the paper's six test conditions (Tables I-VI) are
configuration presets of one parameter file.

Orientation-dependent friction: the paper found the linear slide's friction lower when the
rig is vertical (Sect. V-B, "confirmed by a simulation study"), but gives no number. The
friction of eq. (6) measured horizontally (83 / 34 N, 78 N s/m) is therefore multiplied by
``friction.vertical_scale`` [A] in the vertical orientation (one factor for the stick-slip,
Coulomb and viscous terms: the slide's share of all three drops when its bearings no longer
carry the payload's weight).

Stribeck friction (``friction.stribeck_velocity`` vs, 0 = eq. (6) as printed): eq. (6) drops
the friction from Fsf to Fcf the instant the slide breaks away; with vs > 0 the sliding
friction falls from the break-away level to the Coulomb level with speed,
Fc + (Fs - Fc) exp(-(y'/vs)^2) (the Stribeck curve in the form of Armstrong-Helouvry et al. 1994
and Olsson et al. 1998; Tran & Yanada 2013 fit such a curve, within a LuGre model, to the
friction of pneumatic cylinders). A line fit of
friction against speed over the constant-speed runs the paper's friction identification used
does not see a decay that is over below their speeds.

Test-to-test variation: the paper attributes the spread of its five repetitions to friction
that varies from test to test (Sect. V-B). ``friction.test_to_test_std`` (relative standard
deviation, 0 = off) lets a machine adapter draw one friction factor per run from its seed
(:meth:`PneumaticParams.with_friction_factor`).

Effects library (:mod:`hydro_plants.effects`, ``effects_for('pneumatic_cylinder')``): an
``effects:`` section ``{effect name: {parameter: value}}`` switches additive terms on (extra
Coulomb / viscous / break-away friction, friction asymmetry, a valve dead band, unequal exhaust
edges, piston-seal and sealing-band leakage, extra moving mass); every effect parameter is an
entry of the flat vector (field ``'<effect>.<parameter>'``), at its neutral value when the
effect is not named, and
then the model is the nominal one bit for bit. Effect sizes are extra amounts in their own units
and are not scaled by the orientation or the per-run friction factor.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hydro_plants.effects import EffectsMixin, read_effects
from hydro_plants.pneumatic_cylinder.effects import EFFECTS as _EFFECTS
from hydro_plants.paramfile import ParameterError, Reader, load_yaml
from hydro_plants.pneumatic_cylinder.valve import ValveConstants

MACHINE = 'pneumatic_cylinder'
PACKAGED_FILE = Path(__file__).with_name('pneumatic_cylinder.yaml')   # the packaged parameter file
# flat-vector fields of the effect parameters, in catalogue order
_EFFECT_FIELDS = tuple(p.field for e in _EFFECTS for p in e.parameters)
ORIENTATIONS = ('horizontal', 'vertical')

# Order of the flat parameter vector used by the numba kernels (see kernels.py).
VECTOR_FIELDS = (
    'area_a', 'area_b', 'length_a', 'length_b', 'half_stroke',
    'moving_mass', 'gravity_force',
    'static_friction', 'coulomb_friction', 'viscous_friction', 'stick_velocity',
    'heat_ratio', 'gas_constant', 'temperature',
    'supply_pressure', 'atmosphere', 'command_range',
    'max_conductance', 'underlap', 'critical_ratio', 'reference_density', 'temp_ratio_sqrt',
    'laminar_ratio', 'end_stop_stiffness', 'end_stop_damping', 'pressure_floor',
    'spool_rate',
) + _EFFECT_FIELDS + ('stribeck_velocity',)
EFFECT_FIELDS = _EFFECT_FIELDS
INDEX = {name: i for i, name in enumerate(VECTOR_FIELDS)}


@dataclass
class Configuration:
    """Test condition: payload on the slide (kg) and orientation of the rig."""

    payload: float = 5.8
    orientation: str = 'horizontal'


@dataclass
class PneumaticParams(EffectsMixin):
    """Physical parameters of the rodless cylinder servo (SI units; pressures absolute)."""

    EFFECTS_MACHINE = MACHINE

    configuration: Configuration = field(default_factory=Configuration)
    presets: dict[str, dict[str, Any]] = field(default_factory=dict)
    gravity: float = 9.81                 # m/s^2
    bore: float = 0.025                   # m, piston diameter (DGPL-25) [S]
    stroke: float = 0.6                   # m [S]
    dead_length_a: float = 0.02           # m, dead volume of chamber A / piston area [A]
    dead_length_b: float = 0.02           # m, the same for chamber B [A]
    end_stop_stiffness: float = 1.0e7     # N/m, stroke-end contact [A]
    end_stop_damping: float = 5.0e3       # N s/m [A]
    carriage_mass: float = 0.7            # kg, slide table + piston, added to the payload [A]
    heat_ratio: float = 1.4               # K of eqs. (3)-(4) [S]
    gas_constant: float = 287.0           # J/(kg K) [S]
    temperature: float = 293.0            # K [S]
    atmosphere: float = 101325.0          # Pa abs [S: standard]
    supply_gauge: float = 0.65e6          # Pa gauge, regulated supply [S value, A gauge]
    pressure_floor: float = 1.0e3         # Pa abs, numerical floor of the chamber pressures
    command_range: float = 2.5            # V, |u| that opens the spool fully [S]
    max_conductance: float = 1.5e-8       # m^3/(s Pa), Cmax (~700 L/min valve) [A]
    underlap: float = 0.03                # xi0, open-centre underlap [A]
    critical_ratio: float = 0.30          # b of ISO 6358 [A]
    reference_density: float = 1.185      # kg/m^3, rho0 [A: ISO 8778]
    reference_temperature: float = 293.0  # K, T0 [A]
    laminar_ratio: float = 0.995          # r above which phi falls linearly to 0 [A]
    spool_bandwidth: float = 120.0        # Hz, first-order spool lag; 0 = none [S: 120 Hz]
    static_friction: float = 83.0         # N, Fsf of eq. (6) [S]
    coulomb_friction: float = 34.0        # N, Fcf [S]
    viscous_friction: float = 78.0        # N s/m, Cvf [S]
    stick_velocity: float = 1.0e-4        # m/s, Karnopp band [A]
    stribeck_velocity: float = 0.0        # m/s, Stribeck decay of the sliding friction; 0 = (6)
    vertical_scale: float = 0.8           # friction factor in the vertical orientation [A]
    test_to_test_std: float = 0.0         # relative std of the per-run friction factor
    friction_factor: float = 1.0          # this run's factor (drawn from test_to_test_std)
    encoder_resolution: float = 1.0e-5    # m, 0.01 mm [S]
    pressure_noise_std: float = 1.0e3     # Pa [A]
    pressure_range: tuple[float, float] = (101325.0, 790801.0)  # Pa abs (0-100 psi gauge)
    initial_position: float = 0.0         # m, 0 = mid-stroke
    substeps: int = 10
    # Effects switched on: {effect name: {parameter: value}} (hydro_plants.effects).
    effects: dict[str, dict[str, float]] = field(default_factory=dict)

    # --- derived ----------------------------------------------------------------------
    @property
    def area(self) -> float:
        """Piston area (m^2), Aa = Ab of the rodless cylinder."""
        return math.pi * self.bore ** 2 / 4.0

    @property
    def half_stroke(self) -> float:
        return self.stroke / 2.0

    @property
    def length_a(self) -> float:
        """ya0 of eq. (3): piston to the A end at y = 0 (half stroke + dead length), m."""
        return self.half_stroke + self.dead_length_a

    @property
    def length_b(self) -> float:
        """yb0 of eq. (4), m."""
        return self.half_stroke + self.dead_length_b

    @property
    def supply_pressure(self) -> float:
        """ps, Pa abs."""
        return self.supply_gauge + self.atmosphere

    @property
    def moving_mass(self) -> float:
        """M of eq. (7): payload + carriage, kg."""
        return self.configuration.payload + self.carriage_mass

    @property
    def gravity_force(self) -> float:
        """F_l of eq. (5): 0 horizontal, -M g vertical (gravity pulls towards -y), N."""
        if self.configuration.orientation == 'vertical':
            return -self.moving_mass * self.gravity
        return 0.0

    @property
    def friction_scale(self) -> float:
        """Orientation factor times this run's factor."""
        s = self.vertical_scale if self.configuration.orientation == 'vertical' else 1.0
        return s * self.friction_factor

    @property
    def spool_rate(self) -> float:
        """w = 2 pi spool_bandwidth, 1/s (0: no spool dynamics)."""
        return 2.0 * math.pi * self.spool_bandwidth

    @property
    def krt(self) -> float:
        """k R T, J/kg."""
        return self.heat_ratio * self.gas_constant * self.temperature

    def valve(self) -> ValveConstants:
        """The valve constants of (B8)-(B9)."""
        return ValveConstants(self.supply_pressure, self.atmosphere, self.command_range,
                              self.max_conductance, self.underlap, self.critical_ratio,
                              self.reference_density, self.reference_temperature,
                              self.temperature, self.laminar_ratio)

    def with_preset(self, name: str) -> 'PneumaticParams':
        """A copy in the configuration of preset ``name``."""
        if name not in self.presets:
            raise ParameterError(f'unknown preset {name!r}; known: {sorted(self.presets)}')
        cfg = dataclasses.replace(self.configuration, **self.presets[name])
        return dataclasses.replace(self, configuration=cfg)

    def with_configuration(self, payload: float | None = None,
                           orientation: str | None = None) -> 'PneumaticParams':
        """A copy with another payload (kg) and/or orientation."""
        cfg = self.configuration
        cfg = Configuration(payload=cfg.payload if payload is None else float(payload),
                            orientation=cfg.orientation if orientation is None else orientation)
        if cfg.orientation not in ORIENTATIONS:
            raise ParameterError(f'orientation must be one of {ORIENTATIONS}')
        return dataclasses.replace(self, configuration=cfg)

    def with_friction_factor(self, seed: int) -> 'PneumaticParams':
        """A copy whose friction is multiplied by 1 + test_to_test_std * N(0, 1) drawn from
        ``seed`` (one test of the paper's five), floored at 0.5; unchanged when the std is 0."""
        if self.test_to_test_std <= 0:
            return self
        z = float(np.random.default_rng([int(seed), 7]).standard_normal())
        return dataclasses.replace(self, friction_factor=max(0.5, 1.0 + self.test_to_test_std * z))

    def vector(self) -> np.ndarray:
        """Flat float64 vector in :data:`VECTOR_FIELDS` order (kernel input)."""
        s = self.friction_scale
        values = dict(area_a=self.area, area_b=self.area,
                      static_friction=s * self.static_friction,
                      coulomb_friction=s * self.coulomb_friction,
                      viscous_friction=s * self.viscous_friction,
                      temp_ratio_sqrt=math.sqrt(self.reference_temperature / self.temperature))
        values.update(self.effect_values())
        return np.array([values[n] if n in values else getattr(self, n)
                         for n in VECTOR_FIELDS], dtype=np.float64)

    # --- file I/O ---------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = '<params>') -> 'PneumaticParams':
        """Read and validate the parameter-file form; every problem in one ParameterError."""
        if data.get('model', 'pneumatic_cylinder') != 'pneumatic_cylinder':
            raise ParameterError(f'{source}: model is {data.get("model")!r}, expected '
                                 "'pneumatic_cylinder'")
        r = Reader(data, source)
        d = cls()
        cfg_in = data.get('configuration') or {}
        orientation = cfg_in.get('orientation', d.configuration.orientation)
        if orientation not in ORIENTATIONS:
            r.errors.append(f'configuration.orientation: {orientation!r} is not one of '
                            f'{ORIENTATIONS}')
        cfg = Configuration(payload=r.get('configuration.payload', d.configuration.payload,
                                          lo=0.0), orientation=orientation)
        presets = data.get('presets') or {}
        clean: dict[str, dict[str, Any]] = {}
        if not isinstance(presets, dict):
            r.errors.append('presets: must map names to {payload, orientation}')
            presets = {}
        for name, pre in presets.items():
            if not isinstance(pre, dict) or set(pre) - {'payload', 'orientation'}:
                r.errors.append(f'presets.{name}: must be a mapping of payload and orientation')
                continue
            if pre.get('orientation', orientation) not in ORIENTATIONS:
                r.errors.append(f'presets.{name}.orientation: must be one of {ORIENTATIONS}')
                continue
            item: dict[str, Any] = {}
            if 'payload' in pre:   # preset names may hold dots ('vertical_5.8kg')
                sub = Reader(pre, f'presets.{name}')
                item['payload'] = sub.get('payload', lo=0.0)
                r.errors += [f'presets.{name}.{e}' for e in sub.errors]
            if 'orientation' in pre:
                item['orientation'] = pre['orientation']
            clean[name] = item
        kw: dict[str, Any] = dict(configuration=cfg, presets=clean,
                                  gravity=r.get('gravity', d.gravity, lo=0.0))
        positive = [
            ('bore', 'cylinder.bore'), ('stroke', 'cylinder.stroke'),
            ('dead_length_a', 'cylinder.dead_length_a'),
            ('dead_length_b', 'cylinder.dead_length_b'),
            ('end_stop_stiffness', 'cylinder.end_stop_stiffness'),
            ('carriage_mass', 'cylinder.carriage_mass'),
            ('heat_ratio', 'gas.heat_ratio'), ('gas_constant', 'gas.gas_constant'),
            ('temperature', 'gas.temperature'), ('atmosphere', 'gas.atmosphere'),
            ('supply_gauge', 'gas.supply_gauge'), ('pressure_floor', 'gas.pressure_floor'),
            ('command_range', 'valve.command_range'),
            ('max_conductance', 'valve.max_conductance'),
            ('reference_density', 'valve.reference_density'),
            ('reference_temperature', 'valve.reference_temperature'),
            ('stick_velocity', 'friction.stick_velocity'),
            ('vertical_scale', 'friction.vertical_scale'),
            ('encoder_resolution', 'sensors.encoder_resolution'),
        ]
        for key, path in positive:
            kw[key] = r.get(path, getattr(d, key), positive=True)
        nonneg = [
            ('end_stop_damping', 'cylinder.end_stop_damping'), ('underlap', 'valve.underlap'),
            ('static_friction', 'friction.static'), ('coulomb_friction', 'friction.coulomb'),
            ('viscous_friction', 'friction.viscous'),
            ('stribeck_velocity', 'friction.stribeck_velocity'),
            ('test_to_test_std', 'friction.test_to_test_std'),
            ('pressure_noise_std', 'sensors.pressure_noise_std'),
        ]
        for key, path in nonneg:
            kw[key] = r.get(path, getattr(d, key), lo=0.0)
        kw['critical_ratio'] = r.get('valve.critical_ratio', d.critical_ratio, lo=0.0, hi=0.99)
        kw['spool_bandwidth'] = r.get('valve.spool_bandwidth', d.spool_bandwidth, lo=0.0)
        kw['laminar_ratio'] = r.get('valve.laminar_ratio', d.laminar_ratio, lo=0.9, hi=0.99999)
        kw['initial_position'] = r.get('initial.position', d.initial_position)
        kw['substeps'] = int(r.get('simulation.substeps', d.substeps, lo=1, hi=1000))
        rng = (data.get('sensors') or {}).get('pressure_range', list(d.pressure_range))
        try:
            kw['pressure_range'] = (float(rng[0]), float(rng[1]))
        except (TypeError, ValueError, IndexError):
            r.errors.append('sensors.pressure_range: must be [low, high] in Pa abs')
        effects, errors = read_effects(data.get('effects'), MACHINE)
        r.errors.extend(errors)
        kw['effects'] = effects
        r.check()
        out = cls(**kw)
        if out.coulomb_friction > out.static_friction:
            raise ParameterError(f'{source}: friction.coulomb ({out.coulomb_friction} N) must '
                                 f'not exceed friction.static ({out.static_friction} N)')
        if abs(out.initial_position) > out.half_stroke:
            raise ParameterError(f'{source}: initial.position {out.initial_position} m is '
                                 f'outside the stroke +-{out.half_stroke} m')
        if out.laminar_ratio <= out.critical_ratio:
            raise ParameterError(f'{source}: valve.laminar_ratio must exceed '
                                 'valve.critical_ratio')
        return out

    def to_dict(self) -> dict[str, Any]:
        """The parameter-file form (what :meth:`from_dict` reads)."""
        return {
            'model': 'pneumatic_cylinder',
            'configuration': dataclasses.asdict(self.configuration),
            'presets': self.presets,
            'gravity': self.gravity,
            'cylinder': {'bore': self.bore, 'stroke': self.stroke,
                         'dead_length_a': self.dead_length_a,
                         'dead_length_b': self.dead_length_b,
                         'end_stop_stiffness': self.end_stop_stiffness,
                         'end_stop_damping': self.end_stop_damping,
                         'carriage_mass': self.carriage_mass},
            'gas': {'heat_ratio': self.heat_ratio, 'gas_constant': self.gas_constant,
                    'temperature': self.temperature, 'atmosphere': self.atmosphere,
                    'supply_gauge': self.supply_gauge, 'pressure_floor': self.pressure_floor},
            'valve': {'command_range': self.command_range,
                      'max_conductance': self.max_conductance, 'underlap': self.underlap,
                      'critical_ratio': self.critical_ratio,
                      'reference_density': self.reference_density,
                      'reference_temperature': self.reference_temperature,
                      'laminar_ratio': self.laminar_ratio,
                      'spool_bandwidth': self.spool_bandwidth},
            'friction': {'static': self.static_friction, 'coulomb': self.coulomb_friction,
                         'viscous': self.viscous_friction,
                         'stick_velocity': self.stick_velocity,
                         'stribeck_velocity': self.stribeck_velocity,
                         'vertical_scale': self.vertical_scale,
                         'test_to_test_std': self.test_to_test_std},
            'sensors': {'encoder_resolution': self.encoder_resolution,
                        'pressure_noise_std': self.pressure_noise_std,
                        'pressure_range': list(self.pressure_range)},
            'initial': {'position': self.initial_position},
            'simulation': {'substeps': self.substeps},
            **({'effects': self.active_effects} if self.active_effects else {}),
        }


def load_pneumatic_params(path: str | Path | None = None,
                          preset: str | None = None) -> PneumaticParams:
    """Load a pneumatic cylinder parameter file (the packaged one when ``path`` is None),
    optionally in a configuration preset."""
    path = PACKAGED_FILE if path is None else Path(path)
    params = PneumaticParams.from_dict(load_yaml(path), source=str(path))
    return params.with_preset(preset) if preset else params


__all__ = ['PneumaticParams', 'Configuration', 'ORIENTATIONS', 'VECTOR_FIELDS', 'INDEX',
           'EFFECT_FIELDS',
           'load_pneumatic_params']
