"""One estimator node serving several joints of one JointState (``joint_names``).

Each joint's estimates equal those of a core ThrustEstimator run alone on that joint's samples
with that joint's parameters (the top level deep-merged with ``joints.<joint>.*``), whether
the joints come in one JointState among unrelated joints in any order, or from several drivers
each publishing its own joints to the same topic.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from thrust_estimator import config
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import EstimatorParams, ThrustEstimator
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.testing import RosHarness, stamp_seconds

pytestmark = pytest.mark.ros

JOINTS = ("port", "stbd")
STBD_DIAMETER = 0.3
N = 40
T0 = 3_000_000_000
DT = 5_000_000


def _overrides(**extra: Any) -> list[Parameter]:
    values = {"joint_names": list(JOINTS), "joints.stbd.propeller.diameter": STBD_DIAMETER, **extra}
    return [Parameter(k, value=v) for k, v in values.items()]  # type: ignore[no-untyped-call]


def _sample(k: int, joint: str) -> tuple[float, float]:
    """(omega [rad/s], Q_m [N m]) of sample k: different for each joint."""
    base = 30.0 if joint == "port" else -25.0
    return base + 0.5 * math.sin(0.3 * k), (1.2 if joint == "port" else -0.9) + 0.05 * math.cos(0.2 * k)


def _expected(joint: str) -> list[float]:
    nested = config.load_default_params("thrust_estimator")
    if joint == "stbd":
        nested = config.deep_merge(nested, {"propeller": {"diameter": STBD_DIAMETER}})
    est = ThrustEstimator(EstimatorParams.from_mapping(nested))
    out = []
    for k in range(N):
        result = est.update(k * DT * 1e-9, *_sample(k, joint))
        assert result is not None
        out.append(result.thrust)
    return out


@pytest.mark.parametrize("layout", ["one_message_any_order", "one_driver_per_joint"])
def test_each_joint_is_estimated_on_its_own(layout: str) -> None:
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context, parameter_overrides=_overrides()))
        assert node.joint_names == list(JOINTS)
        assert node.joint_params["stbd"].propeller.diameter == STBD_DIAMETER
        assert node.joint_params["port"].propeller.diameter != STBD_DIAMETER
        got = {j: ros.collect(f"{j}/thrust/estimate", WrenchStamped) for j in JOINTS}
        diags = ros.collect("/diagnostics", DiagnosticArray)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        for k in range(N):
            stamp = T0 + k * DT
            if layout == "one_message_any_order":  # an unrelated joint first, stbd before port
                ros.publish_joint_state(stamp, {"rudder": (0.1, 5.0), "stbd": _sample(k, "stbd"),
                                                "port": _sample(k, "port")})  # fmt: skip
            else:  # two drivers, and a third one publishing an unrelated joint
                ros.publish_joint_state(stamp, {"port": _sample(k, "port")})
                ros.publish_joint_state(stamp, {"stbd": _sample(k, "stbd")})
                ros.publish_joint_state(stamp, {"rudder": (0.1, 5.0)})
            ros.spin_until(lambda k=k: all(len(g) > k for g in got.values()), timeout=5.0)
        for joint in JOINTS:
            assert [stamp_seconds(m) for m in got[joint]] == [(T0 + k * DT) * 1e-9 for k in range(N)]
            assert [m.wrench.force.x for m in got[joint]] == pytest.approx(_expected(joint), rel=1e-12)
        assert abs(got["port"][-1].wrench.force.x - got["stbd"][-1].wrench.force.x) > 1.0, "no cross-talk"
        # one diagnostic status per joint
        assert ros.spin_until(lambda: bool(diags) and len(diags[-1].status) == 2, timeout=5.0)
        names = sorted(s.name for s in diags[-1].status)
        assert names == [f"thrust_estimator: thrust estimator {j}" for j in JOINTS]
        for joint in JOINTS:
            values = node.diagnostic_values(joint)
            assert values["joint"] == joint
            assert values["samples"] == N
            assert values["estimates"] == N
            assert not [k for k in values if k.startswith("malformed.")]
        assert int(str(node.diagnostic_values()["other_joints"])) == (
            N if layout != "one_message_any_order" else 0
        )


def test_a_joint_without_effort_is_counted_for_that_joint_only() -> None:
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context, parameter_overrides=_overrides()))
        got = ros.collect("port/thrust/estimate", WrenchStamped)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        msg = JointState(name=["port", "stbd"], velocity=[30.0, 20.0], effort=[1.0])
        msg.header.stamp.sec = 1
        pub.publish(msg)
        assert ros.spin_until(lambda: bool(got), timeout=5.0)
        assert node.diagnostic_values("stbd")["malformed.no effort for the joint"] == 1
        assert node.diagnostic_values("port")["estimates"] == 1


def test_per_joint_parameters_are_validated_and_named() -> None:
    with RosHarness() as ros:
        with pytest.raises(ParameterError, match=r"joints\.bow\.observer\.tau1 = .*not one of joint_names"):
            EstimatorNode(
                context=ros.context, parameter_overrides=_overrides(**{"joints.bow.observer.tau1": 1.0})
            )
        with pytest.raises(ParameterError, match="is not a known parameter"):
            EstimatorNode(context=ros.context, parameter_overrides=_overrides(**{"joints.port.bogus": 1.0}))
        with pytest.raises(ParameterError, match="is not a known parameter"):
            EstimatorNode(
                context=ros.context, parameter_overrides=_overrides(**{"joints.port.joint_name": "x"})
            )
        with pytest.raises(ParameterError, match=r"joints\.stbd\.observer\.l1 = -1000\.0: must be > -\(kf2"):
            EstimatorNode(
                context=ros.context,
                parameter_overrides=_overrides(**{"joints.stbd.observer.l1": -1000.0}),
            )  # in the descriptor's range, refused by the build (S1)
        with pytest.raises(ParameterError, match="joint_names"):
            EstimatorNode(
                context=ros.context, parameter_overrides=[Parameter("joint_names", value=["a", "a"])]
            )  # type: ignore[no-untyped-call]
        node = ros.add(EstimatorNode(context=ros.context, parameter_overrides=_overrides()))
        refused = node.set_parameters([Parameter("joints.stbd.propeller.diameter", value=0.0)])[0]  # type: ignore[no-untyped-call]
        assert not refused.successful
        assert "joints.stbd.propeller.diameter" in refused.reason  # outside its declared range
        # a top-level change reaches every joint that does not override it
        assert node.set_parameters([Parameter("propeller.diameter", value=0.26)])[0].successful  # type: ignore[no-untyped-call]
        assert node.joint_params["port"].propeller.diameter == 0.26
        assert node.joint_params["stbd"].propeller.diameter == STBD_DIAMETER
        assert node.set_parameters([Parameter("joints.stbd.propeller.diameter", value=0.31)])[0].successful  # type: ignore[no-untyped-call]
        assert node.joint_params["stbd"].propeller.diameter == 0.31
