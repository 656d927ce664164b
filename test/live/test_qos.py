"""Tests of live.qos: rclpy profiles to the bag metadata and back, the recorder's and the player's QoS."""

from __future__ import annotations

from typing import Any

import pytest
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from std_msgs.msg import Float64

from thrust_estimator.core.errors import InputError
from thrust_estimator.live.qos import (
    PLAY_DEPTH,
    RECORD_DEPTH,
    from_bag_qos,
    message_class,
    subscription_qos,
    to_bag_qos,
)

pytestmark = pytest.mark.ros

RELIABLE, BEST_EFFORT = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
LATCHED, VOLATILE = DurabilityPolicy.TRANSIENT_LOCAL, DurabilityPolicy.VOLATILE
B_REL, B_BE = QosReliability.RELIABLE, QosReliability.BEST_EFFORT  # the same in the bag's terms
B_TL, B_VOL = QosDurability.TRANSIENT_LOCAL, QosDurability.VOLATILE


def _profile(reliability: Any = RELIABLE, durability: Any = VOLATILE, depth: int = 10) -> QoSProfile:
    return QoSProfile(  # type: ignore[no-untyped-call]
        history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=reliability, durability=durability
    )


def _bag(reliability: QosReliability, durability: QosDurability, depth: int) -> Qos:
    zero = QosTime(sec=0, nsec=0)
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=depth,
        reliability=reliability,
        durability=durability,
        deadline=zero,
        lifespan=zero,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=zero,
        avoid_ros_namespace_conventions=False,
    )


def test_message_class_imports_the_rclpy_type_of_a_bag_type_name() -> None:
    assert message_class("std_msgs/msg/Float64") is Float64
    from sensor_msgs.msg import JointState

    assert message_class("sensor_msgs/msg/JointState") is JointState


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("std_msgs/Float64", "expected 'package/msg/Name'"),
        ("std_msgs/srv/Float64", "expected 'package/msg/Name'"),
        ("std_msgs/msg/NoSuchType", "is not installed here (no Python module std_msgs.msg)"),
        ("no_such_pkg/msg/Thing", "is not installed here (no Python module no_such_pkg.msg)"),
    ],
)
def test_message_class_refuses_a_malformed_or_unknown_type_in_one_line(name: str, words: str) -> None:
    with pytest.raises(InputError) as err:
        message_class(name)
    text = str(err.value)
    assert text.startswith(f"message type {name!r}")
    assert text.endswith(words)
    assert "\n" not in text


def test_to_bag_qos_keeps_every_policy_and_duration() -> None:
    profile = QoSProfile(  # type: ignore[no-untyped-call]
        history=HistoryPolicy.KEEP_ALL,
        depth=7,
        reliability=BEST_EFFORT,
        durability=LATCHED,
        deadline=Duration(seconds=1, nanoseconds=500_000_000),
        lifespan=Duration(seconds=3),
        liveliness=LivelinessPolicy.MANUAL_BY_TOPIC,
        liveliness_lease_duration=Duration(nanoseconds=250_000_000),
        avoid_ros_namespace_conventions=True,
    )
    qos = to_bag_qos(profile)
    assert qos.history == QosHistory.KEEP_ALL
    assert qos.depth == 7
    assert qos.reliability == QosReliability.BEST_EFFORT
    assert qos.durability == QosDurability.TRANSIENT_LOCAL
    assert qos.deadline == QosTime(sec=1, nsec=500_000_000)
    assert qos.lifespan == QosTime(sec=3, nsec=0)
    assert qos.liveliness == QosLiveliness.MANUAL_BY_TOPIC
    assert qos.liveliness_lease_duration == QosTime(sec=0, nsec=250_000_000)
    assert qos.avoid_ros_namespace_conventions is True


def test_a_recorded_profile_is_played_back_as_offered() -> None:
    played = from_bag_qos([to_bag_qos(_profile(RELIABLE, LATCHED, depth=200))])
    assert (played.reliability, played.durability, played.depth) == (RELIABLE, LATCHED, 200)
    assert played.history == HistoryPolicy.KEEP_LAST


@pytest.mark.parametrize(
    ("recorded", "reliability", "durability"),
    [
        ([], RELIABLE, VOLATILE),  # nothing recorded: reliable, volatile
        ([(B_REL, B_VOL)] * 2, RELIABLE, VOLATILE),
        ([(B_REL, B_VOL), (B_BE, B_VOL)], BEST_EFFORT, VOLATILE),
        ([(B_REL, B_TL)] * 2, RELIABLE, LATCHED),
        ([(B_REL, B_TL), (B_REL, B_VOL)], RELIABLE, VOLATILE),
    ],
)  # fmt: skip
def test_the_player_offers_what_every_recorded_publisher_offered(
    recorded: list[tuple[QosReliability, QosDurability]], reliability: Any, durability: Any
) -> None:
    played = from_bag_qos([_bag(r, d, 10) for r, d in recorded])
    assert (played.reliability, played.durability) == (reliability, durability)


def test_the_player_queue_is_at_least_play_depth_and_reads_plain_integers() -> None:
    assert from_bag_qos([]).depth == PLAY_DEPTH
    assert from_bag_qos([_bag(QosReliability.RELIABLE, QosDurability.VOLATILE, 5)]).depth == PLAY_DEPTH
    deep = [_bag(QosReliability.RELIABLE, QosDurability.VOLATILE, d) for d in (5, PLAY_DEPTH + 50)]
    assert from_bag_qos(deep).depth == PLAY_DEPTH + 50
    plain = _bag(QosReliability.RELIABLE, QosDurability.VOLATILE, 1)._replace(reliability=2, durability=1)
    played = from_bag_qos([plain])  # a profile read back from YAML may carry plain numbers
    assert (played.reliability, played.durability) == (BEST_EFFORT, LATCHED)


@pytest.mark.parametrize(
    ("offered", "reliability", "durability"),
    [
        ([], BEST_EFFORT, VOLATILE),  # matches any publisher that appears later
        ([_profile(RELIABLE)], RELIABLE, VOLATILE),
        ([_profile(RELIABLE), _profile(BEST_EFFORT)], BEST_EFFORT, VOLATILE),
        ([_profile(RELIABLE, LATCHED), _profile(BEST_EFFORT, LATCHED)], BEST_EFFORT, LATCHED),
        ([_profile(RELIABLE, LATCHED), _profile(RELIABLE, VOLATILE)], RELIABLE, VOLATILE),
    ],
)
def test_the_recorder_subscribes_so_that_every_publisher_matches(
    offered: list[QoSProfile], reliability: Any, durability: Any
) -> None:
    qos = subscription_qos(offered)
    assert (qos.reliability, qos.durability) == (reliability, durability)
    assert qos.history == HistoryPolicy.KEEP_LAST
    assert qos.depth == RECORD_DEPTH
