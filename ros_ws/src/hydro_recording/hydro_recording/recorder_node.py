"""The recorder node: records topics, as serialized CDR, into a rosbag2 directory with MCAP
storage.

It writes what ``ros2 bag record -s mcap`` writes on ROS 2 Jazzy: a directory holding
``metadata.yaml`` (rosbag2 version 9, per topic the offered QoS profiles and the
``RIHS01_`` type description hash, as the publishers announce them on the graph) and one MCAP
file (profile ``ros2``, one schema per type in ``ros2msg`` encoding, one channel per topic in
``cdr`` encoding, with ``offered_qos_profiles`` and ``topic_type_hash`` channel metadata, and a
``rosbag2`` metadata record).

Messages are taken from raw subscriptions (``raw=True``) and appended to the file as they came
off the wire: nothing is decoded or re-encoded on the hot path. The log time of a message is
its DDS reception time (wall clock ns, as rosbag2 logs it) or, with ``use_sim_time:=true``,
the node clock at receipt; the header stamps stay inside the messages.

Crash safety: the MCAP chunk in progress is finished and flushed to the operating system every
``flush_period`` seconds, and ``metadata.yaml`` is rewritten atomically (temporary file +
rename) at start, whenever a topic is added, and at every flush. A recorder killed with
SIGKILL therefore leaves an MCAP file without footer that is readable up to its last flush
(:func:`hydro_recording.bag.open_recording` reads it and says it is truncated). On
SIGINT/SIGTERM the recorder drains what is queued, writes the summary, footer and final
metadata, and exits 0.

Run it as its own process::

    python -m hydro_recording.recorder_node --ros-args -p output:=run/bag \\
        -p topics:="['/clock','/crane/joint_states']"
    python -m hydro_recording.recorder_node --ros-args -p output:=run/bag \\
        -p machine:=MACHINE

Parameters: ``output`` (directory, must not exist or be empty; default
``rosbag2_YYYY_MM_DD-HH_MM_SS``), ``topics`` (list of topic names), ``machine`` (an
installed machine, :mod:`hydro_msgs_py.plugins`: record all its topics), ``all`` (record
every topic that appears), ``flush_period`` (s, default 0.5), ``poll_period`` (s, default 0.2),
``compression`` (``none``, ``zstd`` or ``lz4`` MCAP chunk compression; default ``none`` as
rosbag2's default preset).

The file-writing part (:class:`Rosbag2McapWriter`) knows nothing of ROS and can be used alone.
"""
from __future__ import annotations

import bisect
import heapq
import importlib
import json
import math
import os
import re
import signal
import struct
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Sequence

import yaml
from mcap.writer import CompressionType, Writer as McapFileWriter

if TYPE_CHECKING:       # rclpy is imported where the node is made (the top part is ROS-free)
    from rclpy.subscription import Subscription

ROS_DISTRO = 'jazzy'
ROSBAG2_VERSION = 9
_INFINITE_NS = 9223372036854775807
_COMPRESSION = {'none': CompressionType.NONE, '': CompressionType.NONE,
                'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}

# --------------------------------------------------------------------------------------------
# ROS-free part: message definitions, QoS dictionaries, the rosbag2/MCAP writer
# --------------------------------------------------------------------------------------------

class _Rosbag2Dumper(yaml.SafeDumper):
    """YAML as rosbag2 (yaml-cpp) emits it: indented block sequences, ``~`` for null."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> Any:
        return super().increase_indent(flow, False)


_Rosbag2Dumper.add_representer(
    type(None), lambda dumper, _: dumper.represent_scalar('tag:yaml.org,2002:null', '~'))


def _dump_yaml(data: Any) -> str:
    return yaml.dump(data, Dumper=_Rosbag2Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=1 << 20)


_typestore = None


def _jazzy_typestore() -> Any:
    global _typestore
    if _typestore is None:
        from rosbags.typesys import Stores, get_typestore
        _typestore = get_typestore(Stores.ROS2_JAZZY)
    return _typestore


def _register_from_share(store: Any, msgtype: str) -> bool:
    """Register ``msgtype`` (and, recursively, what it uses) from ``share/<pkg>/msg/<T>.msg``."""
    from rosbags.typesys import get_types_from_msg
    pkg, _, name = msgtype.split('/')
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory(pkg))
    except Exception:  # noqa: BLE001 - not installed in an ament prefix
        share = Path(sys.prefix) / 'share' / pkg
    path = share / 'msg' / f'{name}.msg'
    if not path.is_file():
        return False
    store.register(get_types_from_msg(path.read_text(), msgtype))
    return True


def message_definition(msgtype: str) -> tuple[str, str, str]:
    """The ``ros2msg`` definition text of ``msgtype`` as rosbag2 embeds it in MCAP schemas.

    Returns ``(text, encoding, rihs01)``: the type's ``.msg`` text followed by the definitions
    of every type it uses (``====...`` / ``MSG: pkg/msg/Type`` sections), ``'ros2msg'``, and
    the type hash computed from that definition. Types unknown to the Jazzy type store are
    read from the ``.msg`` files of the installed packages. When no definition can be found,
    ``('', '', '')`` is returned and the topic is recorded without schema.
    """
    store = _jazzy_typestore()
    for _ in range(64):  # each round registers one missing type
        try:
            text, _ = store.generate_msgdef(msgtype, ros_version=2)
            return text, 'ros2msg', store.hash_rihs01(msgtype)
        except Exception as exc:  # noqa: BLE001 - rosbags raises KeyError/TypesysError
            missing = msgtype if msgtype not in store.fielddefs else None
            if missing is None:
                found = re.findall(r'[A-Za-z0-9_]+/msg/[A-Za-z0-9_]+', str(exc))
                missing = next((m for m in found if m not in store.fielddefs), None)
            if missing is None:
                break
            try:
                if not _register_from_share(store, missing):
                    break
            except Exception:  # noqa: BLE001 - unparsable .msg file
                break
    return '', '', ''


def qos_to_dict(qos: Any) -> dict[str, Any]:
    """One offered QoS profile (an rclpy ``QoSProfile``) as rosbag2 v9 writes it in YAML."""
    def duration(d: Any) -> dict[str, int]:
        ns = int(d.nanoseconds)
        if ns >= _INFINITE_NS or ns < 0:
            ns = _INFINITE_NS
        sec, nsec = divmod(ns, 1_000_000_000)
        return {'sec': sec, 'nsec': nsec}

    return {
        'history': qos.history.name.lower(),
        'depth': int(qos.depth),
        'reliability': qos.reliability.name.lower(),
        'durability': qos.durability.name.lower(),
        'deadline': duration(qos.deadline),
        'lifespan': duration(qos.lifespan),
        'liveliness': qos.liveliness.name.lower(),
        'liveliness_lease_duration': duration(qos.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(qos.avoid_ros_namespace_conventions),
    }


def prepare_output(path: Path) -> None:
    """Check that ``path`` does not exist or is an empty directory, and create it.

    Raises :class:`~hydro_recording.errors.OutputExistsError` otherwise: an existing
    recording (or anything else) is never overwritten.
    """
    from .errors import OutputExistsError
    if path.exists():
        if not path.is_dir():
            raise OutputExistsError(f'output {str(path)!r} exists and is not a directory; '
                                    'choose a new output path')
        if any(path.iterdir()):
            raise OutputExistsError(f'output directory {str(path)!r} exists and is not empty; '
                                    'choose a new output path (nothing was overwritten)')
    path.mkdir(parents=True, exist_ok=True)


class Rosbag2McapWriter:
    """Writes a rosbag2 (version 9) directory with one MCAP file, as rosbag2's MCAP plugin does.

    ``directory`` must not exist or be empty (see :func:`prepare_output`). Call
    :meth:`add_topic` for each topic, :meth:`write` for each serialized message (the hot path:
    a few microseconds), :meth:`flush` periodically (finishes the chunk, flushes the file and
    rewrites ``metadata.yaml``), and :meth:`close` at the end.
    """

    def __init__(self, directory: Path | str, *, compression: str = 'none',
                 chunk_size: int = 4 * 1024 * 1024) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f'unknown compression {compression!r}; use none, zstd or lz4')
        self.directory = Path(directory)
        prepare_output(self.directory)
        self.file_name = f'{self.directory.name}_0.mcap'
        self.mcap_path = self.directory / self.file_name
        self.metadata_path = self.directory / 'metadata.yaml'
        self._stream = open(self.mcap_path, 'xb')  # noqa: SIM115 - closed in close()
        self._mcap = McapFileWriter(self._stream, chunk_size=chunk_size,
                                    compression=_COMPRESSION[compression])
        self._mcap.start(profile='ros2', library=f'hydro-recorder (mcap-python), rosbag2 '
                                                 f'v{ROSBAG2_VERSION} layout')
        self._stream.flush()  # the header is on disk even if the process dies right away
        self._schemas: dict[str, int] = {}
        self._topics: list[dict[str, Any]] = []   # index = channel id - 1
        self._by_name: dict[str, int] = {}
        self.counts: list[int] = [0]              # index = channel id (0 unused)
        # earliest and latest log time written (meaningful once a message is written: log
        # times need not come in order, and 0 is a valid one -- simulation time starts there)
        self.first_ns = _INFINITE_NS
        self.last_ns = 0
        self.closed = False
        # (channel_id, log_time, data, publish_time, seq)
        self.add_message = self._mcap.add_message
        self.write_metadata()

    # -- topics ------------------------------------------------------------------------------
    def add_topic(self, name: str, msgtype: str, *, offered_qos_profiles: Sequence[dict],
                  type_description_hash: str = '', definition: str | None = None,
                  definition_encoding: str = 'ros2msg', serialization_format: str = 'cdr'
                  ) -> int:
        """Register a topic; returns its channel id for :meth:`write`.

        ``definition`` is the schema text (default: :func:`message_definition`);
        ``type_description_hash`` the ``RIHS01_`` hash announced by the publishers (default:
        computed from the definition).
        """
        if name in self._by_name:
            raise ValueError(f'topic {name} is already registered')
        if definition is None:
            definition, definition_encoding, computed = message_definition(msgtype)
            type_description_hash = type_description_hash or computed
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            schema_id = self._mcap.register_schema(msgtype, definition_encoding,
                                                   definition.encode())
            self._schemas[msgtype] = schema_id
        qos_list = [dict(q) for q in offered_qos_profiles]
        qos_text = _dump_yaml(qos_list).strip() if qos_list else ''
        channel_id = self._mcap.register_channel(
            name, serialization_format, schema_id,
            {'offered_qos_profiles': qos_text, 'topic_type_hash': type_description_hash})
        self._topics.append({'name': name, 'type': msgtype,
                             'serialization_format': serialization_format,
                             'offered_qos_profiles': qos_list,
                             'type_description_hash': type_description_hash})
        self._by_name[name] = channel_id
        self.counts.append(0)
        assert channel_id == len(self._topics)
        self.write_metadata()
        return channel_id

    @property
    def topics(self) -> list[str]:
        """Names of the registered topics, in channel order."""
        return [t['name'] for t in self._topics]

    def channel_id(self, name: str) -> int:
        """The channel id of a registered topic."""
        return self._by_name[name]

    # -- messages ----------------------------------------------------------------------------
    def write(self, channel_id: int, log_time_ns: int, data: bytes,
              publish_time_ns: int = 0, sequence: int = 0) -> None:
        """Append one serialized message (CDR bytes as received) to the current chunk."""
        self._mcap.add_message(channel_id, log_time_ns, data, publish_time_ns or log_time_ns,
                               sequence)
        self.counts[channel_id] += 1
        if log_time_ns < self.first_ns:
            self.first_ns = log_time_ns
        if log_time_ns > self.last_ns:
            self.last_ns = log_time_ns

    def flush(self) -> None:
        """Finish the chunk in progress, hand it to the OS and rewrite ``metadata.yaml``.

        After this, a process kill loses nothing written so far.
        """
        if self.closed:
            return
        self._mcap.flush()
        self.write_metadata()

    # -- metadata ----------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        """Messages written so far."""
        return sum(self.counts)

    def bag_information(self) -> dict[str, Any]:
        """The ``rosbag2_bagfile_information`` mapping as Jazzy's rosbag2 writes it."""
        total = self.message_count
        start = self.first_ns if total else _INFINITE_NS   # what rosbag2 writes when empty
        duration = max(0, self.last_ns - self.first_ns) if total else 0
        return {
            'version': ROSBAG2_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': total,
            'topics_with_message_count': [
                {'topic_metadata': dict(t), 'message_count': self.counts[i + 1]}
                for i, t in enumerate(self._topics)],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file_name],
            'files': [{'path': self.file_name,
                       'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration},
                       'message_count': total}],
            'custom_data': None,
            'ros_distro': ROS_DISTRO,
        }

    def write_metadata(self) -> None:
        """Rewrite ``metadata.yaml`` atomically (temporary file, then rename)."""
        text = _dump_yaml({'rosbag2_bagfile_information': self.bag_information()})
        tmp = self.metadata_path.with_name('.metadata.yaml.tmp')
        with open(tmp, 'w', encoding='utf-8') as f:
            f.write(text)
        os.replace(tmp, self.metadata_path)

    def close(self) -> None:
        """Write the rosbag2 metadata record, the summary and footer; final ``metadata.yaml``."""
        if self.closed:
            return
        info = self.bag_information()
        self._mcap.add_metadata('rosbag2', {
            'serialized_metadata': _dump_yaml(info),
            'ROS_DISTRO': ROS_DISTRO})
        self._mcap.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        self.closed = True
        self.write_metadata()

    def summary(self) -> dict[str, Any]:
        """Per-topic counts and totals (what ``recorder_summary.json`` holds)."""
        return {
            'output': str(self.directory),
            'mcap': self.file_name,
            'message_count': self.message_count,
            'duration_s': (self.last_ns - self.first_ns) / 1e9 if self.message_count else 0.0,
            'topics': {t['name']: {'type': t['type'], 'count': self.counts[i + 1]}
                       for i, t in enumerate(self._topics)},
        }


# --------------------------------------------------------------------------------------------
# ROS part: the node
# --------------------------------------------------------------------------------------------

def _message_class(msgtype: str) -> Any:
    """The Python message class of ``pkg/msg/Type`` (needed for the type support)."""
    parts = msgtype.split('/')
    if len(parts) != 3:
        raise ValueError(f'invalid message type name {msgtype!r}')
    pkg, kind, name = parts
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


def subscription_qos(offered: Sequence[Any]) -> Any:
    """A subscription QoS compatible with every offered profile, losing nothing it can keep.

    RELIABLE + KEEP_ALL when all publishers are reliable, else BEST_EFFORT + KEEP_LAST(1000);
    TRANSIENT_LOCAL when all publishers are transient-local (late joining gets the history),
    else VOLATILE.
    """
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE
                                     for q in offered)
    transient = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                      for q in offered)
    durability = DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE
    if reliable:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                          durability=durability)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.BEST_EFFORT, durability=durability)


class BadParameter(ValueError):
    """A recorder parameter with a wrong type or value (the message names the parameter)."""

    def __init__(self, name: str, problem: str) -> None:
        super().__init__(f'bad parameter {name}: {problem}')
        self.name = name


def _shown(value: Any) -> str:
    """A parameter value with its ROS type, for error messages: ``integer 5``."""
    kind = {bool: 'bool', int: 'integer', float: 'double', str: 'string',
            bytes: 'byte array'}.get(type(value))
    if kind is None and isinstance(value, (list, tuple)):
        kind = 'array'
    return f'{kind or type(value).__name__} {value!r}'


def _string_list(value: Any, name: str = 'topics') -> list[str]:
    """A topic list parameter given as a string array, a YAML list string or comma list.

    Anything else (a number, a bool, an array of numbers) raises :class:`BadParameter`.
    """
    if value is None or (isinstance(value, (bytes, bytearray, list, tuple)) and not value):
        return []
    if isinstance(value, str):
        text = value.strip()
        if not text:
            return []
        if text.startswith('['):
            try:
                loaded = yaml.safe_load(text)
            except yaml.YAMLError:
                raise BadParameter(name, f'not a list of topic names: {text!r}') from None
            if not isinstance(loaded, list) or not all(isinstance(x, str) for x in loaded):
                raise BadParameter(name, f'expected a list of topic names, got {text!r}')
            return list(loaded)
        return [t.strip() for t in text.split(',') if t.strip()]
    if isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value):
        return [str(x) for x in value]
    raise BadParameter(name, f"expected a list of topic names, e.g. \"['/a','/b']\", "
                             f'got {_shown(value)}')


def _seconds(value: Any, name: str) -> float:
    """A period parameter: a finite number of seconds > 0 (an integer is fine)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise BadParameter(name, f'expected a number of seconds > 0, got {_shown(value)}')
    return float(value)


def _clock_ns(data: bytes) -> int | None:
    """The time in a serialized ``rosgraph_msgs/msg/Clock`` (ns), None if unreadable."""
    try:
        if data[1] == 1:                                   # CDR little endian (what rmw uses)
            sec, nsec = _CLOCK_LE.unpack_from(data, 4)
        else:
            sec, nsec = _CLOCK_BE.unpack_from(data, 4)
    except (IndexError, struct.error):
        return None
    return max(0, sec * 1_000_000_000 + nsec)


_CLOCK_LE = struct.Struct('<iI')
_CLOCK_BE = struct.Struct('>iI')


class SimTimeline:
    """Simulation time as the recorder saw it published, and the log time of each message.

    Every ``/clock`` message is kept by its publication time (the source timestamp the
    middleware puts on each sample when it is written, wall ns). A message published at ``p``
    is logged at the simulation time of the latest ``/clock`` published at or before ``p``:
    the simulation time at which it was sent. ``ros2 bag record --use-sim-time`` logs the
    node clock at receipt instead, which depends on the order in which the recorder takes
    its ready subscriptions, on how far behind it runs and on delivery: a lost sample being
    repaired holds back the reliable ``/clock`` samples after it (a loaded 2 s crane run had
    joint states logged up to 11 periods off that way). A publication time is fixed when the
    sample is written; in lockstep every message of period k is published after ``/clock`` k
    and before ``/clock`` k+1 (the plant waits for the command), so it is logged at exactly
    k. Publishers on other hosts are compared through their wall clocks (NTP skew).

    A message newer than every ``/clock`` taken so far is held (:meth:`hold`) until a
    ``/clock`` published after it has been taken (:meth:`release`; one ``/clock`` writer
    delivers in order), at most ``hold_ns`` of wall time (then the latest simulation time
    known is used), and at the end. Before the first ``/clock`` the time is 0 (what a ROS
    clock reads before it has heard of simulation time). ``write(channel_id, log_time_ns,
    data, publish_time_ns, sequence)`` receives the messages, in publication order as far as
    they were held.
    """

    def __init__(self, write: Callable[[int, int, bytes, int, int], None],
                 keep: int = 20000, hold_ns: int = 5_000_000_000) -> None:
        self.write = write
        self.sent: list[int] = []   # publication times of the /clock messages, ascending
        self.sim: list[int] = []    # the simulation time each of them carries
        self.keep = keep            # /clock entries kept when pruning (20 s of a 1 kHz clock)
        self.hold_ns = hold_ns
        self.pruned = False
        self.count = 0              # /clock messages seen
        self._held: list[tuple] = []
        self._n = 0                 # tie-breaker of held entries (never compare the data)

    def push(self, sent_ns: int, sim_ns: int) -> None:
        """One ``/clock`` message, published at ``sent_ns``, saying ``sim_ns``."""
        sent, sim = self.sent, self.sim
        if not sent or sent_ns >= sent[-1]:
            sent.append(sent_ns)
            sim.append(sim_ns)
        else:                       # out of order: several /clock publishers
            i = bisect.bisect_right(sent, sent_ns)
            sent.insert(i, sent_ns)
            sim.insert(i, sim_ns)
        self.count += 1
        if len(sent) > 2 * self.keep:
            del sent[:-self.keep]
            del sim[:-self.keep]
            self.pruned = True

    def at(self, sent_ns: float) -> int:
        """Simulation time (ns) of the latest ``/clock`` published at or before ``sent_ns``."""
        sent = self.sent
        if sent and sent_ns >= sent[-1]:
            return self.sim[-1]
        i = bisect.bisect_right(sent, sent_ns) - 1
        if i >= 0:
            return self.sim[i]
        return self.sim[0] if self.pruned else 0

    def hold(self, sent_ns: int, cid: int, data: bytes, seq: int,
             log_ns: int | None = None) -> None:
        """A message published at ``sent_ns``: written now when a later ``/clock`` is known
        (or none at all yet), else held. ``log_ns`` fixes its log time (a ``/clock`` message:
        the time it carries); it is then written in publication order too."""
        sent = self.sent
        if not sent:
            self.write(cid, 0 if log_ns is None else log_ns, data, sent_ns, seq)
        elif log_ns is None and sent_ns < sent[-1] and not self._held:
            self.write(cid, self.at(sent_ns), data, sent_ns, seq)
        else:
            self._n += 1
            heapq.heappush(self._held, (sent_ns, self._n, cid, data, seq, log_ns))

    def release(self, upto_ns: float | None = None) -> int:
        """Write the held messages published up to ``upto_ns`` (default: the latest
        ``/clock`` taken); returns how many."""
        held = self._held
        if not held:
            return 0
        if upto_ns is None:
            if not self.sent:
                return 0
            upto_ns = self.sent[-1]
        write, at, n = self.write, self.at, 0
        while held and held[0][0] <= upto_ns:
            sent_ns, _, cid, data, seq, log_ns = heapq.heappop(held)
            write(cid, at(sent_ns) if log_ns is None else log_ns, data, sent_ns, seq)
            n += 1
        return n

    def release_stale(self, now_ns: int) -> int:
        """Write what has been held longer than ``hold_ns`` (``/clock`` stopped or stalled)."""
        return self.release(now_ns - self.hold_ns)

    @property
    def held(self) -> int:
        """Messages held now."""
        return len(self._held)


_PARAMETERS: tuple[tuple[str, Any], ...] = (
    ('output', ''), ('topics', []), ('machine', ''), ('all', False),
    ('flush_period', 0.5), ('poll_period', 0.2), ('compression', 'none'))
_CLOCK_TOPIC = '/clock'


class RecorderNode:
    """The ``hydro_recorder`` node: raw subscriptions that feed a :class:`Rosbag2McapWriter`.

    It owns an rclpy node; :meth:`run` spins it until :meth:`stop` is called (signal handler),
    polling the graph for requested topics every ``poll_period`` and flushing every
    ``flush_period`` seconds of wall time. Bad parameters raise :class:`BadParameter` before
    anything is created on disk.
    """

    def __init__(self, context: Any = None) -> None:
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.exceptions import ParameterException
        from rclpy.node import Node

        try:
            self.node = Node('hydro_recorder', context=context)
        except ParameterException as exc:      # use_sim_time of the wrong type (rclpy's check)
            found = re.search(r"parameter '([^']+)' to '(.*)' of type '(\w+)'", str(exc))
            if found is None:
                raise BadParameter('use_sim_time', str(exc)) from None
            value = repr(found[2]) if found[3] == 'STRING' else found[2]
            raise BadParameter(found[1], f'expected true or false, got {found[3].lower()} '
                                         f'{value}') from None
        self._destroyed = False
        try:
            dyn = ParameterDescriptor(dynamic_typing=True)   # types are checked below
            values = {name: self.node.declare_parameter(name, default, dyn).value
                      for name, default in _PARAMETERS}
            self._configure(values)
        except BaseException:
            self.node.destroy_node()
            self._destroyed = True
            raise

    def _configure(self, v: dict[str, Any]) -> None:
        from rcl_interfaces.msg import SetParametersResult
        from rclpy.executors import SingleThreadedExecutor

        node = self.node
        self.log = node.get_logger()
        output = v['output']
        if not isinstance(output, str):
            raise BadParameter('output', f'expected a directory path, got {_shown(output)}')
        self._topic_param = _string_list(v['topics'])
        machine = v['machine']
        if not isinstance(machine, str):
            raise BadParameter('machine', f'expected a machine id, got {_shown(machine)}')
        if not isinstance(v['all'], bool):
            raise BadParameter('all', f'expected true or false, got {_shown(v["all"])}')
        self._record_all = v['all']
        self.flush_period = _seconds(v['flush_period'], 'flush_period')
        self.poll_period = _seconds(v['poll_period'], 'poll_period')
        compression = v['compression']
        if not isinstance(compression, str) or compression.lower() not in _COMPRESSION:
            raise BadParameter('compression', f'expected none, zstd or lz4, got '
                                              f'{_shown(compression)}')
        compression = compression.lower()
        self.use_sim_time = node.get_parameter('use_sim_time').value is True

        required = list(self._topic_param)
        optional: list[str] = []
        if machine:
            from hydro_msgs_py.interfaces import node_interface
            try:
                # the machine's topics under the recorder's namespace when it runs in one
                mi = node_interface(machine, node.get_namespace())
            except KeyError as exc:
                raise BadParameter('machine', str(exc.args[0])) from None
            for t in mi.all_topics():
                # /clock exists in lockstep only: expected when recording in simulation time,
                # recorded if it appears otherwise (a realtime run has none)
                (optional if t == mi.clock and not self.use_sim_time else required).append(t)
        if not required and not optional and not self._record_all:
            raise ValueError('nothing to record: set -p topics:="[\'/a\',\'/b\']", '
                             '-p machine:=<machine id> or -p all:=true')

        def resolve(t: str) -> str:
            try:
                return node.resolve_topic_name(t)
            except Exception:  # noqa: BLE001 - rclpy raises RuntimeError/InvalidTopicName...
                raise BadParameter('topics' if t in self._topic_param else 'machine',
                                   f'invalid topic name {t!r}') from None
        # the time line's topic as remapped (-r /clock:=/crane2/clock: one machine's clock)
        self.clock_topic = resolve(_CLOCK_TOPIC)
        required = [resolve(t) for t in required]
        optional = [resolve(t) for t in optional if resolve(t) not in required]
        self.requested = list(dict.fromkeys(required + optional))
        self.optional = set(optional)
        # a misspelt -p name would be ignored silently by rclpy (the overrides are private)
        ours = sorted([name for name, _ in _PARAMETERS] + ['use_sim_time'])
        overrides = getattr(node, '_parameter_overrides', None) or {}
        unknown = sorted(n for n in overrides if n not in ours and not n.startswith('qos_')
                         and n != 'start_type_description_service')
        if unknown:
            self.log.warning(f'ignoring unknown parameter(s) {", ".join(unknown)}; the '
                             f'recorder has {", ".join(ours)}')
        if not output:
            output = datetime.now().strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self.writer = Rosbag2McapWriter(Path(output), compression=compression)
        self.subscriptions: dict[str, Any] = {}
        self._raw_callbacks: dict[int, Callable[[bytes, dict], None]] = {}
        self._sub_version = 0
        self._warned: set[str] = set()
        self._stop = False
        self.timeline = SimTimeline(self.writer.write)
        self._feed: tuple[Any, Callable[[bytes, dict], None]] | None = None
        if self.use_sim_time:
            # until /clock itself is recorded, time comes from rclpy's time source
            # subscription (best effort, depth 1), taken raw here
            ts = next((s for s in node.subscriptions if s.topic_name == self.clock_topic), None)
            if ts is not None:
                self._feed = (ts, self._tick_callback())
        # parameters are read once, here: a change at run time is refused with the reason
        node.add_on_set_parameters_callback(lambda params: SetParametersResult(
            successful=False,
            reason='hydro_recorder reads its parameters at start only; restart it with '
                   f'the new value of {", ".join(p.name for p in params)}'))
        self.executor = SingleThreadedExecutor(context=node.context)
        self.executor.add_node(node)
        self.log.info(f'recording to {self.writer.directory.resolve()} '
                      f'({self.writer.mcap_path.name}); log times: '
                      f'{"simulation time (/clock)" if self.use_sim_time else "wall clock"}; '
                      f'topics: {", ".join(self.requested) if self.requested else "all"}')

    # -- logging that survives the end of the context ------------------------------------------
    def _say(self, level: str, text: str) -> None:
        """Log through the node while it and its context are alive, else to stderr (rclpy's
        rosout sink fails on a dead context: "Failed to publish log message to rosout")."""
        if not self._destroyed and self.node.context.ok():
            if level == 'info':          # one call site per severity (rclpy requires it)
                self.log.info(text)
            else:
                self.log.warning(text)
        else:
            print(f'[{level.upper()}] [{self.log.name}]: {text}', file=sys.stderr, flush=True)

    # -- graph -------------------------------------------------------------------------------
    def _candidates(self) -> list[str]:
        if self._record_all:
            names = [n for n, _ in self.node.get_topic_names_and_types()]
            return [n for n in dict.fromkeys(self.requested + names)
                    if n not in self.subscriptions]
        return [t for t in self.requested if t not in self.subscriptions]

    def poll_graph(self) -> None:
        """Subscribe to every requested topic that has publishers now."""
        for topic in self._candidates():
            infos = self.node.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            types = list(dict.fromkeys(i.topic_type for i in infos))
            msgtype = types[0]
            if len(types) > 1 and topic not in self._warned:
                self._warned.add(topic)
                self.log.warning(f'{topic} is published with several types {types}; '
                                 f'recording {msgtype}')
            infos = [i for i in infos if i.topic_type == msgtype]
            try:
                cls = _message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                if topic not in self._warned:
                    self._warned.add(topic)
                    self.log.error(f'cannot record {topic}: message type {msgtype} is not '
                                   'installed in this Python environment')
                continue
            offered = [i.qos_profile for i in infos]
            dds_hash = str(infos[0].topic_type_hash)
            text, encoding, computed = message_definition(msgtype)
            type_hash = dds_hash if dds_hash.startswith('RIHS') else computed
            if computed and dds_hash.startswith('RIHS') and computed != dds_hash:
                self.log.warning(f'{topic}: type hash on the graph {dds_hash} differs from '
                                 f'the Jazzy definition {computed}; recording the graph hash')
            cid = self.writer.add_topic(topic, msgtype,
                                        offered_qos_profiles=[qos_to_dict(q) for q in offered],
                                        type_description_hash=type_hash,
                                        definition=text, definition_encoding=encoding)
            qos = subscription_qos(offered)
            is_clock = self.use_sim_time and topic == self.clock_topic and \
                msgtype == 'rosgraph_msgs/msg/Clock'
            callback = self._clock_callback(cid) if is_clock else self._callback(cid)
            # rclpy calls a callback of two arguments with (message, message info); its
            # annotation names only the one-argument form
            sub = self.node.create_subscription(cls, topic, callback, qos,  # type: ignore[arg-type]
                                                raw=True)
            self._raw_callbacks[id(sub)] = callback
            self.subscriptions[topic] = sub
            if is_clock:
                self._feed = (sub, callback)     # every tick, reliable: the time line
            self._sub_version += 1
            self.log.info(f'subscribed {topic} [{msgtype}] '
                          f'{qos.reliability.name.lower()}/{qos.durability.name.lower()}')

    # -- per-message callbacks (the hot path) --------------------------------------------------
    def _writer_hooks(self) -> tuple[Callable, list[int], Rosbag2McapWriter]:
        return self.writer.add_message, self.writer.counts, self.writer

    def _callback(self, cid: int) -> Callable[[bytes, dict], None]:
        if self.use_sim_time:
            hold = self.timeline.hold
            time_ns = time.time_ns

            def on_message_sim(data: bytes, info: dict) -> None:
                hold(info['source_timestamp'] or info['received_timestamp'] or time_ns(), cid,
                     data, info['publication_sequence_number'] & 0xFFFFFFFF)
            return on_message_sim

        add = self.writer.add_message
        counts = self.writer.counts
        writer = self.writer

        def on_message(data: bytes, info: dict) -> None:
            t = info['received_timestamp'] or time.time_ns()
            add(cid, t, data, info['source_timestamp'],
                info['publication_sequence_number'] & 0xFFFFFFFF)
            counts[cid] += 1
            if t < writer.first_ns:
                writer.first_ns = t
            if t > writer.last_ns:
                writer.last_ns = t
        return on_message

    def _clock_callback(self, cid: int) -> Callable[[bytes, dict], None]:
        """The recorded ``/clock`` in simulation time: the time line, and logged at the time it
        carries."""
        timeline = self.timeline
        push, hold = timeline.push, timeline.hold

        def on_clock(data: bytes, info: dict) -> None:
            sent = info['source_timestamp'] or info['received_timestamp'] or time.time_ns()
            t = _clock_ns(data)
            if t is not None:
                push(sent, t)
            hold(sent, cid, data, info['publication_sequence_number'] & 0xFFFFFFFF, t)
        return on_clock

    def _tick_callback(self) -> Callable[[bytes, dict], None]:
        """``/clock`` only as the time line (not recorded)."""
        push = self.timeline.push

        def on_tick(data: bytes, info: dict) -> None:
            t = _clock_ns(data)
            if t is not None:
                push(info['source_timestamp'] or info['received_timestamp'] or time.time_ns(), t)
        return on_tick

    # -- loop --------------------------------------------------------------------------------
    def _make_waiter(self) -> Callable[[float], int] | None:
        """A lean replacement of ``executor.spin_once`` for raw subscriptions.

        rclpy's Python executor builds a wait set, a timeout timer and a task per callback;
        that costs about 80 us per message, most of a core at 9000 messages/s. This waits on
        the node's subscriptions with one reusable rcl wait set and takes every queued message
        of each ready subscription in one go (about 10 us per message); the ``/clock`` that
        carries simulation time comes first. Services are served apart (:meth:`_make_server`).
        Returns ``None`` when this rclpy lacks the wait-set API (the executor is used then).
        """
        try:
            from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
            wait_set_type = _rclpy.WaitSet
        except (ImportError, AttributeError):
            return None
        context = self.node.context
        release = self.timeline.release
        state: dict[str, Any] = {'entries': [], 'ws': None, 'table': {}, 'version': -1,
                                 'feed': None}

        def rebuild() -> None:
            feed = self._feed[0] if self._feed is not None else None
            entries: list[tuple[Subscription, Callable[[bytes, dict], None] | None, bool]] = []
            for sub in self.node.subscriptions:
                mine = self._raw_callbacks.get(id(sub))
                if sub is feed:
                    assert self._feed is not None    # sub is feed, the subscription of self._feed
                    entries.insert(0, (sub, self._feed[1], True))
                elif mine is not None:
                    entries.append((sub, mine, True))
                elif sub.topic_name == self.clock_topic and self.use_sim_time:
                    continue     # the time source's: time comes from the recorded /clock
                else:            # anything else the node has: its own callback
                    entries.append((sub, None, sub.raw))
            handle = context.handle
            assert handle is not None    # set by rclpy.init before the node was made, never unset
            with handle:
                state['ws'] = wait_set_type(len(entries), 0, 0, 0, 0, 0, handle)
            state['entries'] = entries
            state['table'] = {e[0].handle.pointer: e for e in entries}
            state['feed'] = feed

        def wait_and_take(timeout_sec: float) -> int:
            if state['version'] != self._sub_version:
                state['version'] = self._sub_version
                rebuild()
            entries, ws, table = state['entries'], state['ws'], state['table']
            feed = state['feed']
            if not entries:
                time.sleep(timeout_sec)
                return 0
            ws.clear_entities()
            for entry in entries:
                ws.add_subscription(entry[0].handle)
            ws.wait(int(timeout_sec * 1e9))
            taken = 0
            for pointer in ws.get_ready_entities('subscription'):
                sub, mine, raw = table[pointer]
                take = sub.handle.take_message
                msg_type = sub.msg_type
                for _ in range(10000):
                    got = take(msg_type, raw)
                    if got is None:
                        break
                    taken += 1
                    if mine is not None:
                        mine(*got)
                    else:
                        sub.callback(got[0])
                if sub is feed:           # what was held for this /clock can be written
                    release()
            return taken
        return wait_and_take

    def _make_server(self) -> Callable[[], int] | None:
        """Serves the node's services (the standard parameter services, type description):
        a zero-timeout wait on them, called from :meth:`run` every 50 ms, so the message hot
        loop never waits on them. Returns ``None`` without the wait-set API (the executor
        serves them then)."""
        try:
            from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
            wait_set_type = _rclpy.WaitSet
        except (ImportError, AttributeError):
            return None
        from hydro_msgs_py.spin import serve_requests
        context = self.node.context
        state: dict[str, Any] = {'services': None, 'ws': None, 'table': {}}

        def serve() -> int:
            services = list(self.node.services)
            if services != state['services']:
                handle = context.handle
                assert handle is not None    # set by rclpy.init before the node was made
                with handle:
                    state['ws'] = wait_set_type(0, 0, 0, 0, len(services), 0, handle)
                state['services'] = services
                state['table'] = {s.handle.pointer: s for s in services}
            if not services:
                return 0
            ws = state['ws']
            ws.clear_entities()
            for srv in services:
                ws.add_service(srv.handle)
            ws.wait(0)
            return sum(serve_requests(state['table'][pointer], failed)
                       for pointer in ws.get_ready_entities('service'))

        def failed(srv: Any, exc: Exception) -> None:   # a bad request never stops recording
            if srv.srv_name not in self._warned:
                self._warned.add(srv.srv_name)
                self.log.warning(f'service {srv.srv_name} failed: {type(exc).__name__}: {exc}')
        return serve

    def stop(self, *_: Any) -> None:
        """Ask :meth:`run` to finish (safe to call from a signal handler)."""
        self._stop = True

    def run(self) -> None:
        """Spin until stopped; then drain queued messages and close the recording."""
        monotonic = time.monotonic
        try:
            waiter = self._make_waiter()
            # the lean waiter returns the messages taken, the executor's spin_once None
            self._spin: Callable[[float], int | None] = \
                waiter or (lambda t: self.executor.spin_once(timeout_sec=t))
            spin_once = self._spin
            serve = self._make_server() or (lambda: 0)
            timeline = self.timeline
            next_poll = next_serve = 0.0
            next_flush = monotonic() + self.flush_period
            while not self._stop:
                spin_once(0.05)
                if waiter is None:                 # the executor took the /clock too
                    timeline.release()
                now = monotonic()
                if now >= next_poll and (self._record_all
                                         or len(self.subscriptions) < len(self.requested)):
                    self.poll_graph()
                    next_poll = now + self.poll_period
                if now >= next_serve:
                    serve()
                    next_serve = now + 0.05
                if now >= next_flush:
                    timeline.release_stale(time.time_ns())
                    self.writer.flush()
                    next_flush = now + self.flush_period
            self._drain()
        finally:
            self.close()

    def _drain(self, quiet_s: float = 0.1, limit_s: float = 2.0) -> None:
        """Take what is still queued: until ``quiet_s`` passes without a message."""
        end = time.monotonic() + limit_s

        def seen() -> int:
            return self.writer.message_count + self.timeline.held
        last = seen()
        quiet_until = time.monotonic() + quiet_s
        while time.monotonic() < min(end, quiet_until):
            self._spin(0.01)
            n = seen()
            if n != last:
                last = n
                quiet_until = time.monotonic() + quiet_s

    def close(self) -> None:
        """Close the recording, write ``recorder_summary.json`` and log the counts.

        Safe to call at any point, also after the node or the context is gone (the counts
        then go to stderr); a second call does nothing.
        """
        if self.writer.closed:
            return
        self.timeline.release(math.inf)    # held for a /clock that will not come any more
        self.writer.close()
        summary = self.writer.summary()
        absent = [t for t in self.requested if t not in self.subscriptions]
        missing = [t for t in absent if t not in self.optional]
        summary['missing_topics'] = missing
        summary['absent_optional_topics'] = [t for t in absent if t in self.optional]
        summary['log_time'] = 'simulation' if self.use_sim_time else 'wall'
        if self.use_sim_time:
            summary['clock_messages'] = self.timeline.count
        summary['clean_exit'] = True
        summary['cpu_s'] = round(time.process_time(), 3)
        (self.writer.directory / 'recorder_summary.json').write_text(
            json.dumps(summary, indent=2) + '\n')
        counts = ', '.join(f'{k}: {v["count"]}' for k, v in summary['topics'].items())
        self._say('info', f'recorded {summary["message_count"]} messages to '
                          f'{self.writer.directory} ({counts or "no topics"})')
        if missing:
            self._say('warning', f'never saw a publisher on: {", ".join(missing)}')
        if self.use_sim_time and not self.timeline.count and summary['message_count']:
            self._say('warning', 'use_sim_time is true but no /clock message arrived: every '
                                 'message is logged at time 0')

    def destroy(self) -> None:
        """Destroy the executor and node."""
        if self._destroyed:
            return
        self._destroyed = True
        self.executor.shutdown(timeout_sec=0.1)
        self.node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run hydro_recording recorder`` / ``python -m ...``.

    Exit codes: 0 closed cleanly, 1 failed while recording, 2 bad arguments or parameters
    (one line on stderr naming the parameter; nothing created on disk).
    """
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.signals import SignalHandlerOptions

    from .errors import OutputExistsError

    try:
        rclpy.init(args=args if args is not None else sys.argv,
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - RCLError: unparsable --ros-args
        print(f'recorder: error: bad ROS arguments: {" ".join(str(exc).split())}',
              file=sys.stderr)
        return 2
    recorder = None
    code = 0
    stop_requested = []

    def on_signal(*_: Any) -> None:
        stop_requested.append(True)
        if recorder is not None:
            recorder.stop()
    signal.signal(signal.SIGINT, on_signal)    # before anything is created: a signal at any
    signal.signal(signal.SIGTERM, on_signal)   # point below still ends in a closed file
    try:
        try:
            recorder = RecorderNode()
        except (ValueError, OutputExistsError, OSError, ParameterException) as exc:
            print(f'recorder: error: {exc}', file=sys.stderr)
            return 2
        if stop_requested:
            recorder.stop()
        recorder.run()
    except Exception as exc:  # noqa: BLE001 - report one line, exit non-zero
        print(f'recorder: error: {type(exc).__name__}: {exc}', file=sys.stderr)
        code = 1
    finally:
        if recorder is not None:
            try:
                recorder.close()      # done by run(); here if run() never got that far
            except Exception as exc:  # noqa: BLE001
                print(f'recorder: error closing the recording: {exc}', file=sys.stderr)
                code = code or 1
            try:
                recorder.destroy()
            except Exception:  # noqa: BLE001
                pass
        if rclpy.ok():
            rclpy.shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
