"""rosbag2 bag input/output through ``rosbags`` (no rclpy).

Writing
-------
:class:`BagWriter` writes a rosbag2 bag (metadata version 9, ROS 2 Jazzy
message definitions) in MCAP (default) or sqlite3 storage::

    with BagWriter("run1", storage="mcap") as bag:
        bag.write_joint_state("shaft/state", stamp_ns, omega, q_m)
        bag.write_wrench("truth/thrust", stamp_ns, thrust, torque)

* An existing ``path`` is refused (:class:`InputError` naming it) unless
  ``overwrite=True``; even then only a rosbag2 bag folder, a bag file or an
  empty folder is replaced, never another folder.
* The bag is written into a hidden temporary sibling folder
  (``.<name>.partial-XXXX``) and renamed into place only when the ``with``
  block ends without an exception; an exception (including
  ``KeyboardInterrupt``) removes the temporary folder, so a failed or
  interrupted run leaves no half-written bag.  (Only a hard kill can leave the
  hidden folder behind.)
* Topic names are stored absolute, as nodes in the root namespace publish
  them: ``"shaft/state"`` is written as ``"/shaft/state"``.
* The log (receive) time of each message equals its ``header.stamp``
  (``stamp_ns`` argument, integer nanoseconds); messages without a header use
  ``stamp_ns`` as log time.
* Messages are streamed: nothing grows with the number of messages except
  rosbags' small per-chunk index (about 100 bytes per MiB of data).

The fixed-layout messages (JointState with one joint, WrenchStamped,
TwistStamped, Float64, Clock) are serialised with pre-built :mod:`struct`
layouts (CDR, little endian, encapsulation header ``00 01 00 00``); the test
suite checks them byte for byte against ``rosbags``' own serialiser.  So is
DiagnosticArray, with a small CDR builder; anything given to
:meth:`BagWriter.write_message` goes through ``rosbags``' typestore.

Reading
-------
:func:`read_messages` yields ``(topic, stamp_ns, msg)`` for MCAP and sqlite3
bags (a bag folder with ``metadata.yaml``, or a bare ``.mcap`` / ``.db3``
file), as written by this module or by ``ros2 bag record``; ``msg`` is a
``rosbags`` message object (attribute access as in rclpy, array fields are
numpy arrays) and ``stamp_ns`` is ``header.stamp`` where the message has a
header, else the log time.  :func:`bag_topics` lists ``topic -> type``.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import struct
from collections import defaultdict
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from types import TracebackType
from typing import Any, Final, Literal

from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from thrust_estimator.core.errors import InputError

__all__ = [
    "CLOCK",
    "DIAGNOSTIC_ARRAY",
    "DIAGNOSTIC_LEVELS",
    "FLOAT64",
    "JOINT_STATE",
    "SHAFT_JOINT",
    "TWIST_STAMPED",
    "WRENCH_STAMPED",
    "BagWriter",
    "DiagnosticEntry",
    "bag_topics",
    "read_messages",
    "read_topics",
    "serialize_clock",
    "serialize_diagnostics",
    "serialize_float64",
    "serialize_joint_state",
    "serialize_twist",
    "serialize_wrench",
    "typestore",
]

JOINT_STATE: Final = "sensor_msgs/msg/JointState"
WRENCH_STAMPED: Final = "geometry_msgs/msg/WrenchStamped"
TWIST_STAMPED: Final = "geometry_msgs/msg/TwistStamped"
FLOAT64: Final = "std_msgs/msg/Float64"
DIAGNOSTIC_ARRAY: Final = "diagnostic_msgs/msg/DiagnosticArray"
CLOCK: Final = "rosgraph_msgs/msg/Clock"

SHAFT_JOINT: Final = "propeller_shaft"
"""The joint name of ``shaft/state`` (INTERFACE.md)."""

DIAGNOSTIC_LEVELS: Final = {"OK": 0, "WARN": 1, "ERROR": 2, "STALE": 3}
"""``diagnostic_msgs/DiagnosticStatus`` levels by name."""

Storage = Literal["mcap", "sqlite3"]
_STORAGES: Final[dict[str, StoragePlugin]] = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
_NS: Final = 1_000_000_000
_ENC: Final = b"\x00\x01\x00\x00"  # CDR, little endian
_MCAP_CHUNK_SIZE: Final = 2**20  # the chunk size rosbags' McapWriter uses
_MCAP_MESSAGE: Final = struct.Struct("<BQHIQQ")  # opcode, length, channel, sequence, log, publish time
_U32: Final = struct.Struct("<I")

_TYPESTORE: Any = None


def typestore() -> Any:
    """Return the shared ``rosbags`` typestore of ROS 2 Jazzy (created on first use)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


# --------------------------------------------------------------------------- CDR layouts


class _Cdr:
    """Builds the constant bytes of a CDR message body, tracking the alignment offset."""

    def __init__(self) -> None:
        self.buf = bytearray()

    def pad(self, n: int) -> None:
        self.buf += b"\x00" * ((-len(self.buf)) % n)

    def skip(self, n: int) -> int:
        """Reserve ``n`` bytes for a variable field; return their offset."""
        off = len(self.buf)
        self.buf += b"\x00" * n
        return off

    def u32(self, value: int) -> None:
        self.pad(4)
        self.buf += _U32.pack(value)

    def string(self, text: str) -> None:
        raw = text.encode() + b"\x00"
        self.u32(len(raw))
        self.buf += raw


def _stamp(stamp_ns: int) -> tuple[int, int]:
    sec, nsec = divmod(int(stamp_ns), _NS)
    return sec, nsec


@dataclass(frozen=True, slots=True)
class _HeaderLayout:
    """A message ``header + constant block + doubles (+ constant + double)``."""

    struct: struct.Struct
    const1: bytes
    const2: bytes


def _joint_state_layout(frame_id: str, name: str) -> _HeaderLayout:
    # header.stamp (8 bytes), frame_id, name[1], position[0], velocity[1], effort[1]
    b = _Cdr()
    b.skip(8)
    b.string(frame_id)
    b.u32(1)
    b.string(name)
    b.u32(0)
    b.u32(1)
    b.pad(8)
    const1 = bytes(b.buf[8:])
    b.skip(8)
    start2 = len(b.buf)
    b.u32(1)
    b.pad(8)
    const2 = bytes(b.buf[start2:])
    fmt = f"<4siI{len(const1)}sd{len(const2)}sd"
    return _HeaderLayout(struct.Struct(fmt), const1, const2)


def _six_double_layout(frame_id: str, doubles: str = "6d") -> _HeaderLayout:
    # header, then two Vector3 (6 float64), 8-aligned; ``doubles`` may replace fixed zeros by "x" pad bytes
    b = _Cdr()
    b.skip(8)
    b.string(frame_id)
    b.pad(8)
    const1 = bytes(b.buf[8:])
    lay = _HeaderLayout(struct.Struct(f"<4siI{len(const1)}s{doubles}"), const1, b"")
    if lay.struct.size != 4 + len(b.buf) + 48:
        raise AssertionError(f"bad layout {doubles!r}")
    return lay


_FLOAT64: Final = struct.Struct("<4sd")
_CLOCK: Final = struct.Struct("<4siI")


def serialize_joint_state(
    stamp_ns: int, velocity: float, effort: float, *, frame_id: str = "", name: str = SHAFT_JOINT
) -> bytes:
    """CDR bytes of a one-joint ``sensor_msgs/JointState`` (empty ``position``).

    ``velocity`` [rad/s] and ``effort`` [N m] go into ``velocity[0]`` and
    ``effort[0]``; ``stamp_ns`` [ns] into ``header.stamp``.
    """
    lay = _joint_state_layout(frame_id, name)
    sec, nsec = _stamp(stamp_ns)
    return lay.struct.pack(_ENC, sec, nsec, lay.const1, velocity, lay.const2, effort)


def serialize_wrench(
    stamp_ns: int,
    force: Sequence[float] = (0.0, 0.0, 0.0),
    torque: Sequence[float] = (0.0, 0.0, 0.0),
    *,
    frame_id: str = "",
) -> bytes:
    """CDR bytes of a ``geometry_msgs/WrenchStamped`` (force [N], torque [N m])."""
    lay = _six_double_layout(frame_id)
    sec, nsec = _stamp(stamp_ns)
    return lay.struct.pack(_ENC, sec, nsec, lay.const1, *force, *torque)


def serialize_twist(
    stamp_ns: int,
    linear: Sequence[float] = (0.0, 0.0, 0.0),
    angular: Sequence[float] = (0.0, 0.0, 0.0),
    *,
    frame_id: str = "",
) -> bytes:
    """CDR bytes of a ``geometry_msgs/TwistStamped`` (linear [m/s], angular [rad/s])."""
    lay = _six_double_layout(frame_id)
    sec, nsec = _stamp(stamp_ns)
    return lay.struct.pack(_ENC, sec, nsec, lay.const1, *linear, *angular)


def serialize_float64(value: float) -> bytes:
    """CDR bytes of a ``std_msgs/Float64``."""
    return _FLOAT64.pack(_ENC, value)


def serialize_clock(stamp_ns: int) -> bytes:
    """CDR bytes of a ``rosgraph_msgs/Clock`` holding ``stamp_ns`` [ns]."""
    sec, nsec = _stamp(stamp_ns)
    return _CLOCK.pack(_ENC, sec, nsec)


# --------------------------------------------------------------------------- diagnostics


@dataclass(frozen=True, slots=True)
class DiagnosticEntry:
    """One ``diagnostic_msgs/DiagnosticStatus``.

    ``level`` is 0 OK, 1 WARN, 2 ERROR, 3 STALE (see :data:`DIAGNOSTIC_LEVELS`);
    ``values`` become the ``KeyValue`` list, in the given order.
    """

    name: str
    message: str = ""
    level: int = 0
    hardware_id: str = ""
    values: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.level not in DIAGNOSTIC_LEVELS.values():
            raise InputError(f"diagnostic level = {self.level!r}: must be one of 0, 1, 2, 3")


def serialize_diagnostics(stamp_ns: int, entries: Sequence[DiagnosticEntry], *, frame_id: str = "") -> bytes:
    """CDR bytes of a ``diagnostic_msgs/DiagnosticArray`` of ``entries`` stamped ``stamp_ns`` [ns]."""
    sec, nsec = _stamp(stamp_ns)
    b = _Cdr()
    b.buf += struct.pack("<iI", sec, nsec)
    b.string(frame_id)
    b.u32(len(entries))
    for e in entries:
        b.buf.append(e.level)
        b.string(e.name)
        b.string(e.message)
        b.string(e.hardware_id)
        b.u32(len(e.values))
        for key, value in e.values.items():
            b.string(str(key))
            b.string(str(value))
    return _ENC + bytes(b.buf)


# --------------------------------------------------------------------------- writer


def _topic_name(topic: str) -> str:
    if not isinstance(topic, str) or not topic.strip("/"):
        raise InputError(f"topic = {topic!r}: must be a non-empty ROS topic name")
    return topic if topic.startswith("/") else "/" + topic


def _is_bag(path: Path) -> bool:
    """True for a rosbag2 folder (with metadata.yaml) or a bare .mcap / .db3 file."""
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.is_file() and path.suffix in (".mcap", ".db3")


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


_MCAP_HEADER_FMT: Final = "BQHIQQ"  # message record: opcode, length, channel, sequence, log, publish time
_MCAP_HEADER_LEN: Final = struct.calcsize("<" + _MCAP_HEADER_FMT)  # 31 bytes
# Variable fields per message of BagWriter.group.
_GROUP_FIELDS: Final = {JOINT_STATE: 2, WRENCH_STAMPED: 2, TWIST_STAMPED: 1, FLOAT64: 1, CLOCK: 0}


class _Channel:
    """A topic of the open bag: its rosbags connection and its pre-built packer.

    ``packer`` packs an MCAP message record header followed by the CDR body;
    ``reclen`` is the record length of the fixed-layout body (0 when the
    channel has no fixed layout).
    """

    __slots__ = ("c1", "c2", "connection", "id", "joint", "msgtype", "packer", "reclen")

    def __init__(self, connection: Any, msgtype: str, layout: _HeaderLayout | None, joint: str) -> None:
        self.connection = connection
        self.msgtype = msgtype
        self.id: int = connection.id
        self.joint = joint
        self.packer = _MCAP_MESSAGE  # replaced below for the fixed layouts
        self.reclen = 0
        self.c1 = b""
        self.c2 = b""
        if layout is not None:
            self.packer = struct.Struct("<" + _MCAP_HEADER_FMT + layout.struct.format[1:])
            self.reclen = _MCAP_HEADER_LEN - 9 + layout.struct.size
            self.c1 = layout.const1
            self.c2 = layout.const2


class BagWriter:
    """Context manager that streams messages into a new rosbag2 bag.

    Parameters
    ----------
    path:
        The bag folder to create (``ros2 bag record -o`` style).  Its parent
        folders are created when missing.
    storage:
        ``"mcap"`` (default) or ``"sqlite3"``.
    overwrite:
        Replace an existing bag at ``path`` (only once the new one is complete).
    frame_id:
        ``header.frame_id`` of every stamped message (default ``""``).

    Raises
    ------
    InputError
        ``path`` exists (and ``overwrite`` is false, or it is not a bag), or
        ``storage`` is unknown.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        storage: Storage = "mcap",
        overwrite: bool = False,
        frame_id: str = "",
    ) -> None:
        if storage not in _STORAGES:
            raise InputError(f"storage = {storage!r}: must be one of 'mcap', 'sqlite3'")
        self.path = Path(path)
        self.storage: Storage = storage
        self.overwrite = bool(overwrite)
        self.frame_id = str(frame_id)
        self._check_target()
        self._tmpdir: Path | None = None
        self._writer: Any = None
        self._mcap: Any = None  # rosbags' McapWriter when the fast path is on
        self._bio: Any = None  # the pending MCAP chunk buffer
        self._index: Any = None  # the pending chunk's message index {channel id: [(ts, offset)]}
        self._channels: dict[str, _Channel] = {}
        self._alias: dict[str, _Channel] = {}

    # -- life cycle ----------------------------------------------------------

    def _check_target(self) -> None:
        p = self.path
        if not (p.exists() or p.is_symlink()):
            return
        if not self.overwrite:
            raise InputError(f"output {str(p)!r} exists already; pass overwrite (--overwrite) to replace it")
        empty_dir = p.is_dir() and not any(p.iterdir())
        if not (_is_bag(p) or empty_dir):
            raise InputError(f"output {str(p)!r} exists and is not a rosbag2 bag; refusing to replace it")

    def open(self) -> BagWriter:
        """Open the bag for writing (``with`` does this); returns ``self``."""
        if self._writer is not None:
            raise InputError(f"bag {str(self.path)!r} is open already")
        self._check_target()
        parent = self.path.absolute().parent
        parent.mkdir(parents=True, exist_ok=True)
        self._tmpdir = parent / f".{self.path.name}.partial-{secrets.token_hex(4)}"
        self._tmpdir.mkdir()
        try:
            typestore()  # created once per process (~0.1 s), before the first message
            writer = Writer(self._tmpdir / self.path.name, version=9, storage_plugin=_STORAGES[self.storage])
            writer.open()
        except BaseException:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None
            raise
        self._writer = writer
        if _fast_mcap_ok(writer.storage):
            self._mcap = writer.storage
            self._bio = self._mcap.chunk.bio
            self._index = self._mcap.chunk.msgs
        return self

    def close(self) -> Path:
        """Finish the bag and move it to ``path``; returns ``path``."""
        writer, tmpdir = self._writer, self._tmpdir
        if writer is None or tmpdir is None:
            raise InputError(f"bag {str(self.path)!r} is not open")
        try:
            if self._mcap is not None and self._bio.tell():
                self._close_chunk()
            writer.close()
            self._writer = None
            self._check_target()
            trash: Path | None = None
            if self.path.exists() or self.path.is_symlink():
                trash = self.path.absolute().parent / f".{self.path.name}.old-{secrets.token_hex(4)}"
                os.replace(self.path, trash)
            os.replace(tmpdir / self.path.name, self.path)
            if trash is not None:
                _remove(trash)
        except BaseException:
            self.abort()
            raise
        shutil.rmtree(tmpdir, ignore_errors=True)
        self._tmpdir = None
        self._mcap = None
        return self.path

    def abort(self) -> None:
        """Drop everything written so far; ``path`` is left as it was."""
        writer, self._writer = self._writer, None
        self._mcap = None
        if writer is not None:
            with contextlib.suppress(Exception):  # best effort: the folder is removed below
                writer.abort()
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far, by (absolute) topic name."""
        if self._writer is None:
            return {}
        if self._mcap is None:
            return {t: int(self._writer.counts[ch.id]) for t, ch in self._channels.items()}
        stats = self._mcap.channel_stats
        return {t: int(stats[ch.id]) + len(self._index.get(ch.id, ())) for t, ch in self._channels.items()}

    # -- low level -----------------------------------------------------------

    def _channel(self, topic: str, msgtype: str, joint: str = "") -> _Channel:
        """The channel of ``topic``, created on first use (slow path of every write)."""
        if self._writer is None:
            raise InputError(f"bag {str(self.path)!r} is not open")
        name = _topic_name(topic)
        ch = self._channels.get(name)
        if ch is None:
            layout: _HeaderLayout | None = None
            if msgtype == JOINT_STATE:
                layout = _joint_state_layout(self.frame_id, joint)
            elif msgtype == WRENCH_STAMPED:  # force.x, (y, z) = 0, torque.x, (y, z) = 0
                layout = _six_double_layout(self.frame_id, "d16xd16x")
            elif msgtype == TWIST_STAMPED:  # linear.x, (y, z, angular x, y) = 0, angular.z
                layout = _six_double_layout(self.frame_id, "d32xd")
            elif msgtype == FLOAT64:
                layout = _HeaderLayout(_FLOAT64, b"", b"")
            elif msgtype == CLOCK:
                layout = _HeaderLayout(_CLOCK, b"", b"")
            conn = self._writer.add_connection(name, msgtype, typestore=typestore())
            ch = self._channels[name] = _Channel(conn, msgtype, layout, joint)
        elif ch.msgtype != msgtype:
            raise InputError(f"topic {name!r} holds {ch.msgtype}; cannot write a {msgtype} to it")
        self._alias[topic] = ch
        return ch

    def _emit(self, ch: _Channel, ts: int, record: bytes) -> None:
        """Append an MCAP message ``record`` (header + CDR) to the pending chunk."""
        if self._mcap is None:
            if self._writer is None:
                raise InputError(f"bag {str(self.path)!r} is not open")
            self._writer.write(ch.connection, ts, record[_MCAP_HEADER_LEN:])
            return
        bio = self._bio
        pos = bio.tell()
        self._index[ch.id].append((ts, pos))
        bio.write(record)
        if pos > _MCAP_CHUNK_SIZE:
            self._close_chunk()

    def _close_chunk(self) -> None:
        """Write the pending chunk, its message indexes and its chunk index entry.

        The same records as rosbags' ``McapWriter.close_chunk`` writes, with the
        message indexes packed in one go; it also keeps rosbags' statistics
        (message counts, start and end time) that the summary and
        metadata.yaml are written from.
        """
        mcap, writer = self._mcap, self._writer
        chunk = mcap.chunk
        index: dict[int, list[tuple[int, int]]] = chunk.msgs
        start, end = chunk.message_start_time, chunk.message_end_time
        for cid, msgs in index.items():
            start = min(start, min(m[0] for m in msgs))
            end = max(end, max(m[0] for m in msgs))
            mcap.channel_stats[cid] += len(msgs)
            writer.counts[cid] += len(msgs)
        if index:
            mcap.message_start_time = min(mcap.message_start_time, start)
            mcap.message_end_time = max(mcap.message_end_time, end)
            writer.min_timestamp = min(writer.min_timestamp, start)
            writer.max_timestamp = max(writer.max_timestamp, end)
        data = chunk.bio.getvalue()
        compressed = mcap.compressor(data)
        comp = mcap.compression.encode()
        out = mcap.bio
        chunk_start = out.tell()
        body = struct.pack("<QQQII", start, end, len(data), 0, len(comp)) + comp
        body += struct.pack("<Q", len(compressed))
        out.write(struct.pack("<BQ", 0x06, len(body) + len(compressed)))
        out.write(body)
        out.write(compressed)
        chunk_end = out.tell()
        offsets: list[tuple[int, int]] = []
        for cid, msgs in index.items():
            offsets.append((cid, out.tell()))
            flat = [v for m in msgs for v in m]
            out.write(struct.pack(f"<BQHI{len(flat)}Q", 0x07, 6 + 8 * len(flat), cid, 8 * len(flat), *flat))
        rec = BytesIO()
        rec.write(struct.pack("<QQQQI", start, end, chunk_start, chunk_end - chunk_start, len(offsets) * 10))
        for cid, off in offsets:
            rec.write(struct.pack("<HQ", cid, off))
        rec.write(struct.pack("<QI", out.tell() - chunk_end, len(comp)) + comp)
        rec.write(struct.pack("<QQ", len(compressed), len(data)))
        mcap.chunks.append(rec)
        mcap.chunk = type(chunk)(2**63 - 1, 0, BytesIO(), defaultdict(list))
        self._bio = mcap.chunk.bio
        self._index = mcap.chunk.msgs

    def group(self, specs: Sequence[tuple[str, str]]) -> Callable[..., None]:
        """A fast writer of several fixed-layout messages with one stamp, e.g. one plant sample.

        ``specs`` lists ``(topic, msgtype)``; the returned ``write(stamp_ns, *values)``
        takes, in that order, the variable fields of each message:

        - ``sensor_msgs/msg/JointState``: ``velocity``, ``effort`` (joint ``propeller_shaft``)
        - ``geometry_msgs/msg/WrenchStamped``: ``force.x``, ``torque.x``
        - ``geometry_msgs/msg/TwistStamped``: ``linear.x``
        - ``std_msgs/msg/Float64``: ``data``
        - ``rosgraph_msgs/msg/Clock``: (none)

        The messages are byte for byte those of the single ``write_*`` methods;
        all of them are packed with one ``struct`` call.
        """
        names: list[str] = []
        fmt = ["<"]
        args: list[str] = []
        env: dict[str, Any] = {"S": None, "W": self, "ENC": _ENC, "NS": _NS, "CHUNK": _MCAP_CHUNK_SIZE}
        sizes: list[int] = []
        chans: list[_Channel] = []
        for i, (topic, msgtype) in enumerate(specs):
            if msgtype not in _GROUP_FIELDS:
                raise InputError(f"group: {msgtype} has no fixed layout (one of {', '.join(_GROUP_FIELDS)})")
            ch = self._channel(topic, msgtype, SHAFT_JOINT if msgtype == JOINT_STATE else "")
            if msgtype == JOINT_STATE and ch.joint != SHAFT_JOINT:
                raise InputError(f"group: topic {ch.connection.topic!r} has joint {ch.joint!r}")
            chans.append(ch)
            vals = [f"v{i}_{j}" for j in range(_GROUP_FIELDS[msgtype])]
            names += vals
            env[f"C1_{i}"], env[f"C2_{i}"], env[f"K{i}"] = ch.c1, ch.c2, ch.id
            head = ["5", f"L{i}", f"K{i}", "0", "ts", "ts", "ENC"]
            if msgtype == JOINT_STATE:
                body, bargs = (
                    f"4siI{len(ch.c1)}sd{len(ch.c2)}sd",
                    ["sec", "nsec", f"C1_{i}", vals[0], f"C2_{i}", vals[1]],
                )
            elif msgtype == WRENCH_STAMPED:
                body, bargs = f"4siI{len(ch.c1)}sd16xd16x", ["sec", "nsec", f"C1_{i}", *vals]
            elif msgtype == TWIST_STAMPED:
                body, bargs = f"4siI{len(ch.c1)}sd40x", ["sec", "nsec", f"C1_{i}", *vals]
            elif msgtype == FLOAT64:
                body, bargs = "4sd", vals
            else:  # CLOCK
                body, bargs = "4siI", ["sec", "nsec"]
            size = struct.calcsize("<" + body)
            env[f"L{i}"] = _MCAP_HEADER_LEN - 9 + size
            sizes.append(_MCAP_HEADER_LEN + size)
            fmt.append(_MCAP_HEADER_FMT + body)
            args += head + bargs
        env["S"] = struct.Struct("".join(fmt))
        env["SLOW"] = self._write_group_slow
        env["CHANS"] = chans
        env["SIZES"] = sizes
        offsets = [sum(sizes[:i]) for i in range(len(sizes))]
        lines = [
            f"def write(ts, {', '.join(names)}):" if names else "def write(ts):",
            "    ts = int(ts)",
            "    if ts < 0:",
            "        raise BAD(ts)",
            "    sec = ts // NS",
            "    nsec = ts % NS",
            f"    rec = S.pack({', '.join(args)})",
            "    w = W",
            "    if w._mcap is None:",
            "        SLOW(CHANS, SIZES, ts, rec)",
            "        return",
            "    bio = w._bio",
            "    pos = bio.tell()",
            "    idx = w._index",
        ]
        lines += [f"    idx[K{i}].append((ts, pos + {off}))" for i, off in enumerate(offsets)]
        lines += ["    bio.write(rec)", "    if pos > CHUNK:", "        w._close_chunk()"]
        env["BAD"] = _bad_stamp
        exec("\n".join(lines), env)  # a generated packer of constant, validated layouts
        write: Callable[..., None] = env["write"]
        return write

    def _write_group_slow(self, chans: Sequence[_Channel], sizes: Sequence[int], ts: int, rec: bytes) -> None:
        """The non-MCAP (sqlite3) path of :meth:`group`: one rosbags write per message."""
        if self._writer is None:
            raise InputError(f"bag {str(self.path)!r} is not open")
        view = memoryview(rec)
        start = 0
        for ch, size in zip(chans, sizes, strict=True):
            self._writer.write(ch.connection, ts, bytes(view[start + _MCAP_HEADER_LEN : start + size]))
            start += size

    def write_raw(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Write already serialised CDR ``data`` of type ``msgtype`` with log time ``stamp_ns`` [ns]."""
        ch = self._alias.get(topic)
        if ch is None or ch.msgtype != msgtype:
            ch = self._channel(topic, msgtype)
        ts = _check_stamp(stamp_ns)
        head = _MCAP_MESSAGE.pack(0x05, _MCAP_HEADER_LEN - 9 + len(data), ch.id, 0, ts, ts)
        self._emit(ch, ts, head + bytes(data))

    def write_message(self, topic: str, msgtype: str, stamp_ns: int, msg: object) -> None:
        """Serialise a ``rosbags`` message object ``msg`` with the typestore and write it."""
        data = bytes(typestore().serialize_cdr(msg, msgtype))
        self.write_raw(topic, msgtype, stamp_ns, data)

    # -- the INTERFACE.md messages ---------------------------------------------

    def write_joint_state(
        self, topic: str, stamp_ns: int, velocity: float, effort: float, *, name: str = SHAFT_JOINT
    ) -> None:
        """``sensor_msgs/JointState``: ``name=[name]``, ``velocity=[omega]`` [rad/s], ``effort=[Q_m]`` [N m].

        ``position`` is empty.  The first write to a topic fixes the joint name of its fast layout.
        """
        ch = self._alias.get(topic)
        if ch is None or ch.msgtype != JOINT_STATE:
            ch = self._channel(topic, JOINT_STATE, name)
        if name != ch.joint:
            body = serialize_joint_state(stamp_ns, velocity, effort, name=name, frame_id=self.frame_id)
            self.write_raw(topic, JOINT_STATE, stamp_ns, body)
            return
        ts = int(stamp_ns)
        if ts < 0:
            raise _bad_stamp(stamp_ns)
        self._emit(
            ch,
            ts,
            ch.packer.pack(
                5, ch.reclen, ch.id, 0, ts, ts, _ENC, ts // _NS, ts % _NS, ch.c1, velocity, ch.c2, effort
            ),
        )

    def _fixed(self, topic: str, msgtype: str, stamp_ns: int) -> tuple[_Channel, int]:
        """The channel of ``topic`` for ``msgtype`` and the checked stamp [ns] (fixed-layout writers)."""
        ch = self._alias.get(topic)
        if ch is None or ch.msgtype != msgtype:
            ch = self._channel(topic, msgtype)
        ts = int(stamp_ns)
        if ts < 0:
            raise _bad_stamp(stamp_ns)
        return ch, ts

    def _write_stamped_pair(self, topic: str, msgtype: str, stamp_ns: int, a: float, b: float) -> None:
        """A header + two float64 fields (WrenchStamped force.x/torque.x, TwistStamped linear.x/angular.z)."""
        ch, ts = self._fixed(topic, msgtype, stamp_ns)
        self._emit(
            ch, ts, ch.packer.pack(5, ch.reclen, ch.id, 0, ts, ts, _ENC, ts // _NS, ts % _NS, ch.c1, a, b)
        )

    def write_wrench(self, topic: str, stamp_ns: int, force_x: float, torque_x: float = 0.0) -> None:
        """``geometry_msgs/WrenchStamped``: ``force.x`` = T [N], ``torque.x`` = Q [N m]; the rest 0."""
        self._write_stamped_pair(topic, WRENCH_STAMPED, stamp_ns, force_x, torque_x)

    def write_twist(self, topic: str, stamp_ns: int, linear_x: float, angular_z: float = 0.0) -> None:
        """``geometry_msgs/TwistStamped``: ``linear.x`` [m/s] (U or u_a), ``angular.z`` [rad/s]; rest 0."""
        self._write_stamped_pair(topic, TWIST_STAMPED, stamp_ns, linear_x, angular_z)

    def write_float64(self, topic: str, stamp_ns: int, value: float) -> None:
        """``std_msgs/Float64`` ``data = value``, log time ``stamp_ns`` [ns]."""
        ch, ts = self._fixed(topic, FLOAT64, stamp_ns)
        self._emit(ch, ts, ch.packer.pack(5, ch.reclen, ch.id, 0, ts, ts, _ENC, value))

    def write_clock(self, stamp_ns: int, topic: str = "/clock") -> None:
        """``rosgraph_msgs/Clock`` holding ``stamp_ns`` [ns]."""
        ch, ts = self._fixed(topic, CLOCK, stamp_ns)
        self._emit(ch, ts, ch.packer.pack(5, ch.reclen, ch.id, 0, ts, ts, _ENC, ts // _NS, ts % _NS))

    def write_diagnostics(
        self, stamp_ns: int, entries: Sequence[DiagnosticEntry], topic: str = "/diagnostics"
    ) -> None:
        """``diagnostic_msgs/DiagnosticArray`` of ``entries`` (write it at a low rate, e.g. 1 Hz)."""
        ts = _check_stamp(stamp_ns)
        self.write_raw(
            topic, DIAGNOSTIC_ARRAY, ts, serialize_diagnostics(ts, entries, frame_id=self.frame_id)
        )


def _bad_stamp(stamp_ns: object) -> InputError:
    return InputError(f"stamp_ns = {stamp_ns!r}: must be >= 0 ns")


def _check_stamp(stamp_ns: int) -> int:
    ts = int(stamp_ns)
    if ts < 0:
        raise _bad_stamp(stamp_ns)
    return ts


def _fast_mcap_ok(storage: Any) -> bool:
    """True when rosbags' MCAP storage has the internals the fast path writes to."""
    chunk = getattr(storage, "chunk", None)
    return (
        type(storage).__name__ == "McapWriter"
        and getattr(storage, "compression", None) == ""
        and all(
            hasattr(storage, a)
            for a in (
                "bio",
                "chunks",
                "compressor",
                "channel_stats",
                "message_start_time",
                "message_end_time",
            )
        )
        and chunk is not None
        and all(hasattr(chunk, a) for a in ("bio", "msgs", "message_start_time", "message_end_time"))
    )


# --------------------------------------------------------------------------- reading


def _open_reader(path: str | os.PathLike[str]) -> Any:
    p = Path(path)
    if not p.exists():
        raise InputError(f"bag {str(p)!r} does not exist")
    if not _is_bag(p):
        raise InputError(
            f"{str(p)!r} is not a rosbag2 bag (expected a folder with metadata.yaml, or a .mcap / .db3 file)"
        )
    try:
        reader = Reader(p)
        reader.open()
    except (ReaderError, WriterError, FileNotFoundError, OSError, KeyError, ValueError) as err:
        raise InputError(f"cannot read bag {str(p)!r}: {err}") from None
    return reader


def _register_bag_types(connections: Iterable[Any]) -> None:
    """Register message types defined in the bag but unknown to the Jazzy typestore."""
    ts = typestore()
    for conn in connections:
        if conn.msgtype in ts.types:
            continue
        msgdef = getattr(conn, "msgdef", None)
        data = getattr(msgdef, "data", "")
        if not data:
            continue
        try:
            ts.register(get_types_from_msg(data, conn.msgtype))
        except Exception:  # an unreadable type is reported when a message is decoded
            continue


def bag_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """Return ``{topic: message type}`` of a bag (MCAP or sqlite3); InputError when not a bag."""
    reader = _open_reader(path)
    try:
        return {conn.topic: conn.msgtype for conn in reader.connections}
    finally:
        reader.close()


def read_messages(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None
) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, stamp_ns, msg)`` from a bag, in log-time order.

    ``topics`` filters by name (``"shaft/state"`` and ``"/shaft/state"`` are
    the same); ``None`` reads every topic.  ``stamp_ns`` is ``header.stamp``
    [ns] where the message has a header, else the log time.  ``msg`` is a
    ``rosbags`` message object.  A path that is not a bag raises
    :class:`InputError` at once (not when the iterator is first advanced).
    """
    _open_reader(path).close()
    wanted = None if topics is None else {_topic_name(t) for t in topics}
    return _iter_messages(path, wanted)


def _iter_messages(path: str | os.PathLike[str], wanted: set[str] | None) -> Iterator[tuple[str, int, Any]]:
    reader = _open_reader(path)
    try:
        conns = list(reader.connections)
        if wanted is not None:
            conns = [c for c in conns if _topic_name(c.topic) in wanted]
            if not conns:
                return
        _register_bag_types(conns)
        ts = typestore()
        for conn, log_ns, raw in reader.messages(connections=conns):
            try:
                msg = ts.deserialize_cdr(raw, conn.msgtype)
            except Exception as err:
                raise InputError(
                    f"bag {str(path)!r}: cannot decode a {conn.msgtype} on {conn.topic}: {err}"
                ) from None
            header = getattr(msg, "header", None)
            stamp = getattr(header, "stamp", None)
            if stamp is not None:
                yield conn.topic, int(stamp.sec) * _NS + int(stamp.nanosec), msg
            else:
                yield conn.topic, int(log_ns), msg
    finally:
        reader.close()


read_topics = read_messages
"""Alias of :func:`read_messages` (the name docs/ARCHITECTURE.md uses)."""
