"""The CDR codec of the fixed-layout messages of INTERFACE.md (no ``rosbags``, no rclpy).

Encoding (little endian, encapsulation header ``00 01 00 00``) with pre-built :mod:`struct`
layouts: one-joint ``sensor_msgs/JointState``, ``geometry_msgs/WrenchStamped`` and
``TwistStamped``, ``std_msgs/Float64``, ``rosgraph_msgs/Clock`` and ``diagnostic_msgs/
DiagnosticArray``; the tests hold every one byte for byte against ``rosbags``' serialiser.
Decoding of JointState and the WrenchStamped/TwistStamped/Vector3-pair layouts in either byte
order, about three times cheaper per message than the generic ``rosbags`` deserialiser; a
malformed message raises :class:`~thrust_estimator.bag.errors.MalformedMessageError` with a short
reason.  The estimator node, ``replay``, ``identify`` and :class:`~thrust_estimator.bag.writer.
BagWriter` all use this one codec.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Final

from thrust_estimator.bag.errors import JointNotInMessageError, MalformedMessageError
from thrust_estimator.bag.metadata import DIAGNOSTIC_LEVELS, SHAFT_JOINT
from thrust_estimator.core.errors import InputError

__all__ = [
    "DiagnosticEntry",
    "JointValues",
    "joint_index",
    "joint_values",
    "pack_twist_stamped",
    "pack_wrench_stamped",
    "parse_joint_state",
    "parse_joint_state_scan",
    "parse_joint_states",
    "parse_vector_stamped",
    "serialize_clock",
    "serialize_diagnostics",
    "serialize_float64",
    "serialize_joint_state",
    "serialize_vector_stamped",
]

_NS: Final = 1_000_000_000
_ENC: Final = b"\x00\x01\x00\x00"  # CDR, little endian
_CDR_LE: Final = b"\x00\x01"
_CDR_BE: Final = b"\x00\x00"
_U32: Final = struct.Struct("<I")
_FLOAT64: Final = struct.Struct("<4sd")
_CLOCK: Final = struct.Struct("<4siI")

# --------------------------------------------------------------------------- encoding


class _Cdr:
    """Builds the constant bytes of a CDR message body, tracking the alignment offset."""

    def __init__(self) -> None:
        self.buf = bytearray()

    def pad(self, n: int) -> None:
        self.buf += b"\x00" * ((-len(self.buf)) % n)

    def skip(self, n: int) -> None:
        """Reserve ``n`` bytes for a variable field."""
        self.buf += b"\x00" * n

    def u32(self, value: int) -> None:
        self.pad(4)
        self.buf += _U32.pack(value)

    def string(self, text: str) -> None:
        raw = text.encode() + b"\x00"
        self.u32(len(raw))
        self.buf += raw


@dataclass(frozen=True, slots=True)
class _Layout:
    """``header + const1 + double [+ const2 + double]`` or ``header + const1 + 6 doubles``."""

    struct: struct.Struct
    const1: bytes
    const2: bytes = b""


@lru_cache(maxsize=64)
def _joint_state_layout(frame_id: str, name: str) -> _Layout:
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
    return _Layout(struct.Struct(f"<4siI{len(const1)}sd{len(const2)}sd"), const1, const2)


@lru_cache(maxsize=64)
def _vector6_layout(frame_id: str) -> _Layout:
    # header, then two Vector3 (6 float64), 8-aligned: WrenchStamped and TwistStamped
    b = _Cdr()
    b.skip(8)
    b.string(frame_id)
    b.pad(8)
    const1 = bytes(b.buf[8:])
    return _Layout(struct.Struct(f"<4siI{len(const1)}s6d"), const1)


def serialize_joint_state(
    stamp_ns: int, velocity: float, effort: float, *, frame_id: str = "", name: str = SHAFT_JOINT
) -> bytes:
    """CDR bytes of a one-joint ``sensor_msgs/JointState`` (empty ``position``).

    ``velocity`` [rad/s] and ``effort`` [N m] go into ``velocity[0]`` and
    ``effort[0]``; ``stamp_ns`` [ns] into ``header.stamp``.
    """
    lay = _joint_state_layout(frame_id, name)
    sec, nsec = divmod(int(stamp_ns), _NS)
    return lay.struct.pack(_ENC, sec, nsec, lay.const1, velocity, lay.const2, effort)


def serialize_vector_stamped(
    stamp_ns: int, first: Sequence[float], second: Sequence[float], *, frame_id: str = ""
) -> bytes:
    """CDR bytes of a ``geometry_msgs/WrenchStamped`` or ``TwistStamped``: one layout of two Vector3.

    ``first``, ``second`` are (force [N], torque [N m]) of a wrench or (linear [m/s], angular
    [rad/s]) of a twist; the inverse of :func:`parse_vector_stamped`.
    """
    lay = _vector6_layout(frame_id)
    sec, nsec = divmod(int(stamp_ns), _NS)
    return lay.struct.pack(_ENC, sec, nsec, lay.const1, *first, *second)


def pack_wrench_stamped(stamp_ns: int, force_x: float, torque_x: float = 0.0, *, frame_id: str = "") -> bytes:
    """WrenchStamped with ``force.x`` [N] and ``torque.x`` [N m] (the rest 0), as on ``thrust/estimate``."""
    return serialize_vector_stamped(stamp_ns, (force_x, 0.0, 0.0), (torque_x, 0.0, 0.0), frame_id=frame_id)


def pack_twist_stamped(
    stamp_ns: int, linear_x: float, angular_z: float = 0.0, *, frame_id: str = ""
) -> bytes:
    """TwistStamped with ``linear.x`` [m/s] and ``angular.z`` [rad/s] (the rest 0)."""
    return serialize_vector_stamped(stamp_ns, (linear_x, 0.0, 0.0), (0.0, 0.0, angular_z), frame_id=frame_id)


def serialize_float64(value: float) -> bytes:
    """CDR bytes of a ``std_msgs/Float64``."""
    return _FLOAT64.pack(_ENC, value)


def serialize_clock(stamp_ns: int) -> bytes:
    """CDR bytes of a ``rosgraph_msgs/Clock`` holding ``stamp_ns`` [ns]."""
    sec, nsec = divmod(int(stamp_ns), _NS)
    return _CLOCK.pack(_ENC, sec, nsec)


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
    sec, nsec = divmod(int(stamp_ns), _NS)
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


# --------------------------------------------------------------------------- decoding
# XCDR1, both byte orders; offsets are relative to the byte after the 4-byte encapsulation header.

_U32S: Final = {"<": struct.Struct("<I"), ">": struct.Struct(">I")}
_F64S: Final = {"<": struct.Struct("<d"), ">": struct.Struct(">d")}
_HDRS: Final = {"<": struct.Struct("<iII"), ">": struct.Struct(">iII")}
_SIX: Final = {"<": struct.Struct("<6d"), ">": struct.Struct(">6d")}
_STAMPS: Final = {"<": struct.Struct("<iI"), ">": struct.Struct(">iI")}


def _endian(raw: bytes | memoryview) -> str:
    head = bytes(raw[:2])
    if head == _CDR_LE:
        return "<"
    if head == _CDR_BE:
        return ">"
    raise MalformedMessageError(f"unknown CDR encapsulation {head!r}")


def _read_header(raw: bytes | memoryview, e: str) -> tuple[int, int, int]:
    """Return (sec, nanosec, offset after frame_id) of a std_msgs/Header at the start."""
    sec, nsec, length = _HDRS[e].unpack_from(raw, 4)
    end = 16 + length
    if length < 1 or end > len(raw):
        raise MalformedMessageError("bad header.frame_id")
    return sec, nsec, end - 4


def parse_joint_state(raw: bytes | memoryview, joint: str = SHAFT_JOINT) -> tuple[int, float, float]:
    """Decode a CDR ``sensor_msgs/msg/JointState``: return (stamp [ns], omega [rad/s], Q_m [N m]).

    The joint is looked up by name when ``name`` is non-empty, else index 0 is used.
    Raises :class:`MalformedMessageError` with a short reason for a malformed message, its subclass
    :class:`JointNotInMessageError` when ``name`` does not hold ``joint``.
    """
    lay = _last_layout
    if (
        lay is not None
        and len(raw) == lay[0]
        and joint == lay[1]
        and raw[12 : lay[2]] == lay[3]
        and raw[:4] == lay[4]
        and raw[lay[5] : lay[5] + 4] == lay[6]
    ):  # laid out like the last message: same header, names, counts (only stamp and values differ)
        sec, nsec = lay[7](raw, 4)
        return sec * _NS + nsec, lay[8](raw, lay[9])[0], lay[8](raw, lay[10])[0]
    try:
        return _parse_joint_state(raw, joint)
    except struct.error:
        raise MalformedMessageError("truncated message") from None


_last_layout: tuple[Any, ...] | None = None
"""The layout of the last JointState :func:`parse_joint_state` decoded through the scanner:
(length, joint, start of the velocity data, bytes 12 up to it (frame_id, names, position, velocity
count), encapsulation, offset and bytes of the effort count, stamp and double unpackers, offsets of the
joint's velocity and effort).  A message equal in all of these has the same offsets."""


def parse_joint_state_scan(raw: bytes | memoryview, joint: str = SHAFT_JOINT) -> tuple[int, float, float]:
    """:func:`parse_joint_state` through the generic scanner only (the reference of its fast path)."""
    try:
        return _parse_joint_state(raw, joint, remember=False)
    except struct.error:
        raise MalformedMessageError("truncated message") from None


def _scan_joint_state(raw: bytes | memoryview) -> tuple[str, int, list[bytes], list[int], list[int]]:
    """(byte order, stamp [ns], names, starts and counts of position/velocity/effort) of a JointState."""
    e = _endian(raw)
    u32 = _U32S[e].unpack_from
    sec, nsec, off = _read_header(raw, e)
    n = len(raw) - 4
    off = (off + 3) & ~3
    (count,) = u32(raw, off + 4)
    off += 4
    names: list[bytes] = []
    for _ in range(count):
        off = (off + 3) & ~3
        (length,) = u32(raw, off + 4)
        off += 4
        if off + length > n or length < 1:
            raise MalformedMessageError("bad name string")
        names.append(bytes(raw[off + 4 : off + 3 + length]))
        off += length
    counts = [0, 0, 0]
    starts = [0, 0, 0]
    for k in range(3):  # position, velocity, effort
        off = (off + 3) & ~3
        (cnt,) = u32(raw, off + 4)
        off += 4
        if cnt:
            off = (off + 7) & ~7
        if off + 8 * cnt > n:
            raise MalformedMessageError("truncated message")
        counts[k] = cnt
        starts[k] = off
        off += 8 * cnt
    return e, sec * _NS + nsec, names, starts, counts


def _parse_joint_state(
    raw: bytes | memoryview, joint: str, remember: bool = True
) -> tuple[int, float, float]:
    global _last_layout
    e, stamp, names, starts, counts = _scan_joint_state(raw)
    index = 0
    if names:
        try:
            index = names.index(joint.encode("utf-8"))  # the first place, as joint_index
        except ValueError:
            raise JointNotInMessageError(f"joint {joint!r} not in name") from None
    if counts[1] <= index:
        raise MalformedMessageError(NO_VELOCITY)
    if counts[2] <= index:
        raise MalformedMessageError(NO_EFFORT)
    f64 = _F64S[e].unpack_from
    v_at, e_at = starts[1] + 4 + 8 * index, starts[2] + 4 + 8 * index
    (omega,) = f64(raw, v_at)
    (torque,) = f64(raw, e_at)
    if remember:
        # raw offsets: data of velocity (its count and all before it are the layout), effort's count
        v_data = starts[1] + 4
        e_count = ((starts[1] + 8 * counts[1] + 3) & ~3) + 4
        _last_layout = (
            len(raw),
            joint,
            v_data,
            bytes(raw[12:v_data]),
            bytes(raw[:4]),
            e_count,
            bytes(raw[e_count : e_count + 4]),
            _STAMPS[e].unpack_from,
            f64,
            v_at,
            e_at,
        )
    return stamp, omega, torque


JointValues = tuple[float, float] | str | None
"""Of one joint: (omega, Q_m), a reason why the message holds no usable values for it, or None if absent."""

NO_VELOCITY: Final = "no velocity for the joint"
NO_EFFORT: Final = "no effort for the joint"


def joint_index(names: Sequence[str] | Sequence[bytes], joint: str | bytes) -> int | None:
    """Where ``joint``'s values sit in a JointState: its first place in ``name``; 0 when ``name`` is
    empty (a driver of one joint); None when ``name`` holds other joints only (another driver's)."""
    if not names:
        return 0
    for i, name in enumerate(names):
        if name == joint:
            return i
    return None


def joint_values(
    names: Sequence[str], velocity: Sequence[float], effort: Sequence[float], joint: str
) -> JointValues:
    """The JointState rule, plain form: ``(omega, Q_m)`` of ``joint``, None, or why there are none.

    None when ``name`` holds other joints only; :data:`NO_VELOCITY` / :data:`NO_EFFORT` when the
    array is too short for the joint's index (:func:`joint_index`). Values are passed on as the
    message holds them, a non-finite one too: the estimator or controller that receives it counts
    and refuses it. The CDR readers :func:`parse_joint_state` and :func:`parse_joint_states` are
    the fast forms of this rule (a test holds them against it).
    """
    i = joint_index(names, joint)
    if i is None:
        return None
    if len(velocity) <= i:
        return NO_VELOCITY
    if len(effort) <= i:
        return NO_EFFORT
    return float(velocity[i]), float(effort[i])


def parse_joint_states(raw: bytes | memoryview, joints: Sequence[bytes]) -> tuple[int, list[JointValues]]:
    """Decode a CDR JointState for several joints (names as UTF-8 bytes): (stamp [ns], one entry per joint).

    An entry is ``(omega, Q_m)``, None when the joint is not in ``name`` (another driver's message;
    also every joint of a message with an empty ``name``, which names none of several), or a short
    reason (``"no velocity for the joint"``): the rule of :func:`joint_values`.  A malformed message
    as a whole raises :class:`MalformedMessageError`.
    """
    try:
        e, stamp, names, starts, counts = _scan_joint_state(raw)
    except struct.error:
        raise MalformedMessageError("truncated message") from None
    f64 = _F64S[e].unpack_from
    index: dict[bytes, int] = {}
    for k, name in enumerate(names):
        index.setdefault(name, k)  # the first place, as joint_index
    out: list[JointValues] = []
    for joint in joints:
        i = index.get(joint)
        if i is None:
            out.append(None)
        elif counts[1] <= i:
            out.append(NO_VELOCITY)
        elif counts[2] <= i:
            out.append(NO_EFFORT)
        else:
            out.append((f64(raw, starts[1] + 4 + 8 * i)[0], f64(raw, starts[2] + 4 + 8 * i)[0]))
    return stamp, out


def parse_vector_stamped(
    raw: bytes | memoryview,
) -> tuple[int, tuple[float, float, float, float, float, float]]:
    """Decode a CDR WrenchStamped or TwistStamped: (stamp [ns], the six doubles in order).

    Raises :class:`MalformedMessageError` for a malformed message.
    """
    try:
        e = _endian(raw)
        sec, nsec, off = _read_header(raw, e)
        off = (off + 7) & ~7
        if off + 48 > len(raw) - 4:
            raise MalformedMessageError("truncated message")
        values: tuple[float, float, float, float, float, float] = _SIX[e].unpack_from(raw, off + 4)
    except struct.error:
        raise MalformedMessageError("truncated message") from None
    return sec * _NS + nsec, values
