"""External loads: joint torque (N m) as a function of time and state, added to the model.

A load spec is a dict (from a parameter file or a command line ``kind:key=value,...``):

* ``{'kind': 'none'}``
* ``{'kind': 'constant', 'torque': T}``
* ``{'kind': 'step', 'torque': T, 'start': t0, 'stop': t1}`` (stop optional)
* ``{'kind': 'sine', 'amplitude': A, 'frequency': f, 'offset': 0}``
* ``{'kind': 'damper', 'coefficient': c}``: -c q' (a state-dependent load)

Positive torque acts in the direction of positive joint angle (lifting for the crane).
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

LoadFunction = Callable[[float, np.ndarray], np.ndarray]

_KEYS = {'none': set(), 'constant': {'torque'}, 'step': {'torque', 'start', 'stop'},
         'sine': {'amplitude', 'frequency', 'offset'}, 'damper': {'coefficient'}}


def parse_load(text: str) -> dict[str, Any]:
    """``'step:torque=-2000,start=3'`` -> ``{'kind': 'step', 'torque': -2000.0, 'start': 3.0}``."""
    text = text.strip()
    if not text:
        return {'kind': 'none'}
    kind, _, rest = text.partition(':')
    spec: dict[str, Any] = {'kind': kind.strip()}
    for item in filter(None, (s.strip() for s in rest.split(','))):
        key, eq, value = item.partition('=')
        if not eq:
            raise ValueError(f'load spec item {item!r} is not key=value')
        try:
            spec[key.strip()] = float(value)
        except ValueError:
            raise ValueError(f'load spec value {value!r} of {key!r} is not a number') from None
    return spec


def make_load(spec: dict[str, Any] | str | None) -> LoadFunction | None:
    """The load function of a spec (None for no load); ValueError naming what is wrong."""
    if spec is None:
        return None
    if isinstance(spec, str):
        spec = parse_load(spec)
    kind = spec.get('kind', 'none')
    if kind not in _KEYS:
        raise ValueError(f'unknown load kind {kind!r}; known: {sorted(_KEYS)}')
    extra = set(spec) - _KEYS[kind] - {'kind'}
    if extra:
        raise ValueError(f'load {kind!r} has unknown keys {sorted(extra)}; '
                         f'expected {sorted(_KEYS[kind])}')
    if kind == 'none':
        return None
    if kind == 'constant':
        torque = float(spec.get('torque', 0.0))
        return lambda t, x: np.full(x.shape[0], torque)
    if kind == 'step':
        torque = float(spec.get('torque', 0.0))
        start = float(spec.get('start', 0.0))
        stop = float(spec.get('stop', math.inf))
        return lambda t, x: np.full(x.shape[0], torque if start <= t < stop else 0.0)
    if kind == 'sine':
        amp = float(spec.get('amplitude', 0.0))
        freq = float(spec.get('frequency', 1.0))
        off = float(spec.get('offset', 0.0))
        return lambda t, x: np.full(x.shape[0], off + amp * math.sin(2 * math.pi * freq * t))
    coeff = float(spec.get('coefficient', 0.0))
    return lambda t, x: -coeff * x[:, 1]
