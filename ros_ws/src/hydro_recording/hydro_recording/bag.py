"""Reading recordings: rosbag2 directories (``metadata.yaml`` + MCAP files) and bare MCAP files.

:func:`open_recording` opens what ``ros2 bag record -s mcap``, our recorder, Foxglove or any
other rosbag2/MCAP writer left behind and returns a :class:`Recording`: its topics (type,
message count, offered QoS, type hash), start, end and duration, and the messages of a topic,
decoded into rosbags dataclasses with their log times and header stamps.

Types are decoded with the definitions embedded in the MCAP schemas (``ros2msg`` or
``ros2idl``), so recordings of custom types read anywhere; the ROS 2 Jazzy type store of
rosbags is the fallback for topics recorded without schema.

A file that ends early (a recorder killed with SIGKILL leaves no summary and no footer) or that
is corrupt in its middle is read up to the damage: the recording is marked ``truncated``, its
``problem`` says where and after how many messages, and a
:class:`~hydro_recording.errors.TruncatedRecordingWarning` is issued when it is opened.
``messages(topic, strict=True)`` raises
:class:`~hydro_recording.errors.TruncatedRecordingError` after the readable messages
instead.

Pure reading code: no ROS import, works without DDS.
"""
from __future__ import annotations

import bisect
import heapq
import struct
import warnings
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple

import yaml
from mcap import stream_reader as _mcap_stream
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError, UnsupportedCompressionError
from mcap.reader import SeekingReader
from mcap.records import Channel, Chunk, Footer, Message, Schema
from mcap.stream_reader import StreamReader

from .errors import (NotARecordingError, RecordingError, TopicNotFoundError,
                     TruncatedRecordingError, TruncatedRecordingWarning)

MCAP_MAGIC = b'\x89MCAP0\r\n'

# What a damaged MCAP raises while being parsed: ends early (EndOfFile is an McapError,
# struct.error on short reads), bad chunk CRC (ValueError), undecompressible chunk
# (zstd/lz4 raise their own errors, subclasses of Exception), absurd lengths (MemoryError).
_READ_ERRORS: tuple[type[BaseException], ...] = (McapError, struct.error, ValueError,
                                                 EOFError, OSError, MemoryError, KeyError,
                                                 zlib.error, RuntimeError)
try:  # zstandard and lz4 errors are not subclasses of the above
    import zstandard as _zstd
    _READ_ERRORS += (_zstd.ZstdError,)
except ImportError:  # pragma: no cover
    pass


@dataclass(frozen=True)
class TopicInfo:
    """One recorded topic."""

    name: str
    type: str                       # e.g. 'sensor_msgs/msg/JointState'
    count: int                      # readable messages
    serialization_format: str = 'cdr'
    offered_qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_description_hash: str = ''  # 'RIHS01_...' when known

    @property
    def qos(self) -> list[dict[str, Any]]:
        """The offered QoS profiles (rosbag2 v9 mappings), as :attr:`offered_qos_profiles`."""
        return self.offered_qos_profiles


class BagMessage(NamedTuple):
    """A decoded message: ``(log_time_ns, header_stamp_ns, message)``."""

    log_time_ns: int
    header_stamp_ns: int | None     # header.stamp of the message in ns, None without header
    message: Any                    # rosbags dataclass, e.g. sensor_msgs__msg__JointState


class RawMessage(NamedTuple):
    """A serialized message as stored: topic, times and CDR bytes."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@dataclass
class McapFileInfo:
    """What a scan of one MCAP file found."""

    path: Path
    size: int
    complete: bool                   # footer (and summary) present and read
    indexed: bool                    # chunk indexes available for seeking reads
    problem: str | None
    schemas: dict[int, Schema]
    channels: dict[int, Channel]
    counts: dict[int, int]           # channel id -> readable messages
    start_ns: int | None
    end_ns: int | None
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)  # MCAP metadata records

    @property
    def message_count(self) -> int:
        """Readable messages in this file."""
        return sum(self.counts.values())


def _check_magic(path: Path) -> int:
    """The file's size; raises NotARecordingError unless it starts like an MCAP file."""
    size = path.stat().st_size
    with open(path, 'rb') as f:
        head = f.read(len(MCAP_MAGIC))
    if size and not MCAP_MAGIC.startswith(head[:len(MCAP_MAGIC)]):
        raise NotARecordingError(f'{path} is not an MCAP file (it does not start with the MCAP '
                                 'magic bytes); expected a rosbag2 directory or a .mcap file')
    return size


def _read_summary(path: Path) -> Any:
    """The MCAP summary section, or None when the file has no (readable) footer/summary."""
    try:
        with open(path, 'rb') as f:
            f.seek(-len(MCAP_MAGIC), 2)
            if f.read() != MCAP_MAGIC:
                return None
            f.seek(0)
            reader = SeekingReader(f, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None:
                return None
            metadata = {}
            if summary.metadata_indexes:
                for rec in reader.iter_metadata():
                    metadata[rec.name] = dict(rec.metadata)
            summary.hydro_metadata = metadata  # type: ignore[attr-defined]
            return summary
    except _READ_ERRORS:
        return None


def scan_mcap(path: Path | str) -> McapFileInfo:
    """Read the summary of an MCAP file, or scan it linearly when it has none.

    A linear scan stops at the first damaged record; what came before it is counted and the
    damage is described in ``problem``.
    """
    path = Path(path)
    size = _check_magic(path)
    summary = _read_summary(path) if size else None
    if summary is not None and summary.statistics is not None and summary.channels:
        st = summary.statistics
        counts: dict[int, int] = {cid: int(st.channel_message_counts.get(cid, 0))
                                  for cid in summary.channels}
        total = sum(counts.values())
        return McapFileInfo(
            path=path, size=size, complete=True, indexed=bool(summary.chunk_indexes),
            problem=None, schemas=dict(summary.schemas), channels=dict(summary.channels),
            counts=counts,
            start_ns=st.message_start_time if total else None,
            end_ns=st.message_end_time if total else None,
            metadata=getattr(summary, 'hydro_metadata', {}))

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    counts = {}
    metadata: dict[str, dict[str, str]] = {}
    start = end = None
    complete = False
    problem = None
    if size == 0:
        problem = (f'{path.name} is empty (0 bytes; its writer stopped before the first '
                   'flush): truncated after 0 readable messages')
    else:
        with open(path, 'rb') as f:
            try:
                for rec in StreamReader(f, validate_crcs=True).records:
                    if isinstance(rec, Message):
                        counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
                        t = rec.log_time
                        if start is None or t < start:
                            start = t
                        if end is None or t > end:
                            end = t
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec
                        counts.setdefault(rec.id, 0)
                    elif isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Footer):
                        complete = True
                    elif type(rec).__name__ == 'Metadata':
                        metadata[rec.name] = dict(rec.metadata)  # type: ignore[attr-defined]
            except _READ_ERRORS as exc:
                n = sum(counts.values())
                if f.tell() >= size or _is_eof(exc):
                    problem = (f'{path.name} ends without summary and footer at byte {size} '
                               '(its writer did not close it, e.g. it was killed): '
                               f'truncated after {n} readable messages')
                else:
                    problem = (f'{path.name} is damaged near byte {f.tell()} of {size} '
                               f'({type(exc).__name__}: {exc}): truncated after {n} '
                               'readable messages')
    return McapFileInfo(path=path, size=size, complete=complete and problem is None,
                        indexed=False, problem=problem, schemas=schemas, channels=channels,
                        counts=counts, start_ns=start, end_ns=end, metadata=metadata)


def _is_eof(exc: BaseException) -> bool:
    return type(exc).__name__ in ('EndOfFile', 'error') or isinstance(exc, EOFError)


def _parse_qos(value: Any) -> list[dict[str, Any]]:
    """Offered QoS profiles from metadata.yaml (v9 list, or v8 YAML string) or MCAP metadata."""
    if not value:
        return []
    if isinstance(value, str):
        try:
            value = yaml.safe_load(value)
        except yaml.YAMLError:
            return []
    return [dict(x) for x in value] if isinstance(value, list) else []


class _Decoder:
    """CDR decoding with the recording's own schemas, the Jazzy type store as fallback."""

    def __init__(self, schemas: Iterable[Schema]) -> None:
        from rosbags.typesys import Stores, get_typestore
        self._get_typestore, self._stores = get_typestore, Stores
        self._bag = get_typestore(Stores.EMPTY)
        self._jazzy: Any = None     # rosbags Typestore, made on first use
        self._known: set[str] = set()
        self._problems: dict[str, str] = {}
        for schema in schemas:
            self._register(schema)

    def _register(self, schema: Schema) -> None:
        from rosbags.typesys import get_types_from_idl, get_types_from_msg
        text = schema.data.decode('utf-8', errors='replace') if isinstance(
            schema.data, (bytes, bytearray)) else str(schema.data)
        try:
            if schema.encoding == 'ros2msg':
                typs = get_types_from_msg(text, schema.name)
            elif schema.encoding in ('ros2idl', 'omgidl'):
                typs = {}
                sep = '=' * 80 + '\n'
                if text.startswith(f'{sep}IDL: '):
                    for part in text.split(sep)[1:]:
                        _, idl = part.split('\n', 1)
                        typs.update(get_types_from_idl(idl))
                else:
                    typs.update(get_types_from_idl(text))
            else:
                return
            self._bag.register(typs)
            self._known.add(schema.name)
        except Exception as exc:  # noqa: BLE001 - rosbags parser errors are varied
            self._problems[schema.name] = f'{type(exc).__name__}: {exc}'

    def store_for(self, msgtype: str) -> Any:
        if msgtype in self._known:
            return self._bag
        if self._jazzy is None:
            self._jazzy = self._get_typestore(self._stores.ROS2_JAZZY)
        if msgtype in self._jazzy.fielddefs:
            return self._jazzy
        why = self._problems.get(msgtype, 'no schema in the recording and not a Jazzy type')
        raise RecordingError(f'cannot decode {msgtype}: {why}')


def _decode_ignoring_trailing_bytes(store: Any, data: bytes, msgtype: str) -> Any:
    """Decode a complete CDR message followed by bytes that belong to no field."""
    msgdef = store.get_msgdef(msgtype)
    func = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
    try:
        return func(memoryview(data)[4:], 0, msgdef.cls, store)[0]
    except Exception as exc:  # noqa: BLE001 - struct.error, UnicodeDecodeError, ValueError
        raise RecordingError(f'cannot decode a {msgtype} message '
                             f'({type(exc).__name__}: {exc})') from None


def _header_stamp_ns(msg: Any) -> int | None:
    header = getattr(msg, 'header', None)
    stamp = getattr(header, 'stamp', None)
    if stamp is None:
        return None
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


_OP_MESSAGE = 0x05
_MESSAGE_HEAD = struct.Struct('<HIQQ')      # channel id, sequence, log time, publish time
_RECORD_HEAD = struct.Struct('<BQ')         # opcode, record length


def _chunk_data(chunk: Chunk) -> bytes:
    """A chunk's records, decompressed and checked against its CRC (as the mcap reader does,
    with the same compression modules)."""
    if chunk.compression == 'zstd':
        if _mcap_stream.zstandard is None:
            raise UnsupportedCompressionError('zstandard')
        data = _mcap_stream.zstandard.decompress(chunk.data, chunk.uncompressed_size)
    elif chunk.compression == 'lz4':
        if _mcap_stream.lz4 is None:
            raise UnsupportedCompressionError('lz4')
        data = _mcap_stream.lz4.decompress(chunk.data)
    elif chunk.compression == '':
        data = chunk.data
    else:
        raise UnsupportedCompressionError(chunk.compression)
    if chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError(f'chunk CRC mismatch (expected {chunk.uncompressed_crc:#x}, '
                         f'computed {zlib.crc32(data):#x})')
    return data


def _chunk_messages(data: bytes, topic_of: dict[int, str]) -> list[tuple[int, int, str, bytes]]:
    """The messages of ``topic_of``'s channels in a chunk's records, as (log time, publish
    time, topic, data), in log-time order (ties in record order). Walks the records with
    struct instead of building a record object for each of them: the chunk holds every topic
    of the recording, most of them unwanted."""
    out: list[tuple[int, int, str, bytes]] = []
    n = len(data)
    pos = 0
    head, msg_head = _RECORD_HEAD.unpack_from, _MESSAGE_HEAD.unpack_from
    while pos < n:
        op, length = head(data, pos)
        body = pos + 9
        pos = body + length
        if pos > n:
            raise ValueError(f'a record in a chunk runs past its end ({pos} > {n} bytes)')
        if op == _OP_MESSAGE:
            cid, _, log_time, pub_time = msg_head(data, body)
            topic = topic_of.get(cid)
            if topic is not None:
                out.append((log_time, pub_time, topic, data[body + 22:pos]))
    if any(out[i][0] > out[i + 1][0] for i in range(len(out) - 1)):
        out.sort(key=lambda m: m[0])
    return out


def _indexed_messages(f: Any, wanted: set[str] | None) -> Iterator[RawMessage]:
    """The messages of ``wanted`` topics (all when None) of an indexed MCAP file in log-time
    order, chunk by chunk through its chunk indexes (chunks that hold none of the wanted
    channels are not read). Chunks are taken in the order of their first log time; messages
    of overlapping chunks are merged, so the order is the same as the mcap reader's
    ``log_time_order=True``, without its per-message heap."""
    summary = SeekingReader(f, validate_crcs=True).get_summary()
    if summary is None:           # the scan found one: the file changed since
        raise ValueError('the file\'s summary is no longer readable')
    topic_of = {cid: ch.topic for cid, ch in summary.channels.items()
                if wanted is None or ch.topic in wanted}
    chunks = [ci for ci in summary.chunk_indexes
              if not ci.message_index_offsets or wanted is None
              or any(cid in topic_of for cid in ci.message_index_offsets)]
    chunks.sort(key=lambda ci: (ci.message_start_time, ci.chunk_start_offset))
    pending: list[tuple[int, int, str, bytes]] = []
    for i, ci in enumerate(chunks):
        f.seek(ci.chunk_start_offset + 1 + 8)
        msgs = _chunk_messages(_chunk_data(Chunk.read(ReadDataStream(f))), topic_of)
        pending = list(heapq.merge(pending, msgs, key=lambda m: m[0])) if pending else msgs
        if i + 1 < len(chunks):
            # what is before the next chunk's first message cannot be overtaken any more
            limit = chunks[i + 1].message_start_time
            cut = bisect.bisect_left([m[0] for m in pending], limit)
        else:
            cut = len(pending)
        for m in pending[:cut]:
            yield RawMessage(m[2], m[0], m[1], m[3])
        pending = pending[cut:]


class Recording:
    """An opened recording. Create it with :func:`open_recording`.

    Attributes: ``path`` (what was opened), ``files`` (MCAP files, in order),
    ``storage_identifier`` (``'mcap'``), ``ros_distro``, ``version`` (rosbag2 metadata version
    or None for a bare MCAP), ``topics`` (name -> :class:`TopicInfo`), ``start_ns`` /
    ``end_ns`` (log times of the first and last message, None when empty), ``duration_s``,
    ``message_count``, ``size_bytes``, ``truncated`` and ``problem``.
    """

    def __init__(self, path: Path, files: list[McapFileInfo], bag_metadata: dict | None) -> None:
        self.path = path
        self.file_infos = files
        self.files = [f.path for f in files]
        self.storage_identifier = 'mcap'
        meta = bag_metadata or {}
        self.version: int | None = meta.get('version') if bag_metadata else None
        self.ros_distro: str | None = meta.get('ros_distro')
        if self.ros_distro is None:
            for f in files:
                distro = f.metadata.get('rosbag2', {}).get('ROS_DISTRO')
                if distro:
                    self.ros_distro = distro
                    break
        self.metadata = bag_metadata
        self.size_bytes = sum(f.size for f in files)
        problems = [f.problem for f in files if f.problem]
        self.truncated = bool(problems)
        self.problem: str | None = '; '.join(problems) if problems else None
        starts = [f.start_ns for f in files if f.start_ns is not None]
        ends = [f.end_ns for f in files if f.end_ns is not None]
        self.start_ns: int | None = min(starts) if starts else None
        self.end_ns: int | None = max(ends) if ends else None

        yaml_topics: dict[str, dict] = {}
        for entry in meta.get('topics_with_message_count', []) or []:
            tm = entry.get('topic_metadata', {}) if isinstance(entry, dict) else {}
            if tm.get('name'):
                yaml_topics[tm['name']] = tm
        topics: dict[str, dict[str, Any]] = {}
        for f in files:
            for cid, ch in f.channels.items():
                schema = f.schemas.get(ch.schema_id)
                t = topics.setdefault(ch.topic, {
                    'name': ch.topic, 'type': schema.name if schema else '', 'count': 0,
                    'serialization_format': ch.message_encoding,
                    'offered_qos_profiles': _parse_qos(ch.metadata.get('offered_qos_profiles')),
                    'type_description_hash': ch.metadata.get('topic_type_hash', '')})
                t['count'] += f.counts.get(cid, 0)
        for name, tm in yaml_topics.items():
            t = topics.setdefault(name, {'name': name, 'type': tm.get('type', ''), 'count': 0,
                                         'serialization_format': 'cdr',
                                         'offered_qos_profiles': [],
                                         'type_description_hash': ''})
            t['type'] = t['type'] or tm.get('type', '')
            t['serialization_format'] = tm.get('serialization_format') or \
                t['serialization_format']
            qos = _parse_qos(tm.get('offered_qos_profiles'))
            if qos:
                t['offered_qos_profiles'] = qos
            t['type_description_hash'] = tm.get('type_description_hash') or \
                t['type_description_hash']
        self.topics: dict[str, TopicInfo] = {n: TopicInfo(**t) for n, t in sorted(topics.items())}
        self._decoder: _Decoder | None = None

    # -- summary -----------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        """Readable messages, all topics."""
        return sum(f.message_count for f in self.file_infos)

    @property
    def duration_s(self) -> float:
        """Seconds between the first and the last message's log time (0 when empty)."""
        if self.start_ns is None or self.end_ns is None:
            return 0.0
        return (self.end_ns - self.start_ns) / 1e9

    @property
    def complete(self) -> bool:
        """True when every file was closed properly and nothing is damaged."""
        return not self.truncated and all(f.complete for f in self.file_infos)

    def topic(self, name: str) -> TopicInfo:
        """The :class:`TopicInfo` of ``name``; TopicNotFoundError when it is not recorded."""
        try:
            return self.topics[name]
        except KeyError:
            raise TopicNotFoundError(name, list(self.topics)) from None

    # -- messages ----------------------------------------------------------------------------
    def raw_messages(self, topics: Iterable[str] | str | None = None, *,
                     strict: bool = False) -> Iterator[RawMessage]:
        """Serialized messages of ``topics`` (all when None), file by file in log-time order.

        A damaged file is read up to the damage; with ``strict`` a
        :class:`TruncatedRecordingError` is raised there instead of stopping quietly.
        """
        if isinstance(topics, str):
            topics = [topics]
        wanted = None if topics is None else set(topics)
        if wanted is not None:
            for name in wanted:
                self.topic(name)
        total = 0
        for info in self.file_infos:
            for msg in self._file_messages(info, wanted, strict, total):
                total += 1
                yield msg

    def _file_messages(self, info: McapFileInfo, wanted: set[str] | None, strict: bool,
                       before: int) -> Iterator[RawMessage]:
        count = 0
        if info.size == 0:
            if strict and info.problem:
                raise TruncatedRecordingError(info.problem, before)
            return
        try:
            with open(info.path, 'rb') as f:
                ch: Channel | None     # None: a message of a channel not (yet) seen
                if info.indexed:
                    for m in _indexed_messages(f, wanted):
                        count += 1
                        yield m
                else:
                    channels: dict[int, Channel] = {}
                    for rec in StreamReader(f, validate_crcs=True).records:
                        if isinstance(rec, Message):
                            ch = channels.get(rec.channel_id) or info.channels.get(rec.channel_id)
                            if ch is None:
                                continue
                            if wanted is None or ch.topic in wanted:
                                count += 1
                                yield RawMessage(ch.topic, rec.log_time, rec.publish_time,
                                                 rec.data)
                        elif isinstance(rec, Channel):
                            channels[rec.id] = rec
        except _READ_ERRORS as exc:
            if info.problem and not strict:
                return  # known damage: stop where the scan stopped
            msg = info.problem or (f'{info.path.name} is corrupt ({type(exc).__name__}: {exc}); '
                                   f'read {before + count} messages before the damage')
            raise TruncatedRecordingError(msg, before + count) from None
        if strict and info.problem:
            raise TruncatedRecordingError(info.problem, before + count)

    def decode(self, msgtype: str, data: bytes) -> Any:
        """Decode CDR ``data`` of type ``msgtype`` into a rosbags dataclass."""
        if self._decoder is None:
            schemas: dict[str, Schema] = {}
            for f in self.file_infos:
                for s in f.schemas.values():
                    schemas.setdefault(s.name, s)
            self._decoder = _Decoder(schemas.values())
        store = self._decoder.store_for(msgtype)
        try:
            return store.deserialize_cdr(data, msgtype)
        except Exception as exc:  # noqa: BLE001 - rosbags raises several error types
            if 'size mismatch' in str(exc):
                # rosbags refuses bytes after the end of a complete message (more than the
                # 3 bytes of alignment padding); rclpy's serializer leaves such bytes after
                # some messages (e.g. JointState, JointTrajectory) and every ROS 2 reader
                # (rclpy, rclcpp, Fast CDR) ignores them, so this reader does too
                return _decode_ignoring_trailing_bytes(store, data, msgtype)
            raise RecordingError(f'cannot decode a {msgtype} message '
                                 f'({type(exc).__name__}: {exc})') from None

    def messages(self, topic: str, *, strict: bool = False,
                 undecodable: list[int] | None = None) -> Iterator[BagMessage]:
        """Decoded messages of ``topic``: ``(log_time_ns, header_stamp_ns, message)``.

        Raises TopicNotFoundError for a topic that is not recorded; see :meth:`raw_messages`
        for damaged files and ``strict``. A message whose bytes are no message of the
        topic's type (a misbehaving publisher's, recorded as it came) raises
        :class:`RecordingError`, or, with ``undecodable`` (a list), is skipped and its log time
        appended there.
        """
        info = self.topic(topic)
        decode = self.decode
        for raw in self.raw_messages([topic], strict=strict):
            try:
                msg = decode(info.type, raw.data)
            except RecordingError:
                if undecodable is None:
                    raise
                undecodable.append(raw.log_time_ns)
                continue
            yield BagMessage(raw.log_time_ns, _header_stamp_ns(msg), msg)

    # -- description -------------------------------------------------------------------------
    def info(self) -> dict[str, Any]:
        """What ``ros2 bag info`` shows, as a mapping (used by ``hydro-inspect bag info``)."""
        return {
            'path': str(self.path),
            'files': [str(p.name) for p in self.files],
            'size_bytes': self.size_bytes,
            'storage_identifier': self.storage_identifier,
            'ros_distro': self.ros_distro,
            'version': self.version,
            'duration_s': self.duration_s,
            'start_ns': self.start_ns,
            'end_ns': self.end_ns,
            'message_count': self.message_count,
            'complete': self.complete,
            'truncated': self.truncated,
            'problem': self.problem,
            'topics': {n: {'type': t.type, 'count': t.count,
                           'serialization_format': t.serialization_format,
                           'type_description_hash': t.type_description_hash}
                       for n, t in self.topics.items()},
        }

    def close(self) -> None:
        """Nothing to release (files are opened per read); for symmetry with readers."""

    def __enter__(self) -> 'Recording':
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        state = 'truncated' if self.truncated else 'complete' if self.complete else 'open'
        return (f'<Recording {self.path} {len(self.topics)} topics {self.message_count} '
                f'messages {self.duration_s:.3f} s {state}>')


def _load_metadata(directory: Path) -> dict | None:
    """The ``rosbag2_bagfile_information`` mapping of ``directory/metadata.yaml`` or None."""
    meta_path = directory / 'metadata.yaml'
    if not meta_path.is_file():
        return None
    try:
        loaded = yaml.safe_load(meta_path.read_text(encoding='utf-8'))
    except (yaml.YAMLError, UnicodeDecodeError, OSError):
        return None
    if not isinstance(loaded, dict) or not isinstance(
            loaded.get('rosbag2_bagfile_information'), dict):
        return None
    return loaded['rosbag2_bagfile_information']


def open_recording(path: Path | str, *, allow_truncated: bool = True) -> Recording:
    """Open a rosbag2 directory (MCAP storage) or a bare ``.mcap`` file.

    Raises :class:`NotARecordingError` when ``path`` is neither, and, with
    ``allow_truncated=False``, :class:`TruncatedRecordingError` when a file is damaged
    (otherwise the recording opens with ``truncated`` set and a warning).
    """
    path = Path(path)
    if not path.exists():
        raise NotARecordingError(f'{path} does not exist')
    meta: dict | None = None
    if path.is_dir():
        meta = _load_metadata(path)
        if meta is not None:
            storage = meta.get('storage_identifier', 'mcap')
            if storage != 'mcap':
                raise NotARecordingError(
                    f'{path} uses {storage!r} storage; only MCAP is supported '
                    '(convert it with `ros2 bag convert` to storage mcap)')
            if str(meta.get('compression_mode', '')).lower() in ('file', 'message'):
                raise NotARecordingError(
                    f'{path} is compressed per {str(meta["compression_mode"]).lower()} '
                    f'({meta.get("compression_format") or "zstd"}); decompress it first '
                    '(`ros2 bag decompress`), or record with MCAP chunk compression')
            listed = [path / Path(p).name for p in meta.get('relative_file_paths') or []]
            files = [p for p in listed if p.is_file()]
            missing = [p.name for p in listed if not p.is_file()]
            if missing and not files:
                raise NotARecordingError(f'{path}/metadata.yaml lists {missing} but the file(s) '
                                         'are missing')
            if not listed:
                files = sorted(path.glob('*.mcap'))
        else:
            files = sorted(path.glob('*.mcap'))
            missing = []
            if (path / 'metadata.yaml').exists() and not files:
                raise NotARecordingError(f'{path}/metadata.yaml is not rosbag2 metadata')
        if not files:
            raise NotARecordingError(f'{path} is not a rosbag2 recording: no metadata.yaml and '
                                     'no .mcap file in it')
    elif path.is_file():
        files = [path]
        missing = []
    else:
        raise NotARecordingError(f'{path} is neither a directory nor a file')

    infos = [scan_mcap(p) for p in files]
    rec = Recording(path, infos, meta)
    if missing:
        note = f'missing file(s) listed in metadata.yaml: {missing}'
        rec.problem = f'{rec.problem}; {note}' if rec.problem else note
        rec.truncated = True
    if rec.truncated:
        if not allow_truncated:
            raise TruncatedRecordingError(f'{path}: {rec.problem}', rec.message_count)
        warnings.warn(f'{path}: {rec.problem}', TruncatedRecordingWarning, stacklevel=2)
    return rec


__all__ = ['BagMessage', 'McapFileInfo', 'RawMessage', 'Recording', 'TopicInfo',
           'open_recording', 'scan_mcap']
