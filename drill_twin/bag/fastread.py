"""A direct MCAP reader for the analysis path: channel id -> topic, then every message's bytes.

It walks the top-level records of the data section, checks each chunk's CRC, and parses the
message records with :mod:`struct`, which is several times quicker than the general ``mcap``
reader. Uncompressed chunks only (what rosbag2 and drill_twin write by default); anything
else is handed back to the ``mcap`` library by the caller.
"""
from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Iterator

MAGIC = b'\x89MCAP0\r\n'
OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END, OP_FOOTER = 0x04, 0x05, 0x06, 0x0F, 0x02
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQQ')
_CHUNK = struct.Struct('<QQQI')


class Unsupported(Exception):
    """A feature this reader leaves to the mcap library (compressed chunks)."""


class Damaged(ValueError):
    """A record that is cut short or fails its CRC; the message says where."""


def iter_messages(path: Path, topics: set[str] | None) -> Iterator[tuple[str, int, bytes]]:
    """(topic, log_time_ns, data) of every message on ``topics`` (None: all), in file order."""
    buf = memoryview(Path(path).read_bytes())
    if bytes(buf[:8]) != MAGIC:
        raise Damaged('bad magic')
    channels: dict[int, str] = {}
    wanted: dict[int, bool] = {}
    pos, end = 8, len(buf)
    while pos < end:
        if pos + 9 > end:
            raise Damaged(f'cut short at byte {pos}')
        op, length = _REC.unpack_from(buf, pos)
        body = pos + 9
        if body + length > end:
            raise Damaged(f'record at byte {pos} cut short ({end - body} of {length} bytes)')
        if op == OP_CHANNEL:
            cid, topic = _channel(buf, body)
            channels[cid] = topic
            wanted[cid] = topics is None or topic in topics
        elif op == OP_CHUNK:
            yield from _chunk(buf, body, length, channels, wanted, topics)
        elif op == OP_MESSAGE:
            cid, _seq, log_time, _pub = _MSG.unpack_from(buf, body)
            if wanted.get(cid):
                yield channels[cid], log_time, bytes(buf[body + _MSG.size:body + length])
        elif op in (OP_DATA_END, OP_FOOTER):
            return
        pos = body + length
    raise Damaged('no data end record: the file was cut short')


def _channel(buf: memoryview, at: int) -> tuple[int, str]:
    cid, _schema = struct.unpack_from('<HH', buf, at)
    (n,) = struct.unpack_from('<I', buf, at + 4)
    return cid, bytes(buf[at + 8:at + 8 + n]).decode()


def _chunk(buf: memoryview, at: int, length: int, channels: dict[int, str], wanted: dict[int, bool],
           topics: set[str] | None) -> Iterator[tuple[str, int, bytes]]:
    _start, _end, size, crc = _CHUNK.unpack_from(buf, at)
    (n,) = struct.unpack_from('<I', buf, at + _CHUNK.size)
    compression = bytes(buf[at + _CHUNK.size + 4:at + _CHUNK.size + 4 + n])
    if compression:
        raise Unsupported(f'{compression.decode()} chunks')
    p = at + _CHUNK.size + 4 + n
    (records_len,) = struct.unpack_from('<Q', buf, p)
    p += 8
    records = buf[p:p + records_len]
    if len(records) != size or records_len != size:
        raise Damaged(f'chunk at byte {at - 9} holds {len(records)} of {size} bytes')
    if crc and zlib.crc32(records) != crc:
        raise Damaged(f'chunk at byte {at - 9} fails its CRC')
    q, stop = 0, len(records)
    while q < stop:
        op, rlen = _REC.unpack_from(records, q)
        body = q + 9
        if op == OP_MESSAGE:
            cid, _seq, log_time, _pub = _MSG.unpack_from(records, body)
            if wanted.get(cid):
                yield channels[cid], log_time, bytes(records[body + _MSG.size:body + rlen])
        elif op == OP_CHANNEL:
            cid, topic = _channel(records, body)
            channels[cid] = topic
            wanted[cid] = topics is None or topic in topics
        q = body + rlen
