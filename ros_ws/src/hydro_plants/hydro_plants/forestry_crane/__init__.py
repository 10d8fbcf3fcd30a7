"""Forestry crane inner boom: seed 000 (La Hera & Ortiz Morales 2015),
docs/models/forestry_crane.md.

The machine's plant-side plug-in (:mod:`hydro_plants.forestry_crane.plugin`, registered as
entry point ``forestry_crane`` of ``hydro.machines``): parameters (``params``), kernels, model,
effects catalogue, sensors and the plant adapter. The heavy modules are imported on first use,
so that the registry can read the plug-in's interface cheaply.
"""
from __future__ import annotations

import importlib
from typing import Any

_LAZY = {'CraneParams': 'params', 'load_crane_params': 'params', 'ForestryCrane': 'model'}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f'{__name__}.{_LAZY[name]}'), name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


__all__ = ['CraneParams', 'ForestryCrane', 'load_crane_params']
