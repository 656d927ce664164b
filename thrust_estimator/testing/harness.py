"""A private rclpy Context with one executor and a helper node: spin, wait, collect, publish.

Modelled on tf2_ros_py's tests: the test spins the executor itself
(:meth:`RosHarness.spin_until`) until a condition holds, so no thread races
the assertions. Every harness owns its own Context: tests never see each
other's nodes. A timeout is measured on a clock of the graph when one is given
(the helper node's clock follows ``/clock`` under ``use_sim_time``), and on the
wall clock only as a hard outer bound.

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        ros.spin_until(lambda: len(got) >= 3)
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from types import TracebackType
from typing import Any, cast

import rclpy
from rclpy.clock import Clock
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.core.timestamps import seconds
from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER
from thrust_estimator.nodes.stamps import ns_to_stamp, stamp_to_ns
from thrust_estimator.testing.env import DISCOVERY_ENV

__all__ = ["DEFAULT_WALL_BOUND_S", "RosHarness", "joint_state_msg", "stamp_seconds"]

DEFAULT_WALL_BOUND_S = 120.0
"""Hard wall-clock bound of a wait measured on a (simulated) clock, unless given."""


def stamp_seconds(msg: Any) -> float:
    """``msg.header.stamp`` in seconds."""
    return seconds(stamp_to_ns(msg.header.stamp))


def joint_state_msg(stamp_ns: int, joints: Mapping[str, tuple[float, float]]) -> JointState:
    """A JointState of several joints: ``{name: (velocity [rad/s], effort [N m])}``, no position."""
    msg = JointState()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.name = list(joints)
    msg.velocity = [float(v) for v, _ in joints.values()]
    msg.effort = [float(e) for _, e in joints.values()]
    return msg


class RosHarness:
    """A private rclpy Context with a SingleThreadedExecutor and a helper node ``test_helper``.

    ``domain_id`` goes to ``rclpy.init``; ``discovery`` sets ROS_AUTOMATIC_DISCOVERY_RANGE
    while the Context starts (``OFF``: this process only; ``LOCALHOST`` to talk to node
    processes on this host; ``None`` leaves the environment alone). ``use_sim_time``
    makes the helper node's clock follow ``/clock``.
    """

    def __init__(
        self,
        domain_id: int | None = None,
        *,
        discovery: str | None = "OFF",
        use_sim_time: bool = False,
    ) -> None:
        self.context = Context()
        self._domain_id = domain_id
        self._discovery = discovery
        self._use_sim_time = use_sim_time
        self._nodes: list[Node] = []
        self._publishers: dict[tuple[str, Any], Any] = {}
        self.executor: SingleThreadedExecutor
        self.helper_node: Node

    # -- lifetime ------------------------------------------------------------------------------
    def __enter__(self) -> RosHarness:
        kwargs: dict[str, Any] = {"context": self.context}
        if self._domain_id is not None:
            kwargs["domain_id"] = self._domain_id
        saved = os.environ.get(DISCOVERY_ENV)
        if self._discovery is not None:
            os.environ[DISCOVERY_ENV] = self._discovery  # read by rcl when the Context starts
        try:
            rclpy.init(**kwargs)
        finally:
            if self._discovery is not None:
                if saved is None:
                    os.environ.pop(DISCOVERY_ENV, None)
                else:
                    os.environ[DISCOVERY_ENV] = saved
        self.executor = SingleThreadedExecutor(context=self.context)
        overrides = [cast(Any, Parameter)("use_sim_time", value=True)] if self._use_sim_time else []
        self.helper_node = self.add(Node("test_helper", context=self.context, parameter_overrides=overrides))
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

    def remove(self, node: Node) -> None:
        """Take ``node`` out of the executor and destroy it now."""
        if node in self._nodes:
            self._nodes.remove(node)
            self.executor.remove_node(node)
            cast(Any, node).destroy_node()

    @property
    def clock(self) -> Clock:
        """The helper node's clock (``/clock`` under ``use_sim_time``, else the system clock)."""
        return self.helper_node.get_clock()

    # -- spinning ------------------------------------------------------------------------------
    def spin_until(
        self,
        predicate: Callable[[], bool],
        timeout: float = 10.0,
        *,
        clock: Clock | None = None,
        wall_timeout: float | None = None,
    ) -> bool:
        """Spin until ``predicate()`` is true; False when the timeout passes first (not a speed check).

        Without ``clock`` the timeout is wall-clock seconds. With ``clock`` (for example
        ``node.get_clock()`` or :attr:`clock` under sim time) it is seconds of that clock,
        counted from its first non-zero reading (a sim clock reads 0 until ``/clock``
        arrives), and ``wall_timeout`` (default :data:`DEFAULT_WALL_BOUND_S`) bounds the
        wait in wall-clock seconds however slow or paused that clock is.
        """
        wall_bound = timeout if clock is None else (wall_timeout or DEFAULT_WALL_BOUND_S)
        wall_deadline = time.monotonic() + wall_bound
        start_ns: int | None = None
        while time.monotonic() < wall_deadline:
            if predicate():
                return True
            if clock is not None:
                now_ns = int(clock.now().nanoseconds)
                if start_ns is None and now_ns > 0:
                    start_ns = now_ns
                if start_ns is not None and now_ns - start_ns >= timeout * 1e9:
                    break
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def spin_for(self, seconds: float, *, clock: Clock | None = None) -> None:
        """Spin for ``seconds`` (of ``clock`` when given, bounded as in :meth:`spin_until`)."""
        self.spin_until(lambda: False, seconds, clock=clock)

    # -- services ------------------------------------------------------------------------------
    def call(self, service: str, srv_type: Any, request: Any, timeout: float = 10.0) -> Any:
        """Call ``service`` from the helper node and spin until the response; None after ``timeout`` s."""
        client = self.helper_node.create_client(srv_type, service)
        try:
            if not self.spin_until(client.service_is_ready, timeout):
                return None
            future = client.call_async(request)
            if not self.spin_until(future.done, timeout):
                return None
            return cast(Any, future).result()
        finally:
            self.helper_node.destroy_client(client)

    # -- topics --------------------------------------------------------------------------------
    def collect(self, topic: str, msg_type: Any, *, raw: bool = False) -> list[Any]:
        """Subscribe (BEST_EFFORT) on the helper node; return the list the messages land in."""
        got: list[Any] = []
        self.helper_node.create_subscription(msg_type, topic, got.append, QOS_SUBSCRIBER, raw=raw)
        return got

    def collect_until(
        self,
        topic: str,
        msg_type: Any,
        *,
        count: int | None = None,
        until: Callable[[list[Any]], bool] | None = None,
        timeout: float = 10.0,
        clock: Clock | None = None,
        wall_timeout: float | None = None,
    ) -> list[Any]:
        """Collect ``topic`` until ``count`` messages, ``until(messages)`` or the timeout; return them.

        With neither ``count`` nor ``until`` it collects for the whole ``timeout`` (a duration,
        on ``clock`` when given).
        """
        got = self.collect(topic, msg_type)

        def done() -> bool:
            if count is not None and len(got) >= count:
                return True
            return until is not None and until(got)

        self.spin_until(done, timeout, clock=clock, wall_timeout=wall_timeout)
        return got

    def wait_for_topic(
        self,
        topic: str,
        msg_type: Any = None,
        *,
        publishers: int = 1,
        timeout: float = 10.0,
    ) -> bool:
        """Spin until ``topic`` has ``publishers`` publishers (and, given ``msg_type``, a first message)."""
        got: list[Any] = [] if msg_type is None else self.collect(topic, msg_type)

        def ready() -> bool:
            if self.helper_node.count_publishers(topic) < publishers:
                return False
            return msg_type is None or bool(got)

        return self.spin_until(ready, timeout)

    def publisher(self, topic: str, msg_type: Any) -> Any:
        """A RELIABLE publisher on the helper node (one per topic and type)."""
        key = (topic, msg_type)
        if key not in self._publishers:
            self._publishers[key] = self.helper_node.create_publisher(msg_type, topic, QOS_PUBLISHER)
        return self._publishers[key]

    def wait_for_subscribers(self, pub: Any, count: int = 1, timeout: float = 10.0) -> bool:
        """Spin until ``pub`` is matched by ``count`` subscriptions."""
        return self.spin_until(lambda: pub.get_subscription_count() >= count, timeout)

    def publish_setpoint(self, value: float, topic: str = "thrust/setpoint") -> None:
        """Publish a thrust set-point T_d [N] (std_msgs/Float64)."""
        if not math.isfinite(value):
            raise ValueError(f"set-point {value!r}: must be finite")
        self.publisher(topic, Float64).publish(Float64(data=float(value)))

    def publish_joint_state(
        self,
        stamp_ns: int,
        joints: Mapping[str, tuple[float, float]],
        topic: str = "shaft/state",
    ) -> JointState:
        """Publish a JointState of ``{name: (velocity, effort)}`` stamped ``stamp_ns``; return it."""
        msg = joint_state_msg(stamp_ns, joints)
        self.publisher(topic, JointState).publish(msg)
        return msg

    def topic_names(self) -> Sequence[str]:
        """The topics this Context sees now."""
        return [name for name, _ in self.helper_node.get_topic_names_and_types()]
