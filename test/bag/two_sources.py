"""Bags that hold unlucky data: two connections on one topic, no messages, malformed samples (tests)."""

from __future__ import annotations

from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from thrust_estimator.bag import BagWriter, serialize_joint_state
from thrust_estimator.bag.metadata import JOINT_STATE, typestore

__all__ = ["write_empty_bag", "write_joint_bag", "write_two_source_bag"]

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
