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


def _real_stream(seed: int) -> list[tuple[int, float, float]]:
    """(stamp [ns], omega, Q_m) at 200 Hz with +-50 us jitter, a duplicate, an out-of-order stamp,
    an omega glitch (x5), a NaN, a negative stamp, a 10 s jump back and a 1 s gap; seeded."""
    import random

    rng = random.Random(seed)
    t0 = 1_700_000_000 * SEC
    out: list[tuple[int, float, float]] = []
    for k in range(400):
        stamp = t0 + k * 5_000_000 + rng.randint(-50_000, 50_000)
        if k >= 300:
            stamp += SEC  # a gap
        if 250 <= k < 300:
            stamp -= 10 * SEC  # the stamps jump back
        omega = 30.0 + 2.0 * math.sin(k / 40.0) + rng.gauss(0.0, 0.02)
        out.append((stamp, omega, 0.8 + 0.05 * math.sin(k / 40.0) + rng.gauss(0.0, 0.005)))
    out[60] = (out[59][0], *out[60][1:])  # a duplicate stamp
    out[90] = (out[89][0] - 1_000, *out[90][1:])  # 1 us back: out of order
    out[120] = (out[120][0], 5.0 * out[120][1], out[120][2])  # a glitch of omega
    out[150] = (out[150][0], math.nan, out[150][2])  # not finite
    out[170] = (-5_000_000, *out[170][1:])  # a negative stamp
    return out


def test_the_node_and_replay_give_the_same_estimates_and_counters(tmp_path: Any) -> None:
    """One per-sample path (core.pipeline): the same real-looking samples, one at a time into the
    node and as a bag into replay, give identical estimates (bit for bit) and counters."""
    from thrust_estimator.bag import BagWriter, iter_estimates
    from thrust_estimator.bag.codec import serialize_joint_state
    from thrust_estimator.bag.metadata import JOINT_STATE
    from thrust_estimator.config.factory import load_estimator_params
    from thrust_estimator.runs.replay import replay_bag

    samples = _real_stream(seed=20)
    bag = tmp_path / "in"
    with BagWriter(bag) as writer:  # logged as received: in the order published, every 5 ms
        for k, (stamp, omega, qm) in enumerate(samples):
            body = serialize_joint_state(stamp, omega, qm)
            writer.write_raw("/shaft/state", JOINT_STATE, 1_700_000_100 * SEC + k * 5_000_000, body)
    replayed: list[tuple[int, float, float]] = []  # in the order replay computed them
    res = replay_bag(
        bag,
        load_estimator_params(None),
        tmp_path / "out",
        on_estimate=lambda stamp, est: replayed.append((stamp, est.thrust, est.torque)),
    )
    written = [(s, t, q) for _log, s, t, q in iter_estimates(tmp_path / "out")]
    assert sorted(written) == sorted(replayed)

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        (sub,) = [s for s in ros.helper_node.subscriptions if s.topic_name == "/thrust/estimate"]
        assert ros.spin_until(lambda: sub.get_publisher_count() >= 1)

        def taken(n: int) -> bool:
            """The node took n samples and the collector every estimate of them."""
            values = node.diagnostic_values()
            return bool(values["samples"] == n and values["estimates"] == len(got))

        for i, (stamp, omega, qm) in enumerate(samples):
            pub.publish(_state(stamp, omega, qm))
            assert ros.spin_until(lambda n=i + 1: taken(n)), i  # type: ignore[misc]
        values = node.diagnostic_values()
    live = [(_stamp(m), m.wrench.force.x, m.wrench.torque.x) for m in got]
    assert len(live) == len(replayed)
    assert [i for i, (a, b) in enumerate(zip(live, replayed, strict=True)) if a != b] == []
    assert res.rejected == {
        "nonfinite": 1,
        "duplicate": 1,
        "out_of_order": 1,
        "spike_omega": 1,
        "negative_stamp": 1,
    }
    assert res.reinitialised == {"gap": 1, "time_backwards": 1}
    node_rejected = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("rejected.") and v}
    node_reinit = {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("reinitialised.") and v}
    assert node_rejected == res.rejected
    assert node_reinit == res.reinitialised
