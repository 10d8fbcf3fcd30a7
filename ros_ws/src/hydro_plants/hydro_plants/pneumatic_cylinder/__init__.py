"""Pneumatic rodless cylinder servo: seed 001 (Ning & Bone 2007),
docs/models/pneumatic_cylinder.md.

The machine's plant-side plug-in (:mod:`hydro_plants.pneumatic_cylinder.plugin`, registered as
entry point ``pneumatic_cylinder`` of ``hydro.machines``): parameters, kernels, model, valve
command chain, effects catalogue, sensors and the plant adapter. The heavy modules are
imported on first use, so that the registry can read the plug-in's interface cheaply.
"""
from __future__ import annotations

import importlib
from typing import Any

_LAZY = {'PneumaticParams': 'params', 'load_pneumatic_params': 'params',
         'PneumaticCylinder': 'model', 'linearised_coefficients': 'model'}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f'{__name__}.{_LAZY[name]}'), name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


__all__ = ['PneumaticParams', 'PneumaticCylinder', 'load_pneumatic_params',
           'linearised_coefficients']
