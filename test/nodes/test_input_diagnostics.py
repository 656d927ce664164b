"""The estimator's diagnostics see spike rejections, samples lost in the stamps and two sources mixed."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import JointState

from thrust_estimator.bag.codec import serialize_joint_state
from thrust_estimator.core.estimator import DROP_KEYS
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.nodes.qos import QOS_PUBLISHER
from thrust_estimator.testing.harness import RosHarness

pytestmark = pytest.mark.ros

PERIOD_NS = 5_000_000  # 200 Hz stamps


def _values(status: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def _feed_until(
    ros: RosHarness, diags: list[Any], publish: Callable[[int], None], done: Callable[[Any], bool]
) -> Any:
    """Publish batches of samples (``publish(i)``) until a diagnostics status satisfies ``done``."""
    i = 0
    for _ in range(400):  # a bound: about 20 diagnostics periods
        for _ in range(10):
            publish(i)
            i += 1
        ros.spin_for(0.05)
        for array in diags:
            for status in array.status:
                if done(status):
                    return status
    pytest.fail(f"no such diagnostics; last: {[s.message for a in diags[-2:] for s in a.status]}")


def test_spike_rejections_are_counted_in_the_diagnostics() -> None:
    with RosHarness() as ros:
        ros.add(EstimatorNode(context=ros.context))
        diags = ros.collect("/diagnostics", DiagnosticArray)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)

        def publish(i: int) -> None:
            omega = 1e6 if i % 4 == 3 else 30.0  # every fourth a spike beyond input.max_speed
            pub.publish(serialize_joint_state(10**9 + i * PERIOD_NS, omega, 2.2))

        status = _feed_until(
            ros, diags, publish, lambda s: int(_values(s).get("rejected.spike_omega", 0)) >= 20
        )
        values = _values(status)
        assert {f"rejected.{k}" for k in DROP_KEYS} <= set(values)
        rejected = sum(int(values[f"rejected.{k}"]) for k in DROP_KEYS)
        assert rejected >= 20
        assert "0 samples rejected" not in status.message


def test_samples_lost_in_the_stamps_are_warned() -> None:
    rng = np.random.default_rng(11)
    with RosHarness() as ros:
        ros.add(EstimatorNode(context=ros.context))
        diags = ros.collect("/diagnostics", DiagnosticArray)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        stamp = [10**9]

        def publish(_: int) -> None:
            stamp[0] += PERIOD_NS * (1 + int(rng.geometric(0.5)) - 1)  # about half the samples never sent
            pub.publish(serialize_joint_state(stamp[0], 30.0, 2.2))

        status = _feed_until(ros, diags, publish, lambda s: "samples lost" in s.message)
        assert status.level == bytes([1])  # WARN
        assert int(_values(status)["lost"]) > 0
        assert float(_values(status)["input_expected_hz"]) == pytest.approx(200.0, rel=0.05)


def test_two_drives_on_one_input_are_an_error_naming_them() -> None:
    with RosHarness() as ros:
        ros.add(EstimatorNode(context=ros.context))
        diags = ros.collect("/diagnostics", DiagnosticArray)
        drives = [ros.add(Node(name, context=ros.context)) for name in ("port_drive", "stbd_drive")]
        pubs = [d.create_publisher(JointState, "shaft/state", QOS_PUBLISHER) for d in drives]
        for p in pubs:
            assert ros.wait_for_subscribers(p)

        def publish(i: int) -> None:  # sample by sample, two clocks 40 ms apart
            pubs[i % 2].publish(
                serialize_joint_state(10**9 + (i // 2) * PERIOD_NS + (i % 2) * 40_000_000, 30.0, 2.2)
            )

        status = _feed_until(ros, diags, publish, lambda s: "interleaved stamps" in s.message)
        assert status.level == bytes([2])  # ERROR
        assert "2 publishers (/port_drive, /stbd_drive)" in status.message
        values = _values(status)
        assert values["publishers"] == "2"
        assert int(values["stamp_backsteps"]) > 0


def test_the_controller_diagnoses_two_drives_too() -> None:
    from thrust_estimator.nodes.controller import ControllerNode

    with RosHarness() as ros:
        ros.add(ControllerNode(context=ros.context))
        diags = ros.collect("/diagnostics", DiagnosticArray)
        drives = [ros.add(Node(name, context=ros.context)) for name in ("port_drive", "stbd_drive")]
        pubs = [d.create_publisher(JointState, "shaft/state", QOS_PUBLISHER) for d in drives]
        for p in pubs:
            assert ros.wait_for_subscribers(p)

        def publish(i: int) -> None:
            stamp = 10**9 + (i // 2) * PERIOD_NS + (i % 2) * 40_000_000
            pubs[i % 2].publish(serialize_joint_state(stamp, 30.0, 2.2))

        status = _feed_until(ros, diags, publish, lambda s: "interleaved stamps" in s.message)
        assert status.level == bytes([2])  # ERROR
        assert "2 publishers (/port_drive, /stbd_drive)" in status.message
        assert {"input_expected_hz", "lost", "stamp_backsteps", "publisher_names"} <= set(_values(status))
