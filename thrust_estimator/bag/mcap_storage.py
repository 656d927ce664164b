"""The MCAP storage of a rosbag2 bag, written record by record: the fast path of :class:`BagWriter`.

:class:`McapStorage` writes ``<bag>/<bag>.mcap`` (MCAP v0, profile ``ros2``) and
``<bag>/metadata.yaml`` (rosbag2 metadata version 9), the layout ``ros2 bag record`` and
``rosbags``' Writer produce: schemas (``ros2msg`` definitions from the ``rosbags`` typestore, with
their RIHS01 hash) and channels inside the first chunk, messages in chunks of about 1 MiB (zstd
on request) each followed by its message indexes, then the ``rosbag2`` metadata record, and a
summary section (schemas, channels, chunk indexes, metadata index, statistics, summary offsets)
with a CRC in the footer.  The log and publish time of a message are its ``stamp_ns``.

It packs each record with a prepared :class:`struct.Struct` into one buffer per chunk, about a
fifth of the per-message cost of ``rosbags``' writer; ``test/bag/test_mcap_storage.py`` reads its
bags back with ``rosbags``' Reader and the official ``mcap`` reader (CRCs checked) and compares
them byte for byte with the bags of ``rosbags``' writer.  The format is
https://mcap.dev/spec (record opcodes and field layouts).
"""

from __future__ import annotations

import importlib
import struct
import sys
import zlib
from pathlib import Path
from typing import Any, Final, NamedTuple

__all__ = ["CHUNK_SIZE", "McapConnection", "McapStorage"]

CHUNK_SIZE: Final = 1 << 20
"""Uncompressed bytes after which a chunk is closed [B]."""

_MAGIC: Final = b"\x89MCAP0\r\n"
_NO_TIME: Final = 2**63 - 1
_MESSAGE = struct.Struct("<BQHIQQ")  # opcode, record length, channel id, sequence, log time, publish time
_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_REC = struct.Struct("<BQ")  # opcode, record length
_CHUNK_HEAD = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed crc
_U16U64 = struct.Struct("<HQ")


class McapConnection(NamedTuple):
    """One channel of the bag: ``id`` (MCAP channel id, from 1), absolute ``topic``, ``msgtype``."""

    id: int
    topic: str
    msgtype: str
    digest: str
    qos: Any  # the offered QoS profiles as the metadata holds them (rosbags' dump_qos_v9)


def _zstd() -> Any:
    """The zstd module ``rosbags`` uses: ``compression.zstd`` (Python >= 3.14) or ``backports.zstd``."""
    name = "compression.zstd" if sys.version_info >= (3, 14) else "backports.zstd"
    return importlib.import_module(name)


def _yaml(value: Any) -> str:
    import yaml  # only when a bag is written

    return yaml.safe_dump(value, default_flow_style=False, sort_keys=False)


def _string(text: str) -> bytes:
    raw = text.encode()
    return _U32.pack(len(raw)) + raw


def _record(opcode: int, body: bytes) -> bytes:
    return _REC.pack(opcode, len(body)) + body


def _str_map(items: dict[str, str]) -> bytes:
    body = b"".join(_string(k) + _string(v) for k, v in items.items())
    return _U32.pack(len(body)) + body


class McapStorage:
    """Writes one rosbag2 MCAP bag into the folder ``path`` (created; must not exist).

    :meth:`add_connection` per topic, :meth:`write` per message (``data``: serialised CDR),
    :meth:`close` writes the summary and metadata.yaml; :meth:`abort` just closes the file.
    ``compress``: zstd-compressed chunks (the metadata then says no rosbag2 compression, as for
    rosbags' ``CompressionMode.STORAGE``).
    """

    def __init__(self, path: Path, *, compress: bool = False, library: str = "thrust_estimator") -> None:
        path.mkdir(mode=0o755, parents=True)
        self.path = path
        self.file = path / f"{path.name}.mcap"
        self._out = self.file.open("xb")
        self._compress = bool(compress)
        head = _MAGIC + _record(0x01, _string("ros2") + _string(library))
        self._out.write(head)
        self._pos = len(head)  # bytes written to the file so far
        self.connections: list[McapConnection] = []
        self.counts: dict[int, int] = {}
        self._schemas: dict[str, int] = {}
        self._schema_records: list[bytes] = []
        self._channel_records: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._buf = bytearray()
        self._index: dict[int, list[int]] = {}  # channel id -> [log time, offset, ...] of this chunk
        self._cstart = _NO_TIME
        self._cend = 0
        self.start = _NO_TIME  # of all messages (as rosbags: 2**63 - 1 and 0 while there are none)
        self.end = 0

    def add_connection(self, topic: str, msgtype: str, msgdef: str, digest: str, qos: Any) -> McapConnection:
        """Add channel ``topic`` of ``msgtype`` (``msgdef``: its ros2msg definition; RIHS01 ``digest``).

        ``qos``: the metadata.yaml value of the offered QoS profiles (rosbags' ``dump_qos_v9``);
        its YAML text is the channel's ``offered_qos_profiles`` metadata.
        """
        qos_text = qos if isinstance(qos, str) else _yaml(qos).strip()
        sid = self._schemas.get(msgtype)
        if sid is None:
            sid = self._schemas[msgtype] = len(self._schemas) + 1
            rec = _record(0x03, _U16.pack(sid) + _string(msgtype) + _string("ros2msg") + _string(msgdef))
            self._schema_records.append(rec)
            self._buf += rec
        cid = len(self.connections) + 1
        body = (
            _U16.pack(cid)
            + _U16.pack(sid)
            + _string(topic)
            + _string("cdr")
            + _str_map({"offered_qos_profiles": qos_text})
        )
        rec = _record(0x04, body)
        self._channel_records.append(rec)
        self._buf += rec
        conn = McapConnection(cid, topic, msgtype, digest, qos)
        self.connections.append(conn)
        self.counts[cid] = 0
        return conn

    def write(self, conn: McapConnection, timestamp: int, data: bytes) -> None:
        """Append one message record (log and publish time ``timestamp`` [ns]) to the chunk."""
        buf = self._buf
        cid = conn.id
        index = self._index.get(cid)
        if index is None:
            index = self._index[cid] = []
        index += (timestamp, len(buf))
        buf += _MESSAGE.pack(0x05, 22 + len(data), cid, 0, timestamp, timestamp)
        buf += data
        self.counts[cid] += 1
        if timestamp < self._cstart:
            self._cstart = timestamp
        if timestamp > self._cend:
            self._cend = timestamp
        if len(buf) > CHUNK_SIZE:
            self._close_chunk()

    def _close_chunk(self) -> None:
        raw = bytes(self._buf)
        if not raw:
            return
        if self._compress:
            data, compression = _zstd().compress(raw), "zstd"
        else:
            data, compression = raw, ""
        if not self._index:  # schemas and channels only: no message times
            self._cstart = 0
        body = (
            _CHUNK_HEAD.pack(self._cstart, self._cend, len(raw), zlib.crc32(raw))
            + _string(compression)
            + _U64.pack(len(data))
        )
        out = self._out
        chunk_start = self._pos
        out.write(_REC.pack(0x06, len(body) + len(data)) + body)
        out.write(data)
        pos = chunk_start + _REC.size + len(body) + len(data)
        chunk_length = pos - chunk_start
        offsets = []
        for cid, flat in self._index.items():
            offsets.append(_U16U64.pack(cid, pos))
            rec = _record(
                0x07, _U16.pack(cid) + _U32.pack(8 * len(flat)) + struct.pack(f"<{len(flat)}Q", *flat)
            )
            out.write(rec)
            pos += len(rec)
        offs = b"".join(offsets)
        self._chunk_indexes.append(
            _record(
                0x08,
                _U64.pack(self._cstart)
                + _U64.pack(self._cend)
                + _U64.pack(chunk_start)
                + _U64.pack(chunk_length)
                + _U32.pack(len(offs))
                + offs
                + _U64.pack(pos - chunk_start - chunk_length)
                + _string(compression)
                + _U64.pack(len(data))
                + _U64.pack(len(raw)),
            )
        )
        self._pos = pos
        if self._index:
            self.start = min(self.start, self._cstart)
            self.end = max(self.end, self._cend)
        self._buf = bytearray()
        self._index = {}
        self._cstart = _NO_TIME
        self._cend = 0

    def close(self) -> None:
        """Write the last chunk, the ``rosbag2`` metadata record, the summary and metadata.yaml."""
        self._close_chunk()
        info = self.metadata()
        out = self._out
        meta_start = self._pos
        meta = _record(0x0C, _string("rosbag2") + _str_map({"serialized_metadata": _yaml(info).strip()}))
        data_end = _record(0x0F, _U32.pack(0))
        out.write(meta + data_end)
        pos = meta_start + len(meta) + len(data_end)
        summary_start = pos
        counts = b"".join(_U16U64.pack(cid, n) for cid, n in sorted(self.counts.items()))
        stats = (
            _U64.pack(sum(self.counts.values()))
            + _U16.pack(len(self._schemas))
            + _U32.pack(len(self.connections))
            + _U32.pack(0)  # attachments
            + _U32.pack(1)  # metadata
            + _U32.pack(len(self._chunk_indexes))
            + _U64.pack(self.start)
            + _U64.pack(self.end)
            + _U32.pack(len(counts))
            + counts
        )
        groups: list[tuple[int, bytes]] = [
            (0x03, b"".join(self._schema_records)),
            (0x04, b"".join(self._channel_records)),
            (0x08, b"".join(self._chunk_indexes)),
            (0x0D, _record(0x0D, _U64.pack(meta_start) + _U64.pack(len(meta)) + _string("rosbag2"))),
            (0x0B, _record(0x0B, stats)),
        ]
        summary = bytearray()
        offsets = bytearray()
        for opcode, blob in groups:
            if blob:
                offsets += _record(0x0E, bytes([opcode]) + _U64.pack(pos) + _U64.pack(len(blob)))
                summary += blob
                pos += len(blob)
        offset_start = pos
        summary += offsets
        summary += _REC.pack(0x02, 20) + _U64.pack(summary_start) + _U64.pack(offset_start)
        crc = zlib.crc32(summary)  # from the summary's start through the footer's offsets
        out.write(bytes(summary) + _U32.pack(crc) + _MAGIC)
        out.close()
        tmp = self.path / "metadata.yaml.tmp"
        tmp.write_text(_yaml({"rosbag2_bagfile_information": info}), "utf8")
        tmp.replace(self.path / "metadata.yaml")

    def abort(self) -> None:
        """Close the file without a summary (the caller removes the folder)."""
        self._out.close()

    def metadata(self) -> dict[str, Any]:
        """``rosbag2_bagfile_information`` (metadata version 9) of the messages of the closed chunks."""
        duration = max(0, self.end - self.start)
        count = sum(self.counts.values())
        topics = [
            {
                "topic_metadata": {
                    "name": c.topic,
                    "type": c.msgtype,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": c.qos,
                    "type_description_hash": c.digest,
                },
                "message_count": self.counts[c.id],
            }
            for c in self.connections
        ]
        return {
            "version": 9,
            "storage_identifier": "mcap",
            "relative_file_paths": [self.file.name],
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": self.start},
            "message_count": count,
            "topics_with_message_count": topics,
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": self.file.name,
                    "starting_time": {"nanoseconds_since_epoch": self.start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": None,
            "ros_distro": "jazzy",
        }
