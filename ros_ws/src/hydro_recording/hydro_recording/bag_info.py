"""The text of ``ros2 bag info`` (ROS 2 Jazzy), for ``hydro-inspect bag info``.

Our own implementation of what rosbag2 prints. Jazzy's rosbag2 prints it in two ways, and
``hydro-inspect`` follows one or the other:

**Without** ``--sort``: rosbag2 **0.26.5**, branch ``jazzy`` of ros2/rosbag2 (last commit
64717ee, Oct 2024):

* ``rosbag2_py/src/rosbag2_py/format_bag_metadata.cpp`` ``format_bag_meta_data`` walks
  ``topics_with_message_count`` in order: topics and services are listed in the recording's
  own order, i.e. the order of ``metadata.yaml`` for a directory. For a bare ``.mcap`` file
  the list is built by ``rosbag2_storage_mcap/src/mcap_storage.cpp`` ``read_metadata`` from
  ``McapReader::channels()`` (mcap C++ 1.3.0, the ``mcap_vendor`` version): a copy of a
  ``std::unordered_map<ChannelId, ChannelPtr>`` filled in the order of the file's channel
  records, iterated as libstdc++ iterates it (:func:`std_unordered_map_order`).
* ``ros2bag/ros2bag/verb/info.py``: ``print(metadata)`` (the text + a newline); ``-t`` prints
  the topic names in that same order, leaving out service event topics by the verb's own
  Python test (:func:`is_service_event_topic_py`).
* ``-v``: ``rosbag2_py/src/rosbag2_py/_info.cpp`` ``read_metadata_and_output_service_verbose``
  prints ``format_bag_meta_data(metadata, true)`` (the ``true`` is ``only_topic``: the text
  stops after ``Topic information``, no ``Service:`` lines from the metadata; the topic lines
  are those of the plain text, without sizes), then ``format_service_info.cpp``:
  ``Service:`` with the number of services found, ``Service information: `` and
  ``Service: S | Type: T | Request Count: R | Response Count: P | Serialization Format: F``,
  further ones indented by 21, then a newline. The services are those of
  ``rosbag2_cpp/src/rosbag2_cpp/info.cpp`` ``Info::read_service_info``, called for each entry
  of ``files`` of the metadata, opened as ``<bag path>/<file path>``: per file, in the
  iteration order of its ``std::unordered_map<std::string, ...>`` (libstdc++ again); requests
  (event types 0, 1) and responses (2, 3) are counted once per client gid and sequence
  number. A listed file that cannot be opened fails the command ("No plugin detected that
  could open file ..."): so does a bare ``.mcap`` whose rosbag2 metadata record lists its
  file (rosbag2 writes it so), as ``<file>/<file name>`` is no file.
* ``-t`` with ``-v``: the warning line of info.py, then the ``-v`` text.

**With** ``--sort name|type|count`` (the option rosbag2 **0.26.6** added; in the snapshot it is
on branch ``rolling``: ``rosbag2_py/src/rosbag2_py/info_sorting_method.cpp``, ``_info.cpp``
``print_output`` / ``print_output_topic_name_only`` / ``print_output_verbose``): topics and
services sorted by name, type or count (ascending; ``std::sort``, which keeps the recording's
order among ties for up to 16 entries); ``-t`` the sorted names, service event topics left out
by ``rosbag2_cpp::is_service_event_topic``; ``-v`` each topic and service with
``Size Contribution: S | `` (``compute_messages_size_contribution``: the serialized lengths)
and the services sorted by request + response count. For a bare ``.mcap`` file
``hydro-inspect`` reads the file itself here (rosbag2 opens ``<file>/<file name>`` as above).

Common to both (rosbag2, branch ``jazzy``):

* ``format_bag_metadata.cpp``: the labels, padded to 19 columns (``Files:``, ``Bag size:``,
  ``Storage id:``, ``ROS Distro:``, ``Duration:``, ``Start:``, ``End:``, ``Messages:``,
  ``Topic information:``, ``Service:``, ``Service information:``), a leading empty line,
  further files and topics indented by 19 spaces and further services by 21;
  ``format_file_size`` (B without decimals, then KiB, MiB, GiB, TiB with one);
  ``format_duration`` (whole seconds truncated toward zero, ``.`` and the nanoseconds padded
  to 9 digits; dates in local time as ``%b %e %Y %H:%M:%S``); ``Messages:`` excludes the
  messages of service event topics, which are listed as services instead.
* ``rosbag2_cpp/src/rosbag2_cpp/service_utils.cpp``: what a service event topic is.
* ``rosbag2_storage/src/rosbag2_storage/metadata_io.cpp`` (+ rcutils ``filesystem.c``): for a
  directory the values are those of ``metadata.yaml`` and the bag size is the size of the
  files directly in the directory (``metadata.yaml`` included, subdirectories not);
  ``mcap_storage.cpp``: for a bare ``.mcap`` file they come from the MCAP summary and the
  file is listed as it was given.
"""
from __future__ import annotations

import os
import struct
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Hashable, Iterable, Sequence

from .errors import RecordingError

if TYPE_CHECKING:                # .bag (mcap, yaml) is imported where it is used
    from .bag import McapFileInfo

INDENT = 19                      # "The longest info field (Topics with Type:) plus one space."
SERVICE_INDENT = INDENT + 2      # len('Service information: ')
SORT_METHODS = ('name', 'type', 'count')
SERVICE_EVENT_SUFFIX = '/_service_event'   # RCL_SERVICE_INTROSPECTION_TOPIC_POSTFIX
_MONTHS = ('Jan', 'Feb', 'Mar', 'Apr', 'May', 'Jun', 'Jul', 'Aug', 'Sep', 'Oct', 'Nov', 'Dec')
BOTH_FLAGS_WARNING = ("Warning! You have set both the '-t' and '-v' parameters. The '-t' "
                       'parameter will be ignored.')
JAZZY = 'rosbag2 0.26.5 (branch jazzy)'
SORTED = 'rosbag2 0.26.6 and later (--sort)'


class UnopenableBagFileError(RecordingError):
    """A file of the metadata's ``files`` that rosbag2 0.26.5 ``ros2 bag info -v`` cannot open."""


# --------------------------------------------------------------------------------------------
# number formats
# --------------------------------------------------------------------------------------------

def format_file_size(size: int) -> str:
    """``1536`` -> ``'1.5 KiB'``: divide by 1024 while >= 1024 (up to TiB); B has no decimals."""
    value = float(size)
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    index = 0
    while value >= 1024 and index < len(units) - 1:
        value /= 1024
        index += 1
    return f'{value:.0f} {units[index]}' if index == 0 else f'{value:.1f} {units[index]}'


def _split_ns(ns: int) -> tuple[int, str]:
    """Whole seconds (truncated toward zero, as std::chrono::duration_cast) and the rest in ns,
    right-aligned in 9 characters filled with '0' (std::setw(9) << std::setfill('0'))."""
    whole = abs(ns) // 1_000_000_000
    seconds = whole if ns >= 0 else -whole
    return seconds, str(ns - seconds * 1_000_000_000).rjust(9, '0')


def format_seconds(ns: int) -> str:
    """``2_500_000_007`` -> ``'2.500000007'`` (the ``time_in_sec`` of rosbag2)."""
    seconds, fraction = _split_ns(ns)
    return f'{seconds}.{fraction}'


def format_time_point(ns: int) -> str:
    """``'Jan  6 2024 05:43:20.123456789 (1704500000.123456789)'``, in local time."""
    seconds, fraction = _split_ns(ns)
    t = time.localtime(seconds)
    return (f'{_MONTHS[t.tm_mon - 1]} {t.tm_mday:2d} {t.tm_year} '
            f'{t.tm_hour:02d}:{t.tm_min:02d}:{t.tm_sec:02d}.{fraction} ({seconds}.{fraction})')


# --------------------------------------------------------------------------------------------
# services
# --------------------------------------------------------------------------------------------

def is_service_event_topic(name: str, msgtype: str) -> bool:
    """A topic of service introspection: ``<service>/_service_event`` of a ``.../srv/X_Event``
    (``rosbag2_cpp::is_service_event_topic``)."""
    return (len(name) > len(SERVICE_EVENT_SUFFIX) and name.endswith(SERVICE_EVENT_SUFFIX)
            and len(msgtype) > len('_Event') and '/srv/' in msgtype
            and msgtype.endswith('_Event'))


def is_service_event_topic_py(name: str, msgtype: str) -> bool:
    """The test of rosbag2 0.26.5's ``ros2bag/verb/info.py`` for ``-t``: the same, but without
    the length checks (a topic named just ``/_service_event`` counts as a service there)."""
    return ('/srv/' in msgtype and msgtype.endswith('_Event')
            and name.endswith(SERVICE_EVENT_SUFFIX))


def service_name(topic: str) -> str:
    return topic[:-len(SERVICE_EVENT_SUFFIX)]


def service_type(msgtype: str) -> str:
    return msgtype[:-len('_Event')]


# --------------------------------------------------------------------------------------------
# the iteration order of libstdc++'s std::unordered_map (the order rosbag2 lists things in)
# --------------------------------------------------------------------------------------------
# rosbag2 and mcap keep channels and services in std::unordered_map; what they print follows
# its iteration order, which for libstdc++ (GCC, the Linux builds of Jazzy) is fixed by:
# * std::hash of an integer is the integer; of a std::string ``_Hash_bytes(data, len,
#   0xc70f6907)`` (hash_bytes.cc, the 64-bit MurmurHash2 variant);
# * the bucket of a key is hash % bucket count; the nodes are one list, each bucket's nodes
#   next to each other; a new key goes in front of its bucket's nodes, or at the very front
#   of the list when its bucket is empty; a rehash re-inserts the nodes in list order by the
#   same rule;
# * _Prime_rehash_policy (max load 1.0), inserting one key at a time: 13 buckets at the first
#   key, then the counts below when the size reaches the first number;
# * a copy (mcap's channels() returns one) keeps the order.
# Checked against GCC 12's libstdc++ with random key sets of up to 2500 keys.

_MASK64 = (1 << 64) - 1
_MURMUR_MUL = 0xc6a4a7935bd1e995
_STRING_HASH_SEED = 0xc70f6907
_BUCKET_GROWTH = ((1, 13), (14, 29), (30, 59), (60, 127), (128, 257), (258, 541), (542, 1109),
                  (1110, 2357), (2358, 5087), (5088, 10273), (10274, 20753), (20754, 42043),
                  (42044, 85229), (85230, 172933))


def _shift_mix(v: int) -> int:
    return v ^ (v >> 47)


def std_string_hash(text: str) -> int:
    """``std::hash<std::string>`` of libstdc++ on a 64-bit machine (of the UTF-8 bytes)."""
    data = text.encode('utf-8')
    n = len(data)
    aligned = n & ~7
    h = (_STRING_HASH_SEED ^ (n * _MURMUR_MUL)) & _MASK64
    for i in range(0, aligned, 8):
        k = _shift_mix((int.from_bytes(data[i:i + 8], 'little') * _MURMUR_MUL) & _MASK64)
        h = ((h ^ ((k * _MURMUR_MUL) & _MASK64)) * _MURMUR_MUL) & _MASK64
    if n & 7:
        h = ((h ^ int.from_bytes(data[aligned:], 'little')) * _MURMUR_MUL) & _MASK64
    return _shift_mix((_shift_mix(h) * _MURMUR_MUL) & _MASK64)


def _bucket_count(size: int) -> int:
    count = 1
    for at, buckets in _BUCKET_GROWTH:
        if size < at:
            break
        count = buckets
    return count


def std_unordered_map_order(keys: Iterable[Hashable],
                            hash_fn: Callable[[Any], int] = int) -> list[Any]:
    """The keys in the order a libstdc++ ``std::unordered_map`` iterates them after they were
    inserted one by one in the given order (a key already in it is not inserted again)."""
    head = object()
    codes: dict[Any, int] = {}
    after: dict[Any, Any] = {head: None}     # singly linked list: node -> next node
    before: dict[int, Any] = {}              # bucket -> node before the bucket's first node
    buckets = 1

    def insert(key: Any) -> None:
        bucket = codes[key] % buckets
        prev = before.get(bucket)
        if prev is not None:
            after[key] = after[prev]
            after[prev] = key
            return
        first = after[head]
        after[key] = first
        after[head] = key
        if first is not None:
            before[codes[first] % buckets] = key
        before[bucket] = head

    def walk() -> list[Any]:
        out, node = [], after[head]
        while node is not None:
            out.append(node)
            node = after[node]
        return out

    for key in keys:
        if key in codes:
            continue
        codes[key] = hash_fn(key)
        wanted = _bucket_count(len(codes))
        if wanted != buckets:
            nodes = walk()
            buckets = wanted
            after.clear()
            after[head] = None
            before.clear()
            for node in nodes:
                insert(node)
        insert(key)
    return walk()


def rosbag2_channel_order(channels: dict[int, Any]) -> list[int]:
    """Channel ids of an MCAP file (``channels`` in the order of its channel records, as the
    summary or a scan lists them) in the order rosbag2_storage_mcap lists their topics."""
    return std_unordered_map_order(channels, int)


# --------------------------------------------------------------------------------------------
# what is shown
# --------------------------------------------------------------------------------------------

@dataclass
class TopicEntry:
    name: str
    type: str
    count: int
    serialization_format: str = 'cdr'


@dataclass
class BagSummary:
    """The values ``ros2 bag info`` shows, with the topics in the order rosbag2 lists them
    (``metadata.yaml``'s, or for a bare MCAP file that of rosbag2_storage_mcap)."""

    files: list[str]
    bag_size: int
    storage_identifier: str
    ros_distro: str
    duration_ns: int
    start_ns: int
    message_count: int
    topics: list[TopicEntry]
    data_files: list[Path] = field(default_factory=list)  # the files read for -v with --sort
    # the files rosbag2 0.26.5 -v opens: '<bag path>/<path>' of each entry of 'files'
    listed_files: list[str] = field(default_factory=list)

    @property
    def plain_topics(self) -> list[TopicEntry]:
        return [t for t in self.topics if not is_service_event_topic(t.name, t.type)]

    @property
    def service_topics(self) -> list[TopicEntry]:
        return [t for t in self.topics if is_service_event_topic(t.name, t.type)]


def directory_size(path: Path) -> int:
    """Sum of the sizes of the files directly in ``path`` (rcutils_calculate_directory_size)."""
    total = 0
    with os.scandir(path) as entries:
        for entry in entries:
            try:
                if entry.is_dir():
                    continue
                total += os.stat(entry.path).st_size
            except OSError:
                continue
    return total


def _int(value: Any, default: int = 0) -> int:
    try:
        return int(value)
    except (TypeError, ValueError):
        return default


def _listed_files(meta: dict, bag_path: str) -> list[str]:
    """``<bag path>/<path>`` of each ``files`` entry (rosbag2 reads ``files`` from metadata
    version 5 on; older metadata has none)."""
    if 'files' not in meta or _int(meta.get('version'), 5) < 5:
        return []
    return [f'{bag_path}/{f.get("path", "")}' for f in meta.get('files') or []
            if isinstance(f, dict)]


def _embedded_metadata(info: Any) -> dict:
    """The ``serialized_metadata`` of the ``rosbag2`` metadata record of an MCAP file."""
    text = (info.metadata.get('rosbag2') or {}).get('serialized_metadata')
    if not text:
        return {}
    import yaml
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return {}
    return data if isinstance(data, dict) else {}


def _channel_entries(info: Any) -> list[TopicEntry]:
    """One entry per channel of an MCAP file, in the order rosbag2_storage_mcap lists them."""
    entries = []
    for cid in rosbag2_channel_order(info.channels):
        ch = info.channels[cid]
        schema = info.schemas.get(ch.schema_id)
        entries.append(TopicEntry(ch.topic, schema.name if schema else '',
                                  info.counts.get(cid, 0), ch.message_encoding))
    return entries


def summary_of(rec: Any, given_path: str) -> BagSummary:
    """The :class:`BagSummary` of an opened :class:`~hydro_recording.bag.Recording`.

    A directory with ``metadata.yaml`` shows what ``metadata.yaml`` says (as rosbag2 does,
    even when a file is damaged); a bare MCAP file (or a directory without metadata) shows
    what its summary or, when it has none, a scan of its readable part says.
    """
    meta = rec.metadata
    path = Path(rec.path)
    if meta is not None:
        topics = []
        for entry in meta.get('topics_with_message_count') or []:
            if not isinstance(entry, dict):
                continue
            tm = entry.get('topic_metadata') or {}
            topics.append(TopicEntry(str(tm.get('name', '')), str(tm.get('type', '')),
                                     _int(entry.get('message_count')),
                                     str(tm.get('serialization_format', ''))))
        if 'files' in meta:
            data_files = [path / str(f.get('path', '')) for f in meta.get('files') or []
                          if isinstance(f, dict)]
        else:  # metadata older than version 5: rosbag2 -v reads nothing
            data_files = []
        return BagSummary(
            files=[str(p) for p in meta.get('relative_file_paths') or []],
            bag_size=directory_size(path),
            storage_identifier=str(meta.get('storage_identifier', '')),
            ros_distro=str(meta.get('ros_distro') or '') or 'unknown',
            duration_ns=_int((meta.get('duration') or {}).get('nanoseconds')),
            start_ns=_int((meta.get('starting_time') or {}).get('nanoseconds_since_epoch')),
            message_count=_int(meta.get('message_count')),
            topics=topics, data_files=data_files,
            listed_files=_listed_files(meta, given_path))

    if path.is_file():
        info = rec.file_infos[0]
        topics = _channel_entries(info)      # one entry per channel, as rosbag2 lists them
        listed = _listed_files(_embedded_metadata(info), given_path)
    else:  # a directory without metadata.yaml (rosbag2 refuses it): the files, merged by name
        by_name: dict[str, TopicEntry] = {}
        for info in rec.file_infos:
            for t in _channel_entries(info):
                have = by_name.setdefault(t.name, TopicEntry(t.name, t.type, 0,
                                                             t.serialization_format))
                have.count += t.count
        topics = list(by_name.values())
        listed = [str(p) for p in rec.files]
    start = rec.start_ns or 0
    end = rec.end_ns or 0
    return BagSummary(
        files=[given_path] if path.is_file() else [p.name for p in rec.files],
        bag_size=rec.size_bytes if path.is_file() else directory_size(path),
        storage_identifier=rec.storage_identifier,
        ros_distro=rec.ros_distro or 'unknown',
        duration_ns=end - start, start_ns=start, message_count=rec.message_count,
        topics=topics, data_files=list(rec.files), listed_files=listed)


def _sort_key(method: str):
    if method == 'name':
        return lambda t: t.name
    if method == 'type':
        return lambda t: t.type
    if method == 'count':
        return lambda t: t.count
    raise ValueError(f'unknown sorting method {method!r}; use one of {", ".join(SORT_METHODS)}')


def sort_entries(entries: Iterable[Any], method: str | None) -> list[Any]:
    """``entries`` sorted by ``name``, ``type`` or ``count`` (ascending; ties keep their order,
    as rosbag2's std::sort does for up to 16 entries); as they are when ``method`` is None
    (rosbag2 0.26.5 does not sort)."""
    if method is None:
        return list(entries)
    return sorted(entries, key=_sort_key(method))


# --------------------------------------------------------------------------------------------
# the outputs
# --------------------------------------------------------------------------------------------

def _lines(first_label: str, items: Sequence[str], indent: int) -> str:
    """``label`` + first item, the others on their own lines indented; a bare label if none."""
    if not items:
        return first_label + '\n'
    return first_label + items[0] + '\n' + ''.join(' ' * indent + s + '\n' for s in items[1:])


def _head(s: BagSummary, sizes: dict[str, int] | None, sort: str | None) -> str:
    """``format_bag_meta_data`` up to the topic lines (``Size Contribution`` with ``sizes``)."""
    services_count = sum(t.count for t in s.service_topics)
    topic_lines = []
    for t in sort_entries(s.plain_topics, sort):
        size = '' if sizes is None else \
            f'Size Contribution: {format_file_size(sizes.get(t.name, 0))} | '
        topic_lines.append(f'Topic: {t.name} | Type: {t.type} | Count: {t.count} | {size}'
                           f'Serialization Format: {t.serialization_format}')
    return ('\n'
            + _lines('Files:'.ljust(INDENT), s.files, INDENT)
            + 'Bag size:'.ljust(INDENT) + format_file_size(s.bag_size) + '\n'
            + 'Storage id:'.ljust(INDENT) + s.storage_identifier + '\n'
            + 'ROS Distro:'.ljust(INDENT) + s.ros_distro + '\n'
            + 'Duration:'.ljust(INDENT) + format_seconds(s.duration_ns) + 's\n'
            + 'Start:'.ljust(INDENT) + format_time_point(s.start_ns) + '\n'
            + 'End:'.ljust(INDENT) + format_time_point(s.start_ns + s.duration_ns) + '\n'
            + 'Messages:'.ljust(INDENT) + str(s.message_count - services_count) + '\n'
            + _lines('Topic information: ', topic_lines, INDENT))


def _services(lines: Sequence[str]) -> str:
    """``Service:`` (count), ``Service information: `` and the lines, + print's newline."""
    text = 'Service:'.ljust(INDENT) + f'{len(lines)}\n' + 'Service information: '
    if lines:
        text += _lines('', lines, SERVICE_INDENT)
    return text + '\n'


def format_info(s: BagSummary, sort: str | None = None) -> str:
    """What ``ros2 bag info BAG`` prints: in the recording's order (rosbag2 0.26.5, branch
    jazzy) or, with ``sort``, as ``ros2 bag info BAG --sort M`` of 0.26.6+ (the text ends with
    a newline)."""
    services = sort_entries([TopicEntry(service_name(t.name), service_type(t.type), t.count,
                                        t.serialization_format) for t in s.service_topics],
                            sort)
    return _head(s, None, sort) + _services([
        f'Service: {v.name} | Type: {v.type} | Event Count: {v.count} | '
        f'Serialization Format: {v.serialization_format}' for v in services])


def format_topic_names(s: BagSummary, sort: str | None = None) -> str:
    """What ``ros2 bag info -t BAG`` prints: the topic names (no services), one a line; in
    the recording's order (0.26.5: the Python test of info.py) or sorted (0.26.6+)."""
    if sort is None:
        return ''.join(t.name + '\n' for t in s.topics
                       if not is_service_event_topic_py(t.name, t.type))
    return ''.join(t.name + '\n' for t in sort_entries(s.plain_topics, sort))


@dataclass
class ServiceCounts:
    name: str
    type: str
    serialization_format: str
    requests: int = 0
    responses: int = 0

    @property
    def count(self) -> int:
        return self.requests + self.responses


def _event_info(data: bytes) -> tuple[int, bytes, int] | None:
    """``(event_type, client_gid, sequence_number)`` of a serialized ``*_Event`` message: its
    first field is a service_msgs/ServiceEventInfo (uint8 event_type, Time stamp,
    char[16] client_gid, int64 sequence_number), CDR with 4-byte encapsulation header."""
    if len(data) < 4 + 40:
        return None
    endian = '<' if data[1] & 1 else '>'
    body = data[4:]
    event_type = body[0]
    gid = bytes(body[12:28])
    (sequence,) = struct.unpack_from(endian + 'q', body, 32)
    return event_type, gid, sequence


def _file_services(file: Path, sizes: dict[str, int] | None) -> list[ServiceCounts]:
    """The services of one data file, as ``Info::read_service_info`` of rosbag2_cpp lists
    them (in the iteration order of its ``std::unordered_map`` keyed by event topic name,
    filled in the order the storage lists the topics); with ``sizes``, the serialized bytes
    of every topic are added to it (``compute_messages_size_contribution``)."""
    from .bag import open_recording
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        rec = open_recording(file)
    seen: dict[str, tuple[ServiceCounts, set, set]] = {}
    info: McapFileInfo | tuple[int, bytes, int] | None   # a file, then a service event
    for info in rec.file_infos:
        for t in _channel_entries(info):
            if is_service_event_topic(t.name, t.type) and t.name not in seen:
                seen[t.name] = (ServiceCounts(service_name(t.name), service_type(t.type),
                                              t.serialization_format), set(), set())
    if sizes is None and not seen:
        return []                              # rosbag2 reads no message then
    for raw in rec.raw_messages(None if sizes is not None else list(seen)):
        if sizes is not None:
            sizes[raw.topic] = sizes.get(raw.topic, 0) + len(raw.data)
        if raw.topic in seen:
            info = _event_info(raw.data)
            if info is None:
                continue
            event_type, gid, sequence = info
            if event_type in (0, 1):      # REQUEST_SENT, REQUEST_RECEIVED
                seen[raw.topic][1].add((gid, sequence))
            elif event_type in (2, 3):    # RESPONSE_SENT, RESPONSE_RECEIVED
                seen[raw.topic][2].add((gid, sequence))
    services = []
    for topic in std_unordered_map_order(seen, std_string_hash):
        sc, requests, responses = seen[topic]
        sc.requests, sc.responses = len(requests), len(responses)
        services.append(sc)
    return services


def verbose_services(s: BagSummary) -> list[ServiceCounts]:
    """The services rosbag2 0.26.5 ``ros2 bag info -v`` lists: those of each file of the
    metadata's ``files``, opened as ``<bag path>/<path>`` (a service is listed once per file
    that has its event topic). Raises :class:`UnopenableBagFileError`, as rosbag2 fails, at
    the first such path that is no file."""
    services: list[ServiceCounts] = []
    for listed in s.listed_files:
        file = Path(listed)
        if not file.is_file():
            raise UnopenableBagFileError(
                f'No plugin detected that could open file {listed} (ros2 bag info -v of '
                f'{JAZZY} opens each file listed in the metadata as <bag path>/<file>; '
                '--sort name prints the 0.26.6+ text, read from the recording itself)')
        services.extend(_file_services(file, None))
    return services


def verbose_details(s: BagSummary) -> tuple[dict[str, int], list[ServiceCounts]]:
    """Per-topic serialized bytes and the services with their request/response counts of
    the data files, for ``-v --sort`` (0.26.6+; a missing file is skipped)."""
    sizes: dict[str, int] = {}
    services: list[ServiceCounts] = []
    for file in s.data_files:
        if file.is_file():
            services.extend(_file_services(file, sizes))
    return sizes, services


def format_verbose(s: BagSummary, sizes: dict[str, int] | None,
                   services: list[ServiceCounts], sort: str | None = None) -> str:
    """What ``ros2 bag info -v BAG`` prints.

    Without ``sort`` (rosbag2 0.26.5, branch jazzy): the topic lines of the plain text, then
    the services with their request and response counts in the order given. With ``sort``
    (``-v --sort M``, 0.26.6+): topics and services sorted, each with its
    ``Size Contribution`` from ``sizes``.
    """
    if sort is None:
        return _head(s, None, None) + _services([
            f'Service: {v.name} | Type: {v.type} | Request Count: {v.requests} | '
            f'Response Count: {v.responses} | Serialization Format: {v.serialization_format}'
            for v in services])
    sizes = sizes or {}
    lines = []
    for v in sort_entries(services, sort):
        size = format_file_size(sizes.get(v.name + SERVICE_EVENT_SUFFIX, 0))
        lines.append(f'Service: {v.name} | Type: {v.type} | Request Count: {v.requests} | '
                     f'Response Count: {v.responses} | Size Contribution: {size} | '
                     f'Serialization Format: {v.serialization_format}')
    return _head(s, sizes, sort) + _services(lines)


__all__ = ['BagSummary', 'JAZZY', 'SORTED', 'SORT_METHODS', 'TopicEntry',
           'UnopenableBagFileError', 'directory_size', 'format_file_size', 'format_info',
           'format_seconds', 'format_time_point', 'format_topic_names', 'format_verbose',
           'is_service_event_topic', 'is_service_event_topic_py', 'rosbag2_channel_order',
           'std_string_hash', 'std_unordered_map_order', 'summary_of', 'verbose_details',
           'verbose_services']
