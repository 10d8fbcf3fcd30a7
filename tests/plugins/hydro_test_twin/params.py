"""Parameters of the twin (a test fixture, not a model from the literature): one test
cylinder parameter set per side (:mod:`hydro_test_machine.params`).

The file (``params/test_twin.yaml``) has ``machine: test_twin`` and the sections ``left`` and
``right``: each the cylinder's packaged file with the side's entries over it, read and checked
by the cylinder's reader (every problem named, prefixed by its side). A preset is one of the
cylinder file's presets and applies to both sides.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydro_plants.paramfile import ParameterError, load_yaml

from hydro_test_machine import params as cylinder

MACHINE = 'test_twin'
SIDES = ('left', 'right')
PACKAGED_FILE = Path(__file__).resolve().parent / 'params' / 'test_twin.yaml'


@dataclass(frozen=True)
class TwinParams:
    """The two sides' :class:`~hydro_test_machine.params.CylinderParams`."""

    left: cylinder.CylinderParams
    right: cylinder.CylinderParams
    source: str = '<params>'

    @property
    def sides(self) -> tuple[cylinder.CylinderParams, cylinder.CylinderParams]:
        return self.left, self.right


def from_dict(data: Any, source: str = '<params>', preset: str | None = None) -> TwinParams:
    """A parameter set from a file's mapping; every problem in one :class:`ParameterError`."""
    errors: list[str] = []
    if not isinstance(data, dict):
        raise ParameterError(f'{source}: must be a mapping with sections left and right')
    for key in sorted(set(data) - {'machine', *SIDES}):
        errors.append(f'{key}: unknown section (known: machine, left, right)')
    if data.get('machine', MACHINE) != MACHINE:
        errors.append(f'machine: the file is for {data["machine"]!r}, not {MACHINE!r}')
    base = load_yaml(cylinder.PACKAGED_FILE)
    sides: dict[str, cylinder.CylinderParams] = {}
    for side in SIDES:
        over = data.get(side) or {}
        if not isinstance(over, dict):
            errors.append(f'{side}: must map cylinder parameters to values')
            continue
        try:
            sides[side] = cylinder.from_dict({**base, **over}, f'{side}', preset)
        except ParameterError as exc:
            errors.append(str(exc))
    if errors:
        raise ParameterError(f'{source}: ' + '; '.join(errors))
    return TwinParams(sides['left'], sides['right'], source)


def load_params(path: str | Path | None = None, preset: str | None = None) -> TwinParams:
    """The parameter set of a file (None: the packaged ``params/test_twin.yaml``)."""
    p = Path(path) if path else PACKAGED_FILE
    return from_dict(load_yaml(p), str(p), preset or None)


__all__ = ['MACHINE', 'PACKAGED_FILE', 'SIDES', 'TwinParams', 'from_dict', 'load_params']
