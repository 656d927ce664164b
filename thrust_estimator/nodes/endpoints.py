"""Endpoints that cannot talk to a node's topics, found on the ROS graph at the diagnostics rate.

rclpy's default QoS-event handlers (incompatible QoS, incompatible type) add two waitables per
publisher and subscription to the executor's wait set, and rclpy rebuilds that set for every
message: on the estimator's 1 kHz path that costs more than the estimate itself
(docs/benchmarks.md).  A node whose hot topics are created with :data:`NO_PUBLISHER_EVENTS` /
:data:`NO_SUBSCRIPTION_EVENTS` watches them here instead: :meth:`EndpointCheck.check`, called
once per diagnostics period, lists the graph's endpoints on each watched topic whose type
differs or whose QoS cannot match, logs each new one once (as rclpy's handlers would) and
returns the lines for the node's diagnostics.
"""

from __future__ import annotations

from typing import Any

from rclpy.duration import Duration, Infinite
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSCompatibility, QoSProfile, qos_check_compatible

__all__ = ["NO_PUBLISHER_EVENTS", "NO_SUBSCRIPTION_EVENTS", "EndpointCheck", "publisher_names", "type_name"]

NO_PUBLISHER_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)
"""``event_callbacks`` of a publisher with no QoS-event waitables (watch it with EndpointCheck)."""
NO_SUBSCRIPTION_EVENTS = SubscriptionEventCallbacks(use_default_callbacks=False)
"""``event_callbacks`` of a subscription with no QoS-event waitables (watch it with EndpointCheck)."""


def _as_declared(qos: QoSProfile) -> QoSProfile:
    """A profile as the graph reports it, with its infinite durations as a node declares them (0)."""
    out = QoSProfile(**{k.lstrip("_"): getattr(qos, k) for k in qos.__slots__})
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        if getattr(out, key) == Infinite:
            setattr(out, key, Duration())
    return out


def type_name(msg_type: Any) -> str:
    """The ROS name of a message class, e.g. ``sensor_msgs/msg/JointState``."""
    package = msg_type.__module__.split(".")[0]
    return f"{package}/msg/{msg_type.__name__}"


def publisher_names(node: Node, topic: str) -> list[str]:
    """The full names of the nodes publishing on ``topic`` (one entry per publisher), from the graph."""
    infos = node.get_publishers_info_by_topic(topic)
    return [f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos]


class EndpointCheck:
    """The publishers and subscriptions of one node whose peers are checked on the graph."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._watched: list[Any] = []  # the node's Publisher and Subscription objects
        self._reported: set[tuple[str, bytes]] = set()

    def watch(self, endpoint: Any) -> Any:
        """Watch a publisher or subscription of the node (returned unchanged)."""
        self._watched.append(endpoint)
        return endpoint

    def unwatch(self, endpoint: Any) -> None:
        """Stop watching ``endpoint`` (before it is destroyed)."""
        self._watched = [w for w in self._watched if w is not endpoint]

    def check(self) -> list[str]:
        """One line per endpoint of the graph that cannot talk to a watched topic (new ones logged)."""
        node = self._node
        problems: list[str] = []
        for endpoint in self._watched:
            topic, ours, qos = endpoint.topic_name, type_name(endpoint.msg_type), endpoint.qos_profile
            is_publisher = hasattr(endpoint, "publish")
            peers = (
                node.get_subscriptions_info_by_topic(topic)
                if is_publisher
                else node.get_publishers_info_by_topic(topic)
            )
            for peer in peers:
                role = "subscriber" if is_publisher else "publisher"
                if not peer.node_name.startswith("_NODE_NAME_UNKNOWN"):  # not yet told by its participant
                    role += f" {peer.node_namespace.rstrip('/')}/{peer.node_name}"
                if peer.topic_type != ours:
                    line = f"{role} on {topic} has type {peer.topic_type}, not {ours}"
                else:
                    theirs = _as_declared(peer.qos_profile)
                    pub_qos, sub_qos = (qos, theirs) if is_publisher else (theirs, qos)
                    compatible, reason = qos_check_compatible(pub_qos, sub_qos)
                    if compatible != QoSCompatibility.ERROR:
                        continue
                    line = f"{role} on {topic} has an incompatible QoS: {reason.strip().rstrip(';')}"
                problems.append(line)
                key = (topic, bytes(peer.endpoint_gid))
                if key not in self._reported:  # once per endpoint, whether or not its name is known yet
                    self._reported.add(key)
                    node.get_logger().warning(line)
        return problems
