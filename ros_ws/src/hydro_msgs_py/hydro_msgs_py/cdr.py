"""Fast CDR codecs for the hot-path messages of the hydro graph.

rclpy converts every message between Python objects and C structs on publish and take; for the
small messages of a 1 kHz loop that conversion costs 15-35 us each, more than the DDS transport
itself. The nodes' hot paths therefore publish serialized bytes (``Publisher.publish(bytes)``)
and take raw bytes (``create_subscription(..., raw=True)``), encoded and decoded here with
:mod:`struct`. The wire format is exactly what rclpy and every ROS 2 tool read and write: the
standard ``sensor_msgs/JointState``, ``sensor_msgs/FluidPressure``,
``geometry_msgs/WrenchStamped``, ``rosgraph_msgs/Clock`` and ``trajectory_msgs/JointTrajectory``
types, plain CDR (XCDR1) as rmw implementations use for ROS types: a 4-byte encapsulation
header (``00 01`` little endian, ``00 00`` big endian), then the fields, each primitive aligned
to its size relative to the end of the header; strings as uint32 length (with the terminating
NUL) + bytes + NUL; sequences as uint32 count + elements (OMG DDS-XTypes 1.3, Sect. 7.4.3
"Extended CDR encoding version 1"). ``tests/hydro_msgs_py/test_cdr.py`` checks every codec
against rclpy's own serialisation in both directions.

Decoders accept either endianness and trailing bytes (rclpy's buffers may carry alignment
padding at the end) and raise :class:`CdrError` on anything malformed, so a node can reject a
bad message instead of crashing.
"""
from __future__ import annotations

import struct
from typing import Any, NamedTuple, Sequence

NS = 1_000_000_000
LE_HEADER = b'\x00\x01\x00\x00'


class CdrError(ValueError):
    """A buffer that is not a valid CDR encoding of the expected type."""


# --- encoding -------------------------------------------------------------------------
class _Layout:
    """Builds a little-endian :class:`struct.Struct` for a fixed message layout, inserting
    the alignment padding CDR requires (offsets relative to the payload start). Constant
    parts (strings known in advance) are merged into one ``s`` field each run, passed by the
    encoder as the bytes :meth:`build` returns."""

    def __init__(self) -> None:
        # (kind, value): ('pad', byte count), ('var', struct code), ('const', bytes)
        self.items: list[tuple[str, Any]] = []
        self.offset = 0

    def _pad(self, n: int) -> None:
        pad = (-self.offset) % n
        if pad:
            self.items.append(('pad', pad))
            self.offset += pad

    def prim(self, code: str, count: int = 1) -> '_Layout':
        size = struct.calcsize('<' + code)
        if count:
            self._pad(size)
            self.items.append(('var', f'{count}{code}' if count > 1 else code))
            self.offset += size * count
        return self

    def string(self, text: str) -> '_Layout':
        """A constant string (uint32 length with the NUL, bytes, NUL)."""
        self._pad(4)
        data = text.encode('utf-8') + b'\x00'
        self.items.append(('const', struct.pack('<I', len(data)) + data))
        self.offset += 4 + len(data)
        return self

    def strings(self, texts: Sequence[str]) -> '_Layout':
        """A constant sequence of strings."""
        self._pad(4)
        self.items.append(('const', struct.pack('<I', len(texts))))
        self.offset += 4
        for t in texts:
            self.string(t)
        return self

    def build(self) -> tuple[struct.Struct, list[bytes]]:
        """(Struct starting with the 4-byte encapsulation header field, constant runs)."""
        fmt, consts, run = ['<4s'], [], None
        for kind, val in self.items:
            if kind == 'const' or (kind == 'pad' and run is not None):
                run = (run or b'') + (val if kind == 'const' else b'\x00' * val)
                continue
            if run is not None:
                fmt.append(f'{len(run)}s')
                consts.append(run)
                run = None
            fmt.append(f'{val}x' if kind == 'pad' else val)
        if run is not None:
            fmt.append(f'{len(run)}s')
            consts.append(run)
        return struct.Struct(''.join(fmt)), consts


class ClockEncoder:
    """``rosgraph_msgs/Clock``."""

    _s = struct.Struct('<4siI')

    def encode(self, stamp_ns: int) -> bytes:
        return self._s.pack(LE_HEADER, stamp_ns // NS, stamp_ns % NS)


class FluidPressureEncoder:
    """``sensor_msgs/FluidPressure`` with a fixed ``frame_id``."""

    def __init__(self, frame_id: str) -> None:
        self._s, (self._frame,) = _Layout().prim('i').prim('I').string(frame_id) \
            .prim('d', 2).build()

    def encode(self, stamp_ns: int, pressure: float, variance: float = 0.0) -> bytes:
        return self._s.pack(LE_HEADER, stamp_ns // NS, stamp_ns % NS, self._frame,
                            pressure, variance)


class WrenchStampedEncoder:
    """``geometry_msgs/WrenchStamped`` with a fixed ``frame_id``."""

    def __init__(self, frame_id: str) -> None:
        self._s, (self._frame,) = _Layout().prim('i').prim('I').string(frame_id) \
            .prim('d', 6).build()

    def encode(self, stamp_ns: int, force: Sequence[float] = (0.0, 0.0, 0.0),
               torque: Sequence[float] = (0.0, 0.0, 0.0)) -> bytes:
        return self._s.pack(LE_HEADER, stamp_ns // NS, stamp_ns % NS, self._frame,
                            *force, *torque)


class JointStateEncoder:
    """``sensor_msgs/JointState`` with fixed ``frame_id`` and joint names; the layout for
    each (len(position), len(velocity), len(effort)) is built once and cached."""

    def __init__(self, frame_id: str, names: Sequence[str]) -> None:
        self.frame_id = frame_id
        self.names = list(names)
        self._cache: dict[tuple[int, int, int], tuple[struct.Struct, bytes]] = {}

    def _layout(self, key: tuple[int, int, int]) -> tuple[struct.Struct, bytes]:
        lay = _Layout().prim('i').prim('I').string(self.frame_id).strings(self.names)
        for n in key:
            lay.prim('I').prim('d', n)
        s, (const,) = lay.build()
        self._cache[key] = (s, const)
        return s, const

    def encode(self, stamp_ns: int, position: Sequence[float], velocity: Sequence[float] = (),
               effort: Sequence[float] = ()) -> bytes:
        key = (len(position), len(velocity), len(effort))
        entry = self._cache.get(key)
        s, const = entry if entry is not None else self._layout(key)
        return s.pack(LE_HEADER, stamp_ns // NS, stamp_ns % NS, const,
                      key[0], *position, key[1], *velocity, key[2], *effort)


class JointTrajectoryEncoder:
    """``trajectory_msgs/JointTrajectory`` with fixed ``frame_id``, joint names and number of
    points; per point positions, velocities, accelerations (one value per joint), an empty
    effort and a fixed ``time_from_start``."""

    def __init__(self, names: Sequence[str], times_from_start_ns: Sequence[int],
                 frame_id: str = '') -> None:
        self._n = n = len(names)
        lay = _Layout().prim('i').prim('I').string(frame_id).strings(names).prim('I')
        for _ in times_from_start_ns:
            for _ in range(3):
                lay.prim('I').prim('d', n)
            lay.prim('I').prim('i').prim('I')          # empty effort, Duration
        self._s, (self._const,) = lay.build()
        self._times = [(int(t) // NS, int(t) % NS) for t in times_from_start_ns]

    def encode(self, stamp_ns: int, points: Sequence[tuple[Sequence[float], Sequence[float],
                                                           Sequence[float]]]) -> bytes:
        """``points``: one (positions, velocities, accelerations) per point."""
        n = self._n
        if len(points) != len(self._times):
            raise ValueError(f'expected {len(self._times)} points, got {len(points)}')
        args: list = [LE_HEADER, stamp_ns // NS, stamp_ns % NS, self._const, len(self._times)]
        for (pos, vel, acc), (sec, nsec) in zip(points, self._times):
            if not (len(pos) == len(vel) == len(acc) == n):
                raise ValueError(f'every point needs {n} positions, velocities, accelerations')
            args += [n, *pos, n, *vel, n, *acc, 0, sec, nsec]
        return self._s.pack(*args)


# --- decoding -------------------------------------------------------------------------
class _Reader:
    """Sequential CDR reader over ``buf`` (either endianness)."""

    __slots__ = ('buf', 'o', 'e', 'n')

    def __init__(self, buf: bytes) -> None:
        if len(buf) < 4 or buf[0] != 0 or buf[1] not in (0, 1):
            raise CdrError('not a plain CDR buffer (encapsulation header '
                           f'{bytes(buf[:4]).hex() or "missing"})')
        self.buf = buf
        self.o = 4
        self.e = '<' if buf[1] == 1 else '>'
        self.n = len(buf)

    def _take(self, fmt: str, size: int, align: int):
        o = self.o
        o += (-(o - 4)) % align
        end = o + size
        if end > self.n:
            raise CdrError(f'truncated message ({self.n} bytes, needs {end})')
        self.o = end
        return struct.unpack_from(self.e + fmt, self.buf, o)

    def u32(self) -> int:
        return self._take('I', 4, 4)[0]

    def stamp(self) -> int:
        sec, nsec = self._take('iI', 8, 4)
        return sec * NS + nsec

    def string(self) -> str:
        n = self.u32()
        o = self.o
        if n == 0 or o + n > self.n:
            raise CdrError('bad string length')
        self.o = o + n
        try:
            return bytes(self.buf[o:o + n - 1]).decode('utf-8')
        except UnicodeDecodeError as exc:
            raise CdrError(f'string is not UTF-8: {exc}') from None

    def count(self) -> int:
        """A sequence length; one larger than the buffer is a CdrError."""
        n = self.u32()
        if n > self.n:
            raise CdrError('bad sequence length')
        return n

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.count())]

    def doubles(self) -> list[float]:
        n = self.u32()
        if n == 0:
            return []
        if 8 * n > self.n:
            raise CdrError('bad sequence length')
        return list(self._take(f'{n}d', 8 * n, 8))


class Header(NamedTuple):
    stamp_ns: int
    frame_id: str


class JointStateData(NamedTuple):
    stamp_ns: int
    frame_id: str
    name: list[str]
    position: list[float]
    velocity: list[float]
    effort: list[float]


class FluidPressureData(NamedTuple):
    stamp_ns: int
    frame_id: str
    fluid_pressure: float
    variance: float


class TrajectoryPointData(NamedTuple):
    positions: list[float]
    velocities: list[float]
    accelerations: list[float]
    effort: list[float]
    time_from_start_ns: int


class JointTrajectoryData(NamedTuple):
    stamp_ns: int
    frame_id: str
    joint_names: list[str]
    points: list[TrajectoryPointData]


_HEAD = struct.Struct('<iII')     # stamp sec, nanosec, frame_id length (little endian)
_U32 = struct.Struct('<I')
_D2 = struct.Struct('<2d')
_DUR = struct.Struct('<iI')


def _le_count(buf, o: int) -> tuple[int, int]:
    """A little-endian sequence length at ``o`` -> (count, offset after it); a count larger
    than the buffer is a CdrError."""
    n = _U32.unpack_from(buf, o)[0]
    if n > len(buf):
        raise CdrError('bad sequence length')
    return n, o + 4


def _le_string(buf, o: int) -> tuple[str, int]:
    """A little-endian CDR string at ``o`` (4-aligned) -> (text, offset after it)."""
    n = _U32.unpack_from(buf, o)[0]
    end = o + 4 + n
    if n == 0 or end > len(buf):
        raise CdrError('bad string length')
    return bytes(buf[o + 4:end - 1]).decode('utf-8'), end


def _le_doubles(buf, o: int) -> tuple[list[float], int]:
    """A little-endian CDR sequence<float64> at ``o`` (4-aligned) -> (values, offset)."""
    n = _U32.unpack_from(buf, o)[0]
    o += 4
    if n == 0:
        return [], o
    o += (o - 4) & 4                 # align 8 relative to the payload start
    end = o + 8 * n
    if end > len(buf):
        raise CdrError(f'truncated message ({len(buf)} bytes, needs {end})')
    return list(struct.unpack_from(f'<{n}d', buf, o)), end


def _le_strings(buf, o: int) -> tuple[list[str], int]:
    n, o = _le_count(buf, o)
    out = []
    for _ in range(n):
        o += (-(o - 4)) % 4
        t, o = _le_string(buf, o)
        out.append(t)
    return out, o


def _fast(decode_le, decode_any, buf):
    """Little-endian buffers (what rmw implementations on x86/ARM write) by the fast path,
    anything else by the general reader; malformed input -> CdrError either way."""
    if len(buf) >= 4 and buf[0] == 0 and buf[1] == 1:
        try:
            return decode_le(buf)
        except CdrError:
            raise
        except (struct.error, UnicodeDecodeError, IndexError, OverflowError) as exc:
            raise CdrError(f'malformed message: {exc}') from None
    return decode_any(buf)


def decode_clock(buf: bytes) -> int:
    """``rosgraph_msgs/Clock`` -> nanoseconds."""
    return _Reader(buf).stamp()


def _fluid_pressure_le(buf) -> FluidPressureData:
    sec, nsec, _ = _HEAD.unpack_from(buf, 4)
    frame, o = _le_string(buf, 12)
    o += (-(o - 4)) % 8
    p, var = _D2.unpack_from(buf, o)
    return FluidPressureData(sec * NS + nsec, frame, p, var)


def _fluid_pressure_any(buf) -> FluidPressureData:
    r = _Reader(buf)
    stamp = r.stamp()
    frame = r.string()
    p, var = r._take('2d', 16, 8)
    return FluidPressureData(stamp, frame, p, var)


def decode_fluid_pressure(buf: bytes) -> FluidPressureData:
    return _fast(_fluid_pressure_le, _fluid_pressure_any, buf)


def _le_named_header(buf) -> tuple[int, str, list[str], int]:
    """Header and a list of names (JointState.name, JointTrajectory.joint_names) ->
    (stamp_ns, frame_id, names, offset after them, 4-aligned)."""
    sec, nsec, _ = _HEAD.unpack_from(buf, 4)
    frame, o = _le_string(buf, 12)
    o += (-(o - 4)) % 4
    names, o = _le_strings(buf, o)
    return sec * NS + nsec, frame, names, o + (-(o - 4)) % 4


def _joint_state_le(buf) -> JointStateData:
    stamp, frame, names, o = _le_named_header(buf)
    pos, o = _le_doubles(buf, o)
    vel, o = _le_doubles(buf, o)
    eff, o = _le_doubles(buf, o)
    return JointStateData(stamp, frame, names, pos, vel, eff)


def _joint_state_any(buf) -> JointStateData:
    r = _Reader(buf)
    stamp = r.stamp()
    frame = r.string()
    names = r.strings()
    return JointStateData(stamp, frame, names, r.doubles(), r.doubles(), r.doubles())


def decode_joint_state(buf: bytes) -> JointStateData:
    return _fast(_joint_state_le, _joint_state_any, buf)


def _joint_trajectory_le(buf) -> JointTrajectoryData:
    stamp, frame, names, o = _le_named_header(buf)
    n, o = _le_count(buf, o)
    points = []
    for _ in range(n):
        pos, o = _le_doubles(buf, o)
        vel, o = _le_doubles(buf, o)
        acc, o = _le_doubles(buf, o)
        eff, o = _le_doubles(buf, o)
        s_, ns_ = _DUR.unpack_from(buf, o)
        o += 8
        points.append(TrajectoryPointData(pos, vel, acc, eff, s_ * NS + ns_))
    return JointTrajectoryData(stamp, frame, names, points)


def _joint_trajectory_any(buf) -> JointTrajectoryData:
    r = _Reader(buf)
    stamp = r.stamp()
    frame = r.string()
    names = r.strings()
    n = r.count()
    points = []
    for _ in range(n):
        pos, vel, acc, eff = r.doubles(), r.doubles(), r.doubles(), r.doubles()
        points.append(TrajectoryPointData(pos, vel, acc, eff, r.stamp()))
    return JointTrajectoryData(stamp, frame, names, points)


def decode_joint_trajectory(buf: bytes) -> JointTrajectoryData:
    return _fast(_joint_trajectory_le, _joint_trajectory_any, buf)
