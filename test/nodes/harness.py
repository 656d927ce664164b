"""Launch-free test harness for nodes: a private Context, an executor, spin_until.

Modelled on tf2_ros_py's tests. Every harness owns its own rclpy Context, so
tests never see each other's nodes; discovery is kept on this host
(``ROS_AUTOMATIC_DISCOVERY_RANGE=OFF`` is set in ``test/conftest.py``).

Import it in a test under test/nodes/ as ``from harness import RosHarness``
(pytest puts the test's folder on sys.path; test folders have no __init__.py,
so test file names must be unique across the whole test tree).

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        ros.spin_until(lambda: len(got) >= 3)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from types import TracebackType
from typing import Any, cast

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from thrust_estimator.nodes.common import QOS_PUBLISHER, QOS_SUBSCRIBER

__all__ = ["RosHarness"]


class RosHarness:
    """A private rclpy Context with a SingleThreadedExecutor and a helper node."""

    def __init__(self, domain_id: int | None = None) -> None:
        self.context = Context()
        self._domain_id = domain_id
        self._nodes: list[Node] = []
        self.executor: SingleThreadedExecutor
        self.helper_node: Node

    def __enter__(self) -> RosHarness:
        kwargs: dict[str, Any] = {"context": self.context}
        if self._domain_id is not None:
            kwargs["domain_id"] = self._domain_id
        rclpy.init(**kwargs)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.helper_node = self.add(Node("test_helper", context=self.context))
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            self.executor.shutdown()
            for node in self._nodes:
                cast(Any, node).destroy_node()
        finally:
            rclpy.try_shutdown(context=self.context)

    def add(self, node: Node) -> Any:
        """Add ``node`` to the executor and return it (destroyed on exit)."""
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
        """Spin until ``predicate()`` is true; return False on timeout (not a speed check)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        """Spin for a while (to let messages flow)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def collect(self, topic: str, msg_type: Any, *, raw: bool = False) -> list[Any]:
        """Subscribe (BEST_EFFORT) on the helper node; return the list messages land in."""
        got: list[Any] = []
        self.helper_node.create_subscription(msg_type, topic, got.append, QOS_SUBSCRIBER, raw=raw)
        return got

    def publisher(self, topic: str, msg_type: Any) -> Any:
        """A RELIABLE publisher on the helper node."""
        return self.helper_node.create_publisher(msg_type, topic, QOS_PUBLISHER)

    def wait_for_subscribers(self, pub: Any, count: int = 1, timeout: float = 10.0) -> bool:
        """Spin until ``pub`` is matched by ``count`` subscriptions."""
        return self.spin_until(lambda: pub.get_subscription_count() >= count, timeout)
