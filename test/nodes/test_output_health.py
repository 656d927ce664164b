"""A node whose output stops for a reason it knows says so (WARN, then ERROR, the reason).

The estimator and the controller under sim time, fed only samples they refuse (wrong joint name,
non-finite values): /diagnostics goes WARN after 1 s and ERROR after 5 s of the node's clock and
names the dominant refusal.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from thrust_estimator.nodes.controller import ControllerNode
from thrust_estimator.nodes.diagnostics import diagnostic_level
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.nodes.stamps import ns_to_stamp, stamp_to_ns
from thrust_estimator.testing.harness import RosHarness

pytestmark = pytest.mark.ros

SEC = 1_000_000_000
START_NS = 100 * SEC


def _refusals(node: Any) -> int:
    """The samples ``node`` has refused so far: another joint's, or non-finite."""
    values = node.diagnostic_values()
    return sum(int(str(values.get(key, 0))) for key in ("other_joints", "rejected.nonfinite"))


def _feed_refused(
    ros: RosHarness, node: Any, joints: dict[str, tuple[float, float]], until_s: float
) -> list[Any]:
    """/clock in 0.25 s steps from 100 s to ``until_s``, 5 refused samples a step; the diagnostics.

    Each step waits until the node has counted its 5 refusals, and the end until the node's
    diagnostics of the last second of the run have arrived.
    """
    diags = ros.collect("/diagnostics", DiagnosticArray)
    assert ros.wait_for_subscribers(ros.publisher("shaft/state", JointState))
    clock = ros.publisher("/clock", Clock)
    clock.publish(Clock(clock=ns_to_stamp(START_NS)))
    assert ros.spin_until(lambda: node.get_clock().now().nanoseconds >= START_NS)
    steps = round((until_s - 100.0) / 0.25)
    for k in range(steps + 1):
        t_ns = START_NS + k * SEC // 4
        refused = _refusals(node)
        for i in range(5):
            ros.publish_joint_state(t_ns + i * 5_000_000, joints)
        clock.publish(Clock(clock=ns_to_stamp(t_ns)))
        assert ros.spin_until(lambda t=t_ns: node.get_clock().now().nanoseconds >= t)
        assert ros.spin_until(lambda n=refused: _refusals(node) >= n + 5), f"step {k}: samples not counted"
    end_ns = START_NS + steps * SEC // 4
    assert ros.spin_until(lambda: any(stamp_to_ns(d.header.stamp) > end_ns - SEC for d in diags))
    return [s for d in diags for s in d.status if s.hardware_id == s.name and node.get_name() in s.name]


def _first(statuses: list[Any], level: int) -> Any:
    return next((s for s in statuses if diagnostic_level(s.level) == level), None)


@pytest.mark.parametrize(
    ("joints", "reason"),
    [
        ({"other_joint": (30.0, 2.2)}, "no sample for joint 'propeller_shaft' in "),
        ({"propeller_shaft": (math.nan, math.nan)}, " non-finite samples"),
    ],
)
def test_estimator_diagnoses_an_output_stopped_by_refused_samples(joints: Any, reason: str) -> None:
    with RosHarness() as ros:
        node = ros.add(
            EstimatorNode(context=ros.context, parameter_overrides=[Parameter("use_sim_time", value=True)])
        )
        statuses = _feed_refused(ros, node, joints, until_s=106.5)
        warn, error = _first(statuses, DiagnosticStatus.WARN[0]), _first(statuses, DiagnosticStatus.ERROR[0])
        assert warn is not None, [s.message for s in statuses]
        assert error is not None, [s.message for s in statuses]
        assert statuses.index(warn) < statuses.index(error)
        assert warn.message.startswith("no thrust/estimate for ")
        assert reason in warn.message
        assert reason in error.message
        assert all(
            diagnostic_level(s.level) != DiagnosticStatus.OK[0] for s in statuses[statuses.index(error) :]
        )


def test_controller_says_why_it_commands_zero_torque() -> None:
    with RosHarness() as ros:
        node = ros.add(
            ControllerNode(context=ros.context, parameter_overrides=[Parameter("use_sim_time", value=True)])
        )
        statuses = _feed_refused(ros, node, {"other_joint": (30.0, 0.0)}, until_s=103.0)
        errors = [s for s in statuses if diagnostic_level(s.level) == DiagnosticStatus.ERROR[0]]
        assert errors, [s.message for s in statuses]
        last = errors[-1].message
        assert "no sample for joint 'propeller_shaft' in " in last
        assert last.endswith("commanding zero torque")
