"""CDR (XCDR1, little endian) encoding of the twin's sensor_msgs/JointState messages.

The nodes publish and subscribe serialized bytes: packing a fixed layout with :mod:`struct`
costs about a microsecond, where building and converting a Python message costs ten. The
decoder reads any JointState (other publishers may use other names or frame ids) and has a
fast path for the layout the twin itself writes. No rclpy here: the tests check these bytes
against rclpy's and rosbags' own decoders.
"""
from __future__ import annotations

import operator
import struct
from typing import NamedTuple

from ..core.wiring import FIELDS

ENCAPSULATION = b'\x00\x01\x00\x00'  # CDR_LE, options 0


class WireError(ValueError):
    """Bytes that are not a well-formed CDR JointState. Its text (``problem % args``) is made only when
    it is read: a flood of garbage raises it by the thousand, and the door logs a few."""

    def __init__(self, problem: str, *args: object) -> None:
        super().__init__(problem, *args)
        self.problem, self.details = problem, args

    def __str__(self) -> str:
        return self.problem % self.details if self.details else self.problem


class JointSample(NamedTuple):
    """One decoded JointState (a tuple: built in C, for the same reason)."""
    sec: int
    nanosec: int
    frame_id: str
    name: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


def _pad(offset: int, align: int) -> int:
    return (-offset) % align


class _Writer:
    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.offset = 0  # relative to the end of the encapsulation header

    def raw(self, data: bytes, align: int = 1) -> None:
        pad = _pad(self.offset, align)
        if pad:
            self.parts.append(b'\x00' * pad)
        self.parts.append(data)
        self.offset += pad + len(data)

    def string(self, s: str) -> None:
        b = s.encode() + b'\x00'
        self.raw(struct.pack('<I', len(b)), 4)
        self.raw(b)


def _encode(sec: int, nanosec: int, frame_id: str, name, position, velocity, effort) -> tuple[bytes, list[int]]:
    w = _Writer()
    w.raw(struct.pack('<iI', sec, nanosec), 4)
    w.string(frame_id)
    w.raw(struct.pack('<I', len(name)), 4)
    for n in name:
        w.string(n)
    offsets = []
    for seq in (position, velocity, effort):
        w.raw(struct.pack('<I', len(seq)), 4)
        if seq:
            w.raw(b'', 8)
            offsets.append(4 + w.offset)
            w.raw(struct.pack(f'<{len(seq)}d', *seq))
        else:
            offsets.append(-1)
    return ENCAPSULATION + b''.join(w.parts), offsets


def encode_joint_state(sec: int, nanosec: int, frame_id: str, name, position=(), velocity=(), effort=()) -> bytes:
    """Serialized sensor_msgs/msg/JointState (general path)."""
    return _encode(sec, nanosec, frame_id, name, position, velocity, effort)[0]


class JointStateLayout:
    """A fixed JointState layout (frame id, names, array lengths) packed or unpacked in one struct call.

    ``counts`` are the lengths of position, velocity and effort; ``values`` are the three arrays
    concatenated. :meth:`encode` gives the same bytes as :func:`encode_joint_state`.
    """

    def __init__(self, name, counts: tuple[int, int, int], frame_id: str = '') -> None:
        self.name = tuple(name)
        self.counts = tuple(counts)
        template, offsets = _encode(0, 0, frame_id, self.name, *([0.0] * c for c in self.counts))
        variable = [(4, 'iI', 8, 2)] + [(o, f'{c}d', 8 * c, c) for o, c in zip(offsets, self.counts) if c]
        fmt, at = '<', 0
        self._consts: list[tuple[int, bytes]] = []   # (struct field index, bytes)
        value_fields: list[int] = []                 # struct field indices holding stamp + doubles
        n_fields = 0
        for offset, code, size, count in variable:
            if offset > at:
                fmt += f'{offset - at}s'
                self._consts.append((n_fields, template[at:offset]))
                n_fields += 1
            fmt += code
            value_fields.extend(range(n_fields, n_fields + count))
            n_fields += count
            at = offset + size
        if at < len(template):
            fmt += f'{len(template) - at}s'
            self._consts.append((n_fields, template[at:]))
            n_fields += 1
        self._struct = struct.Struct(fmt)
        self._value_fields = value_fields
        self._n_fields = n_fields
        self.size = len(template)
        # decode in C: the stamp and values picked, the constant parts compared, as tuples
        self._pick = operator.itemgetter(*value_fields)
        const_fields = [i for i, _ in self._consts]
        self._const_pick = (lambda f: ()) if not const_fields else \
            (lambda f, i=const_fields[0]: (f[i],)) if len(const_fields) == 1 else operator.itemgetter(*const_fields)
        self._const_values = tuple(c for _, c in self._consts)

    def encode(self, sec: int, nanosec: int, values) -> bytes:
        args: list[object] = [None] * self._n_fields
        for i, const in self._consts:
            args[i] = const
        for i, v in zip(self._value_fields, (sec, nanosec, *values)):
            args[i] = v
        return self._struct.pack(*args)

    @staticmethod
    def stamp(data: bytes) -> tuple[int, int]:
        """(sec, nanosec) of any serialized message that starts with a header stamp or a Time."""
        return struct.unpack_from('<iI', data, 4)

    def decode(self, data: bytes) -> tuple | None:
        """(sec, nanosec, *values) if ``data`` has exactly this layout, else None."""
        if len(data) != self.size:
            return None
        fields_ = self._struct.unpack(data)
        if self._const_pick(fields_) != self._const_values:
            return None
        return self._pick(fields_)


def encode_clock(sec: int, nanosec: int) -> bytes:
    """Serialized rosgraph_msgs/msg/Clock."""
    return ENCAPSULATION + struct.pack('<iI', sec, nanosec)


_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')


def decode_joint_state(data: bytes | memoryview, matched: bool = False) -> JointSample:
    """Parse serialized sensor_msgs/msg/JointState; raises WireError on malformed bytes, and with
    ``matched`` also on an array that is neither empty nor one value per joint (the ROS convention),
    before any value is unpacked.

    One pass with precompiled structs and no inner functions: foreign JointStates (and garbage, a
    flood of it too) come through here, so it is kept cheap. Offsets count from the start of
    ``data``; CDR aligns from the end of the 4-byte encapsulation header."""
    data = bytes(data)
    end = len(data)
    if end < 4 or data[1] != 0x01:
        raise WireError('not little-endian CDR (bad encapsulation header)')
    if end < 16:
        raise WireError('truncated at byte %d of %d', 4 if end < 12 else 12, end)
    sec, nanosec = _STAMP.unpack_from(data, 4)
    (n,) = _U32.unpack_from(data, 12)   # the frame id
    if n == 0 or 16 + n > end:
        raise WireError('bad string length %d at byte %d', n, 12)
    frame_id = data[16:15 + n].decode('utf-8', errors='replace')
    pos = 16 + n
    pos += -pos & 3
    if pos + 4 > end:
        raise WireError('truncated at byte %d of %d', pos, end)
    (count,) = _U32.unpack_from(data, pos)
    pos += 4
    if count > end - 4:
        raise WireError('bad name count %d', count)
    names = []
    for _ in range(count):
        pos += -pos & 3
        if pos + 4 > end:
            raise WireError('truncated at byte %d of %d', pos, end)
        (n,) = _U32.unpack_from(data, pos)
        pos += 4
        if n == 0 or pos + n > end:
            raise WireError('bad string length %d at byte %d', n, pos - 4)
        names.append(data[pos:pos + n - 1].decode('utf-8', errors='replace'))
        pos += n
    arrays = []
    for field in FIELDS:
        pos += -pos & 3
        if pos + 4 > end:
            raise WireError('truncated at byte %d of %d', pos, end)
        (c,) = _U32.unpack_from(data, pos)
        pos += 4
        if c * 8 > end - 4:
            raise WireError('bad array length %d', c)
        if c:
            if matched and c != count:
                raise WireError('%d %s values for %d joints %r (expected none or one per joint)',
                                c, field, count, names)
            pos += -(pos - 4) & 7
            if pos + 8 * c > end:
                raise WireError('truncated at byte %d of %d', pos, end)
            arrays.append(struct.unpack_from(f'<{c}d', data, pos))
            pos += 8 * c
        else:
            arrays.append(())
    return JointSample(sec, nanosec, frame_id, tuple(names), *arrays)
