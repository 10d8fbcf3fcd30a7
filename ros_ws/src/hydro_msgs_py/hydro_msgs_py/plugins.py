"""The machine plug-in registry: machines, controller families and identification models by name.

A machine is a plug-in. Its parts live in folders of their own (``hydro_plants/<machine>/``,
``hydro_controllers/<machine>/``, ``hydro_identification/<machine>/``, or any installed
package) and register themselves through Python entry points, declared in the package's
``setup.py`` -- the way rosbags finds storage plugins or ros2_control loads hardware plugins:

``hydro.machines``
    ``<machine> = package.module:OBJECT``, a :class:`MachinePlugin`: the machine's topic
    interface and where its plant-side parts are (adapter, parameter loader, effects
    catalogue, default trajectory, scenario defaults).
``hydro.controller_families``
    ``<machine>.<family> = package.module:OBJECT``, a :class:`ControllerFamily`.
``hydro.identification_models``
    ``<machine> = package.module:OBJECT``, the machine's model as identification sees it
    (see :mod:`hydro_identification.models` for what it provides).

The generic code -- plant, controller, reference and recorder nodes, ``hydro-identify``,
``hydro-inspect``, reports and scenarios -- knows machines only through this module: it holds
no machine name, no machine branch and no per-machine table. Heavy parts (numba kernels,
scipy) are named as ``'module:attribute'`` strings and imported on first use, so listing the
machines or looking up a topic interface stays cheap (the recorder and the inspector do that).

No ROS import here.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any, Callable

from hydro_msgs_py.interfaces import MachineInterface

GROUP_MACHINES = 'hydro.machines'
GROUP_FAMILIES = 'hydro.controller_families'
GROUP_IDENTIFICATION = 'hydro.identification_models'


class PluginError(KeyError, ValueError):
    """An unknown name, a broken entry point or two plug-ins claiming one name (a KeyError
    for lookups, a ValueError for parameter checks; its text is the message alone)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ''


def resolve(ref: str) -> Any:
    """The object named by ``'package.module:attribute'`` (attribute may be dotted)."""
    module, _, attr = ref.partition(':')
    obj: Any = importlib.import_module(module)
    for part in filter(None, attr.split('.')):
        obj = getattr(obj, part)
    return obj


@dataclass(frozen=True)
class MachinePlugin:
    """Everything the generic code needs to find of one machine.

    ``adapter``: ``'module:Class'`` of the plant adapter, constructed as
    ``Class(params_file=, preset=, control_period=, seed=, load=, sensor_noise=)`` (see
    :mod:`hydro_plants.machines` for what an adapter provides); ``load_params``:
    ``'module:function'`` ``(path | None, preset | None) -> parameter set``;
    ``params_file``: the packaged parameter file, ``'package:relative/path.yaml'``; ``effects``:
    ``'module:TUPLE'`` of :class:`hydro_plants.effects.Effect` (None: no effects library);
    ``trajectory``: the default manoeuvre as a trajectory spec
    (:func:`hydro_controllers.trajectories.make_trajectory`); ``default_family``: the
    controller family a controller node runs when none is named; ``excitation``:
    ``'module:function'`` returning the packaged identification-experiment file of the
    machine (None: the library default); ``documentation``: the model's document, relative
    to the repository (for users and ``--help``); ``scenario``: scenario defaults
    (e.g. ``{'duration': 10.0}``).
    """

    interface: MachineInterface
    adapter: str
    load_params: str
    params_file: str
    default_family: str
    trajectory: dict[str, Any]
    effects: str | None = None
    excitation: str | None = None
    documentation: str = ''
    description: str = ''
    scenario: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.interface.machine

    def adapter_class(self) -> Callable[..., Any]:
        return resolve(self.adapter)

    def params_loader(self) -> Callable[..., Any]:
        return resolve(self.load_params)

    def effects_catalogue(self) -> tuple[Any, ...]:
        return tuple(resolve(self.effects)) if self.effects else ()

    def packaged_params_file(self) -> Path:
        return package_file(self.params_file)


def package_file(ref: str) -> Path:
    """The file ``'package:relative/path'`` of an installed package."""
    from importlib import resources
    package, _, rel = ref.partition(':')
    return Path(str(resources.files(package).joinpath(rel)))


@dataclass(frozen=True)
class ControllerFamily:
    """One controller family of one machine.

    ``make``: ``'module:function'`` ``(config: dict, control_period: float) -> Controller``;
    ``load_config``: ``'module:function'`` ``(family, path, overrides) -> config dict`` that
    validates a parameter file (every problem in one ``ValueError``); ``params_file``: the
    packaged parameter file, ``'package:relative/path.yaml'`` (read with
    ``importlib.resources``).
    """

    machine: str
    family: str
    make: str
    load_config: str
    params_file: str
    description: str = ''

    def packaged_params_file(self) -> Path:
        return package_file(self.params_file)


def _entry_points(group: str) -> list[metadata.EntryPoint]:
    return sorted(metadata.entry_points(group=group), key=lambda ep: ep.name)


def _load(group: str, ep: metadata.EntryPoint, kind: type) -> Any:
    try:
        obj = ep.load()
    except Exception as exc:  # noqa: BLE001 -- a broken plug-in is named, not a traceback
        raise PluginError(f'entry point {ep.name} = {ep.value} of group {group} does not '
                          f'load: {type(exc).__name__}: {exc}') from exc
    if not isinstance(obj, kind):
        raise PluginError(f'entry point {ep.name} = {ep.value} of group {group} is a '
                          f'{type(obj).__name__}, not a {kind.__name__}')
    return obj


def _unique(group: str) -> dict[str, metadata.EntryPoint]:
    out: dict[str, metadata.EntryPoint] = {}
    for ep in _entry_points(group):
        if ep.name in out and out[ep.name].value != ep.value:
            raise PluginError(f'two plug-ins register {ep.name!r} in {group}: '
                              f'{out[ep.name].value} and {ep.value}')
        out[ep.name] = ep
    return out


@lru_cache(maxsize=None)
def machine_names() -> tuple[str, ...]:
    """The installed machines (sorted), without importing any of them."""
    return tuple(_unique(GROUP_MACHINES))


@lru_cache(maxsize=None)
def machine(name: str) -> MachinePlugin:
    """The :class:`MachinePlugin` of ``name``; a :class:`PluginError` listing the installed
    machines otherwise."""
    eps = _unique(GROUP_MACHINES)
    if name not in eps:
        raise PluginError(f'unknown machine {name!r}; installed: '
                          f'{", ".join(eps) or "none"}')
    plugin = _load(GROUP_MACHINES, eps[name], MachinePlugin)
    if plugin.name != name:
        raise PluginError(f'entry point {name} = {eps[name].value} describes machine '
                          f'{plugin.name!r}')
    return plugin


def machines() -> dict[str, MachinePlugin]:
    """Every installed machine, loaded."""
    return {n: machine(n) for n in machine_names()}


def interface(name: str) -> MachineInterface:
    """The topic interface of machine ``name``."""
    return machine(name).interface


def machine_for_namespace(namespace: str) -> str | None:
    """The installed machine whose topics live under ``namespace`` (e.g. a node's
    ``-r __ns:=``), or None."""
    ns = '/' + namespace.strip('/')
    for plugin in machines().values():
        if plugin.interface.namespace == ns:
            return plugin.name
    return None


def default_machine(namespace: str = '') -> str:
    """The machine a node runs when its ``machine`` parameter is empty: the one whose
    namespace the node runs in, else the only installed machine; a :class:`PluginError`
    saying what to set otherwise."""
    found = machine_for_namespace(namespace) if namespace.strip('/') else None
    if found is not None:
        return found
    names = machine_names()
    if len(names) == 1:
        return names[0]
    raise PluginError('no machine named: set the machine parameter or run the node in a '
                      "machine's namespace (" + ', '.join(
                          f'{n}: {machine(n).interface.namespace}' for n in names) + ')')


@lru_cache(maxsize=None)
def _families() -> dict[tuple[str, str], metadata.EntryPoint]:
    out: dict[tuple[str, str], metadata.EntryPoint] = {}
    for name, ep in _unique(GROUP_FAMILIES).items():
        m, dot, fam = name.partition('.')
        if not dot or not m or not fam:
            raise PluginError(f'entry point {name} = {ep.value} of group {GROUP_FAMILIES}: '
                              'its name must be <machine>.<family>')
        out[(m, fam)] = ep
    return out


def family_names(machine_name: str) -> tuple[str, ...]:
    """The controller families installed for ``machine_name`` (in name order)."""
    return tuple(f for (m, f) in _families() if m == machine_name)


def all_families() -> dict[str, tuple[str, ...]]:
    """machine -> its installed families, for every machine that has any."""
    out: dict[str, list[str]] = {}
    for (m, f) in _families():
        out.setdefault(m, []).append(f)
    return {m: tuple(fs) for m, fs in out.items()}


@lru_cache(maxsize=None)
def family(machine_name: str, family_name: str) -> ControllerFamily:
    """The :class:`ControllerFamily` ``family_name`` of ``machine_name``."""
    machine(machine_name)     # an unknown machine is named as such
    eps = _families()
    if (machine_name, family_name) not in eps:
        known = family_names(machine_name)
        raise PluginError(f'unknown controller family {family_name!r}; known families for '
                          f'{machine_name}: {", ".join(known) or "none"}')
    fam = _load(GROUP_FAMILIES, eps[(machine_name, family_name)], ControllerFamily)
    if (fam.machine, fam.family) != (machine_name, family_name):
        raise PluginError(f'entry point {machine_name}.{family_name} describes '
                          f'{fam.machine}.{fam.family}')
    return fam


@lru_cache(maxsize=None)
def identification_names() -> tuple[str, ...]:
    """Machines with an installed identification model."""
    return tuple(_unique(GROUP_IDENTIFICATION))


@lru_cache(maxsize=None)
def identification_model(name: str) -> Any:
    """The identification model of machine ``name``."""
    eps = _unique(GROUP_IDENTIFICATION)
    if name not in eps:
        raise PluginError(f'unknown model {name!r}; known: {", ".join(eps) or "none"}')
    ep = eps[name]
    try:
        model = ep.load()
    except Exception as exc:  # noqa: BLE001
        raise PluginError(f'entry point {ep.name} = {ep.value} of group '
                          f'{GROUP_IDENTIFICATION} does not load: {type(exc).__name__}: '
                          f'{exc}') from exc
    if getattr(model, 'name', None) != name:
        raise PluginError(f'entry point {name} = {ep.value} describes model '
                          f'{getattr(model, "name", None)!r}')
    return model


def clear_cache() -> None:
    """Forget what was discovered (after installing a plug-in into a running process)."""
    for fn in (machine_names, machine, _families, family, identification_names,
               identification_model):
        fn.cache_clear()


__all__ = ['ControllerFamily', 'GROUP_FAMILIES', 'GROUP_IDENTIFICATION', 'GROUP_MACHINES',
           'MachinePlugin', 'PluginError', 'all_families', 'clear_cache', 'default_machine',
           'family', 'family_names', 'identification_model', 'identification_names',
           'interface', 'machine', 'machine_for_namespace', 'machine_names', 'machines',
           'package_file', 'resolve']
