"""Loading and validating parameter files (YAML) shared by all machine models.

A parameter file is a nested mapping; each machine declares its entries once
(:mod:`hydro_plants.paramspec`), which reports, in one message, every missing, non-numeric or
out-of-range value with its dotted path, so that a bad file never starts a plant. Here: the
packaged file of a machine, YAML loading with clear errors, and parameter batches.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


class ParameterError(ValueError):
    """A parameter file is missing, malformed or holds an invalid value."""


def packaged_params(machine: str) -> Path:
    """Path of the packaged parameter file of the installed machine ``machine`` (what its
    plug-in names, :mod:`hydro_msgs_py.plugins`)."""
    from hydro_msgs_py.plugins import machine as _machine
    path = _machine(machine).packaged_params_file()
    if not path.exists():
        raise ParameterError(f'no packaged parameter file for {machine!r} ({path})')
    return path


def load_yaml(path: str | Path, what: str = 'parameter file') -> dict[str, Any]:
    """Read a YAML mapping; a clear :class:`ParameterError` for any problem, naming the file
    as ``what`` ('parameter file', 'controller parameter file', ...)."""
    path = Path(path)
    if not path.is_file():
        raise ParameterError(f'{what} {path} does not exist')
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ParameterError(f'{what} {path} is not valid YAML: {exc}') from None
    if not isinstance(data, dict):
        raise ParameterError(f'{what} {path} must hold a mapping at the top level')
    return data


def parameter_batch(params: Any, cls: type[Any], n_params: int,
                    substeps: int | None = None) -> tuple[list | None, Any, int]:
    """(parameter sets or None, contiguous float64 vectors (B, n_params), RK4 substeps) of a
    model's ``params`` argument: one ``cls`` instance, a list of them (a batch), or an array
    of kernel vectors. ``substeps`` None: the first set's ``substeps`` (10 for bare vectors)."""
    import numpy as np
    if isinstance(params, cls):
        sets = [params]
        vec = params.vector()[None, :]
    elif isinstance(params, np.ndarray):
        sets = None
        vec = np.atleast_2d(np.asarray(params, dtype=np.float64))
    else:
        sets = list(params)
        vec = np.stack([p.vector() for p in sets])
    if vec.shape[1] != n_params:
        raise ValueError(f'parameter vector must have {n_params} entries')
    if substeps is None:
        substeps = sets[0].substeps if sets else 10
    return sets, np.ascontiguousarray(vec), int(substeps)
