"""Sensor building blocks shared by the machines' sensor models (each machine's sensors live in
its plug-in, ``hydro_plants/<machine>/sensors.py``)."""
from __future__ import annotations

import math


def quantise(value: float, resolution: float) -> float:
    """An incremental encoder's reading: the true value floored to whole counts."""
    if resolution <= 0:
        return value
    return math.floor(value / resolution) * resolution


__all__ = ['quantise']
