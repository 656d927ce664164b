"""The QoS profiles of the nodes' topics (INTERFACE.md).

Publishers RELIABLE depth 10, subscribers BEST_EFFORT (depth 5, or the node parameter
``input_depth``: :func:`subscriber_qos`), so every subscriber matches every publisher and a slow
consumer drops old samples instead of queueing them.
"""

from __future__ import annotations

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["QOS_PUBLISHER", "QOS_SUBSCRIBER", "subscriber_qos"]

QOS_PUBLISHER = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
QOS_SUBSCRIBER = QoSProfile(
    depth=5, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST
)


def subscriber_qos(depth: int) -> QoSProfile:
    """BEST_EFFORT, KEEP_LAST ``depth``: the input subscriptions of the estimator and the controller."""
    return QoSProfile(
        depth=int(depth), reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST
    )
