"""Bags that hold unlucky data: two connections on one topic, no messages, malformed samples (tests)."""

from __future__ import annotations

from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from thrust_estimator.bag import BagWriter, serialize_joint_state
from thrust_estimator.bag.metadata import JOINT_STATE, typestore

__all__ = [
    "retype_metadata",
    "write_empty_bag",
    "write_joint_bag",
    "write_two_source_bag",
    "write_two_type_bag",
]

_NS = 1_000_000_000


def _qos(depth: int) -> Qos:
    zero = QosTime(sec=0, nsec=0)
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=depth,
        reliability=QosReliability.BEST_EFFORT,
        durability=QosDurability.VOLATILE,
        deadline=zero,
        lifespan=zero,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=zero,
        avoid_ros_namespace_conventions=False,
    )


def write_two_source_bag(path: Path, n: int = 200, rate_hz: float = 200.0) -> Path:
    """``/shaft/state`` from two drives (two connections of one type: other QoS depth), interleaved."""
    from rosbags.rosbag2 import Writer

    ts = typestore()
    writer = Writer(path, version=9)
    writer.open()
    try:
        a = writer.add_connection("/shaft/state", JOINT_STATE, typestore=ts, offered_qos_profiles=[_qos(10)])
        b = writer.add_connection("/shaft/state", JOINT_STATE, typestore=ts, offered_qos_profiles=[_qos(5)])
        for i in range(n):
            t = int(1 * _NS + i * _NS / rate_hz)
            writer.write(a, t, serialize_joint_state(t, 10.0, 20.0))
            writer.write(b, t + 1000, serialize_joint_state(t + 1000, -10.0, -20.0))
    finally:
        writer.close()
    return path


def write_joint_bag(
    path: Path, n: int = 100, *, name: str = "propeller_shaft", rate_hz: float = 200.0
) -> Path:
    """``/shaft/state`` samples of the joint ``name`` (a bag whose samples miss the default joint)."""
    with BagWriter(path) as bag:
        for i in range(n):
            t = int(1 * _NS + i * _NS / rate_hz)
            bag.write_raw("/shaft/state", JOINT_STATE, t, serialize_joint_state(t, 10.0, 20.0, name=name))
    return path


def write_empty_bag(path: Path) -> Path:
    """A bag with the ``/shaft/state`` connection and no message."""
    with BagWriter(path) as bag:
        bag.declare("/shaft/state", JOINT_STATE)
    return path


def write_two_type_bag(path: Path, n: int = 20) -> Path:
    """``/shaft/state`` recorded with two types (JointState and TwistStamped connections)."""
    from rosbags.rosbag2 import Writer

    from thrust_estimator.bag import pack_twist_stamped
    from thrust_estimator.bag.metadata import TWIST_STAMPED

    ts = typestore()
    writer = Writer(path, version=9)
    writer.open()
    try:
        a = writer.add_connection("/shaft/state", JOINT_STATE, typestore=ts)
        b = writer.add_connection("/shaft/state", TWIST_STAMPED, typestore=ts)
        for i in range(n):
            t = _NS + i * 5_000_000
            writer.write(a, t, serialize_joint_state(t, 10.0, 20.0))
            writer.write(b, t + 1, pack_twist_stamped(t + 1, 1.0))
    finally:
        writer.close()
    return path


def retype_metadata(bag: Path, topic: str, msgtype: str) -> Path:
    """Change the type ``metadata.yaml`` lists for ``topic`` (its data keeps the recorded type)."""
    meta = bag / "metadata.yaml"
    lines = meta.read_text().splitlines()
    out, in_topic = [], False
    for line in lines:
        if line.strip().startswith("name:"):
            in_topic = line.split(":", 1)[1].strip() == topic
        if in_topic and line.strip().startswith("type:"):
            line = line.split("type:")[0] + f"type: {msgtype}"
        out.append(line)
    meta.write_text("\n".join(out) + "\n")
    return bag
