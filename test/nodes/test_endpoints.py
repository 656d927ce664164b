"""Endpoints that cannot talk to a node's topics: found on the graph, logged once, in diagnostics."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from harness import RosHarness
from rclpy.event_handler import EventHandler
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from thrust_estimator.nodes.endpoints import (
    NO_PUBLISHER_EVENTS,
    NO_SUBSCRIPTION_EVENTS,
    EndpointCheck,
    type_name,
)
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER
from thrust_estimator.testing import next_domain_id
from thrust_estimator.testing.passthrough import PassThroughNode

pytestmark = pytest.mark.ros

LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def test_type_name_is_the_ros_name() -> None:
    assert type_name(JointState) == "sensor_msgs/msg/JointState"
    assert type_name(WrenchStamped) == "geometry_msgs/msg/WrenchStamped"


def _pair() -> tuple[RosHarness, RosHarness]:
    """Two participants on a domain of their own (one participant cannot hold two types of a topic)."""
    domain = next_domain_id()
    return RosHarness(domain, discovery="LOCALHOST"), RosHarness(domain, discovery="LOCALHOST")


def test_wrong_type_and_incompatible_qos_are_found_and_matching_peers_are_not() -> None:
    ours, other = _pair()
    with ours as ros, other:
        node = ros.helper_node
        check = EndpointCheck(node)
        sub = check.watch(
            node.create_subscription(
                JointState,
                "/e/state",
                lambda _m: None,
                QOS_SUBSCRIBER,
                event_callbacks=NO_SUBSCRIPTION_EVENTS,
            )
        )
        check.watch(
            node.create_publisher(WrenchStamped, "/e/out", QOS_PUBLISHER, event_callbacks=NO_PUBLISHER_EVENTS)
        )
        node.create_publisher(JointState, "/e/state", QOS_PUBLISHER)  # fine: same type
        node.create_subscription(WrenchStamped, "/e/out", lambda _m: None, QOS_SUBSCRIBER)  # fine
        assert ros.spin_until(lambda: node.count_publishers("/e/state") == 1)
        assert ros.spin_until(lambda: node.count_subscribers("/e/out") == 1)
        assert check.check() == []
        other.helper_node.create_publisher(String, "/e/state", QOS_PUBLISHER)
        other.helper_node.create_subscription(WrenchStamped, "/e/out", lambda _m: None, LATCHED)
        assert ros.spin_until(lambda: len(check.check()) == 2)
        wrong_type, bad_qos = sorted(check.check())
        assert wrong_type.startswith("publisher")
        assert "on /e/state has type std_msgs/msg/String, not sensor_msgs/msg/JointState" in wrong_type
        assert bad_qos.startswith("subscriber")
        assert "on /e/out has an incompatible QoS" in bad_qos
        assert "Volatile publisher and transient local subscription" in bad_qos
        check.unwatch(sub)
        # the peer's node name may reach the graph between two checks: compare what the line says
        (left,) = check.check()
        assert left.startswith("subscriber")
        assert "on /e/out has an incompatible QoS" in left


def test_the_estimator_reports_a_publisher_of_another_type_on_shaft_state() -> None:
    ours, other = _pair()
    with ours as ros, other:
        ros.add(EstimatorNode(context=ros.context))
        diags = ros.collect("/diagnostics", DiagnosticArray)
        other.publisher("shaft/state", String)

        def warned() -> bool:
            return any(
                s.level == DiagnosticStatus.WARN and "has type std_msgs/msg/String" in s.message
                for arr in diags
                for s in arr.status
            )

        assert ros.spin_until(warned, timeout=5.0)
        status = next(s for arr in diags for s in arr.status if s.level == DiagnosticStatus.WARN)
        values = {kv.key: kv.value for kv in status.values}
        assert "shaft/state has type std_msgs/msg/String" in values["endpoints"]


@pytest.mark.parametrize("make", [EstimatorNode, PassThroughNode])
def test_hot_path_nodes_have_only_the_qos_event_handlers_rclpy_gives_every_node(make: type[Node]) -> None:
    # the pass-through is the latency floor of the estimator: both create their topics without handlers
    with RosHarness(next_domain_id()) as ros:
        node = ros.add(make(context=ros.context))
        bare = ros.add(Node("bare", context=ros.context))
        assert _event_handlers(node) == _event_handlers(bare)


def _event_handlers(node: Node) -> list[str]:
    return sorted(str(w.event_type) for w in node.waitables if isinstance(w, EventHandler))
