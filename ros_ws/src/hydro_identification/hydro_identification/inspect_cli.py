"""``hydro-inspect``: look at the live graph and at recordings, like ``ros2 topic`` / ``ros2 bag``.

Live commands (they honour ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE``, wait for
discovery up to ``--timeout`` seconds and say so when a topic does not exist)::

    hydro-inspect topic list [-t]
    hydro-inspect topic echo TOPIC [--once] [--count N] [--field PATH]
    hydro-inspect topic hz TOPIC [--window N] [--duration S]
    hydro-inspect topic info TOPIC [-v]

Recordings (rosbag2 directories with MCAP storage, or bare ``.mcap`` files; no DDS needed)::

    hydro-inspect bag info PATH [--json]
    hydro-inspect bag echo PATH TOPIC [--count N] [--field PATH]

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
from datetime import datetime, timezone
from typing import Any, Sequence

PROG = 'hydro-inspect'


class CliError(Exception):
    """A runtime error reported as one line on stderr with exit code ``code``."""

    def __init__(self, message: str, code: int = 1) -> None:
        super().__init__(message)
        self.code = code


# --------------------------------------------------------------------------------------------
# message -> plain data -> YAML-like text (for rclpy messages and rosbags dataclasses alike)
# --------------------------------------------------------------------------------------------

def to_plain(value: Any) -> Any:
    """A message (rclpy or rosbags), array or scalar as dicts, lists and scalars."""
    if hasattr(value, 'get_fields_and_field_types'):
        return {name: to_plain(getattr(value, name))
                for name in value.get_fields_and_field_types()}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if not f.name.startswith('__')}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, array.array):
        return value.tolist()
    if hasattr(value, 'tolist') and hasattr(value, 'dtype'):  # numpy arrays and scalars
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    return value


def _yaml_text(data: Any) -> str:
    import yaml
    if not isinstance(data, (dict, list)):
        return yaml.safe_dump(data, allow_unicode=True, width=sys.maxsize,
                              default_flow_style=False, explicit_end=False).replace(
                                  '\n...\n', '\n')
    return yaml.safe_dump(data, allow_unicode=True, width=sys.maxsize, sort_keys=False,
                          default_flow_style=False)


def format_message(msg: Any, field: str | None = None) -> str:
    """``msg`` (or one field of it) as ``ros2 topic echo`` prints it, ending with ``---``."""
    value = select_field(msg, field) if field else msg
    return _yaml_text(to_plain(value)) + '---'


_FIELD_PART = re.compile(r'^([A-Za-z_][A-Za-z0-9_]*)((?:\[-?\d+\])*)$')


def select_field(msg: Any, path: str, *, names_only: bool = False) -> Any:
    """The value at ``path`` (``header.stamp``, ``position[0]``) of ``msg``.

    With ``names_only`` the indexes are not applied (to check a path against an empty
    message of the type before any message arrived).
    """
    value = msg
    for part in path.split('.'):
        m = _FIELD_PART.match(part)
        if not m:
            raise CliError(f'invalid field path {path!r} (use names and [index], e.g. '
                           'header.stamp or position[0])', 2)
        name, indexes = m.group(1), m.group(2)
        if name.startswith('_') or not hasattr(value, name):
            have = list(to_plain(value)) if isinstance(to_plain(value), dict) else []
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
    pkg, kind, name = msgtype.split('/')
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

        def on_message(msg: Any) -> None:
            nonlocal received
            if limit and received >= limit:
                return
            received += 1
            print(format_message(msg, args.field), flush=True)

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

def _size_text(n: int) -> str:
    for unit in ('B', 'KiB', 'MiB', 'GiB'):
        if n < 1024 or unit == 'GiB':
            return f'{n} B' if unit == 'B' else f'{n:.1f} {unit}'
        n /= 1024  # type: ignore[assignment]
    return f'{n} B'  # pragma: no cover


def _time_text(ns: int | None) -> str:
    if ns is None:
        return '(no messages)'
    dt = datetime.fromtimestamp(ns / 1e9, tz=timezone.utc).astimezone()
    return f'{dt:%b %d %Y %H:%M:%S}.{ns % 1_000_000_000:09d} ({ns // 1_000_000_000}.' \
           f'{ns % 1_000_000_000:09d})'


def _open(path: str) -> Any:
    from .bag import open_recording
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        return open_recording(path)


def cmd_bag_info(args: argparse.Namespace) -> int:
    rec = _open(args.path)
    if args.json:
        print(json.dumps(rec.info(), indent=2))
        return 0
    pad = 19
    print()
    files = [p.name for p in rec.files]
    print('Files:'.ljust(pad) + ('\n' + ' ' * pad).join(files))
    print('Bag size:'.ljust(pad) + _size_text(rec.size_bytes))
    print('Storage id:'.ljust(pad) + rec.storage_identifier)
    print('ROS Distro:'.ljust(pad) + (rec.ros_distro or 'unknown'))
    print('Duration:'.ljust(pad) + f'{rec.duration_s:.9f}s')
    print('Start:'.ljust(pad) + _time_text(rec.start_ns))
    print('End:'.ljust(pad) + _time_text(rec.end_ns))
    print('Messages:'.ljust(pad) + str(rec.message_count))
    lines = [f'Topic: {t.name} | Type: {t.type} | Count: {t.count} | '
             f'Serialization Format: {t.serialization_format}' for t in rec.topics.values()]
    print('Topic information: ' + ('\n' + ' ' * pad).join(lines) if lines
          else 'Topic information: (none)')
    state = 'complete' if rec.complete else 'TRUNCATED' if rec.truncated else 'not closed'
    print('State:'.ljust(pad) + state)
    if rec.problem:
        print('Problem:'.ljust(pad) + rec.problem)
        print(f'{PROG}: warning: {rec.path}: {rec.problem}', file=sys.stderr)
    return 0


def cmd_bag_echo(args: argparse.Namespace) -> int:
    from .errors import TruncatedRecordingError
    rec = _open(args.path)
    info = rec.topic(args.topic)
    shown = 0
    try:
        for raw in rec.raw_messages([info.name], strict=True):
            msg = rec.decode(info.type, raw.data)
            if shown == 0 and args.field:
                select_field(msg, args.field)
            print(format_message(msg, args.field), flush=False)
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

def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a whole number, got {text!r}') from None
    if value < 1:
        raise argparse.ArgumentTypeError(f'expected a number >= 1, got {value}')
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f'expected a number > 0, got {value:g}')
    return value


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
                        description='Print the messages of a topic as YAML, like ros2 topic echo.')
    p.add_argument('topic', help='topic name, e.g. /crane/joint_states')
    p.add_argument('--once', action='store_true', help='print one message and exit')
    p.add_argument('--count', type=_positive_int, default=0, metavar='N',
                   help='print N messages and exit')
    p.add_argument('--field', metavar='PATH', help='print only this field, e.g. header.stamp '
                   'or position[0]')
    p.add_argument('--timeout', type=_positive_float, default=5.0, metavar='S',
                   help='seconds to wait for a publisher (default 5)')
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
                        description='Files, size, duration, start, end and topics of a '
                                    'recording, like ros2 bag info.')
    p.add_argument('path', help='rosbag2 directory or .mcap file')
    p.add_argument('--json', action='store_true', help='print the summary as JSON')
    p.set_defaults(func=cmd_bag_info)
    p = bsub.add_parser('echo', help='print recorded messages of a topic',
                        description='Print the recorded messages of a topic as YAML.')
    p.add_argument('path', help='rosbag2 directory or .mcap file')
    p.add_argument('topic', help='topic name')
    p.add_argument('--count', type=_positive_int, default=0, metavar='N',
                   help='print the first N messages only')
    p.add_argument('--field', metavar='PATH', help='print only this field')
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
