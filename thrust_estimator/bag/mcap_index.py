"""Raw messages of an indexed MCAP file, chunk by chunk: the fast path of the bag reader.

:func:`read_index` parses the summary section (channels, schemas, chunk indexes) of an MCAP file
(https://mcap.dev/spec); :func:`iter_messages` yields ``(channel id, log time, data)`` of the
wanted channels in the order ``rosbags``' Reader yields them (by log time; equal times in file
order), reading each chunk once with one ``struct`` unpack per message.  It applies only when
the file has a summary with chunk indexes whose time ranges do not overlap and whose
compression is none or zstd (:attr:`McapIndex.sequential`); otherwise the caller uses
``rosbags``.  ``test/bag/test_mcap_index.py`` holds it against ``rosbags``' Reader.
"""

from __future__ import annotations

import importlib
import itertools
import struct
import sys
import zlib
from collections.abc import Iterator
from operator import itemgetter
from pathlib import Path
from typing import Any, NamedTuple

__all__ = ["ChunkEntry", "McapIndex", "iter_messages", "read_index"]

_MAGIC = b"\x89MCAP0\r\n"
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary start, summary offset start, crc
_CHUNK_TIMES = struct.Struct("<QQQQ")  # start, end, chunk start offset, chunk length
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed crc
_by_time = itemgetter(1)


class ChunkEntry(NamedTuple):
    """One chunk index: message times [ns], where the chunk record is, its compression."""

    start: int
    end: int
    offset: int
    compression: str


class McapIndex(NamedTuple):
    """Channels ``{id: (topic, schema name)}`` and chunk indexes (file order) of an MCAP file."""

    channels: dict[int, tuple[str, str]]
    chunks: list[ChunkEntry]
    sequential: bool  # chunks in file order are in time order (no overlap); none or zstd


def _string(buf: bytes, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(buf, pos)
    return buf[pos + 4 : pos + 4 + n].decode(), pos + 4 + n


def read_index(path: Path) -> McapIndex | None:
    """The :class:`McapIndex` of the MCAP file ``path``, or None when it has no usable summary."""
    with path.open("rb") as f:
        f.seek(0, 2)
        size = f.tell()
        tail = _FOOTER.size + len(_MAGIC)
        if size < tail + len(_MAGIC):
            return None
        f.seek(size - tail)
        end = f.read(tail)
        if end[-8:] != _MAGIC:
            return None
        opcode, _, summary_start, _, _ = _FOOTER.unpack_from(end)
        if opcode != 0x02 or not summary_start:
            return None
        f.seek(summary_start)
        summary = f.read(size - tail - summary_start)
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[int, str]] = {}
    chunks: list[ChunkEntry] = []
    pos = 0
    while pos + _REC.size <= len(summary):
        op, length = _REC.unpack_from(summary, pos)
        body = pos + _REC.size
        if op == 0x03:
            (sid,) = _U16.unpack_from(summary, body)
            schemas[sid], _ = _string(summary, body + 2)
        elif op == 0x04:
            cid, sid = struct.unpack_from("<HH", summary, body)
            topic, _ = _string(summary, body + 4)
            channels[cid] = (sid, topic)
        elif op == 0x08:
            start, stop, offset, _ = _CHUNK_TIMES.unpack_from(summary, body)
            (map_len,) = _U32.unpack_from(summary, body + 32)
            comp, _ = _string(summary, body + 36 + map_len + 8)
            chunks.append(ChunkEntry(start, stop, offset, comp))
        pos = body + length
    if not chunks:
        return None
    chunks.sort(key=lambda c: c.offset)
    ordered = all(a.end <= b.start for a, b in itertools.pairwise(chunks))
    known = all(c.compression in ("", "zstd") for c in chunks)
    named = {cid: (topic, schemas.get(sid, "")) for cid, (sid, topic) in channels.items()}
    return McapIndex(named, chunks, ordered and known)


def _zstd() -> Any:
    name = "compression.zstd" if sys.version_info >= (3, 14) else "backports.zstd"
    return importlib.import_module(name)


def _chunk_records(f: Any, chunk: ChunkEntry) -> bytes:
    f.seek(chunk.offset)
    op, length = _REC.unpack(f.read(_REC.size))
    if op != 0x06:
        raise ValueError(f"no chunk record at offset {chunk.offset}")
    body: bytes = f.read(length)
    _, _, usize, crc = _CHUNK_HEAD.unpack_from(body)
    comp, pos = _string(body, _CHUNK_HEAD.size)
    (n,) = _U64.unpack_from(body, pos)
    data = body[pos + 8 : pos + 8 + n]
    if comp == "zstd":
        data = bytes(_zstd().decompress(data))
    if len(data) != usize:
        raise ValueError(f"chunk at offset {chunk.offset}: {len(data)} bytes, expected {usize}")
    if crc and zlib.crc32(data) != crc:
        raise ValueError(f"chunk at offset {chunk.offset}: checksum mismatch")
    return data


def iter_messages(path: Path, index: McapIndex, wanted: set[int]) -> Iterator[tuple[int, int, bytes]]:
    """(channel id, log time [ns], data) of the channels ``wanted``, in rosbags' order.

    Needs ``index.sequential``.  Within a chunk the messages are sorted by log time (stably, as
    rosbags sorts them); the chunks follow in file order.
    """
    if not index.sequential:
        raise ValueError("chunks overlap in time or use an unknown compression")
    unpack = _MSG.unpack_from
    rec = _REC.unpack_from
    with path.open("rb") as f:
        for chunk in index.chunks:
            buf = _chunk_records(f, chunk)
            out: list[tuple[int, int, bytes]] = []
            pos, n = 0, len(buf)
            ordered = True
            last = -1
            while pos < n:
                op, length = rec(buf, pos)
                if pos + 9 + length > n or (op == 0x05 and length < 22):
                    raise ValueError(f"chunk at offset {chunk.offset}: record at {pos} overruns it")
                if op == 0x05:
                    cid, _, log_time, _ = unpack(buf, pos + 9)
                    if cid in wanted:
                        out.append((cid, log_time, buf[pos + 31 : pos + 9 + length]))
                        if log_time < last:
                            ordered = False
                        last = log_time
                pos += 9 + length
            if not ordered:
                out.sort(key=_by_time)
            yield from out
