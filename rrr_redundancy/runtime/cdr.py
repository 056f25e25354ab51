"""
A CDR codec of the data plane's messages, written and read without rclpy's objects.

A vectorized ``trajectory_msgs/JointTrajectory``, and ``sensor_msgs/JointState`` and
``geometry_msgs/PoseStamped`` for the 100 Hz streams.

Building a JointTrajectory of 200 points in rclpy makes 200 Python point objects and 600
arrays; serializing, and then turning the bytes back into objects at every subscriber, costs
about 1 to 1.5 ms each (benchmarks/bench_rclpy.py). The nodes instead publish the
serialized bytes (``Publisher.publish`` accepts them) and subscribe with ``raw=True``; this
module writes and reads those bytes with numpy, a few array operations per message.

The format is what rmw_fastrtps writes, the plain little-endian CDR of XCDR1 (encapsulation
``00 01 00 00``): alignment of each primitive to its size, counted from the end of the
4-byte encapsulation header; a sequence is its ``uint32`` length followed by its elements
(no padding when it is empty); a string is its ``uint32`` length including the NUL, its
bytes and the NUL. Padding bytes are undefined: rclpy's serializer leaves them, and some
bytes after the end, uninitialized; this codec writes zeros. The tests check every layout
against rclpy's own ``serialize_message`` and ``deserialize_message``. Anything that does
not parse raises ValueError with the byte offset, and the caller refuses the message.

The 100 Hz streams go the same way for the same reason at a smaller scale
(benchmarks/bench_rclpy.py): a JointState built in Python and published costs about
0.15 ms more than its bytes, and a subscription that takes the message as an object about
0.1 ms more than one that takes the bytes. Those are a few % of a core per stream.
"""

from __future__ import annotations

import struct
from typing import NamedTuple, Optional, Sequence, Tuple

import numpy as np

from .jtc import TrajectoryArrays

#: CDR little endian, XCDR1 (what rmw_fastrtps_cpp publishes)
ENCAPSULATION = b'\x00\x01\x00\x00'
NS = 1_000_000_000


def _pad(offset: int, align: int) -> int:
    return (-offset) % align


class _Writer:
    """Append CDR fields to a bytearray (offsets from the CDR origin)."""

    def __init__(self):
        self.buf = bytearray()

    def align(self, n: int):
        self.buf += b'\x00' * _pad(len(self.buf), n)

    def u32(self, v: int):
        self.align(4)
        self.buf += struct.pack('<I', v)

    def i32(self, v: int):
        self.align(4)
        self.buf += struct.pack('<i', v)

    def string(self, s: str):
        b = s.encode('utf-8')
        self.u32(len(b) + 1)
        self.buf += b + b'\x00'


def _point_layout(start: int, m: int, counts: Sequence[int]) -> Tuple[list, list, int]:
    """
    Return (count offsets, data offsets, end) of a point that starts at ``start``.

    ``counts``: the lengths of positions, velocities, accelerations, effort. Offsets are
    from the CDR origin; data offsets are None for empty arrays.
    """
    o = start
    count_at, data_at = [], []
    for c in counts:
        o += _pad(o, 4)
        count_at.append(o)
        o += 4
        if c:
            o += _pad(o, 8)
            data_at.append(o)
            o += 8 * c
        else:
            data_at.append(None)
    o += _pad(o, 4)
    return count_at, data_at, o + 8          # + time_from_start (int32 sec, uint32 nanosec)


class _Points:
    """
    Where every field of n points starting at ``start`` lies (offsets from the CDR origin).

    A point's padding depends only on its start modulo 8, so two layouts (start = 0 and 4
    mod 8) and the sequence of starts give every offset; ``field(j)``, ``data(j)`` and
    ``duration`` are (n,) arrays, ``end`` the offset after the last point.
    """

    def __init__(self, start: int, n: int, m: int, counts: Sequence[int]):
        layouts = {}
        for r in (0, 4):
            a = 8 + r
            c, d, e = _point_layout(a, m, counts)
            layouts[r] = ([x - a for x in c], [None if x is None else x - a for x in d],
                          e - a)
        starts = np.empty(n, dtype=np.int64)
        o = start
        for k in range(n):
            starts[k] = o
            o += layouts[o % 8][2]
        self.end = o
        r4 = (starts % 8) == 4
        self._pick = lambda a, b: starts + np.where(r4, b, a)
        self._layouts = layouts

    def field(self, j: int) -> np.ndarray:
        return self._pick(self._layouts[0][0][j], self._layouts[4][0][j])

    def data(self, j: int) -> np.ndarray:
        return self._pick(self._layouts[0][1][j], self._layouts[4][1][j])

    @property
    def duration(self) -> np.ndarray:
        return self._pick(self._layouts[0][2] - 8, self._layouts[4][2] - 8)


def encode_joint_trajectory(stamp_ns: int, frame_id: str, joint_names: Sequence[str],
                            time_from_start_ns, positions, velocities=None,
                            accelerations=None) -> bytes:
    """
    Return the serialized JointTrajectory (bytes for ``Publisher.publish``).

    ``stamp_ns``: ``header.stamp`` (ns, >= 0); ``time_from_start_ns`` (n,) int ns >= 0;
    ``positions`` (n, m) and the optional ``velocities``, ``accelerations`` (n, m), SI
    units; ``effort`` is left empty. ValueError for shapes that do not match.
    """
    names = list(joint_names)
    m = len(names)
    tfs = np.asarray(time_from_start_ns, dtype=np.int64).reshape(-1)
    n = len(tfs)
    arrays = []
    for name, a in (('positions', positions), ('velocities', velocities),
                    ('accelerations', accelerations)):
        if a is None:
            arrays.append(None)
            continue
        a = np.ascontiguousarray(a, dtype='<f8')
        if a.shape != (n, m):
            raise ValueError(f'{name} has shape {a.shape}, expected ({n}, {m})')
        arrays.append(a)
    if stamp_ns < 0 or (n and tfs.min() < 0):
        raise ValueError('header.stamp and time_from_start must not be negative')
    w = _Writer()
    w.i32(int(stamp_ns) // NS)
    w.u32(int(stamp_ns) % NS)
    w.string(frame_id)
    w.u32(m)
    for s in names:
        w.string(s)
    w.u32(n)
    counts = [m if a is not None else 0 for a in arrays] + [0]
    start = len(w.buf)
    if n == 0:
        return ENCAPSULATION + bytes(w.buf)
    pts = _Points(start, n, m, counts)
    out = np.zeros(pts.end, dtype=np.uint8)
    out[:start] = np.frombuffer(bytes(w.buf), dtype=np.uint8)
    u32 = np.zeros(n, dtype='<u4')
    for j, c in enumerate(counts):
        u32[:] = c
        out[pts.field(j)[:, None] + np.arange(4)] = u32.view(np.uint8).reshape(n, 4)
        if c:
            out[pts.data(j)[:, None] + np.arange(8 * m)] = \
                arrays[j].view(np.uint8).reshape(n, 8 * m)
    dur = np.empty((n, 2), dtype='<u4')
    dur[:, 0] = (tfs // NS).astype('<i4').view('<u4')
    dur[:, 1] = tfs % NS
    out[pts.duration[:, None] + np.arange(8)] = dur.view(np.uint8).reshape(n, 8)
    return ENCAPSULATION + out.tobytes()


class _Reader:
    """Read CDR fields from bytes (offsets from the CDR origin, after the header)."""

    def __init__(self, data: bytes):
        if len(data) < 4 or data[:2] != b'\x00\x01':
            raise ValueError(f'not little-endian CDR: encapsulation {data[:4].hex()}')
        self.data = memoryview(data)[4:]
        self.o = 0

    def _need(self, n: int, what: str):
        if self.o + n > len(self.data):
            raise ValueError(f'{what} at byte {self.o} runs past the end ({len(self.data)} '
                             f'bytes)')

    def unpack(self, fmt: str, size: int, align: int, what: str) -> tuple:
        """Read ``size`` bytes of struct format ``fmt`` (little endian) at ``align``."""
        self.o += _pad(self.o, align)
        self._need(size, what)
        vals = struct.unpack_from('<' + fmt, self.data, self.o)
        self.o += size
        return vals

    def u32(self, what: str) -> int:
        return self.unpack('I', 4, 4, what)[0]

    def i32(self, what: str) -> int:
        return self.unpack('i', 4, 4, what)[0]

    def string(self, what: str) -> str:
        n = self.u32(what)
        self._need(n, what)
        raw = bytes(self.data[self.o:self.o + n])
        self.o += n
        if n == 0 or raw[-1] != 0:
            raise ValueError(f'{what} is not a NUL-terminated string')
        return raw[:-1].decode('utf-8', errors='replace')


def _irregular(r: _Reader, n: int, fields, counts):
    """Raise ValueError naming the first point whose arrays differ from point 0's in size."""
    for i in range(n):
        for f, c in zip(fields, counts):
            got = r.u32(f'points[{i}].{f}')
            if got != c:
                raise ValueError(f'points[{i}].{f} has {got} values, points[0] {c}')
            if got:
                r.o += _pad(r.o, 8)
                r._need(8 * got, f'points[{i}].{f}')
                r.o += 8 * got
        r.i32(f'points[{i}].time_from_start.sec')
        r.u32(f'points[{i}].time_from_start.nanosec')


def decode_joint_trajectory(data: bytes) -> Tuple[TrajectoryArrays, str]:
    """
    Return (:class:`~.jtc.TrajectoryArrays`, ``header.frame_id``) of a serialized message.

    ValueError (with the byte offset) when the bytes are not a JointTrajectory, or when the
    points' arrays differ in size (``points[i].positions has ...``, as ``jtc.validate``).
    """
    r = _Reader(data)
    sec = r.i32('header.stamp.sec')
    nsec = r.u32('header.stamp.nanosec')
    frame = r.string('header.frame_id')
    m = r.u32('joint_names')
    if m > 4096:
        raise ValueError(f'joint_names has {m} entries')
    names = tuple(r.string(f'joint_names[{i}]') for i in range(m))
    n = r.u32('points')
    buf = r.data
    if n > (len(buf) - r.o) // 24:
        raise ValueError(f'points has {n} entries for {len(buf) - r.o} bytes')
    stamp = sec * NS + nsec
    if n == 0:
        return TrajectoryArrays(names, stamp, np.zeros(0, np.int64), np.zeros((0, m))), frame
    start = r.o + _pad(r.o, 4)
    fields = ('positions', 'velocities', 'accelerations', 'effort')
    counts = []
    o = start
    for f in fields:                       # the sizes of point 0 set the layout
        o += _pad(o, 4)
        if o + 4 > len(buf):
            raise ValueError(f'points[0].{f} at byte {o} runs past the end')
        (c,) = struct.unpack_from('<I', buf, o)
        counts.append(c)
        o += 4
        if c:
            o += _pad(o, 8) + 8 * c
    pts = _Points(start, n, m, counts)
    if pts.end > len(buf):
        _irregular(r, n, fields, counts)
        raise ValueError(f'{n} points of {counts[0]} positions run past the end '
                         f'({len(buf)} bytes)')
    raw = np.frombuffer(buf, dtype=np.uint8, count=pts.end)
    out = {}
    for j, (f, c) in enumerate(zip(fields, counts)):
        got = raw[pts.field(j)[:, None] + np.arange(4)].copy().view('<u4').reshape(n)
        if np.any(got != c):
            _irregular(r, n, fields, counts)
        if c:
            vals = raw[pts.data(j)[:, None] + np.arange(8 * c)].copy()
            out[f] = vals.view('<f8').reshape(n, c).astype(float)
        else:
            out[f] = None
    dur = raw[pts.duration[:, None] + np.arange(8)].copy().view('<u4').reshape(n, 2)
    tfs = dur[:, 0].view('<i4').astype(np.int64) * NS + dur[:, 1].astype(np.int64)
    pos = out['positions'] if out['positions'] is not None else np.zeros((n, 0))
    return TrajectoryArrays(names, stamp, tfs, pos, out['velocities'],
                            out['accelerations']), frame


class JointStateArrays(NamedTuple):
    """
    A decoded sensor_msgs/JointState, with the message's field names.

    ``name`` tuple of str; ``position``, ``velocity``, ``effort`` tuples of float (rad or m,
    per s, N or N m), each as long as the message had it (a broadcaster may send any of
    them empty, or NaN for an interface the hardware does not export).
    """

    stamp_ns: int
    frame_id: str
    name: Tuple[str, ...]
    position: Tuple[float, ...]
    velocity: Tuple[float, ...]
    effort: Tuple[float, ...]


def _header(w: _Writer, stamp_ns: int, frame_id: str):
    if stamp_ns < 0:
        raise ValueError(f'header.stamp {stamp_ns} ns must not be negative')
    w.i32(int(stamp_ns) // NS)
    w.u32(int(stamp_ns) % NS)
    w.string(frame_id)


def _doubles(w: _Writer, vals):
    w.u32(len(vals))
    if vals:
        w.align(8)
        w.buf += struct.pack(f'<{len(vals)}d', *vals)


#: the byte layouts of the JointStates encoded lately: (frame_id, names, lengths) ->
#: (the message with zero stamp and values, the offset of each array's values or None)
_joint_state_layouts: dict = {}


def _joint_state_layout(frame_id: str, names: Tuple[str, ...], lengths: Tuple[int, ...]):
    key = (frame_id, names, lengths)
    layout = _joint_state_layouts.get(key)
    if layout is None:
        w = _Writer()
        _header(w, 0, frame_id)
        w.u32(len(names))
        for n in names:
            w.string(n)
        offsets = []
        for length in lengths:
            w.u32(length)
            if length:
                w.align(8)
                offsets.append(len(ENCAPSULATION) + len(w.buf))
                w.buf += bytes(8 * length)
            else:
                offsets.append(None)
        layout = (ENCAPSULATION + bytes(w.buf), tuple(offsets))
        if len(_joint_state_layouts) >= 16:         # (a stream has one: a few at most)
            _joint_state_layouts.clear()
        _joint_state_layouts[key] = layout
    return layout


def encode_joint_state(stamp_ns: int, frame_id: str, names: Sequence[str], position,
                       velocity=(), effort=()) -> bytes:
    """
    Return the serialized sensor_msgs/JointState (bytes for ``Publisher.publish``).

    ``stamp_ns`` (ns, >= 0); ``position`` as long as ``names`` (rad, m); ``velocity`` and
    ``effort`` empty or as long. ValueError for lengths that do not match. A stream's
    layout (its frame_id, names and lengths) is computed once and reused: each message is
    then a copy of it with the stamp and the values written in.
    """
    names = tuple(names)
    if stamp_ns < 0:
        raise ValueError(f'header.stamp {stamp_ns} ns must not be negative')
    arrays = []
    for what, vals in (('position', position), ('velocity', velocity), ('effort', effort)):
        a = np.asarray(vals, dtype='<f8').reshape(-1)
        if len(a) != len(names) and (len(a) or what == 'position'):
            raise ValueError(f'{what} has {len(a)} values for {len(names)} names')
        arrays.append(a)
    template, offsets = _joint_state_layout(frame_id, names, tuple(len(a) for a in arrays))
    buf = bytearray(template)
    struct.pack_into('<iI', buf, len(ENCAPSULATION), int(stamp_ns) // NS, int(stamp_ns) % NS)
    for at, a in zip(offsets, arrays):
        if at is not None:
            buf[at:at + 8 * len(a)] = a.tobytes()
    return bytes(buf)


def encode_pose_stamped(stamp_ns: int, frame_id: str, position, orientation) -> bytes:
    """
    Return the serialized geometry_msgs/PoseStamped.

    ``position`` (3,) m; ``orientation`` (4,) quaternion (x, y, z, w).
    """
    position, orientation = [float(v) for v in position], [float(v) for v in orientation]
    if len(position) != 3 or len(orientation) != 4:
        raise ValueError(f'a pose is 3 coordinates and 4 quaternion components, not '
                         f'{len(position)} and {len(orientation)}')
    w = _Writer()
    _header(w, stamp_ns, frame_id)
    w.align(8)
    w.buf += struct.pack('<7d', *position, *orientation)
    return ENCAPSULATION + bytes(w.buf)


def _read_doubles(r: _Reader, what: str) -> Tuple[float, ...]:
    n = r.u32(what)
    return r.unpack(f'{n}d', 8 * n, 8, what) if n else ()


class _StreamLayout(NamedTuple):
    """The layout of the last JointState decoded: a stream's next ones have the same."""

    size: int                       # the message's length (bytes)
    head_end: int                   # where its names end (from the start of the bytes)
    head: bytes                     # its bytes from the frame_id to there
    frame_id: str
    name: Tuple[str, ...]
    unpack: struct.Struct           # the stamp, then each array's count and values
    counts: Tuple[int, int, int]    # of position, velocity, effort


#: the last JointState's layout (one read and one write: another thread may replace it)
_last_layout: Optional[_StreamLayout] = None
_HEAD = len(ENCAPSULATION) + 8      # the frame_id starts after the stamp


def _layout_of(size: int, data: bytes, head_end: int, frame: str, names,
               counts) -> _StreamLayout:
    """Return the layout of a JointState whose names end at CDR offset ``head_end``."""
    fmt, o = [f'<{len(ENCAPSULATION)}xiI{head_end - 8}x'], head_end
    for c in counts:
        fmt.append(f'{_pad(o, 4)}xI')
        o += _pad(o, 4) + 4
        if c:
            fmt.append(f'{_pad(o, 8)}x{c}d')
            o += _pad(o, 8) + 8 * c
    end = len(ENCAPSULATION) + head_end
    return _StreamLayout(size, end, bytes(data[_HEAD:end]), frame, tuple(names),
                         struct.Struct(''.join(fmt)), tuple(counts))


def _decode_as_last(data: bytes, layout: _StreamLayout) -> Optional[JointStateArrays]:
    """Return the JointState if ``data`` has ``layout`` (else None: decode it field by field)."""
    if len(data) != layout.size or data[:2] != b'\x00\x01' or \
            data[_HEAD:layout.head_end] != layout.head:
        return None
    vals = layout.unpack.unpack_from(data)
    arrays, i = [], 2
    for c in layout.counts:
        if vals[i] != c:
            return None                  # the same length and names, other array lengths
        arrays.append(vals[i + 1:i + 1 + c])
        i += 1 + c
    return JointStateArrays(vals[0] * NS + vals[1], layout.frame_id, layout.name, *arrays)


def decode_joint_state(data: bytes) -> JointStateArrays:
    """
    Return the :class:`JointStateArrays` of a serialized sensor_msgs/JointState.

    ValueError (with the byte offset) when the bytes are not one. The lengths of the arrays
    are the message's: the caller judges them (``messages.joint_values``). A stream repeats
    its frame_id, names and array lengths: a message with the bytes of the last one's up to
    the end of the names, its length and its counts is read in one unpack.
    """
    global _last_layout
    layout = _last_layout
    if layout is not None:
        js = _decode_as_last(data, layout)
        if js is not None:
            return js
    r = _Reader(data)
    sec = r.i32('header.stamp.sec')
    nsec = r.u32('header.stamp.nanosec')
    frame = r.string('header.frame_id')
    m = r.u32('name')
    if m > (len(r.data) - r.o) // 5:               # each name: its length and a NUL
        raise ValueError(f'name has {m} entries for {len(r.data) - r.o} bytes')
    names = tuple(r.string(f'name[{i}]') for i in range(m))
    head_end = r.o
    js = JointStateArrays(sec * NS + nsec, frame, names, _read_doubles(r, 'position'),
                          _read_doubles(r, 'velocity'), _read_doubles(r, 'effort'))
    _last_layout = _layout_of(len(data), data, head_end, frame, names,
                              (len(js.position), len(js.velocity), len(js.effort)))
    return js
