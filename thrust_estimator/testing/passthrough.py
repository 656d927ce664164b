"""A pass-through node: JointState in, WrenchStamped out with the same stamp, no math.

The floor that rclpy sets on a machine for the estimator node's latency
(``benchmarks/bench_latency.py``): it subscribes ``shaft/state`` as the estimator does
(serialized, BEST_EFFORT depth 5, no QoS-event handlers), takes the header stamp out of the CDR bytes and
publishes, serialized, one ``thrust/estimate`` per message (RELIABLE depth 10), or with
``joint_names`` one ``<joint>/thrust/estimate`` per joint, each with that stamp and zero
force. Run it as ``python -m thrust_estimator.testing.passthrough --ros-args ...``.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from thrust_estimator.bag.codec import pack_wrench_stamped
from thrust_estimator.nodes.endpoints import NO_PUBLISHER_EVENTS, NO_SUBSCRIPTION_EVENTS
from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER
from thrust_estimator.nodes.run import run_node

__all__ = ["NODE_NAME", "PassThroughNode", "main"]

NODE_NAME = "pass_through"
_STAMP = struct.Struct("<iI")  # header.stamp after the 4-byte CDR encapsulation (little endian)


class PassThroughNode(Node):
    """``shaft/state`` -> ``thrust/estimate`` (or one per joint of ``joint_names``), stamp kept."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        joints = list(self.declare_parameter("joint_names", [""]).value or [""])
        topics = [f"{j}/thrust/estimate" if j else "thrust/estimate" for j in joints]
        self._pubs = [
            self.create_publisher(WrenchStamped, t, QOS_PUBLISHER, event_callbacks=NO_PUBLISHER_EVENTS)
            for t in topics
        ]
        self.create_subscription(
            JointState,
            "shaft/state",
            self._on_state,
            QOS_SUBSCRIBER,
            raw=True,
            event_callbacks=NO_SUBSCRIPTION_EVENTS,
        )

    def _on_state(self, raw: bytes) -> None:
        sec, nsec = _STAMP.unpack_from(raw, 4)
        out = pack_wrench_stamped(sec * 1_000_000_000 + nsec, 0.0, 0.0)
        for pub in self._pubs:
            pub.publish(out)


def main(args: Sequence[str] | None = None) -> int:
    """Spin the pass-through node until Ctrl-C."""
    return run_node(PassThroughNode, args)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
