"""Node thrust_estimator in a private Context: estimates per sample, parameter refusal, diagnostics."""

from __future__ import annotations

import math
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, WrenchStamped
from harness import RosHarness
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from thrust_estimator.nodes.estimator import EstimatorNode

pytestmark = pytest.mark.ros

SEC = 1_000_000_000


def _state(
    stamp_ns: int,
    omega: float,
    torque: float,
    names: tuple[str, ...] = ("propeller_shaft",),
    effort: bool = True,
) -> Any:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, SEC)
    msg.name = list(names)
    msg.velocity = [omega] * max(len(names), 1)
    msg.effort = [torque] * max(len(names), 1) if effort else []
    return msg


def _stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * SEC + int(msg.header.stamp.nanosec)


def _publish_run(
    ros: RosHarness, pub: Any, got: list[Any], start_ns: int, n: int, omega: float = 30.0
) -> list[int]:
    """Publish n samples at 200 Hz (by stamp), one at a time, waiting for each estimate."""
    stamps = []
    for i in range(n):
        stamp = start_ns + i * 5_000_000
        before = len(got)
        pub.publish(_state(stamp, omega, 2.2))  # about friction + K_Q(0) load at 30 rad/s (D = 0.25 m)
        assert ros.spin_until(lambda b=before: len(got) > b, timeout=5.0)
        stamps.append(stamp)
    return stamps


def test_estimates_carry_the_input_stamps_and_a_bad_parameter_is_refused() -> None:
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        inflow = ros.collect("inflow/estimate", TwistStamped)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        assert ros.spin_until(lambda: node.count_publishers("thrust/estimate") == 1)
        assert ros.spin_until(lambda: node.count_subscribers("thrust/estimate") >= 1)
        assert ros.spin_until(lambda: node.count_subscribers("inflow/estimate") >= 1)
        # inflow/estimate is published once a mark of the node (every 0.1 s) saw its subscriber
        assert ros.spin_until(lambda: all(ch.inflow_wanted for ch in node._channels))
        stamps = _publish_run(ros, pub, got, 1_700_000_000 * SEC, 20)
        assert [_stamp(m) for m in got] == stamps
        assert all(math.isfinite(m.wrench.force.x) and m.wrench.force.x > 0 for m in got)
        assert ros.spin_until(lambda: len(inflow) >= 20)
        assert [_stamp(m) for m in inflow] == stamps

        before = node.params
        for bad, fragment in (
            ([Parameter("propeller.diameter", value=-1.0)], "propeller.diameter"),
            ([Parameter("propeller.forward.j", value=[0.0, 0.5, 0.4] + [1.0] * 50)], "propeller.forward.j"),
            ([Parameter("observer.l1", value="three")], "observer.l1"),
        ):
            result = node.set_parameters(bad)[0]
            assert not result.successful
            assert fragment in result.reason
            assert node.params is before
        assert node.get_parameter("propeller.diameter").value == pytest.approx(0.25)
        # an int where a float is wanted is accepted (YAML `7`), and the node keeps estimating
        assert node.set_parameters([Parameter("observer.tau1", value=7)])[0].successful
        assert node.params.observer.tau1 == pytest.approx(7.0)
        more = _publish_run(ros, pub, got, stamps[-1] + 5_000_000, 5)
        assert [_stamp(m) for m in got[-5:]] == more


def test_malformed_and_rejected_samples_are_counted_in_diagnostics() -> None:
    with RosHarness() as ros:
        ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        diags = ros.collect("/diagnostics", DiagnosticArray)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        t0 = 50 * SEC
        _publish_run(ros, pub, got, t0, 3)
        pub.publish(_state(t0 + 20_000_000, 30.0, 0.4, names=("rudder",)))  # another joint: ignored
        pub.publish(_state(t0 + 22_000_000, 30.0, 0.4, names=("propeller_shaft",), effort=False))
        pub.publish(_state(t0 + 25_000_000, math.nan, 0.4))  # non-finite
        pub.publish(_state(t0 + 10_000_000, 30.0, 0.4))  # duplicate stamp of sample 3
        values: dict[str, str] = {}

        def seen() -> bool:
            for arr in diags:
                for status in arr.status:
                    if "thrust estimator" in status.name:
                        values.clear()
                        values.update({kv.key: kv.value for kv in status.values})
            return values.get("rejected.nonfinite") == "1" and values.get("rejected.duplicate") == "1"

        assert ros.spin_until(seen, timeout=5.0)
        assert any(k.startswith("malformed.") and v == "1" for k, v in values.items())
        assert values["other_joints"] == "1", "a message of other joints only is not malformed"
        assert int(values["samples"]) == 6
        assert int(values["estimates"]) == 3
        for key in ("input_rate_hz", "staleness_s", "residual_rad_s", "zone", "gain_check"):
            assert key in values
        assert len(got) == 3


def test_reading_the_diagnostic_values_leaves_the_rate_window_alone() -> None:
    """diagnostic_values() is a reading: a second reading sees the same arrivals in its rate window."""
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        first: dict[str, object] = {}
        for i in range(200):  # until a reading sees arrivals in its window (a diagnostics may restart it)
            _publish_run(ros, pub, got, 80 * SEC + i * 5_000_000, 1)
            first = node.diagnostic_values()
            if float(str(first["input_rate_hz"])) > 0.0:
                break
        second = node.diagnostic_values()  # no spin between: no arrival, no diagnostics published
        assert float(str(first["input_rate_hz"])) > 0.0
        assert second["samples"] == first["samples"]
        assert float(str(second["input_rate_hz"])) > 0.0


def test_ct_baseline_follows_its_parameter() -> None:
    """baseline.enabled = false at start-up (override): no CT; switched on at run time: CT published."""
    with RosHarness() as ros:
        node = ros.add(
            EstimatorNode(
                context=ros.context, parameter_overrides=[Parameter("baseline.enabled", value=False)]
            )
        )
        assert node.params.baseline.enabled is False
        got = ros.collect("thrust/estimate", WrenchStamped)
        ct = ros.collect("thrust/estimate_ct", WrenchStamped)
        pub = ros.publisher("shaft/state", JointState)
        vel = ros.publisher("vessel/velocity", TwistStamped)
        assert ros.wait_for_subscribers(pub)
        assert vel.get_subscription_count() == 0  # no vessel/velocity subscription while off
        assert node.set_parameters([Parameter("baseline.enabled", value=True)])[0].successful
        assert ros.wait_for_subscribers(vel)
        t0 = 7 * SEC
        speed = TwistStamped()
        speed.header.stamp.sec = 7
        speed.twist.linear.x = 0.5
        vel.publish(speed)
        assert ros.spin_until(lambda: node._channels[0].estimator.counters["velocity_accepted"] == 1)
        stamps = _publish_run(ros, pub, got, t0 + 5_000_000, 5)
        assert ros.spin_until(lambda: len(ct) >= 5)
        assert [_stamp(m) for m in ct] == stamps
        assert all(math.isfinite(m.wrench.force.x) and m.wrench.force.x > 0 for m in ct)


@pytest.mark.parametrize(("overrides", "depth"), [([], 20), ([Parameter("input_depth", value=100)], 100)])
def test_input_depth_is_the_parameter(overrides: list[Parameter], depth: int) -> None:
    """The BEST_EFFORT inputs hold input_depth samples (default 20: 100 ms at 200 Hz); read-only."""
    from rclpy.qos import ReliabilityPolicy

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context, parameter_overrides=overrides))
        subs = {s.topic_name: s.qos_profile for s in node.subscriptions}
        assert subs["/shaft/state"].depth == depth
        assert subs["/shaft/state"].reliability == ReliabilityPolicy.BEST_EFFORT
        assert not node.set_parameters([Parameter("input_depth", value=5)])[0].successful
