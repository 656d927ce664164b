"""Tests of live.session: a node in a Context of its own (or the caller's), spun by one executor."""

from __future__ import annotations

import signal
import time

import pytest
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64

from thrust_estimator.live.session import Session
from thrust_estimator.testing import next_domain_id

pytestmark = pytest.mark.ros


def test_an_own_context_is_started_with_the_ros_args_and_shut_down_at_the_end() -> None:
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    args = ["-r", "__ns:=/sess", "-p", "use_sim_time:=true"]
    with Session("te_session", ros_args=args) as s:
        assert s.context.ok()
        assert s.node.get_name() == "te_session"
        assert s.node.get_namespace() == "/sess"
        assert s.node.get_parameter("use_sim_time").value is True
        assert {sig: signal.getsignal(sig) for sig in handlers} == handlers, "no rclpy signal handlers"
        services = [name for name, _ in s.node.get_service_names_and_types()]
        assert not [name for name in services if name.endswith("_parameters")], "no parameter services"
        ctx = s.context
    assert not ctx.ok()


def test_an_own_context_is_shut_down_when_the_block_raises() -> None:
    session = Session("te_session_err")

    def fail_inside() -> None:
        with session:
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        fail_inside()
    assert not session.context.ok()


def test_a_given_context_is_used_as_it_is_and_outlives_the_session() -> None:
    ctx = Context()
    rclpy.init(context=ctx, domain_id=next_domain_id())
    try:
        helper = Node("te_helper", context=ctx)
        got: list[float] = []
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)  # type: ignore[no-untyped-call]
        with Session("te_session_given", ctx) as s:
            assert s.context is ctx
            s.node.create_subscription(Float64, "/te/value", lambda m: got.append(m.data), qos)
            pub = helper.create_publisher(Float64, "/te/value", qos)
            deadline = time.monotonic() + 30.0  # a bound in seconds (only a fault reaches it), not in spins
            while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
                s.executor.spin_once(timeout_sec=0.01)  # until matched, spinning the session's executor
            assert pub.get_subscription_count() == 1
            pub.publish(Float64(data=2.5))
            while not got and time.monotonic() < deadline:
                s.executor.spin_once(timeout_sec=0.01)
            assert got == [2.5], "the session's executor spins the session's node"
        assert ctx.ok(), "a given Context is not shut down"
        assert "te_session_given" not in helper.get_node_names(), "the session's node is destroyed"
        helper.destroy_node()  # type: ignore[no-untyped-call]
    finally:
        rclpy.try_shutdown(context=ctx)
