"""``hydro-inspect``: look at the live graph and at recordings, like ``ros2 topic`` / ``ros2 bag``.

Live commands (they honour ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE``, wait for
discovery up to ``--timeout`` seconds and say so when a topic does not exist)::

    hydro-inspect topic list [-t]
    hydro-inspect topic echo TOPIC [--once] [--count N] [--field PATH] [-l N | -f]
                                   [--flow-style]
    hydro-inspect topic hz TOPIC [--window N] [--duration S]
    hydro-inspect topic info TOPIC [-v]

Recordings (rosbag2 directories with MCAP storage, or bare ``.mcap`` files; no DDS needed)::

    hydro-inspect bag info PATH [-t] [-v] [--sort {name,type,count}] [--json]
    hydro-inspect bag echo PATH TOPIC [--count N] [--field PATH] [-l N | -f] [--flow-style]

``bag info`` prints the text of Jazzy's ``ros2 bag info`` (see :mod:`.bag_info`): without
``--sort`` that of rosbag2 0.26.5 (branch ``jazzy``: topics and services in the recording's
order, ``-v`` with request/response counts), with ``--sort`` that of rosbag2 0.26.6 and later
(sorted, ``-v`` with the size contribution of each topic and service). ``echo`` prints
messages as Jazzy's ``ros2 topic echo`` does (recorded messages are decoded into the
installed rclpy types when there are).

Exit codes: 0 ok, 1 runtime error (no such topic, not a recording, ...), 2 usage error.
Errors are one line on stderr, never a traceback.
"""
from __future__ import annotations

import argparse
import array
import dataclasses
import json
import math
import os
import re
import sys
import time
import warnings
from collections import OrderedDict
from typing import Any, Sequence

from .bag_info import SORT_METHODS

PROG = 'hydro-inspect'


class CliError(Exception):
    """A runtime error reported as one line on stderr with exit code ``code``."""

    def __init__(self, message: str, code: int = 1) -> None:
        super().__init__(message)
        self.code = code


# --------------------------------------------------------------------------------------------
# messages as ``ros2 topic echo`` prints them (rclpy messages and rosbags dataclasses alike)
# --------------------------------------------------------------------------------------------
# The rules are those of rosidl_runtime_py (jazzy) convert.py ``message_to_yaml`` /
# ``_convert_value`` and ros2topic (jazzy) verb/echo.py, in our own code:
# * a message is a mapping of its fields in definition order;
# * ``bytes`` (a ``byte`` field: b'\x00') becomes the string of its characters (chr of each
#   byte), so YAML shows it quoted and escaped: ``level: "\0"``;
# * strings, ``bytes`` and sequences (list, tuple, array.array, numpy arrays; so ``uint8[]``
#   and ``float64[9]`` are lists of numbers, ``byte[]`` a list of one-character strings) longer
#   than the truncate length (default 128) are cut there and end with ``'...'``;
# * numpy scalars become Python numbers; floats are written by PyYAML (repr: 0.1, 1.0e-05,
#   .nan, .inf);
# * yaml.dump with allow_unicode, no line wrapping; --flow-style sets default_flow_style only
#   (mappings stay in block style, sequences go flow: ``position: [0.25]``);
# * ``--field`` selecting something that is not a message prints ``str()`` of the Python
#   value: ``b'\x00'``, ``array('d', [0.25])``, ``['boom_lift']``, ``10``.

DEFAULT_TRUNCATE_LENGTH = 128


def _is_message(value: Any) -> bool:
    return hasattr(value, 'get_fields_and_field_types') or (
        dataclasses.is_dataclass(value) and not isinstance(value, type))


def _message_fields(msg: Any) -> list[str]:
    """Field names of an rclpy message or a rosbags dataclass, in definition order."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return list(msg.get_fields_and_field_types())
    return [f.name for f in dataclasses.fields(msg) if not f.name.startswith('__')
            and not str(f.type).startswith('ClassVar')]


def to_yaml_data(value: Any, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH) -> Any:
    """``value`` (message, sequence, scalar) as the data ``ros2 topic echo`` dumps to YAML."""
    import numpy
    limit = truncate_length
    if isinstance(value, bytes):
        cut = limit is not None and len(value) > limit
        text = ''.join(chr(c) for c in (value[:limit] if cut else value))
        return text + '...' if cut else text
    if isinstance(value, str):
        return value[:limit] + '...' if limit is not None and len(value) > limit else value
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        cut = limit is not None and len(value) > limit
        items = [to_yaml_data(v, limit) for v in (value[:limit] if cut else value)]
        return items + ['...'] if cut else items
    if isinstance(value, dict):
        return {to_yaml_data(k, None): to_yaml_data(v, limit) for k, v in value.items()}
    if isinstance(value, numpy.generic):
        return value.item()
    if isinstance(value, (bool, float, int)):
        return value
    return OrderedDict((name, to_yaml_data(getattr(value, name, None), limit))
                       for name in _message_fields(value))


_DUMPER: Any = None


def _yaml_dump(data: Any, flow_style: bool = False) -> str:
    global _DUMPER
    import yaml
    if _DUMPER is None:
        class EchoDumper(yaml.Dumper):
            """yaml.Dumper that writes an OrderedDict as a plain mapping in its own order."""

        def represent_ordered(dumper: Any, mapping: OrderedDict) -> Any:
            return yaml.nodes.MappingNode('tag:yaml.org,2002:map', [
                (dumper.represent_data(k), dumper.represent_data(v)) for k, v in mapping.items()])

        EchoDumper.add_representer(OrderedDict, represent_ordered)
        _DUMPER = EchoDumper
    return yaml.dump(data, Dumper=_DUMPER, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=flow_style)


def format_message(msg: Any, field: str | None = None, *,
                   truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH,
                   flow_style: bool = False) -> str:
    """``msg`` (or one field of it) as ``ros2 topic echo`` prints it, ending with ``---``."""
    value = select_field(msg, field) if field else msg
    if _is_message(value):
        return _yaml_dump(to_yaml_data(value, truncate_length), flow_style) + '---'
    return f'{value}\n---'


_FIELD_PART = re.compile(r'^([A-Za-z_][A-Za-z0-9_]*)((?:\[-?\d+\])*)$')


def select_field(msg: Any, path: str, *, names_only: bool = False) -> Any:
    """The value at ``path`` (``header.stamp``, ``position[0]``) of ``msg``.

    Empty parts are skipped (``ros2 topic echo --field`` does so); ``[index]`` is our
    addition. With ``names_only`` the indexes are not applied (to check a path against an
    empty message of the type before any message arrived).
    """
    parts = [p for p in path.split('.') if p]
    if not parts:
        raise CliError(f'invalid field path {path!r} (use names and [index], e.g. '
                       'header.stamp or position[0])', 2)
    value = msg
    for part in parts:
        m = _FIELD_PART.match(part)
        if not m:
            raise CliError(f'invalid field path {path!r} (use names and [index], e.g. '
                           'header.stamp or position[0])', 2)
        name, indexes = m.group(1), m.group(2)
        if name.startswith('_') or not hasattr(value, name):
            have = _message_fields(value) if _is_message(value) else []
            raise CliError(f'field {name!r} of {path!r} does not exist; fields here: '
                           f'{", ".join(have) or "(none)"}', 2)
        value = getattr(value, name)
        if names_only and indexes:
            return value
        for idx in re.findall(r'\[(-?\d+)\]', indexes):
            try:
                value = value[int(idx)]
            except (IndexError, TypeError):
                raise CliError(f'index [{idx}] of {path!r} is out of range', 1) from None
    return value


# --------------------------------------------------------------------------------------------
# live graph
# --------------------------------------------------------------------------------------------

class _Live:
    """An rclpy node for one command; closed by :meth:`close`."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        self.rclpy = rclpy
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'hydro_inspect_{os.getpid()}',
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.executor.spin_once(timeout_sec=min(left, 0.1))

    def topics(self) -> dict[str, list[str]]:
        return dict(self.node.get_topic_names_and_types())

    def wait_for_publishers(self, topic: str, timeout: float) -> list[Any]:
        """Publisher endpoint infos of ``topic``; CliError when none appear in ``timeout``."""
        end = time.monotonic() + timeout
        while True:
            infos = self.node.get_publishers_info_by_topic(topic)
            if infos:
                return infos
            if time.monotonic() >= end:
                known = sorted(self.topics())
                hint = 'no topics are visible' if not known else \
                    f'visible topics: {", ".join(known)}'
                raise CliError(f'topic {topic} does not exist: no publisher appeared within '
                               f'{timeout:g} s ({hint}; ROS_DOMAIN_ID='
                               f'{os.environ.get("ROS_DOMAIN_ID", "0")})')
            self.spin(0.05)

    def close(self) -> None:
        try:
            self.executor.shutdown(timeout_sec=0.1)
            self.node.destroy_node()
        finally:
            if self.rclpy.ok():
                self.rclpy.shutdown()


def _message_class(msgtype: str) -> Any:
    import importlib
    try:
        pkg, kind, name = msgtype.split('/')
    except ValueError:
        raise CliError(f'{msgtype!r} is not a message type name (pkg/msg/Type)') from None
    try:
        return getattr(importlib.import_module(f'{pkg}.{kind}'), name)
    except (ImportError, AttributeError):
        raise CliError(f'message type {msgtype} is not installed in this Python environment '
                       f'(install the package {pkg})') from None


def _echo_qos(infos: Sequence[Any]) -> Any:
    """KEEP_LAST(100), reliable/transient-local only when every publisher offers it."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    qos = [i.qos_profile for i in infos]
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in qos)
    transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in qos)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=100,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)


def _topic_type(live: _Live, topic: str, infos: Sequence[Any]) -> str:
    types = sorted({i.topic_type for i in infos})
    if len(types) > 1:
        print(f'{PROG}: warning: {topic} has several types {types}; using {types[0]}',
              file=sys.stderr)
    return types[0]


def _resolve(topic: str) -> str:
    if not topic.startswith('/'):
        topic = '/' + topic
    return topic


def cmd_topic_list(args: argparse.Namespace) -> int:
    live = _Live()
    try:
        live.spin(args.spin_time)
        topics = live.topics()
    finally:
        live.close()
    for name in sorted(topics):
        if args.show_types:
            print(f'{name} [{", ".join(topics[name])}]')
        else:
            print(name)
    return 0


def cmd_topic_info(args: argparse.Namespace) -> int:
    topic = _resolve(args.topic)
    live = _Live()
    try:
        end = time.monotonic() + args.timeout
        while topic not in live.topics():
            if time.monotonic() >= end:
                raise CliError(f'topic {topic} does not exist (not seen on the graph within '
                               f'{args.timeout:g} s; ROS_DOMAIN_ID='
                               f'{os.environ.get("ROS_DOMAIN_ID", "0")})')
            live.spin(0.05)
        live.spin(0.3)  # let the rest of the endpoints be discovered
        types = live.topics().get(topic, [])
        pubs = live.node.get_publishers_info_by_topic(topic)
        subs = live.node.get_subscriptions_info_by_topic(topic)
    finally:
        live.close()
    print(f'Type: {", ".join(types)}')
    print(f'Publisher count: {len(pubs)}')
    if args.verbose:
        for info in pubs:
            print('\n' + str(info))
    print(f'Subscription count: {len(subs)}')
    if args.verbose:
        for info in subs:
            print('\n' + str(info))
    return 0


def cmd_topic_echo(args: argparse.Namespace) -> int:
    topic = _resolve(args.topic)
    limit = 1 if args.once else args.count
    live = _Live()
    try:
        infos = live.wait_for_publishers(topic, args.timeout)
        msgtype = _topic_type(live, topic, infos)
        cls = _message_class(msgtype)
        if args.field:
            # a wrong path is a usage error, found before any message arrives
            select_field(cls(), args.field, names_only=True)
        received = 0
        truncate = None if args.full_length else args.truncate_length

        def on_message(msg: Any) -> None:
            nonlocal received
            if limit and received >= limit:
                return
            received += 1
            print(format_message(msg, args.field, truncate_length=truncate,
                                 flow_style=args.flow_style), flush=True)

        live.node.create_subscription(cls, topic, on_message, _echo_qos(infos))
        while not limit or received < limit:
            live.executor.spin_once(timeout_sec=0.1)
    except KeyboardInterrupt:
        return 0
    finally:
        live.close()
    return 0


def hz_statistics(stamps: Sequence[float]) -> dict[str, float] | None:
    """Rate and period statistics of arrival times (s), as ``ros2 topic hz`` prints them."""
    if len(stamps) < 2:
        return None
    periods = [b - a for a, b in zip(stamps, stamps[1:])]
    n = len(periods)
    mean = sum(periods) / n
    std = math.sqrt(sum((p - mean) ** 2 for p in periods) / n)
    return {'rate': 1.0 / mean if mean > 0 else float('inf'), 'min': min(periods),
            'max': max(periods), 'std': std, 'window': n + 1}


def _print_hz(stats: dict[str, float]) -> None:
    print(f'average rate: {stats["rate"]:.3f}\n'
          f'\tmin: {stats["min"]:.6f}s max: {stats["max"]:.6f}s std dev: {stats["std"]:.5f}s '
          f'window: {stats["window"]}', flush=True)


def cmd_topic_hz(args: argparse.Namespace) -> int:
    from collections import deque
    topic = _resolve(args.topic)
    live = _Live()
    try:
        infos = live.wait_for_publishers(topic, args.timeout)
        cls = _message_class(_topic_type(live, topic, infos))
        stamps: deque[float] = deque(maxlen=args.window)
        clock = time.monotonic

        received = [0]

        def on_message(_: bytes) -> None:
            stamps.append(clock())
            received[0] += 1

        live.node.create_subscription(cls, topic, on_message, _echo_qos(infos), raw=True)
        start = clock()
        next_print = start + 1.0
        last_count = -1
        while args.duration is None or clock() - start < args.duration:
            live.executor.spin_once(timeout_sec=0.05)
            if clock() >= next_print:
                next_print += 1.0
                stats = hz_statistics(list(stamps))
                if stats and received[0] != last_count:
                    _print_hz(stats)
                elif args.duration is None:
                    print('no new messages', flush=True)
                last_count = received[0]
        stats = hz_statistics(list(stamps))
        if stats is None:
            raise CliError(f'fewer than 2 messages on {topic} within {args.duration:g} s: '
                           'no rate to report')
        if received[0] != last_count:
            _print_hz(stats)
    except KeyboardInterrupt:
        return 0
    finally:
        live.close()
    return 0


# --------------------------------------------------------------------------------------------
# recordings
# --------------------------------------------------------------------------------------------

def _open(path: str) -> Any:
    from .bag import open_recording
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        return open_recording(path)


def _warn_about_state(rec: Any, shown_count: int | None) -> None:
    """Damage and unclosed files go to stderr: stdout keeps the exact ros2 bag info text."""
    if rec.problem:
        print(f'{PROG}: warning: {rec.path}: {rec.problem}', file=sys.stderr)
    elif not rec.complete:
        print(f'{PROG}: warning: {rec.path}: not closed (an MCAP file has no summary and '
              'footer)', file=sys.stderr)
    if shown_count is not None and shown_count != rec.message_count:
        print(f'{PROG}: warning: {rec.path}: metadata.yaml counts {shown_count} messages, '
              f'{rec.message_count} are readable', file=sys.stderr)


def cmd_bag_info(args: argparse.Namespace) -> int:
    from . import bag_info
    rec = _open(args.path)
    if args.json:
        print(json.dumps(rec.info(), indent=2))
        return 0
    summary = bag_info.summary_of(rec, args.path)
    if args.topic_name and args.verbose:
        print(bag_info.BOTH_FLAGS_WARNING, flush=True)
    if args.verbose and args.sort is None:       # rosbag2 0.26.5 (branch jazzy)
        text = bag_info.format_verbose(summary, None, bag_info.verbose_services(summary))
    elif args.verbose:                           # rosbag2 0.26.6 and later
        sizes, services = bag_info.verbose_details(summary)
        text = bag_info.format_verbose(summary, sizes, services, args.sort)
    elif args.topic_name:
        text = bag_info.format_topic_names(summary, args.sort)
    else:
        text = bag_info.format_info(summary, args.sort)
    sys.stdout.write(text)
    sys.stdout.flush()
    _warn_about_state(rec, summary.message_count if rec.metadata is not None else None)
    return 0


class _RclpyLike:
    """A decoded message of a type without an installed Python package, holding what an rclpy
    message of the type would hold: ``bytes`` for a ``byte``, ``array.array`` for a numeric
    sequence, a numpy array for a numeric fixed-size array, lists otherwise."""

    def __init__(self, msgtype: str, values: dict[str, Any]) -> None:
        self.__dict__.update(values)
        self.__type = msgtype
        self.__names = list(values)

    def get_fields_and_field_types(self) -> dict[str, str]:
        return dict.fromkeys(self.__names, '')

    def __repr__(self) -> str:
        """As rclpy's: ``pkg.msg.Type(a=1, b=[0.5])``, numeric sequences without ``array()``."""
        args = []
        for name in self.__names:
            value = getattr(self, name)
            text = repr(value)
            if isinstance(value, array.array):
                text = text[len("array('X', "):-1] if len(value) else '[]'
            args.append(f'{name}={text}')
        return f'{self.__type.replace("/", ".")}({", ".join(args)})'


_TYPECODES = {'float32': 'f', 'float64': 'd', 'int8': 'b', 'uint8': 'B', 'int16': 'h',
              'uint16': 'H', 'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q'}


def _rclpy_like(value: Any, desc: Any, fielddefs: dict[str, Any]) -> Any:
    """``value`` of a rosbags dataclass, described by rosbags' ``(Nodetype, ...)`` ``desc``,
    as rclpy's generated code would hold it (rosidl_generator_py _msg.py.em)."""
    import numpy
    kind, arg = int(desc[0]), desc[1]
    if kind == 1:                                   # BASE: (name, string bound)
        if arg[0] in ('byte', 'octet'):
            return bytes([int(value)])
        return value.item() if isinstance(value, numpy.generic) else value
    if kind == 2:                                   # NAME: a nested message
        return _rclpy_message(value, arg, fielddefs)
    (sub_kind, sub_arg), _ = arg[0], arg[1]         # ARRAY (3) or SEQUENCE (4) of sub
    if int(sub_kind) == 1 and sub_arg[0] in ('byte', 'octet'):
        return [bytes([int(b)]) for b in value]
    if int(sub_kind) == 1 and sub_arg[0] in _TYPECODES:
        if kind == 4:
            return array.array(_TYPECODES[sub_arg[0]], [v.item() if isinstance(
                v, numpy.generic) else v for v in value])
        return numpy.asarray(value)
    return [_rclpy_like(v, arg[0], fielddefs) for v in value]


def _rclpy_message(msg: Any, msgtype: str, fielddefs: dict[str, Any]) -> Any:
    fields = fielddefs.get(msgtype)
    if fields is None:
        return msg                                  # unknown: printed field by field as is
    return _RclpyLike(msgtype, {name: _rclpy_like(getattr(msg, name), desc, fielddefs)
                                for name, desc in fields[1]})


def _recording_fielddefs(rec: Any) -> dict[str, Any]:
    """rosbags field descriptions of the Jazzy types and of the recording's ros2msg schemas."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    fielddefs = dict(get_typestore(Stores.ROS2_JAZZY).fielddefs)
    for info in rec.file_infos:
        for schema in info.schemas.values():
            if schema.encoding != 'ros2msg':
                continue
            try:
                fielddefs.update(get_types_from_msg(bytes(schema.data).decode('utf-8'),
                                                    schema.name))
            except Exception:  # noqa: BLE001 - rosbags parser errors are varied
                continue
    return fielddefs


def _bag_decoder(rec: Any, msgtype: str) -> Any:
    """``data -> message``: the installed rclpy type when there is one (so a message prints
    exactly as ``ros2 topic echo`` prints it when the bag is played), else rosbags with the
    recording's own schemas, converted to what rclpy would hold."""
    try:
        cls = _message_class(msgtype)
        from rclpy.serialization import deserialize_message
    except (CliError, ImportError, ValueError):
        fielddefs = _recording_fielddefs(rec)
        return lambda data: _rclpy_message(rec.decode(msgtype, data), msgtype, fielddefs)

    def decode(data: bytes) -> Any:
        try:
            return deserialize_message(data, cls)
        except Exception as exc:  # noqa: BLE001 - rclpy raises several error types
            from .errors import RecordingError
            raise RecordingError(f'cannot decode a {msgtype} message '
                                 f'({type(exc).__name__}: {exc})') from None
    return decode


def cmd_bag_echo(args: argparse.Namespace) -> int:
    from .errors import TruncatedRecordingError
    rec = _open(args.path)
    info = rec.topic(args.topic)
    decode = _bag_decoder(rec, info.type)
    limit = None if args.full_length else args.truncate_length
    shown = 0
    try:
        for raw in rec.raw_messages([info.name], strict=True):
            msg = decode(raw.data)
            if shown == 0 and args.field:
                select_field(msg, args.field)
            print(format_message(msg, args.field, truncate_length=limit,
                                 flow_style=args.flow_style), flush=False)
            shown += 1
            if args.count and shown >= args.count:
                break
    except TruncatedRecordingError as exc:
        sys.stdout.flush()
        print(f'{PROG}: warning: {exc} (printed {shown} messages of {info.name})',
              file=sys.stderr)
    sys.stdout.flush()
    return 0


# --------------------------------------------------------------------------------------------
# argument parsing
# --------------------------------------------------------------------------------------------

def _number(convert: type, lowest: float, strict: bool):
    """An argparse type: ``convert(text)`` (int or float), at least ``lowest`` (above it when
    ``strict``), with the one-line error argparse prints."""
    what = 'a whole number' if convert is int else 'a number'

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'expected {what}, got {text!r}') from None
        if not (value > lowest if strict else value >= lowest):
            bound = f"{'>' if strict else '>='} {lowest:g}"
            shown = value if convert is int else f'{value:g}'
            raise argparse.ArgumentTypeError(f'expected a number {bound}, got {shown}')
        return value
    return parse


_positive_int = _number(int, 1, strict=False)
_positive_float = _number(float, 0, strict=True)
_unsigned_int = _number(int, 0, strict=False)


def _add_echo_format_arguments(p: argparse.ArgumentParser) -> None:
    """The output options of ros2 topic echo that shape the YAML text."""
    p.add_argument('--full-length', '-f', action='store_true',
                   help='print all elements of arrays, bytes and strings longer than '
                        '--truncate-length (by default they are cut there and end with ...)')
    p.add_argument('--truncate-length', '-l', type=_unsigned_int,
                   default=DEFAULT_TRUNCATE_LENGTH, metavar='N',
                   help='length to cut arrays, bytes and strings to (default '
                        f'{DEFAULT_TRUNCATE_LENGTH})')
    p.add_argument('--flow-style', action='store_true',
                   help='print sequences in YAML flow style ([a, b])')


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hydro-inspect`` (every command has ``--help``)."""
    parser = argparse.ArgumentParser(
        prog=PROG, description='Inspect the live ROS 2 graph and rosbag2/MCAP recordings.',
        epilog='Live commands use ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE from the '
               'environment. Exit codes: 0 ok, 1 runtime error, 2 usage error.')
    groups = parser.add_subparsers(dest='group', metavar='{topic,bag}', required=True)

    topic = groups.add_parser('topic', help='live topics (like ros2 topic)',
                              description='Live topics on the ROS graph.')
    tsub = topic.add_subparsers(dest='command', metavar='{list,echo,hz,info}', required=True)

    p = tsub.add_parser('list', help='list topics', description='List the topics on the graph.')
    p.add_argument('-t', '--show-types', action='store_true', help='show the type of each topic')
    p.add_argument('--spin-time', type=_positive_float, default=2.0, metavar='S',
                   help='seconds to listen for discovery (default 2)')
    p.set_defaults(func=cmd_topic_list)

    p = tsub.add_parser('echo', help='print messages of a topic',
                        description='Print the messages of a topic as YAML, as ros2 topic '
                                    'echo of ROS 2 Jazzy prints them.')
    p.add_argument('topic', help='topic name, e.g. /crane/joint_states')
    p.add_argument('--once', action='store_true', help='print one message and exit')
    p.add_argument('--count', type=_positive_int, default=0, metavar='N',
                   help='print N messages and exit')
    p.add_argument('--field', metavar='PATH', help='print only this field, e.g. header.stamp '
                   'or position[0] (a value that is not a message is printed as Python prints '
                   'it, as ros2 topic echo does)')
    p.add_argument('--timeout', type=_positive_float, default=5.0, metavar='S',
                   help='seconds to wait for a publisher (default 5)')
    _add_echo_format_arguments(p)
    p.set_defaults(func=cmd_topic_echo)

    p = tsub.add_parser('hz', help='print the rate of a topic',
                        description='Print the average rate and period statistics of a topic.')
    p.add_argument('topic', help='topic name')
    p.add_argument('--window', type=_positive_int, default=10000, metavar='N',
                   help='messages in the statistics window (default 10000)')
    p.add_argument('--duration', type=_positive_float, default=None, metavar='S',
                   help='measure S seconds, print the result and exit (default: until Ctrl-C)')
    p.add_argument('--timeout', type=_positive_float, default=5.0, metavar='S',
                   help='seconds to wait for a publisher (default 5)')
    p.set_defaults(func=cmd_topic_hz)

    p = tsub.add_parser('info', help='type and endpoint counts of a topic',
                        description='Print the type and the publisher/subscription counts.')
    p.add_argument('topic', help='topic name')
    p.add_argument('-v', '--verbose', action='store_true', help='show each endpoint and its QoS')
    p.add_argument('--timeout', type=_positive_float, default=5.0, metavar='S',
                   help='seconds to wait for the topic to appear (default 5)')
    p.set_defaults(func=cmd_topic_info)

    bag = groups.add_parser('bag', help='recordings (like ros2 bag)',
                            description='rosbag2 recordings (MCAP storage) and bare MCAP files.')
    bsub = bag.add_subparsers(dest='command', metavar='{info,echo}', required=True)
    p = bsub.add_parser('info', help='summary of a recording',
                        description='Files, size, duration, start, end, topics and services '
                                    'of a recording, printed exactly as ros2 bag info of ROS 2 '
                                    'Jazzy prints them (for a directory: the values of its '
                                    'metadata.yaml). Without --sort: the text of rosbag2 '
                                    '0.26.5 (branch jazzy), topics and services in the '
                                    "recording's order (metadata.yaml's; for a bare .mcap "
                                    'file the order rosbag2_storage_mcap lists its channels '
                                    'in). With --sort: the text of rosbag2 0.26.6 and later. '
                                    'Damage and unclosed files are reported on stderr.')
    p.add_argument('path', help='rosbag2 directory or .mcap file')
    p.add_argument('-s', '--storage', default='', choices=['mcap'],
                   help='storage of the bag (only mcap; detected by default)')
    p.add_argument('-t', '--topic-name', action='store_true',
                   help='only print the topic names (services excluded), in the '
                        "recording's order (sorted with --sort)")
    p.add_argument('-v', '--verbose', action='store_true',
                   help='print the request/response counts of each service instead of its '
                        'event count (rosbag2 0.26.5: reads the service event messages of '
                        'each file listed in the metadata, opened as <bag path>/<file>; for '
                        'a bare .mcap file that is a path under the file itself and rosbag2 '
                        '0.26.5 fails, so does this); with --sort also the size contribution '
                        'of each topic and service, as 0.26.6+ prints it (reads all messages)')
    p.add_argument('--sort', default=None, choices=list(SORT_METHODS),
                   help='sort topics and services by name, type or count, as ros2 bag info '
                        'of rosbag2 0.26.6 and later does (there the default is name; -v '
                        "then adds Size Contribution). Without --sort: the recording's "
                        'order and text of rosbag2 0.26.5, the jazzy branch')
    p.add_argument('--json', action='store_true',
                   help='print the summary as JSON (hydro-inspect only; readable counts)')
    p.set_defaults(func=cmd_bag_info)
    p = bsub.add_parser('echo', help='print recorded messages of a topic',
                        description='Print the recorded messages of a topic as YAML, as '
                                    'ros2 topic echo of ROS 2 Jazzy prints them when the bag '
                                    'is played.')
    p.add_argument('path', help='rosbag2 directory or .mcap file')
    p.add_argument('topic', help='topic name')
    p.add_argument('--count', type=_positive_int, default=0, metavar='N',
                   help='print the first N messages only')
    p.add_argument('--field', metavar='PATH', help='print only this field, e.g. header.stamp '
                   'or position[0] (a value that is not a message is printed as Python prints '
                   'it, as ros2 topic echo does)')
    _add_echo_format_arguments(p)
    p.set_defaults(func=cmd_bag_echo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``hydro-inspect``; returns the exit code."""
    from .errors import RecordingError
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return exc.code
    except RecordingError as exc:
        print(f'{PROG}: error: {exc}', file=sys.stderr)
        return 1
    except BrokenPipeError:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except OSError:
            pass
        return 0
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - one line, no traceback
        print(f'{PROG}: error: {type(exc).__name__}: {exc}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
