"""QoS profiles between rclpy and the rosbag2 metadata (``offered_qos_profiles``, as ``ros2 bag`` has them).

:func:`to_bag_qos` turns a publisher's offered :class:`rclpy.qos.QoSProfile` into the ``rosbags``
``Qos`` tuple the writer dumps as YAML; :func:`from_bag_qos` turns the recorded profiles back into
the profile a player offers; :func:`subscription_qos` is the profile a recorder subscribes with
(matches every offered profile, keeps a deep queue so that nothing is dropped at 200 Hz).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Final

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)

__all__ = ["PLAY_DEPTH", "RECORD_DEPTH", "from_bag_qos", "message_class", "subscription_qos", "to_bag_qos"]

RECORD_DEPTH: Final = 1000
"""Queue depth of the recorder's subscriptions (5 s at 200 Hz)."""

PLAY_DEPTH: Final = 100
"""Least queue depth of the player's publishers."""

_NS: Final = 1_000_000_000


def message_class(msgtype: str) -> Any:
    """The rclpy message class of ``"pkg/msg/Name"``; InputError when its package is not installed."""
    import importlib

    from thrust_estimator.core.errors import InputError

    parts = msgtype.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise InputError(f"message type {msgtype!r}: expected 'package/msg/Name'")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError):
        raise InputError(
            f"message type {msgtype!r} is not installed here (no Python module {parts[0]}.msg)"
        ) from None


def _value(policy: Any) -> int:
    """The rmw number of a rosbags QoS enum member (or of a plain int)."""
    return int(getattr(policy, "value", policy))


def _qos_time(duration: Duration) -> Any:
    from rosbags.interfaces import QosTime

    sec, nsec = divmod(int(duration.nanoseconds), _NS)
    return QosTime(sec=sec, nsec=nsec)


def to_bag_qos(profile: QoSProfile) -> Any:
    """The ``rosbags.interfaces.Qos`` of an rclpy profile (the enums share the rmw values)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability

    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def from_bag_qos(profiles: Sequence[Any]) -> QoSProfile:
    """The profile a player offers for a topic recorded with ``profiles`` (rosbags ``Qos`` tuples).

    Reliable and transient-local only when every recorded publisher offered them (as ``ros2 bag
    play`` adapts); KEEP_LAST with at least :data:`PLAY_DEPTH`.  No profiles: RELIABLE, VOLATILE.
    """
    reliable = all(_value(p.reliability) == int(ReliabilityPolicy.RELIABLE) for p in profiles)
    latched = bool(profiles) and all(
        _value(p.durability) == int(DurabilityPolicy.TRANSIENT_LOCAL) for p in profiles
    )
    depth = max([PLAY_DEPTH, *(int(p.depth) for p in profiles)])
    return QoSProfile(  # type: ignore[no-untyped-call]
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        liveliness=LivelinessPolicy.AUTOMATIC,
    )


def subscription_qos(offered: Sequence[QoSProfile]) -> QoSProfile:
    """The recorder's profile: RELIABLE when every publisher offers it, else BEST_EFFORT (matches all)."""
    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(  # type: ignore[no-untyped-call]
        history=HistoryPolicy.KEEP_LAST,
        depth=RECORD_DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )
