"""Model signals from recordings: topic maps, reading, cleaning and uniform resampling.

What it holds
-------------
* :class:`TopicMap` / :class:`SignalSpec` -- which topic and field of a recording is which model
  signal (``position``, ``chamber_a_pressure``, ``command``, ...), with optional unit
  conversion ``value = raw * scale + offset`` and the time base (``header``: ``header.stamp``,
  falling back to the log time for messages without header; or ``log``: the time the recorder
  received the message). Written as YAML::

      signals:
        position: {topic: /crane/joint_states, field: "position[0]"}
        chamber_a_pressure: {topic: /crane/pressure/chamber_a, field: fluid_pressure,
                             scale: 1.0e5}          # the machine publishes bar
        command: {topic: /crane/command, field: "position[0]"}
      time_base: header

  Field paths are attribute names and indexes (by number, or by name in the message's
  ``name`` list: ``position[boom_valve]``): ``fluid_pressure``, ``position[0]``,
  ``data[1]``, ``wrench.torque.z``, ``points[0].positions[0]`` (negative indexes count from
  the end). Further per-signal keys: ``offset``, ``time_base`` (overrides the map's),
  ``resample`` (``zoh`` or ``linear``; default ``zoh`` for names starting with ``command``,
  ``linear`` otherwise), ``optional`` (skip the signal when its topic or field is absent, unless
  it is asked for by name), ``unit`` (documentation).
* :func:`default_map` -- the map of our own recordings, made from the machine's
  :class:`~hydro_msgs_py.interfaces.MachineInterface` (so every machine has one).
* :func:`load_signals` -- reads the signals (one pass over the recording, decoding by
  :mod:`hydro_recording.bag`) into a :class:`SignalSet` of raw ``(stamp_ns, value)``
  series, cleaned and checked: non-finite values dropped and counted, out-of-order messages
  sorted and counted, duplicated stamps reduced to their first message and counted, gaps
  (intervals longer than 1.5 median periods) listed.
* :meth:`SignalSet.resample` -- a common uniform grid (:class:`Uniform`): period from the
  command (else the fastest signal), from the latest start to the earliest end of the signals;
  zero-order hold for commands, linear interpolation for measurements; per-signal quality
  figures for ``report.json``; :meth:`Uniform.segment` and :meth:`Uniform.split` for
  estimation/validation data.

Timing conventions
------------------
Our recordings stamp a command with the stamp of the measurement it answers (lockstep and
realtime alike), and the plant holds it over the following period. The zero-order hold here
therefore gives grid point ``t`` the last command stamped at or before ``t + period/2``
(``zoh_tolerance=0.5``): with exactly periodic stamps on the grid that is the plain
"previous sample"; with the jitter of a realtime run (stamps up to half a period off the grid)
each grid interval ``[t, t + period)`` still gets the command issued at its start, so
``values['command'][k]`` is the input held over sample ``k`` as simulations expect.
``zoh_tolerance=0`` gives the strict previous-sample hold.

Everything is plain Python and numpy; the recording is read by :mod:`hydro_recording.bag`
(no ROS import). Errors a user can cause are :class:`~hydro_identification.errors.SignalError`
subclasses with one-line messages naming what is wrong.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Iterable, Iterator, Literal, Mapping, Sequence

import numpy as np
import yaml

from hydro_recording.bag import Recording, open_recording
from hydro_recording.errors import RecordingError
from .errors import (FieldNotFoundError, MapError, SignalDataError, SignalTopicNotFoundError)

TimeBase = Literal['header', 'log']
ResampleMethod = Literal['zoh', 'linear']
TIME_BASES = ('header', 'log')
RESAMPLE_METHODS = ('zoh', 'linear')
#: an interval longer than this many median periods is a gap
GAP_FACTOR = 1.5
#: fewest usable samples a signal may have
MIN_SAMPLES = 10

_NAME = r'[A-Za-z_][A-Za-z0-9_]*'
_SEGMENT = re.compile(rf'^({_NAME})((?:\[\s*(?:-?\d+|{_NAME})\s*\])*)$')
_INDEX = re.compile(r'\[\s*(-?\d+|[A-Za-z_][A-Za-z0-9_]*)\s*\]')


class NameIndex(str):
    """An index by name, ``position[boom_valve]``: the element at the position of that name in
    the message's ``name`` list (``joint_names`` for a trajectory), the ROS convention of
    JointState (names aligned with position, velocity, effort)."""
_ENTRY_KEYS = ('topic', 'field', 'scale', 'offset', 'time_base', 'resample', 'optional', 'unit')
_MAP_KEYS = ('signals', 'time_base', 'machine', 'description')


# --------------------------------------------------------------------------------------------
# field paths
# --------------------------------------------------------------------------------------------

def parse_field_path(path: str) -> tuple[str | int, ...]:
    """``'points[0].positions[1]'`` -> ``('points', 0, 'positions', 1)``; ValueError if the
    path is not names joined by dots, each with optional ``[index]`` suffixes."""
    if not isinstance(path, str) or not path.strip():
        raise ValueError('empty field path')
    steps: list[str | int] = []
    for part in path.strip().split('.'):
        m = _SEGMENT.match(part.strip())
        if not m:
            raise ValueError(f'invalid field path {path!r} (use names and [index], e.g. '
                             'position[0], fluid_pressure or wrench.torque.z)')
        steps.append(m.group(1))
        steps.extend(int(i) if i.lstrip('-').isdigit() else NameIndex(i)
                     for i in _INDEX.findall(m.group(2)))
    return tuple(steps)


def _format_path(steps: Sequence[str | int]) -> str:
    out = ''
    for s in steps:
        out += f'[{s}]' if isinstance(s, (int, NameIndex)) else (f'.{s}' if out else s)
    return out


def _msgtype(value: Any) -> str:
    return str(getattr(value, '__msgtype__', type(value).__name__))


def _field_names(value: Any) -> list[str]:
    fields = getattr(value, '__dataclass_fields__', None)
    if fields is None:
        return []
    return [n for n in fields if not n.startswith('_')]


def _describe(value: Any) -> str:
    """Short type description of a field value (for error messages)."""
    if hasattr(value, '__dataclass_fields__'):
        return _msgtype(value)
    if isinstance(value, np.ndarray):
        return f'{value.dtype}[{value.shape[0] if value.ndim else ""}]'
    if isinstance(value, (list, tuple)):
        return f'sequence[{len(value)}]'
    if isinstance(value, str):
        return 'string'
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, (int, np.integer)):
        return 'int'
    if isinstance(value, (float, np.floating)):
        return 'float'
    return type(value).__name__


def numeric_fields(msg: Any, prefix: str = '', limit: int = 40) -> list[str]:
    """Paths of the numeric fields of a message (first element of each sequence), e.g.
    ``['header.stamp.sec', ..., 'position[0]', 'effort[0]']``, at most ``limit``."""
    out: list[str] = []

    def walk(value: Any, path: str) -> None:
        if len(out) >= limit:
            return
        if hasattr(value, '__dataclass_fields__'):
            for name in _field_names(value):
                walk(getattr(value, name), f'{path}.{name}' if path else name)
        elif isinstance(value, (np.ndarray, list, tuple)) and not isinstance(value, str):
            if len(value):
                walk(value[0], f'{path}[0]')
        elif isinstance(value, (bool, int, float, np.integer, np.floating)):
            out.append(path)

    walk(msg, prefix)
    return out


class _FieldMissing(Exception):
    """A field path does not resolve in one message (internal; carries the reason).

    ``structural``: the type has no such field or it is not a number (every message of the
    type fails alike); otherwise an index is out of range in this message only."""

    def __init__(self, reason: str, structural: bool = True) -> None:
        super().__init__(reason)
        self.structural = structural


def _extract(msg: Any, steps: Sequence[str | int]) -> float:
    value = msg
    parent = msg
    for i, step in enumerate(steps):
        if isinstance(step, NameIndex):
            names = getattr(parent, 'name', None)
            if names is None:
                names = getattr(parent, 'joint_names', None)
            if names is None:
                raise _FieldMissing(f'[{step}] indexes by name, but {_msgtype(parent)} has no '
                                    "'name' list")
            names = list(names)
            if step not in names:
                raise _FieldMissing(f'{step!r} is not in the names of this message '
                                    f'({", ".join(names) or "none"})', structural=False)
            step = names.index(step)
        if isinstance(step, int):
            try:
                value = value[step]
            except (IndexError, TypeError, KeyError):
                where = _format_path(steps[:i])
                n = len(value) if hasattr(value, '__len__') else 'no'
                raise _FieldMissing(f'index [{step}] is out of range: {where} has {n} '
                                    'element(s)', structural=False) from None
        else:
            if step.startswith('_') or not hasattr(value, '__dataclass_fields__') or \
                    step not in value.__dataclass_fields__:
                where = _format_path(steps[:i]) or 'the message'
                names = _field_names(value)
                have = ', '.join(f'{n} ({_describe(getattr(value, n))})' for n in names) \
                    if names else f'none: it is a {_describe(value)}'
                raise _FieldMissing(f'{step!r} is not a field of {where} ({_msgtype(value)}); '
                                    f'its fields are: {have}')
            parent = value
            value = getattr(value, step)
    if isinstance(value, (bool, int, float, np.integer, np.floating)):
        return float(value)
    raise _FieldMissing(f'it is a {_describe(value)}, not a number')


# --------------------------------------------------------------------------------------------
# topic map
# --------------------------------------------------------------------------------------------

def _number(value: Any) -> Any:
    """A float from a numeric string (YAML 1.1 reads ``1.0e5`` without a sign as a string);
    anything else unchanged (validated by :class:`SignalSpec`)."""
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _is_command_name(name: str) -> bool:
    return name.startswith('command')


@dataclass(frozen=True)
class SignalSpec:
    """Where one model signal is: ``topic``, ``field`` path, ``value = raw * scale + offset``;
    ``time_base`` (None: the map's), ``resample`` (None: ``zoh`` for names starting with
    ``command``, else ``linear``), ``optional``, ``unit``."""

    name: str
    topic: str
    field: str
    scale: float = 1.0
    offset: float = 0.0
    time_base: TimeBase | None = None
    resample: ResampleMethod | None = None
    optional: bool = False
    unit: str = ''

    def __post_init__(self) -> None:
        what = f'signal {self.name!r}'
        if not isinstance(self.topic, str) or not self.topic.startswith('/'):
            raise MapError(f'{what}: topic must be a topic name starting with "/", '
                           f'not {self.topic!r}')
        try:
            parse_field_path(self.field)
        except ValueError as exc:
            raise MapError(f'{what}: {exc}') from None
        for key in ('scale', 'offset'):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise MapError(f'{what}: {key} must be a finite number, not {v!r}')
            object.__setattr__(self, key, float(v))
        if self.scale == 0:
            raise MapError(f'{what}: scale must not be 0')
        if self.time_base is not None and self.time_base not in TIME_BASES:
            raise MapError(f'{what}: time_base must be one of {", ".join(TIME_BASES)}, '
                           f'not {self.time_base!r}')
        if self.resample is not None and self.resample not in RESAMPLE_METHODS:
            raise MapError(f'{what}: resample must be one of {", ".join(RESAMPLE_METHODS)}, '
                           f'not {self.resample!r}')
        if not isinstance(self.optional, bool):
            raise MapError(f'{what}: optional must be true or false, not {self.optional!r}')

    @property
    def steps(self) -> tuple[str | int, ...]:
        """The parsed field path."""
        return parse_field_path(self.field)

    @property
    def method(self) -> ResampleMethod:
        """The resampling method (explicit, or by name)."""
        if self.resample is not None:
            return self.resample
        return 'zoh' if _is_command_name(self.name) else 'linear'

    def to_dict(self) -> dict[str, Any]:
        """The YAML entry (defaults left out)."""
        d: dict[str, Any] = {'topic': self.topic, 'field': self.field}
        if self.scale != 1.0:
            d['scale'] = self.scale
        if self.offset != 0.0:
            d['offset'] = self.offset
        for key in ('time_base', 'resample', 'unit'):
            if getattr(self, key):
                d[key] = getattr(self, key)
        if self.optional:
            d['optional'] = True
        return d


@dataclass(frozen=True)
class TopicMap:
    """Which topic and field is which model signal (see the module docstring for YAML)."""

    signals: dict[str, SignalSpec]
    time_base: TimeBase = 'header'
    source: str = '<map>'
    machine: str | None = None

    def __post_init__(self) -> None:
        if self.time_base not in TIME_BASES:
            raise MapError(f'{self.source}: time_base must be one of {", ".join(TIME_BASES)}, '
                           f'not {self.time_base!r}')
        if not self.signals:
            raise MapError(f'{self.source}: the map lists no signals')

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = '<map>') -> 'TopicMap':
        """A map from its YAML mapping; :class:`MapError` naming the bad entry otherwise."""
        if not isinstance(data, Mapping):
            raise MapError(f'{source}: a topic map must be a mapping with a "signals" entry, '
                           f'not {type(data).__name__}')
        unknown = [k for k in data if k not in _MAP_KEYS]
        if unknown:
            raise MapError(f'{source}: unknown key(s) {", ".join(map(str, unknown))}; '
                           f'allowed: {", ".join(_MAP_KEYS)}')
        sigs = data.get('signals')
        if not isinstance(sigs, Mapping) or not sigs:
            raise MapError(f'{source}: "signals" must be a non-empty mapping of signal name -> '
                           '{topic: ..., field: ...}')
        time_base = data.get('time_base', 'header')
        specs: dict[str, SignalSpec] = {}
        for name, entry in sigs.items():
            what = f'{source}: signal {name!r}'
            if not isinstance(name, str) or not re.match(r'^[A-Za-z_][A-Za-z0-9_.]*$', name):
                raise MapError(f'{source}: signal name {name!r} must be an identifier')
            if not isinstance(entry, Mapping):
                raise MapError(f'{what}: must be a mapping {{topic: ..., field: ...}}, '
                               f'not {entry!r}')
            bad = [k for k in entry if k not in _ENTRY_KEYS]
            if bad:
                raise MapError(f'{what}: unknown key(s) {", ".join(map(str, bad))}; allowed: '
                               f'{", ".join(_ENTRY_KEYS)}')
            for key in ('topic', 'field'):
                if key not in entry:
                    raise MapError(f'{what}: missing {key!r}')
            try:
                specs[name] = SignalSpec(
                    name=name, topic=entry['topic'], field=str(entry['field']),
                    scale=_number(entry.get('scale', 1.0)),
                    offset=_number(entry.get('offset', 0.0)),
                    time_base=entry.get('time_base'), resample=entry.get('resample'),
                    optional=entry.get('optional', False), unit=str(entry.get('unit', '')))
            except MapError as exc:
                raise MapError(f'{source}: {exc}') from None
        machine = data.get('machine')
        return cls(specs, time_base=time_base, source=source,
                   machine=str(machine) if machine else None)

    @classmethod
    def load(cls, path: str | Path) -> 'TopicMap':
        """Read a YAML topic map; :class:`MapError` when it is missing or malformed."""
        path = Path(path)
        try:
            text = path.read_text(encoding='utf-8')
        except OSError as exc:
            raise MapError(f'cannot read topic map {path}: {exc.strerror or exc}') from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise MapError(f'{path} is not valid YAML: {exc}'.replace('\n', ' ')) from None
        return cls.from_dict(data if data is not None else {}, source=str(path))

    @classmethod
    def coerce(cls, value: 'TopicMap | Mapping[str, Any] | str | Path') -> 'TopicMap':
        """A :class:`TopicMap` from a map, its mapping or a YAML path."""
        if isinstance(value, TopicMap):
            return value
        if isinstance(value, Mapping):
            return cls.from_dict(value)
        return cls.load(value)

    # -- use -----------------------------------------------------------------------------
    def select(self, names: Iterable[str]) -> 'TopicMap':
        """The map restricted to ``names`` (in that order), each required (not optional)."""
        names = list(names)
        unknown = [n for n in names if n not in self.signals]
        if unknown:
            raise MapError(f'{self.source}: no signal(s) {", ".join(map(repr, unknown))} in the '
                           f'map; it has: {", ".join(self.signals)}')
        if not names:
            raise MapError(f'{self.source}: no signals selected')
        return replace(self, signals={n: replace(self.signals[n], optional=False)
                                      for n in names})

    def time_base_of(self, name: str) -> TimeBase:
        """The time base of signal ``name`` (its own or the map's)."""
        return self.signals[name].time_base or self.time_base

    @property
    def topics(self) -> list[str]:
        """Topics the map reads, in order of first use."""
        return list(dict.fromkeys(s.topic for s in self.signals.values()))

    def to_dict(self) -> dict[str, Any]:
        """The YAML mapping (for report.json or to save a default map as a template)."""
        d: dict[str, Any] = {'signals': {n: s.to_dict() for n, s in self.signals.items()},
                             'time_base': self.time_base}
        if self.machine:
            d['machine'] = self.machine
        return d

    def dump(self, path: str | Path) -> None:
        """Write the map as YAML."""
        Path(path).write_text(yaml.safe_dump(self.to_dict(), sort_keys=False), encoding='utf-8')


def default_map(machine: Any) -> TopicMap:
    """The topic map of our own recordings of ``machine`` (an installed
    machine's id or a :class:`~hydro_msgs_py.interfaces.MachineInterface`).

    Built from the interface: per joint ``position`` (``joint_states`` ``position[i]``),
    ``velocity`` (``velocity[i]``, a speed sensor's reading; optional: most machines publish
    none) and ``force`` (``effort[i]``, the actuator force; optional); per pressure
    ``<name>_pressure`` (``FluidPressure.fluid_pressure``, Pa; optional unless a control
    pressure); per command
    channel ``command`` (``/<ns>/command`` ``position[i]``, zero-order hold; with several
    channels ``position[<channel>]``, by the names the message carries, since several
    controllers may each command some of them); ``torque`` (``wrench.torque.z`` of each torque
    topic, optional) when the machine publishes it. With several joints, commands or torque
    frames the names get a ``_<joint>`` / ``_<channel>`` / ``_<frame>`` suffix. For the
    crane: ``position, velocity, force, chamber_a_pressure, chamber_b_pressure, supply_pressure,
    command, torque``.
    """
    from hydro_msgs_py.interfaces import MachineInterface, machine_interface
    if isinstance(machine, MachineInterface):
        mi = machine
    else:
        try:
            mi = machine_interface(str(machine))
        except KeyError as exc:
            raise MapError(str(exc.args[0])) from None
    specs: dict[str, SignalSpec] = {}
    multi = len(mi.joints) > 1
    for i, joint in enumerate(mi.joints):
        sfx = f'_{joint}' if multi else ''
        unit = mi.joint_units[i] if i < len(mi.joint_units) else ''
        specs[f'position{sfx}'] = SignalSpec(f'position{sfx}', mi.joint_states,
                                             f'position[{i}]', resample='linear', unit=unit)
        rate = {'rad': 'rad/s', 'm': 'm/s'}.get(unit, f'{unit}/s' if unit else '')
        specs[f'velocity{sfx}'] = SignalSpec(f'velocity{sfx}', mi.joint_states,
                                             f'velocity[{i}]', resample='linear',
                                             optional=True, unit=rate)
        specs[f'force{sfx}'] = SignalSpec(f'force{sfx}', mi.joint_states, f'effort[{i}]',
                                          resample='linear', optional=True, unit='N')
    control = set(mi.control_pressures or mi.pressures)
    for name in mi.pressures:
        specs[f'{name}_pressure'] = SignalSpec(f'{name}_pressure', mi.pressure(name),
                                               'fluid_pressure', resample='linear',
                                               optional=name not in control, unit='Pa')
    multi_c = len(mi.commands) > 1
    for i, channel in enumerate(mi.commands):
        nm = f'command_{channel}' if multi_c else 'command'
        unit = mi.command_units[i] if i < len(mi.command_units) else ''
        # several channels: by name (several controllers may each command some of them)
        field_path = f'position[{channel}]' if multi_c else f'position[{i}]'
        specs[nm] = SignalSpec(nm, mi.command, field_path, resample='zoh', unit=unit)
    multi_t = len(mi.torque_frames) > 1
    for frame, topic in zip(mi.torque_frames, mi.torque_topics):
        nm = f'torque_{frame}' if multi_t else 'torque'
        specs[nm] = SignalSpec(nm, topic, 'wrench.torque.z', resample='linear', optional=True,
                               unit='N m')
    return TopicMap(specs, time_base='header', source=f'default map of {mi.machine}',
                    machine=mi.machine)


def infer_machine(topics: Iterable[str]) -> str | None:
    """The installed machine whose joint_states and command topics are among ``topics``, if
    one is."""
    from hydro_msgs_py.interfaces import installed_interfaces
    have = set(topics)
    for name, mi in installed_interfaces().items():
        if mi.joint_states in have and mi.command in have:
            return name
    return None


# --------------------------------------------------------------------------------------------
# raw signals
# --------------------------------------------------------------------------------------------

@dataclass
class Signal:
    """One signal as recorded, cleaned: sorted unique ``stamp_ns`` (int64) and finite
    ``value`` (float, after scale and offset), with what the cleaning found."""

    name: str
    topic: str
    field: str
    msgtype: str
    stamp_ns: np.ndarray
    value: np.ndarray
    n_raw: int                  # messages on the topic
    missing: int                # messages in which the field was absent (e.g. short array)
    #                             or that could not be decoded (bytes that are no message)
    nonfinite: int              # NaN/inf values dropped
    out_of_order: int           # messages stamped earlier than the one before them
    duplicates: int             # messages whose stamp an earlier message had (dropped)
    gaps: list[tuple[int, int]]  # (stamp before, stamp after) of intervals > 1.5 periods
    period_ns: float            # median sample interval
    time_base: str              # 'header', 'log', or 'log (...)' with the reason
    method: ResampleMethod
    unit: str = ''
    scale: float = 1.0
    offset: float = 0.0

    @property
    def n(self) -> int:
        """Usable samples."""
        return int(self.stamp_ns.size)

    @property
    def rate_hz(self) -> float:
        """Median sampling rate."""
        return 1e9 / self.period_ns if self.period_ns > 0 else float('nan')

    @property
    def start_ns(self) -> int:
        return int(self.stamp_ns[0])

    @property
    def end_ns(self) -> int:
        return int(self.stamp_ns[-1])

    @property
    def t(self) -> np.ndarray:
        """Seconds from the first sample."""
        return (self.stamp_ns - self.stamp_ns[0]) / 1e9

    def quality(self, origin_ns: int | None = None) -> dict[str, Any]:
        """Plain-data quality figures; gap times in s from ``origin_ns`` (default: the first
        sample)."""
        o = self.start_ns if origin_ns is None else int(origin_ns)
        return {
            'topic': self.topic, 'field': self.field, 'unit': self.unit,
            'time_base': self.time_base, 'resample': self.method,
            'n_raw': self.n_raw, 'n_used': self.n, 'missing': self.missing,
            'duplicates': self.duplicates, 'out_of_order': self.out_of_order,
            'nonfinite': self.nonfinite,
            'gaps': [[(a - o) / 1e9, (b - o) / 1e9] for a, b in self.gaps],
            'rate_hz': self.rate_hz,
            'duration_s': (self.end_ns - self.start_ns) / 1e9,
        }


def _clean(name: str, spec: SignalSpec, msgtype: str, n_raw: int, missing: int,
           stamps: list[int], values: list[float], time_base: str,
           min_samples: int) -> Signal:
    what = f'signal {name!r} ({spec.topic} {spec.field})'
    st = np.asarray(stamps, dtype=np.int64)
    val = np.asarray(values, dtype=np.float64)
    out_of_order = int(np.count_nonzero(np.diff(st) < 0)) if st.size > 1 else 0
    finite = np.isfinite(val)
    nonfinite = int(val.size - np.count_nonzero(finite))
    if val.size and nonfinite == val.size:
        raise SignalDataError(f'{what}: all {val.size} values are NaN or infinite')
    st, val = st[finite], val[finite]
    order = np.argsort(st, kind='stable')
    st, val = st[order], val[order]
    dup = np.zeros(st.size, dtype=bool)
    if st.size > 1:
        dup[1:] = st[1:] == st[:-1]
    duplicates = int(np.count_nonzero(dup))
    st, val = st[~dup], val[~dup]
    if st.size < max(min_samples, 2):
        parts = [f'{n_raw} messages']
        for label, k in (('non-finite', nonfinite), ('duplicated stamps', duplicates),
                         ('without the field', missing)):
            if k:
                parts.append(f'{k} {label}')
        raise SignalDataError(f'{what}: only {st.size} usable samples ({", ".join(parts)}); '
                              f'need at least {max(min_samples, 2)}')
    d = np.diff(st)
    period = float(np.median(d))
    big = np.flatnonzero(d > GAP_FACTOR * period)
    gaps = [(int(st[i]), int(st[i + 1])) for i in big]
    return Signal(name=name, topic=spec.topic, field=spec.field, msgtype=msgtype,
                  stamp_ns=st, value=val * spec.scale + spec.offset, n_raw=n_raw,
                  missing=missing, nonfinite=nonfinite, out_of_order=out_of_order,
                  duplicates=duplicates, gaps=gaps, period_ns=period, time_base=time_base,
                  method=spec.method, unit=spec.unit, scale=spec.scale, offset=spec.offset)


#: sampling rates (Hz, times powers of ten) a jittered median period is snapped to
_NICE_RATES = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0)


def _nice_period(median_ns: float, intervals: np.ndarray) -> float:
    """``median_ns``, or for irregular stamps the nearest period of a round rate within 2 %
    (see :meth:`SignalSet.default_period_ns`)."""
    if intervals.size == 0 or np.count_nonzero(intervals == median_ns) >= 0.9 * intervals.size:
        return float(median_ns)
    rate = 1e9 / median_ns
    mag = 10.0 ** math.floor(math.log10(rate))
    for m in _NICE_RATES + (10.0,):
        nice = m * mag
        if abs(nice - rate) <= 0.02 * rate:
            return 1e9 / nice
    return float(median_ns)


def _field_error(spec: SignalSpec, msgtype: str, msg: Any, reason: str) -> FieldNotFoundError:
    numeric = numeric_fields(msg)
    hint = f'; numeric fields: {", ".join(numeric)}' if numeric else ''
    return FieldNotFoundError(
        f'signal {spec.name!r}: field {spec.field!r} not found in {msgtype} on topic '
        f'{spec.topic}: {reason}{hint}', signal=spec.name, topic=spec.topic, field=spec.field,
        msgtype=msgtype, available=_field_names(msg))


def load_signals(recording_path: 'str | Path | Recording',
                 topic_map: 'TopicMap | Mapping[str, Any] | str | Path | None' = None,
                 signals: Sequence[str] | None = None, *,
                 min_samples: int = MIN_SAMPLES) -> 'SignalSet':
    """Read the signals of ``topic_map`` (all, or the names in ``signals``) from a recording.

    ``recording_path``: a rosbag2 directory, a bare ``.mcap`` or an opened
    :class:`~hydro_recording.bag.Recording`. ``topic_map``: a :class:`TopicMap`, its
    mapping, a YAML path, or None for our own recordings (the machine is recognised from the
    topics and :func:`default_map` used). Optional signals whose topic or field is absent are
    skipped (listed in :attr:`SignalSet.skipped`) unless named in ``signals``.

    Raises (all :class:`~hydro_identification.errors.SignalError`):
    :class:`~hydro_identification.errors.SignalTopicNotFoundError` (names the topic and lists
    the recording's), :class:`~hydro_identification.errors.FieldNotFoundError` (names the path
    and the type's fields), :class:`~hydro_identification.errors.SignalDataError` (no message,
    every value non-finite, fewer than ``min_samples`` usable samples), :class:`MapError`;
    :func:`~hydro_recording.bag.open_recording`'s errors for what is not a recording.
    """
    rec = recording_path if isinstance(recording_path, Recording) else \
        open_recording(recording_path)
    if topic_map is None:
        machine = infer_machine(rec.topics)
        if machine is None:
            raise MapError(f'{rec.path}: not one of our recordings (no known machine\'s '
                           'joint_states and command topics); give a topic map (--map)')
        tmap = default_map(machine)
    else:
        tmap = TopicMap.coerce(topic_map)
    if signals is not None:
        tmap = tmap.select(signals)

    skipped: dict[str, str] = {}
    specs: dict[str, SignalSpec] = {}
    for name, spec in tmap.signals.items():
        if spec.topic not in rec.topics:
            if spec.optional:
                skipped[name] = f'topic {spec.topic} not recorded'
                continue
            raise SignalTopicNotFoundError(name, spec.topic, list(rec.topics))
        if rec.topics[spec.topic].count == 0:
            if spec.optional:
                skipped[name] = f'topic {spec.topic} has no messages'
                continue
            raise SignalDataError(f'signal {name!r}: topic {spec.topic} has no messages in '
                                  'the recording')
        specs[name] = spec
    if not specs:
        raise SignalDataError(f'{rec.path}: none of the map\'s signals is in the recording '
                              f'({"; ".join(f"{n}: {r}" for n, r in skipped.items())})')

    by_topic: dict[str, list[SignalSpec]] = {}
    for spec in specs.values():
        by_topic.setdefault(spec.topic, []).append(spec)
    steps = {n: s.steps for n, s in specs.items()}
    use_header = {n: tmap.time_base_of(n) == 'header' for n in specs}
    stamps: dict[str, list[int]] = {n: [] for n in specs}
    values: dict[str, list[float]] = {n: [] for n in specs}
    missing = dict.fromkeys(specs, 0)
    n_raw = dict.fromkeys(by_topic, 0)
    had_header: dict[str, bool] = {}
    nonzero_header: dict[str, bool] = dict.fromkeys(by_topic, False)
    # header stamps kept aside until we know whether the topic's are all zero
    hstamps: dict[str, list[int]] = {n: [] for n in specs}
    first_msg: dict[str, Any] = {}
    first_problem: dict[str, str] = {}
    types = {t: rec.topics[t].type for t in by_topic}
    decode = rec.decode

    for raw in rec.raw_messages(list(by_topic)):
        topic = raw.topic
        tspecs = by_topic[topic]
        n_raw[topic] += 1
        try:
            msg = decode(types[topic], raw.data)
        except RecordingError:
            # bytes that are no message of the type (a rogue publisher's, recorded as they
            # came): no field can be read from it
            for spec in tspecs:
                missing[spec.name] += 1
            continue
        header = getattr(msg, 'header', None)
        stamp = getattr(header, 'stamp', None)
        hs = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec) if stamp is not None else None
        if topic not in first_msg:
            first_msg[topic] = msg
            had_header[topic] = hs is not None
            for spec in tspecs:             # check the paths on the first message
                try:
                    _extract(msg, steps[spec.name])
                except _FieldMissing as exc:
                    if not exc.structural:
                        first_problem[spec.name] = str(exc)
                    elif spec.optional:
                        skipped[spec.name] = f'field {spec.field} not in {types[topic]} ({exc})'
                    else:
                        raise _field_error(spec, types[topic], msg, str(exc)) from None
            tspecs[:] = [s for s in tspecs if s.name not in skipped]
            by_topic[topic] = tspecs
        if hs:
            nonzero_header[topic] = True
        for spec in tspecs:
            name = spec.name
            try:
                v = _extract(msg, steps[name])
            except _FieldMissing:
                missing[name] += 1
                continue
            values[name].append(v)
            stamps[name].append(raw.log_time_ns)
            hstamps[name].append(hs if hs is not None else raw.log_time_ns)

    out: dict[str, Signal] = {}
    for name, spec in specs.items():
        if name in skipped:
            continue
        topic = spec.topic
        if use_header[name]:
            if not had_header.get(topic, False):
                tb, st = 'log (no header)', stamps[name]
            elif not nonzero_header[topic] and n_raw[topic] > 1:
                tb, st = 'log (header stamps all zero)', stamps[name]
            else:
                tb, st = 'header', hstamps[name]
        else:
            tb, st = 'log', stamps[name]
        if not values[name]:
            if spec.optional and signals is None:
                skipped[name] = f'field {spec.field} absent in all messages'
                continue
            if topic not in first_msg:
                raise SignalDataError(f'signal {name!r}: none of the {n_raw[topic]} messages '
                                      f'of {topic} could be decoded as {types[topic]}')
            raise _field_error(spec, types[topic], first_msg[topic],
                               f'{first_problem.get(name, "absent")} (in all '
                               f'{n_raw[topic]} messages)')
        out[name] = _clean(name, spec, types[topic], n_raw[topic], missing[name], st,
                           values[name], tb, min_samples)
    return SignalSet(out, tmap, str(rec.path), skipped=skipped, truncated=rec.truncated,
                     problem=rec.problem)


# --------------------------------------------------------------------------------------------
# sets and uniform grids
# --------------------------------------------------------------------------------------------

class SignalSet:
    """Cleaned raw signals of one recording (from :func:`load_signals`).

    ``signals`` (name -> :class:`Signal`), ``topic_map``, ``recording`` (path), ``skipped``
    (optional signals not found, name -> reason), ``truncated`` / ``problem`` (of the
    recording). Index it by name; :meth:`resample` puts the signals on a common grid.
    """

    def __init__(self, signals: dict[str, Signal], topic_map: TopicMap, recording: str = '',
                 *, skipped: dict[str, str] | None = None, truncated: bool = False,
                 problem: str | None = None) -> None:
        self.signals = signals
        self.topic_map = topic_map
        self.recording = recording
        self.skipped = dict(skipped or {})
        self.truncated = truncated
        self.problem = problem

    def __getitem__(self, name: str) -> Signal:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f'no signal {name!r}; have: {", ".join(self.signals)}') from None

    def __contains__(self, name: object) -> bool:
        return name in self.signals

    def __iter__(self) -> Iterator[str]:
        return iter(self.signals)

    def __len__(self) -> int:
        return len(self.signals)

    @property
    def names(self) -> list[str]:
        return list(self.signals)

    def span_ns(self, names: Sequence[str] | None = None) -> tuple[int, int]:
        """Common time span (latest start, earliest end) of the signals, in stamp ns."""
        sigs = [self[n] for n in (names or self.names)]
        return max(s.start_ns for s in sigs), min(s.end_ns for s in sigs)

    def default_period_ns(self, names: Sequence[str] | None = None) -> float:
        """Median period of the command signal(s) if any, else of the fastest signal.

        When that signal's stamps are irregular (a realtime run: fewer than 90 % of its
        intervals equal the median), a rate within 2 % of ``1/median`` that is 1, 1.25, 1.5,
        2, 2.5, 3, 4, 5, 6 or 8 times a power of ten is taken instead, so a nominal 1 kHz loop
        whose median interval is 0.99943 ms gets a 1 ms grid; otherwise the median stays.
        """
        sigs = [self[n] for n in (names or self.names)]
        cmds = [s for s in sigs if _is_command_name(s.name)]
        sig = min(cmds or sigs, key=lambda s: s.period_ns)
        return _nice_period(sig.period_ns, np.diff(sig.stamp_ns))

    def quality(self, origin_ns: int | None = None) -> dict[str, dict[str, Any]]:
        """Per-signal quality figures (gap times from ``origin_ns``, default the common
        start)."""
        o = self.span_ns()[0] if origin_ns is None else origin_ns
        return {n: s.quality(o) for n, s in self.signals.items()}

    def resample(self, period: float | None = None, start: float | None = None,
                 end: float | None = None,
                 method: 'ResampleMethod | Mapping[str, ResampleMethod] | None' = None, *,
                 names: Sequence[str] | None = None,
                 zoh_tolerance: float = 0.5) -> 'Uniform':
        """The signals on one uniform grid.

        ``period`` (s): default :meth:`default_period_ns`. ``start`` / ``end`` (s from the
        common start, i.e. the latest first sample of the signals): default the common span
        up to the earliest last sample; clipped to it. ``method``: ``'zoh'`` (zero-order
        hold) or ``'linear'`` for all, a mapping name -> method, or None for each signal's
        own (commands ``zoh``, measurements ``linear``). ``names``: a subset of signals.
        ``zoh_tolerance``: see the module docstring (fraction of ``period``).
        """
        names = list(names) if names is not None else self.names
        for n in names:
            self[n]
        if not names:
            raise SignalDataError('no signals to resample')
        t0, t1 = self.span_ns(names)
        if t1 <= t0:
            spans = ', '.join(f'{n}: {self[n].start_ns / 1e9:.3f}..{self[n].end_ns / 1e9:.3f} s '
                              f'({self[n].time_base})' for n in names)
            raise SignalDataError(f'the signals do not overlap in time ({spans}); if their '
                                  'time bases differ, set time_base: log in the topic map')
        if period is None:
            period_ns = self.default_period_ns(names)
        else:
            if not (period > 0 and math.isfinite(period)):
                raise ValueError(f'period must be a positive number of seconds, not {period}')
            period_ns = float(period) * 1e9
        g0 = t0 if start is None else max(t0, t0 + int(round(float(start) * 1e9)))
        g1 = t1 if end is None else min(t1, t0 + int(round(float(end) * 1e9)))
        if g1 < g0:
            raise SignalDataError(f'empty time range: start {start} s, end {end} s (the common '
                                  f'span is 0 .. {(t1 - t0) / 1e9:.6g} s)')
        n_samples = int(math.floor((g1 - g0) / period_ns + 1e-9)) + 1
        if n_samples < 2:
            raise SignalDataError(f'the time range {(g1 - g0) / 1e9:.6g} s holds fewer than 2 '
                                  f'samples of period {period_ns / 1e9:.6g} s')
        k = np.arange(n_samples)
        grid_ns = g0 + np.round(k * period_ns).astype(np.int64)
        methods: dict[str, ResampleMethod] = {}
        for nm in names:
            m = method.get(nm, self[nm].method) if isinstance(method, Mapping) else \
                (method or self[nm].method)
            if m not in RESAMPLE_METHODS:
                raise ValueError(f'method must be one of {", ".join(RESAMPLE_METHODS)}, '
                                 f'not {m!r}')
            methods[nm] = m
        values: dict[str, np.ndarray] = {}
        tol = int(round(zoh_tolerance * period_ns))
        for nm in names:
            s = self[nm]
            if methods[nm] == 'zoh':
                idx = np.searchsorted(s.stamp_ns, grid_ns + tol, side='right') - 1
                values[nm] = s.value[np.clip(idx, 0, s.n - 1)]
            else:
                values[nm] = np.interp((grid_ns - g0).astype(np.float64),
                                       (s.stamp_ns - g0).astype(np.float64), s.value)
        gaps_ns = {nm: list(self[nm].gaps) for nm in names}
        quality = {nm: self[nm].quality(g0) for nm in names}
        for nm in names:
            quality[nm]['resample'] = methods[nm]
        uni = Uniform(t=k * (period_ns / 1e9), values=values, period=period_ns / 1e9,
                      start_ns=int(g0), quality=quality, methods=methods,
                      recording=self.recording, _gaps_ns=gaps_ns)
        uni._set_gaps()
        return uni


@dataclass
class Uniform:
    """Signals on a common uniform grid (from :meth:`SignalSet.resample`).

    ``t``: s from the grid start (``t[k] = k * period``); ``values``: name -> array like
    ``t``; ``period`` (s); ``start_ns``: stamp of ``t = 0``; ``quality``: per signal
    ``n_raw, n_used, missing, duplicates, out_of_order, nonfinite, gaps ([[t0, t1], ...]: the
    gaps overlapping this grid, in s of its time; t0 < 0 for one spanning the start), rate_hz,
    duration_s (of the raw signal), topic, field, unit, time_base, resample`` (the counts are
    of the whole recording, also for segments);
    ``methods``: name -> resampling method; ``offset``: time of ``t = 0`` on the grid this one
    was cut from (0 unless made by :meth:`segment` / :meth:`split`).
    """

    t: np.ndarray
    values: dict[str, np.ndarray]
    period: float
    start_ns: int
    quality: dict[str, dict[str, Any]]
    methods: dict[str, ResampleMethod] = field(default_factory=dict)
    offset: float = 0.0
    recording: str = ''
    _gaps_ns: dict[str, list[tuple[int, int]]] = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return int(self.t.size)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.values[name]
        except KeyError:
            raise KeyError(f'no signal {name!r}; have: {", ".join(self.values)}') from None

    def __contains__(self, name: object) -> bool:
        return name in self.values

    @property
    def names(self) -> list[str]:
        return list(self.values)

    @property
    def duration(self) -> float:
        """s from the first to the last grid point."""
        return float(self.t[-1]) if self.t.size else 0.0

    def _cut(self, i0: int, i1: int) -> 'Uniform':
        """Grid points ``i0 <= k < i1`` as a new grid starting at t = 0."""
        if i1 - i0 < 2:
            raise SignalDataError(f'a segment needs at least 2 samples, this one has '
                                  f'{max(i1 - i0, 0)}')
        shift = i0 * self.period
        uni = Uniform(t=np.arange(i1 - i0) * self.period,
                      values={n: v[i0:i1].copy() for n, v in self.values.items()},
                      period=self.period, start_ns=self.start_ns + int(round(shift * 1e9)),
                      quality={n: dict(q) for n, q in self.quality.items()},
                      methods=dict(self.methods), offset=self.offset + shift,
                      recording=self.recording, _gaps_ns=self._gaps_ns)
        uni._set_gaps()
        return uni

    def _set_gaps(self) -> None:
        """quality[...]['gaps']: the gaps overlapping this grid, in s of its time."""
        s0 = self.start_ns
        s1 = self.start_ns + int(round(self.duration * 1e9))
        for nm, q in self.quality.items():
            q['gaps'] = [[(a - s0) / 1e9, (b - s0) / 1e9] for a, b in self._gaps_ns.get(nm, [])
                         if b > s0 and a < s1]

    def segment(self, t0: float, t1: float) -> 'Uniform':
        """The grid points with ``t0 <= t <= t1`` (s on this grid), re-based to t = 0."""
        eps = 1e-9 * max(1.0, abs(t0), abs(t1))
        i0 = max(0, int(math.ceil((t0 - eps) / self.period)))
        i1 = min(len(self), int(math.floor((t1 + eps) / self.period)) + 1)
        return self._cut(i0, i1)

    def split(self, fraction: float = 0.7) -> tuple['Uniform', 'Uniform']:
        """(estimation, validation): the first ``fraction`` of the samples and the rest."""
        if not 0.0 < fraction < 1.0:
            raise ValueError(f'fraction must be between 0 and 1, not {fraction}')
        k = int(round(fraction * len(self)))
        return self._cut(0, k), self._cut(k, len(self))

    def gap_mask(self, names: Sequence[str] | None = None) -> np.ndarray:
        """True at grid points where none of ``names`` (default all) is inside a gap (values
        there are held or interpolated across missing data)."""
        ok = np.ones(len(self), dtype=bool)
        t_ns = self.start_ns + np.round(self.t * 1e9).astype(np.int64)
        for nm in (names or self.names):
            for a, b in self._gaps_ns.get(nm, []):
                ok &= ~((t_ns > a) & (t_ns < b))
        return ok

    def as_array(self, names: Sequence[str] | None = None) -> np.ndarray:
        """(N, len(names)) array of the named signals (default all, in order)."""
        return np.column_stack([self[n] for n in (names or self.names)])

    def summary(self) -> dict[str, Any]:
        """Grid and per-signal quality as plain data (for report.json)."""
        return {'recording': self.recording, 'period_s': self.period, 'samples': len(self),
                'duration_s': self.duration, 'start_ns': self.start_ns, 'offset_s': self.offset,
                'signals': self.quality}


__all__ = ['GAP_FACTOR', 'MIN_SAMPLES', 'Signal', 'SignalSet', 'SignalSpec', 'TopicMap',
           'Uniform', 'default_map', 'infer_machine', 'load_signals', 'numeric_fields',
           'parse_field_path']
