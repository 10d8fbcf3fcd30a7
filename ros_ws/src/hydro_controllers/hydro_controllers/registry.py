"""Controller families by name: every family is a plug-in of its machine.

:func:`make_controller` is what the controller node, the scenarios and the in-process runs
call: ``make_controller('smc1_sd', machine=m)`` loads the family's packaged parameter file;
``make_controller('smc1_sd', 'my.yaml', machine=m)`` another file. Families are entry points
``<machine>.<family>`` of the group ``hydro.controller_families``
(:class:`hydro_msgs_py.plugins.ControllerFamily`: where the family's law, its file checker and
its packaged file are); a machine's families live in its folder
(``hydro_controllers/<machine>/``). A parameter file holds the family's gains (with units and
sources in its comments) and, for model-based families, the **nominal plant parameter file**
the model terms use; a controller never sees the plant's true parameters.

The helpers below (:func:`read_controller_file`, :func:`_numbers`) are what families use to
check their files: every problem of a file (unknown section or key, missing gain, non-number,
out of range) is reported in one :class:`ValueError`.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from hydro_msgs_py import plugins
from hydro_controllers.base import Controller


def families(machine: str) -> tuple[str, ...]:
    """The controller families installed for ``machine``."""
    plugins.machine(machine)
    return plugins.family_names(machine)


def packaged_params_file(family: str, *, machine: str) -> Path:
    """Path of the packaged parameter file of ``family`` of ``machine``."""
    return _family(family, machine).packaged_params_file()


def _family(family: str, machine: str) -> plugins.ControllerFamily:
    try:
        return plugins.family(machine, family)
    except plugins.PluginError as exc:
        raise ValueError(str(exc)) from None


def _numbers(section: Any, spec: dict, where: str, errors: list[str],
             required: bool = True) -> dict[str, float]:
    """Validate one mapping of numbers against ``spec``; collect errors."""
    if section is None:
        section = {}
    if not isinstance(section, dict):
        errors.append(f'{where}: must be a mapping')
        return {}
    out: dict[str, float] = {}
    for key in sorted(set(section) - set(spec)):
        errors.append(f'{where}.{key}: unknown (known: {", ".join(spec)})')
    for key, (default, (lo, strict)) in spec.items():
        if key not in section:
            if default is None and required:
                errors.append(f'{where}.{key}: missing')
            elif default is not None:
                out[key] = float(default)
            continue
        value = section[key]
        if isinstance(value, bool):
            errors.append(f'{where}.{key}: {value!r} is not a number')
            continue
        try:
            x = float(value)
        except (TypeError, ValueError):
            errors.append(f'{where}.{key}: {value!r} is not a number')
            continue
        if not math.isfinite(x):
            errors.append(f'{where}.{key}: {value!r} is not finite')
        elif (strict and x <= lo) or (not strict and x < lo):
            errors.append(f'{where}.{key}: {x} must be {">" if strict else ">="} {lo}')
        else:
            out[key] = x
    return out


def read_controller_file(path: Path, family: str, machine: str, sections: tuple[str, ...],
                         overrides: dict[str, Any] | None = None) -> tuple[dict, list[str]]:
    """(data, errors) of a controller parameter file: read as YAML (a missing, unreadable or
    non-mapping file is a ValueError at once), ``overrides`` merged in, and the problems of
    its top level listed (unknown sections, a file for another family or machine)."""
    from hydro_plants.paramfile import load_yaml
    data = load_yaml(path, 'controller parameter file')
    if overrides:
        data = _merge(data, overrides)
    errors: list[str] = []
    for key in sorted(set(data) - set(sections)):
        errors.append(f'{key}: unknown section (known: {", ".join(sections)})')
    if data.get('family', family) != family:
        errors.append(f'family: the file is for {data.get("family")!r}, requested {family!r}')
    if data.get('machine', machine) != machine:
        errors.append(f'machine: the file is for {data.get("machine")!r}, requested {machine!r}')
    return data, errors


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def load_controller_config(family: str, params_file: str | Path | None = None, *,
                           machine: str,
                           overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Read and validate a controller parameter file.

    Parameters
    ----------
    family:
        One of the families of ``machine`` (:func:`families`).
    params_file:
        YAML file; None: the family's packaged one.
    machine:
        An installed machine.
    overrides:
        Nested mapping merged over the file's content before validation (tuning sweeps),
        e.g. ``{'gains': {'k': 20.0}}``.

    Returns
    -------
    dict
        At least ``family``, ``machine``, ``source`` (path) and ``gains``; the rest is the
        family's.

    Raises
    ------
    ValueError
        Unknown family or machine, missing or unreadable file, or any invalid entry (all
        listed in one message).
    """
    fam = _family(family, machine)
    path = fam.packaged_params_file() if params_file is None else Path(params_file)
    return plugins.resolve(fam.load_config)(family, path, overrides)


def make_controller(family: str, params_file: str | Path | None = None, *, machine: str,
                    control_period: float = 1e-3,
                    overrides: dict[str, Any] | None = None) -> Controller:
    """A ready controller of ``family``.

    Parameters
    ----------
    family:
        One of the families of ``machine`` (:func:`families`).
    params_file:
        Controller parameter file (YAML); None: the family's packaged one.
    machine:
        An installed machine.
    control_period:
        s.
    overrides:
        Nested mapping merged over the file (see :func:`load_controller_config`).

    Returns
    -------
    Controller

    Raises
    ------
    ValueError
        Unknown family or machine, bad parameter file, bad nominal plant parameter file.
    """
    if not control_period > 0:
        raise ValueError(f'control_period must be > 0 s, got {control_period}')
    fam = _family(family, machine)
    cfg = load_controller_config(family, params_file, machine=machine, overrides=overrides)
    return plugins.resolve(fam.make)(cfg, control_period)


__all__ = ['families', 'load_controller_config', 'make_controller', 'packaged_params_file',
           'read_controller_file']
