"""Parameter set of the hydraulic pressure-coupling drive and its flat vector for the kernels.

Ahn, Ho & Do, "Investigation of speed control of a pressure coupling energy saving hydraulic
system", FPM 2011 (seed 003); values, sources and the reasons for every assumption in
docs/models/pressure_coupling_drive.md. :class:`DriveParams` holds the physical parameters in
SI units (pressures gauge, Pa; displacements m^3/rad; speeds rad/s).

Displacement: the bench's units are "55 cc/rev" (Sect. 4.1) while the paper's nominal model
writes "Dmax = 55 cc/rad" and Ksv = 55e-6/3.4 m^3/(rad V), a factor 2 pi apart. The bench
figure is taken: Dmax = 55 cm^3/rev = 8.7535e-6 m^3/rad, and the DCM gain is read as "full
displacement at 3.4 V", Ksv = Dmax / 3.4 V = 2.5746e-6 m^3/(rad V) (the nominal model's
value divided by 2 pi), so that the normalised gain Kb = Ksv / Dmax = 1/3.4 per volt keeps the
paper's full-stroke voltage whichever unit reading is right.

Every parameter is declared once, in :data:`SPEC` (:mod:`hydro_plants.paramspec`): name, file
path, unit, default, bounds, source tag, identifiable or not, re-calibration group. The
kernel vector's order (:data:`VECTOR_FIELDS`, :data:`INDEX`, the kernels' index constants),
reading and writing the parameter file with per-field errors (:meth:`DriveParams.from_dict`,
:meth:`DriveParams.to_dict`) derive from it. Derived vector entry: the pump's delivery
``pump_flow`` = eta_v1 D1 n1 (:meth:`DriveParams.vector`).

Tags: [S] stated in the paper, [A] assumed (the reason in the description).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydro_plants.effects import EffectsMixin
from hydro_plants.paramfile import load_yaml
from hydro_plants.paramspec import (ANY, NONNEGATIVE, POSITIVE, Bounds, Parameter,
                                    ParameterSpec, between, effect_entries, raise_errors)
from hydro_plants.pressure_coupling_drive.effects import EFFECTS as _EFFECTS

MACHINE = 'pressure_coupling_drive'
PACKAGED_FILE = Path(__file__).with_name('pressure_coupling_drive.yaml')

#: 55 cm^3/rev in m^3/rad, the displacement of P1 and PM2 on the bench (Sect. 4.1) [S]
DISPLACEMENT_55CC = 55e-6 / (2.0 * math.pi)
#: rad/s of 1 rpm (docstrings give rpm for orientation; everything inside is rad/s)
RPM = 2.0 * math.pi / 60.0
_BAR = 1e5

# The parameters, declared once: the kernel vector is the entries with vector=True in this
# order; equation numbers are the paper's.
_VECTOR_ENTRIES = (
    # --- secondary unit PM2, eqs. (1)-(6) ---
    Parameter('max_displacement', 'secondary_unit.max_displacement', 'm^3/rad',
              DISPLACEMENT_55CC, POSITIVE,
              'Dmax of eqs. (1)-(2): 55 cm^3/rev [S bench, Sect. 4.1]; the nominal model\'s '
              '"55 cc/rad" is read as a unit slip'),
    Parameter('leakage', 'secondary_unit.leakage', 'm^3/(s Pa)', 1.5e-12, NONNEGATIVE,
              'Cs of Qloss = Cs dp in eqs. (3), (5), always drawn from the HP line [A: '
              'eta_v ~ 0.95 near the nominal point; the paper measures the losses but gives '
              'no numbers]', search=(0.3, 3.0), identifiable=True, group='losses'),
    Parameter('loss_torque', 'secondary_unit.loss_torque', 'N m', 2.0, NONNEGATIVE,
              'T0 of Tloss = T0 + Cv |w| + Cf |Ti| in eqs. (4), (6) [A]', search=(0.5, 2.0),
              identifiable=True, group='losses'),
    Parameter('loss_viscous', 'secondary_unit.loss_viscous', 'N m s/rad', 0.02, NONNEGATIVE,
              'Cv of Tloss [A]', search=(0.5, 2.0), identifiable=True,
              group='losses'),
    Parameter('loss_torque_ratio', 'secondary_unit.loss_torque_ratio', '1', 0.03,
              between(0.0, 0.5),
              'Cf of Tloss, the load-proportional share [A: eta_hm ~ 0.9 near the nominal '
              'point]', search=(0.5, 2.0), identifiable=True, group='losses'),
    # --- displacement control mechanism, eq. (7), and its input dead-zone, eq. (14) ---
    Parameter('dcm_time_constant', 'dcm.time_constant', 's', 0.3, POSITIVE,
              'tau of eq. (7), the DCM reduced to first order [S nominal model]',
              search=(0.5, 2.0), identifiable=True, group='dcm'),
    Parameter('dcm_gain', 'dcm.gain', 'm^3/(rad V)', DISPLACEMENT_55CC / 3.4, POSITIVE,
              'Ksv of eq. (7) = Dmax / 3.4 V (full stroke at 3.4 V) [A: the nominal model\'s '
              '55e-6/3.4 with Dmax in m^3/rad]', search=(0.7, 1.4), identifiable=True,
              group='dcm'),
    Parameter('deadzone_positive', 'dcm.deadzone_positive', 'V', 0.3, NONNEGATIVE,
              'bp of eq. (14) [A: the paper bounds it only]', search=(0.5, 2.0),
              identifiable=True, group='dcm'),
    Parameter('deadzone_negative', 'dcm.deadzone_negative', 'V', -0.3,
              Bounds(hi=0.0),
              'bn of eq. (14), bn <= 0 [A]', search=(0.5, 2.0), identifiable=True,
              group='dcm'),
    Parameter('deadzone_slope', 'dcm.deadzone_slope', '1', 1.0, POSITIVE,
              'm of eq. (14) [A]; eq. (7) holds it only in the product Ksv m with the DCM '
              'gain, so a fit of both is rank-deficient (the output-error default fits Ksv)',
              identifiable=True, group='dcm'),
    Parameter('command_range', 'dcm.command_range', 'V', 10.0, POSITIVE,
              '|u| of the D/A output; commands beyond are clipped [A: a +-10 V output]'),
    # --- flywheel, eqs. (10)-(11) ---
    Parameter('inertia', 'flywheel.inertia', 'kg m^2', 2.5, POSITIVE,
              'J of eq. (11) [S]', search=(0.7, 1.4), identifiable=True),
    Parameter('coulomb', 'flywheel.coulomb', 'N m', 1.0, NONNEGATIVE,
              'Tc of eq. (10) [A]', search=(0.5, 2.0), identifiable=True,
              group='friction'),
    Parameter('static_friction', 'flywheel.static', 'N m', 1.5, NONNEGATIVE,
              'Ts of eq. (10), break-away level of the Stribeck curve [A]',
              search=(0.7, 3.0), identifiable=True, group='friction'),
    Parameter('stribeck_speed', 'flywheel.stribeck_speed', 'rad/s', 0.05, POSITIVE,
              'a of eq. (10) [A: the paper\'s 0.001-0.01 "m/s" is a linear speed]',
              identifiable=True, group='friction'),
    Parameter('viscous', 'flywheel.viscous', 'N m s/rad', 0.05, NONNEGATIVE,
              'C of eqs. (10), (12) [S nominal model]', search=(0.5, 2.0),
              identifiable=True, group='friction'),
    Parameter('smoothing_speed', 'flywheel.smoothing_speed', 'rad/s', 0.01, POSITIVE,
              'w_eps of the smooth signum tanh(w / w_eps) of every torque that opposes the '
              'motion (friction, losses, brake) [A: 0.1 rpm, a fifth of a]'),
    # --- HP accumulator, eqs. (8)-(9) ---
    Parameter('gas_volume', 'accumulator.gas_volume', 'm^3', 0.020, POSITIVE,
              'Vga0 of eq. (8), the gas volume at the precharge pressure: 20 L [S]',
              search=(0.7, 1.4), identifiable=True, group='accumulator'),
    Parameter('precharge', 'accumulator.precharge', 'Pa', 120.0 * _BAR, POSITIVE,
              'pga0 of eq. (8): 120 bar [S]'),
    Parameter('polytropic_exponent', 'accumulator.polytropic_exponent', '1', 1.4,
              between(1.0, 1.67),
              'n of eq. (8); the paper gives the range 1..1.4 [A: 1.4, adiabatic]',
              identifiable=True, group='accumulator'),
    Parameter('line_stiffness', 'accumulator.line_stiffness', 'Pa/m^3', 1.5e12, POSITIVE,
              'dp/dV of the HP line once the accumulator is empty (gas volume above Vga0): '
              'oil bulk modulus 1.5 GPa over 1 L of line [A: outside the paper\'s model]'),
    Parameter('relief_pressure', 'relief.pressure', 'Pa', 200.0 * _BAR, POSITIVE,
              'setting of the HP relief valve: 200 bar [S]'),
    Parameter('relief_conductance', 'relief.conductance', 'm^3/(s Pa)', 2.0e-7, POSITIVE,
              'slope of the relief characteristic above its setting: 0.1 bar override at '
              '2 L/s [A]'),
    # --- LP line and the charging pump P1 ---
    Parameter('low_pressure', 'lp_line.pressure', 'Pa', 5.0 * _BAR, NONNEGATIVE,
              'pr, held constant (the LP accumulator near PM2 keeps it) [A: 5 bar]'),
    Parameter('pump_flow', None, 'm^3/s', None, ANY,
              'q1 of eq. (9) with u1 = 1: eta_v1 D1 n1 (derived from the pump section)'),
    Parameter('pump_off_pressure', 'pump.off_pressure', 'Pa', 150.0 * _BAR, POSITIVE,
              'P1 runs until ps reaches this (Sect. 4.2): 150 bar [S]'),
    Parameter('pump_on_pressure', 'pump.on_pressure', 'Pa', 125.0 * _BAR, POSITIVE,
              'P1 stays off until ps falls to this (Sect. 4.2): 125 bar [S]'),
)
# file entries outside the kernel vector
_FILE_ENTRIES = (
    Parameter('pump_displacement', 'pump.displacement', 'm^3/rad', DISPLACEMENT_55CC,
              POSITIVE, 'D1 of P1: 55 cm^3/rev [S bench]', vector=False),
    Parameter('pump_speed', 'pump.speed', 'rad/s', 1450.0 * RPM, POSITIVE,
              'n1, the drive speed of P1: 1450 rpm, a 4-pole induction motor [A]',
              vector=False),
    Parameter('pump_efficiency', 'pump.volumetric_efficiency', '1', 0.95, between(0.0, 1.0),
              'eta_v1 of P1 [A]', vector=False),
    Parameter('adc_bits', 'sensors.adc_bits', '1', 12, between(0, 24),
              'resolution of the A/D board (Advantech PCI-1711, 12 bit) [S]; 0 = exact',
              vector=False, integer=True),
    Parameter('speed_range', 'sensors.speed_range', 'rad/s', 3000.0 * RPM, POSITIVE,
              'speed sensor span +-3000 rpm on the A/D [A]', vector=False),
    Parameter('torque_range', 'sensors.torque_range', 'N m', 200.0, POSITIVE,
              'torque sensor span +-200 N m [A]', vector=False),
    Parameter('pressure_range', 'sensors.pressure_range', 'Pa', 250.0 * _BAR, POSITIVE,
              'pressure transducer span 0..250 bar [A]', vector=False),
    Parameter('flow_range', 'sensors.flow_range', 'm^3/s', 2.0e-3, POSITIVE,
              'flow meter span +-120 L/min [A]', vector=False),
    Parameter('speed_noise_std', 'sensors.speed_noise_std', 'rad/s', 0.05, NONNEGATIVE,
              'white noise on the speed reading [A]', vector=False),
    Parameter('torque_noise_std', 'sensors.torque_noise_std', 'N m', 0.2, NONNEGATIVE,
              'white noise on the torque reading [A]', vector=False),
    Parameter('pressure_noise_std', 'sensors.pressure_noise_std', 'Pa', 0.2 * _BAR,
              NONNEGATIVE, 'white noise on the pressure readings [A]', vector=False),
    Parameter('flow_noise_std', 'sensors.flow_noise_std', 'm^3/s', 5.0e-6, NONNEGATIVE,
              'white noise on the flow reading [A]', vector=False),
    Parameter('initial_hp_pressure', 'initial.hp_pressure', 'Pa', 140.0 * _BAR, POSITIVE,
              'ps at reset: the nominal model\'s operating pressure [A]', vector=False),
    Parameter('initial_pump_on', 'initial.pump_on', '1', 0, between(0, 1),
              'P1 running at reset (1) or not (0) [A]', vector=False, integer=True),
    Parameter('substeps', 'simulation.substeps', '1', 8, between(1, 1000),
              'RK4 substeps per control period [A: 0.25 ms at 500 Hz, chosen from the '
              'stiffest rate, the smoothed torques at rest]', vector=False,
              integer=True),
)
# the effects catalogue's parameters follow the base entries (hydro_plants.effects): vector
# field '<effect>.<parameter>', file path effects.<effect>.<parameter>, neutral by default
SPEC = ParameterSpec(
    _VECTOR_ENTRIES + effect_entries(_EFFECTS) + _FILE_ENTRIES,
    layout=('model', 'secondary_unit', 'dcm', 'flywheel', 'accumulator', 'relief', 'lp_line',
            'pump', 'sensors', 'initial', 'simulation', 'effects'),
    other_keys=('model',))

VECTOR_FIELDS = SPEC.fields
EFFECT_FIELDS = SPEC.effect_fields
INDEX = SPEC.index
_D = SPEC.defaults
_ATTRIBUTES = tuple(p.name for p in SPEC if p.path is not None and p.effect is None)
_NEUTRAL = {p.field: p.neutral for e in _EFFECTS for p in e.parameters}


@dataclass
class DriveParams(EffectsMixin):
    """Physical parameters of the pressure-coupling drive (SI units, pressures gauge); units,
    bounds and sources in :data:`SPEC`; ``effects`` switches terms of the effects catalogue on
    (:mod:`hydro_plants.pressure_coupling_drive.effects`)."""

    EFFECTS_MACHINE = MACHINE

    max_displacement: float = _D['max_displacement']
    leakage: float = _D['leakage']
    loss_torque: float = _D['loss_torque']
    loss_viscous: float = _D['loss_viscous']
    loss_torque_ratio: float = _D['loss_torque_ratio']
    dcm_time_constant: float = _D['dcm_time_constant']
    dcm_gain: float = _D['dcm_gain']
    deadzone_positive: float = _D['deadzone_positive']
    deadzone_negative: float = _D['deadzone_negative']
    deadzone_slope: float = _D['deadzone_slope']
    command_range: float = _D['command_range']
    inertia: float = _D['inertia']
    coulomb: float = _D['coulomb']
    static_friction: float = _D['static_friction']
    stribeck_speed: float = _D['stribeck_speed']
    viscous: float = _D['viscous']
    smoothing_speed: float = _D['smoothing_speed']
    gas_volume: float = _D['gas_volume']
    precharge: float = _D['precharge']
    polytropic_exponent: float = _D['polytropic_exponent']
    line_stiffness: float = _D['line_stiffness']
    relief_pressure: float = _D['relief_pressure']
    relief_conductance: float = _D['relief_conductance']
    low_pressure: float = _D['low_pressure']
    pump_off_pressure: float = _D['pump_off_pressure']
    pump_on_pressure: float = _D['pump_on_pressure']
    pump_displacement: float = _D['pump_displacement']
    pump_speed: float = _D['pump_speed']
    pump_efficiency: float = _D['pump_efficiency']
    adc_bits: int = int(_D['adc_bits'])
    speed_range: float = _D['speed_range']
    torque_range: float = _D['torque_range']
    pressure_range: float = _D['pressure_range']
    flow_range: float = _D['flow_range']
    speed_noise_std: float = _D['speed_noise_std']
    torque_noise_std: float = _D['torque_noise_std']
    pressure_noise_std: float = _D['pressure_noise_std']
    flow_noise_std: float = _D['flow_noise_std']
    initial_hp_pressure: float = _D['initial_hp_pressure']
    initial_pump_on: int = int(_D['initial_pump_on'])
    substeps: int = int(_D['substeps'])
    # Effects switched on: {effect name: {parameter: value}} (hydro_plants.effects).
    effects: dict[str, dict[str, float]] = dataclasses.field(default_factory=dict)

    # --- derived ----------------------------------------------------------------------
    @property
    def pump_flow(self) -> float:
        """q1 of eq. (9) with the pump on, eta_v1 D1 n1, m^3/s (75.8 L/min nominal)."""
        return self.pump_efficiency * self.pump_displacement * self.pump_speed

    @property
    def displacement_gain(self) -> float:
        """Kb = Ksv / Dmax of the normalised eq. (7), tau beta' + beta = Kb w_dz, 1/V."""
        return self.dcm_gain / self.max_displacement

    def effect_values(self) -> dict[str, float]:
        """field -> value of every effect parameter (neutral unless switched on), from this
        machine's own catalogue."""
        values = dict(_NEUTRAL)
        for name, vals in self.effects.items():
            for key, v in vals.items():
                values[f'{name}.{key}'] = float(v)
        return values

    @property
    def active_effects(self) -> dict[str, dict[str, float]]:
        """The effects that are on (some size not neutral)."""
        lib = {e.name: e for e in _EFFECTS}
        return {n: {k: float(v) for k, v in vals.items()} for n, vals in self.effects.items()
                if n in lib and lib[n].is_on(vals)}

    def vector(self) -> np.ndarray:
        """Flat float64 vector in :data:`VECTOR_FIELDS` order (kernel input)."""
        values = {'pump_flow': self.pump_flow}
        values.update(self.effect_values())
        return np.array([values[n] if n in values else getattr(self, n)
                         for n in VECTOR_FIELDS], dtype=np.float64)

    # --- file I/O ---------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = '<params>') -> 'DriveParams':
        """Read and validate the parameter-file form (:data:`SPEC`); every problem in one
        ParameterError."""
        errors: list[str] = []
        if data.get('model', MACHINE) != MACHINE:
            errors.append(f'{source}: model is {data.get("model")!r}, expected {MACHINE!r}')
        values, spec_errors = SPEC.read(data, source)
        errors.extend(spec_errors)
        raise_errors(errors)
        out = cls(effects=SPEC.effects(values), **{n: values[n] for n in _ATTRIBUTES})
        errors = out.problems(source)
        raise_errors(errors)
        return out

    def problems(self, source: str = '<params>') -> list[str]:
        """What makes this set inconsistent (the relations between entries the bounds of
        single entries cannot say)."""
        out = []
        if self.deadzone_negative > 0.0 or self.deadzone_positive < 0.0:
            out.append(f'{source}: dcm: the dead-zone needs bn <= 0 <= bp')
        if self.coulomb > self.static_friction:
            out.append(f'{source}: flywheel.coulomb ({self.coulomb} N m) must not exceed '
                       f'flywheel.static ({self.static_friction} N m)')
        if not self.pump_on_pressure < self.pump_off_pressure:
            out.append(f'{source}: pump.on_pressure must be below pump.off_pressure')
        if not self.low_pressure < self.precharge < self.relief_pressure:
            out.append(f'{source}: lp_line.pressure < accumulator.precharge < '
                       'relief.pressure is required')
        if not self.low_pressure <= self.initial_hp_pressure <= self.relief_pressure:
            out.append(f'{source}: initial.hp_pressure must lie between lp_line.pressure '
                       'and relief.pressure')
        return out

    def to_dict(self) -> dict[str, Any]:
        """The parameter-file form (what :meth:`from_dict` reads)."""
        values: dict[str, Any] = {n: getattr(self, n) for n in _ATTRIBUTES}
        values.update(SPEC.effect_values(self.active_effects))
        return SPEC.write(values, {'model': MACHINE})


def load_drive_params(path: str | Path | None = None) -> DriveParams:
    """Load a pressure-coupling drive parameter file (the packaged one when ``path`` is
    None)."""
    path = PACKAGED_FILE if path is None else Path(path)
    return DriveParams.from_dict(load_yaml(path), source=str(path))


__all__ = ['DISPLACEMENT_55CC', 'DriveParams', 'EFFECT_FIELDS', 'INDEX', 'MACHINE',
           'PACKAGED_FILE', 'RPM', 'SPEC', 'VECTOR_FIELDS', 'load_drive_params']
