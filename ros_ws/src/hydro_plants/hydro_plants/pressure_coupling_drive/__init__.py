"""Hydraulic pressure-coupling drive: seed 003 (Ahn, Ho & Do 2011),
docs/models/pressure_coupling_drive.md.

A variable-displacement secondary unit (pump/motor PM2) on a high-pressure line with a gas
accumulator, charged by an on/off constant pump P1, driving (and braking) a flywheel. This
folder holds the physics: parameters (``params``), the batched numba kernels, the plain model
object and the sensors. The plant adapter, the plug-in and its entry point are not written
yet. The heavy modules are imported on first use.
"""
from __future__ import annotations

import importlib
from typing import Any

_LAZY = {'DriveParams': 'params', 'load_drive_params': 'params',
         'PressureCouplingDrive': 'model'}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f'{__name__}.{_LAZY[name]}'), name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')


__all__ = ['DriveParams', 'PressureCouplingDrive', 'load_drive_params']
