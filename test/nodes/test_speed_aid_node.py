"""Node thrust_estimator with speed_aid.enabled (MODEL.md S1-S14) in a private Context: it subscribes
to vessel/velocity for the aid, publishes estimates, and its diagnostics give the weight of the measured
ratio."""

from __future__ import annotations

import math
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, WrenchStamped
from harness import RosHarness
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from thrust_estimator import config
from thrust_estimator.core.estimator import EstimatorParams, ThrustEstimator
from thrust_estimator.nodes.estimator import EstimatorNode

pytestmark = pytest.mark.ros

SEC = 1_000_000_000
OMEGA, SPEED = 30.0, 0.5  # J = 2 pi U / (omega D) = 0.42 on the shipped table (zone 1)


def _steady_inputs() -> tuple[float, float]:
    """(Q_m [N m] of a steady open-water run at OMEGA, SPEED (M1, M3, M11-M12), its table thrust [N])."""
    params = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
    cm = ThrustEstimator(params).thrust_map.curve_map(OMEGA)
    d, rho = cm.diameter, params.propeller.water_density
    j = 2.0 * math.pi * SPEED / (OMEGA * d)
    c = rho * d**4 * OMEGA**2 / (4.0 * math.pi**2)
    q_p = cm.kq_at(j) * c * d
    q_m = (q_p + float(params.shaft.friction.torque(OMEGA))) / params.shaft.gear_ratio
    return q_m, cm.kt_at(j) * c


def _state(stamp_ns: int, torque: float) -> Any:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, SEC)
    msg.name = ["propeller_shaft"]
    msg.velocity = [OMEGA]
    msg.effort = [torque]
    return msg


def _speed(stamp_ns: int) -> Any:
    msg = TwistStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, SEC)
    msg.twist.linear.x = SPEED
    return msg


def _aid_values(diags: list[Any]) -> dict[str, str]:
    values: dict[str, str] = {}
    for arr in diags:
        for status in arr.status:
            if "thrust estimator" in status.name:
                values = {kv.key: kv.value for kv in status.values}
    return values


def test_speed_aided_node_publishes_and_reports_the_weight() -> None:
    """speed_aid.enabled with the C_T baseline off: vessel/velocity is still read (for the aid); a run
    whose torque agrees with the logged speed gives the measured ratio full weight."""
    q_m, thrust_table = _steady_inputs()
    overrides = [
        Parameter("speed_aid.enabled", value=True),
        Parameter("speed_aid.rise_time", value=0.0),
        Parameter("speed_aid.fade_time", value=0.05),
        Parameter("baseline.enabled", value=False),
    ]
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context, parameter_overrides=overrides))
        assert node.params.speed_aid.enabled is True
        got = ros.collect("thrust/estimate", WrenchStamped)
        ct = ros.collect("thrust/estimate_ct", WrenchStamped)
        diags = ros.collect("/diagnostics", DiagnosticArray)
        pub = ros.publisher("shaft/state", JointState)
        vel = ros.publisher("vessel/velocity", TwistStamped)
        assert ros.wait_for_subscribers(pub)
        assert ros.wait_for_subscribers(vel)  # subscribed for the aid although the baseline is off
        t0 = 9 * SEC
        estimator = node._channels[0].estimator  # each speed is taken before its sample
        for i in range(60):  # 0.3 s at 200 Hz (by stamp)
            stamp = t0 + i * 5_000_000
            vel.publish(_speed(stamp))
            assert ros.spin_until(lambda i=i: estimator.counters["velocity_accepted"] == i + 1, timeout=5.0)
            before = len(got)
            pub.publish(_state(stamp, q_m))
            assert ros.spin_until(lambda b=before: len(got) > b, timeout=5.0)
        assert all(math.isfinite(m.wrench.force.x) for m in got)
        assert got[-1].wrench.force.x == pytest.approx(thrust_table, rel=0.03)
        assert ct == []  # the C_T baseline stays off

        def aid_reported() -> bool:
            values = _aid_values(diags)
            return values.get("speed_aid") == "in use" and float(values["speed_aid.weight"]) > 0.9

        assert ros.spin_until(aid_reported, timeout=5.0)
        values = _aid_values(diags)
        assert values["speed_aid.speed_fresh"] == "True"
        assert float(values["speed_aid.availability"]) == pytest.approx(1.0)
        assert values["baseline_ct"] == "off"

        # switched off at run time: the diagnostics say so, the node keeps estimating
        assert node.set_parameters([Parameter("speed_aid.enabled", value=False)])[0].successful
        assert node.diagnostic_values()["speed_aid"] == "off"
        assert "speed_aid.weight" not in node.diagnostic_values()
        before = len(got)
        pub.publish(_state(t0 + 60 * 5_000_000, q_m))
        assert ros.spin_until(lambda: len(got) > before, timeout=5.0)
