"""Sliding-mode position tracking of the pneumatic cylinder: SMCL and SMCN of seed 001.

Ning & Bone, "Experimental comparison of position tracking control algorithms for pneumatic
cylinder actuators", IEEE/ASME Trans. Mechatronics (seed 001), Sect. IV; equation numbers are
the paper's (labels of docs/models/pneumatic_cylinder.md in brackets). Both laws share the
sliding surface

    S = (y'' - y_d'') + 2 lambda (y' - y_d') + lambda^2 (y - y_d)          (9)  [B12]

and the switching term u_s = -ks sat(S / phi) (11) [B14], u = u_eq + u_s (12), clipped to the
valve's +-2.5 V. They differ in the equivalent control:

* ``smcl`` -- on the linearised third-order model y''' = -d2 y'' - d1 y' + n0 u (8) [B10]:
  u_eq = (y_d''' + d2 y'' + d1 y' - 2 lambda (y'' - y_d'') - lambda^2 (y' - y_d')) / n0
  (10) [B13], with the paper's n0 = 926.8, d1 = 405.8, d2 = 17.27 (5.8 kg);
* ``smcn`` -- on the nonlinear model (13)-(20) with F_l constant and friction viscous only
  (16)-(17): setting S' = 0 in (21) gives the force rate the valve must produce,
  U_hat = H + Cvf y'' + M (y_d''' - 2 lambda (y'' - y_d'') - lambda^2 (y' - y_d')) (22) [B19],
  H = k pa Aa y' / (ya0 + y) + k pb Ab y' / (yb0 - y) (20) [B17], and u_eq solves
  U(u_eq, y, pa, pb) = U_hat, U = k R T fa(u, pa) / (ya0 + y) - k R T fb(u, pb) / (yb0 - y)
  (19) [B16], by linear interpolation in a lookup table of the valve flow functions built
  offline (:class:`hydro_plants.pneumatic_cylinder.valve.ValveTable`) from the controller's
  own nominal parameter file (5.8 kg, horizontal), never the plant's true parameters; as on
  the rig, whose table came from valve functions fitted to experiments (the paper's ref. [8]),
  the table is built from the valve constants an emulated flow identification fits
  (``table.identification`` of the parameter file;
  :class:`hydro_plants.pneumatic_cylinder.valve.FlowIdentification`).

Velocity and acceleration come from backward differences of the encoder position, as on the
rig (Sect. II): y'_k = (y_k - y_k-1) / h, y''_k = (y'_k - y'_k-1) / h. Both laws were tuned for
the nominal payload and horizontal motion (lambda = 70 1/s, ks = 0.7 V, phi = 4 m/s^2) and are
not retuned for other payloads or the vertical orientation (Sect. V-A). The per-step path is
plain floats and ``math`` except the table's two small vector interpolations.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydro_msgs_py.domain import Measurement, Reference
from hydro_controllers.base import PeriodClock, sat

FAMILIES = ('smcl', 'smcn')
MACHINE = 'pneumatic_cylinder'


class BackwardDifference:
    """Velocity and acceleration of a sampled position by first and second backward
    differences (seed 001 Sect. II). Starts at rest: before two samples the missing
    differences are 0.

    Parameters
    ----------
    period:
        s, nominal sampling period (used when time stamps are missing or jump).
    """

    def __init__(self, period: float) -> None:
        self.clock = PeriodClock(period)
        self.reset()

    def reset(self) -> None:
        self.clock.reset()
        self.y: float | None = None
        self.v = 0.0
        self.a = 0.0

    def update(self, t: float, y: float) -> tuple[float, float]:
        """(y', y'') at time ``t`` from the new sample ``y``."""
        h = self.clock.step(t)
        if self.y is None:
            self.y = y
            return 0.0, 0.0
        v = (y - self.y) / h
        self.a = (v - self.v) / h
        self.v = v
        self.y = y
        return self.v, self.a


@dataclass(frozen=True)
class SmcGains:
    """Gains shared by SMCL and SMCN (seed 001 Sect. V-A, tuned manually)."""

    lam: float     # 1/s, lambda of (9)
    ks: float      # V, switching gain of (11)
    phi: float     # m/s^2, boundary layer of (11)


class _PneumaticSmc:
    """Shared parts: the surface (9), the switching term (11), the sum (12) and the clip."""

    family = ''

    def __init__(self, gains: SmcGains, control_period: float, command_limit: float = 2.5):
        self.gains = gains
        self.control_period = float(control_period)
        self.command_limit = float(command_limit)
        self.diff = BackwardDifference(control_period)
        self._diag: dict[str, float] = {}

    def reset(self) -> None:
        self.diff.reset()
        self._diag = {}

    def equivalent_control(self, y: float, v: float, a: float, meas: Measurement,
                           yd: float, vd: float, ad: float, jd: float) -> float:
        raise NotImplementedError

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        y = meas.position[0]
        v, a = self.diff.update(t, y)
        yd, vd, ad, jd = ref.position[0], ref.velocity[0], ref.acceleration[0], ref.jerk[0]
        g = self.gains
        s = (a - ad) + 2.0 * g.lam * (v - vd) + g.lam * g.lam * (y - yd)   # (9)
        u_eq = self.equivalent_control(y, v, a, meas, yd, vd, ad, jd)
        u_s = -g.ks * sat(s / g.phi)                                         # (11)
        u = u_eq + u_s                                                       # (12)
        lim = self.command_limit
        u_out = -lim if u < -lim else (lim if u > lim else u)
        self._diag = {'s': s, 'u_eq': u_eq, 'u_s': u_s, 'velocity': v, 'acceleration': a}
        return [u_out]

    def diagnostics(self) -> dict[str, float]:
        return dict(self._diag)


class LinearModelSmc(_PneumaticSmc):
    """SMCL: equivalent control (10) on the linearised model (8).

    Parameters
    ----------
    gains:
        lambda, ks, phi.
    n0, d1, d2:
        Coefficients of (8): m/(s^3 V), 1/s^2, 1/s.
    control_period:
        s.
    command_limit:
        V, |u| clip.
    """

    family = 'smcl'

    def __init__(self, gains: SmcGains, n0: float, d1: float, d2: float,
                 control_period: float = 2e-3, command_limit: float = 2.5):
        super().__init__(gains, control_period, command_limit)
        if not n0 > 0:
            raise ValueError(f'smcl: n0 must be > 0, got {n0}')
        self.n0, self.d1, self.d2 = float(n0), float(d1), float(d2)

    def equivalent_control(self, y, v, a, meas, yd, vd, ad, jd) -> float:
        lam = self.gains.lam
        return (jd + self.d2 * a + self.d1 * v - 2.0 * lam * (a - ad)
                - lam * lam * (v - vd)) / self.n0                             # (10)


_TABLES: dict[tuple, Any] = {}


class NominalPneumaticModel:
    """The model terms SMCN uses, on its nominal parameters: M, Cvf, areas, ya0, yb0, k R T
    and the offline valve table of (1)-(2).

    Parameters
    ----------
    params:
        A :class:`hydro_plants.pneumatic_cylinder.PneumaticParams` (the nominal set).
    command_points, pressure_points:
        Size of the valve table grid.
    valve:
        The valve constants the table is built from: ``params.valve()`` when None (an exact
        table of the nominal valve), else e.g. the constants a flow identification fitted
        (:class:`hydro_plants.pneumatic_cylinder.valve.FlowIdentification`), as the paper's
        table was built from functions fitted to experiments (its ref. [8]).
    """

    def __init__(self, params: Any, command_points: int = 101, pressure_points: int = 121,
                 valve: Any = None):
        from hydro_plants.pneumatic_cylinder.valve import ValveTable
        self.params = params
        self.valve = params.valve() if valve is None else valve
        self.mass = params.moving_mass
        self.viscous = params.viscous_friction * params.friction_scale
        self.area_a = self.area_b = params.area
        self.length_a = params.length_a
        self.length_b = params.length_b
        self.min_length_a = 0.1 * params.dead_length_a
        self.min_length_b = 0.1 * params.dead_length_b
        self.heat_ratio = params.heat_ratio
        self.krt = params.krt
        key = (self.valve, int(command_points), int(pressure_points))
        if key not in _TABLES:    # offline and deterministic: built once per process
            _TABLES[key] = ValveTable.from_valve(self.valve, command_points, pressure_points)
        self.table = _TABLES[key]

    def lengths(self, y: float) -> tuple[float, float]:
        """(ya0 + y, yb0 - y), floored as in the plant kernel."""
        la = self.length_a + y
        lb = self.length_b - y
        return max(la, self.min_length_a), max(lb, self.min_length_b)

    def h_term(self, y: float, v: float, pa: float, pb: float) -> float:
        """H(y, y', pa, pb) of (20), N/s."""
        la, lb = self.lengths(y)
        k = self.heat_ratio
        return k * pa * self.area_a * v / la + k * pb * self.area_b * v / lb

    def u_term(self, u: float, y: float, pa: float, pb: float) -> float:
        """U(u, y, pa, pb) of (19) from the table, N/s."""
        la, lb = self.lengths(y)
        fa, fb = self.table.flows(u, pa, pb)
        return self.krt * fa / la - self.krt * fb / lb

    def solve(self, target: float, y: float, pa: float, pb: float) -> float:
        """u with U(u, y, pa, pb) = target, by the table (Sect. IV-B)."""
        la, lb = self.lengths(y)
        return self.table.solve_command(target, pa, pb, la, lb, self.krt)


class NonlinearModelSmc(_PneumaticSmc):
    """SMCN: equivalent control from (22) and the inverted valve table.

    Parameters
    ----------
    gains:
        lambda, ks, phi.
    model:
        :class:`NominalPneumaticModel`.
    control_period:
        s.
    command_limit:
        V, |u| clip.
    """

    family = 'smcn'

    def __init__(self, gains: SmcGains, model: NominalPneumaticModel,
                 control_period: float = 2e-3, command_limit: float = 2.5):
        super().__init__(gains, control_period, command_limit)
        self.model = model

    def equivalent_control(self, y, v, a, meas, yd, vd, ad, jd) -> float:
        lam = self.gains.lam
        m = self.model
        pa = meas.pressures['chamber_a']
        pb = meas.pressures['chamber_b']
        u_hat = (m.h_term(y, v, pa, pb) + m.viscous * a
                 + m.mass * (jd - 2.0 * lam * (a - ad) - lam * lam * (v - vd)))   # (22)
        self._u_hat = u_hat
        return m.solve(u_hat, y, pa, pb)

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        out = super().update(t, meas, ref)
        self._diag['u_hat'] = self._u_hat
        return out


# --- parameter files -------------------------------------------------------------------------

SECTIONS = ('family', 'machine', 'gains', 'linear_model', 'nominal_model', 'table', 'limits')
_GAIN_KEYS = ('lam', 'ks', 'phi')
_LINEAR_KEYS = ('n0', 'd1', 'd2')
_IDENT_KEYS = ('command_step', 'pressure_levels', 'flow_gain_error', 'flow_noise_std', 'seed')


def _number(section: dict, key: str, where: str, errors: list[str], positive: bool = True,
            default: float | None = None) -> float:
    if key not in section:
        if default is not None:
            return float(default)
        errors.append(f'{where}.{key}: missing')
        return math.nan
    value = section[key]
    if isinstance(value, bool):
        errors.append(f'{where}.{key}: {value!r} is not a number')
        return math.nan
    try:
        x = float(value)
    except (TypeError, ValueError):
        errors.append(f'{where}.{key}: {value!r} is not a number')
        return math.nan
    if not math.isfinite(x):
        errors.append(f'{where}.{key}: {value!r} is not finite')
    elif positive and x <= 0:
        errors.append(f'{where}.{key}: {x} must be > 0')
    elif not positive and x < 0:
        errors.append(f'{where}.{key}: {x} must be >= 0')
    return x


def _integer(x: float, default: int) -> int:
    return int(x) if math.isfinite(x) else default


def _mapping(data: dict, name: str, keys: tuple[str, ...], errors: list[str],
             where: str | None = None) -> dict:
    where = name if where is None else where
    section = data.get(name) or {}
    if not isinstance(section, dict):
        errors.append(f'{where}: must be a mapping')
        return {}
    for key in sorted(set(section) - set(keys)):
        errors.append(f'{where}.{key}: unknown (known: {", ".join(keys)})')
    return section


def load_config(family: str, path: Path, overrides: dict[str, Any] | None = None) -> dict:
    """Read and validate a pneumatic controller parameter file (every problem in one
    ValueError). Returns ``family``, ``machine``, ``source``, ``gains``, ``limits`` and, per
    family, ``linear_model`` (smcl) or ``nominal_model`` + ``table`` (smcn)."""
    from hydro_controllers.registry import read_controller_file
    if family not in FAMILIES:
        raise ValueError(f'unknown controller family {family!r}; known families for '
                         f'{MACHINE}: {", ".join(FAMILIES)}')
    data, errors = read_controller_file(path, family, MACHINE, SECTIONS, overrides)
    g = _mapping(data, 'gains', _GAIN_KEYS, errors)
    cfg: dict[str, Any] = {'family': family, 'machine': MACHINE, 'source': str(path),
                           'gains': {k: _number(g, k, 'gains', errors) for k in _GAIN_KEYS}}
    lim = _mapping(data, 'limits', ('command_limit',), errors)
    cfg['limits'] = {'command_limit': _number(lim, 'command_limit', 'limits', errors,
                                              default=2.5)}
    if family == 'smcl':
        lm = _mapping(data, 'linear_model', _LINEAR_KEYS, errors)
        cfg['linear_model'] = {'n0': _number(lm, 'n0', 'linear_model', errors),
                               'd1': _number(lm, 'd1', 'linear_model', errors, positive=False),
                               'd2': _number(lm, 'd2', 'linear_model', errors, positive=False)}
        for key in ('nominal_model', 'table'):
            if data.get(key):
                errors.append(f'{key}: not used by the smcl family')
    else:
        nm = _mapping(data, 'nominal_model', ('params_file', 'preset'), errors)
        pf = nm.get('params_file')
        resolved = None
        if pf is not None:
            p = Path(str(pf))
            resolved = p if p.is_absolute() else path.parent / p
            if not resolved.is_file():
                errors.append(f'nominal_model.params_file: {resolved} does not exist')
        preset = nm.get('preset')
        if preset is not None and not isinstance(preset, str):
            errors.append('nominal_model.preset: must be a preset name or null')
        cfg['nominal_model'] = {'params_file': resolved, 'preset': preset}
        tb = _mapping(data, 'table', ('command_points', 'pressure_points', 'identification'),
                      errors)
        cfg['table'] = {}
        for key, default in (('command_points', 101), ('pressure_points', 121)):
            n = _number(tb, key, 'table', errors, default=default)
            if math.isfinite(n) and n < 3:
                errors.append(f'table.{key}: {n} must be >= 3')
            cfg['table'][key] = int(n) if math.isfinite(n) else default
        cfg['identification'] = None
        if tb.get('identification') is not None:
            where = 'table.identification'
            ident = _mapping(tb, 'identification', _IDENT_KEYS, errors, where)
            cfg['identification'] = {
                'command_step': _number(ident, 'command_step', where, errors, default=0.25),
                'pressure_levels': _integer(_number(ident, 'pressure_levels', where, errors,
                                                    default=7), 7),
                'flow_gain_error': _number(ident, 'flow_gain_error', where, errors,
                                           positive=False, default=0.0),
                'flow_noise_std': _number(ident, 'flow_noise_std', where, errors,
                                          positive=False, default=0.0),
                'seed': _integer(_number(ident, 'seed', where, errors, positive=False,
                                         default=0), 0)}
        if data.get('linear_model'):
            errors.append('linear_model: not used by the smcn family')
    if errors:
        raise ValueError(f'{path}: ' + '; '.join(errors))
    return cfg


def make(cfg: dict, control_period: float) -> _PneumaticSmc:
    """The controller of a validated config (see :func:`load_config`)."""
    gains = SmcGains(**cfg['gains'])
    limit = cfg['limits']['command_limit']
    if cfg['family'] == 'smcl':
        lm = cfg['linear_model']
        return LinearModelSmc(gains, lm['n0'], lm['d1'], lm['d2'], control_period, limit)
    nm = cfg['nominal_model']
    try:
        params = _nominal_params(nm['params_file'], nm['preset'])
    except ValueError as exc:
        raise ValueError(f'{cfg["source"]}: nominal_model: {exc}') from None
    valve = None
    if cfg.get('identification'):
        valve = fitted_valve(params.valve(), tuple(sorted(cfg['identification'].items())))
    model = NominalPneumaticModel(params, **cfg['table'], valve=valve)
    return NonlinearModelSmc(gains, model, control_period, limit)


_FITTED: dict[tuple, Any] = {}
_NOMINAL: dict[tuple, Any] = {}


def _nominal_params(params_file: Path | None, preset: str | None) -> Any:
    """The nominal plant parameters of an SMCN file, read once per file version and preset
    (a table reproduction makes a controller per run)."""
    from hydro_plants.pneumatic_cylinder.params import PACKAGED_FILE, load_pneumatic_params
    path = Path(params_file) if params_file is not None else PACKAGED_FILE
    try:
        stamp = path.stat().st_mtime_ns
    except OSError:
        stamp = None
    key = (str(path), stamp, preset)
    if key not in _NOMINAL:
        _NOMINAL[key] = load_pneumatic_params(params_file, preset=preset)
    return _NOMINAL[key]


def fitted_valve(valve: Any, identification: tuple) -> Any:
    """The valve constants the flow identification ``identification`` (sorted (key, value)
    pairs of :class:`~hydro_plants.pneumatic_cylinder.valve.FlowIdentification`) fits to
    ``valve``; deterministic, so remembered per process."""
    from hydro_plants.pneumatic_cylinder.valve import FlowIdentification
    key = (valve, identification)
    if key not in _FITTED:
        _FITTED[key] = FlowIdentification(**dict(identification)).fit(valve)
    return _FITTED[key]


__all__ = ['BackwardDifference', 'SmcGains', 'LinearModelSmc', 'NonlinearModelSmc',
           'NominalPneumaticModel', 'FAMILIES', 'load_config', 'make']
