"""Controller family ``p`` of the test cylinder (a test fixture, not a law from the
literature): proportional position feedback with velocity feed-forward,

    u = clip(kv v_ref + kp (x_ref - x), -output_limit, output_limit)

``kv`` (s/m) is the inverse of the rod speed at full valve opening, so the feed-forward opens
the valve as far as the reference moves; ``kp`` (1/m) closes the loop on the encoder. The
rod speed is nearly proportional to the opening (the cylinder integrates the valve flow), so
this is a type-1 loop: it holds a position with a closed valve and no integrator.

The family follows the controller protocol of :mod:`hydro_controllers.base` and is the
object the ``hydro.controller_families`` entry point ``test_cylinder.p`` names (:data:`P`).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hydro_msgs_py.domain import Measurement, Reference
from hydro_msgs_py.plugins import ControllerFamily

P = ControllerFamily(
    machine='test_cylinder', family='p',
    make='hydro_test_machine.controllers:make',
    load_config='hydro_test_machine.controllers:load_config',
    params_file='hydro_test_machine:params/p.yaml',
    description='proportional position feedback with velocity feed-forward (test fixture)')

SECTIONS = ('family', 'machine', 'gains')
# gain -> (default or None if required, lower bound, strict, unit)
GAINS: dict[str, tuple[float | None, float, bool, str]] = {
    'kp': (None, 0.0, False, '1/m'),
    'kv': (None, 0.0, False, 's/m'),
    'output_limit': (1.0, 0.0, True, '1'),
}


def _gains(section: Any, errors: list[str]) -> dict[str, float]:
    if section is None:
        section = {}
    if not isinstance(section, dict):
        errors.append('gains: must be a mapping')
        return {}
    out: dict[str, float] = {}
    for key in sorted(set(section) - set(GAINS)):
        errors.append(f'gains.{key}: unknown (known: {", ".join(GAINS)})')
    for key, (default, lo, strict, _unit) in GAINS.items():
        if key not in section:
            if default is None:
                errors.append(f'gains.{key}: missing')
            else:
                out[key] = default
            continue
        raw = section[key]
        try:
            if isinstance(raw, bool):
                raise TypeError
            x = float(raw)
        except (TypeError, ValueError):
            errors.append(f'gains.{key}: {raw!r} is not a number')
            continue
        if not math.isfinite(x):
            errors.append(f'gains.{key}: {raw!r} is not finite')
        elif x < lo or (strict and x == lo):
            errors.append(f'gains.{key}: {x:g} must be {">" if strict else ">="} {lo:g}')
        else:
            out[key] = x
    return out


def load_config(family: str, path: str | Path, overrides: dict[str, Any] | None = None
                ) -> dict[str, Any]:
    """The validated configuration of a parameter file of family ``p`` (``overrides``, a
    nested mapping, merged over it): ``family``, ``machine``, ``source``, ``gains``; every
    problem of the file in one ``ValueError``."""
    from hydro_controllers.registry import read_controller_file
    path = Path(path)
    data, errors = read_controller_file(path, family, P.machine, SECTIONS, overrides)
    if family != P.family:
        errors.append(f'family: {family!r} is not a family of this module (p)')
    gains = _gains(data.get('gains'), errors)
    if errors:
        raise ValueError(f'{path}: ' + '; '.join(errors))
    return {'family': family, 'machine': P.machine, 'source': str(path), 'gains': gains}


class PositionController:
    """u = clip(kv v_ref + kp (x_ref - x)); stateless apart from what it reports."""

    family = 'p'

    def __init__(self, kp: float, kv: float, output_limit: float = 1.0,
                 control_period: float = 5e-3):
        self.kp, self.kv, self.limit = float(kp), float(kv), float(output_limit)
        self.control_period = float(control_period)
        self.reset()

    def reset(self) -> None:
        self._error = 0.0
        self._feedforward = 0.0

    def update(self, t: float, meas: Measurement, ref: Reference) -> list[float]:
        self._error = e = ref.position[0] - meas.position[0]
        self._feedforward = ff = self.kv * ref.velocity[0]
        u = ff + self.kp * e
        lim = self.limit
        return [lim if u > lim else -lim if u < -lim else u]

    def diagnostics(self) -> dict[str, float]:
        return {'error': self._error, 'feedforward': self._feedforward}


def make(config: dict[str, Any], control_period: float) -> PositionController:
    """The controller of a configuration of :func:`load_config`."""
    g = config['gains']
    return PositionController(g['kp'], g['kv'], g.get('output_limit', 1.0), control_period)


__all__ = ['P', 'PositionController', 'load_config', 'make']
