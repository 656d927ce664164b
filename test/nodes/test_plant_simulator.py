"""The plant_simulator node in a private Context: rate and stamps, parameters, torque commands."""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, WrenchStamped
from harness import RosHarness
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode
from thrust_estimator.nodes.stamps import stamp_to_ns

pytestmark = pytest.mark.ros

SCENARIO = """\
description: "test: towed at U = 0, torque mode, no torque profile"
duration: 100.0
drive_mode: torque
surge_speed: 0.0
thrust_setpoint: 40.0
"""


@pytest.fixture
def scenario_file(tmp_path: Path) -> str:
    path = tmp_path / "node_test.yaml"
    path.write_text(SCENARIO)
    return str(path)


def _param(name: str, value: object) -> Parameter:
    return Parameter(name, value=value)  # type: ignore[no-untyped-call]


def _node(ros: RosHarness, scenario: str, **params: object) -> PlantSimulatorNode:
    overrides = [_param("scenario", scenario)]
    overrides += [_param(k, v) for k, v in params.items()]
    node: PlantSimulatorNode = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=overrides))
    return node


def test_publishes_every_topic_at_the_set_rate_in_sim_time(scenario_file: str) -> None:
    with RosHarness() as ros:
        shaft = ros.collect("shaft/state", JointState)
        velocity = ros.collect("vessel/velocity", TwistStamped)
        thrust = ros.collect("truth/thrust", WrenchStamped)
        inflow = ros.collect("truth/inflow", TwistStamped)
        clock = ros.collect("/clock", Clock)
        diag = ros.collect("/diagnostics", DiagnosticArray)
        setpoint = ros.collect("thrust/setpoint", Float64)
        _node(
            ros, scenario_file, rate_hz=100.0, real_time_factor=2.0, publish_clock=True, publish_setpoint=True
        )
        # 1.5 s of simulated time, 0.75 s of wall time at 2x; the bound is the failure condition only (a
        # starved machine), with what had arrived by then
        got = ros.spin_until(lambda: len(shaft) >= 150 and len(diag) >= 1, timeout=60.0)
        assert got, f"{len(shaft)} shaft/state, {len(diag)} /diagnostics in 60 s"
        for got in (velocity, thrust, inflow, clock, setpoint):
            assert got
    stamps = [stamp_to_ns(m.header.stamp) for m in shaft]
    steps = [b - a for a, b in itertools.pairwise(stamps)]
    # on the 1 / rate_hz grid of simulated time; a BEST_EFFORT subscriber may drop a sample now and then
    assert all(s > 0 and s % 10_000_000 == 0 for s in steps)
    assert min(steps) == 10_000_000  # one period apart where none was lost: the set rate, not a multiple
    assert all(t % 10_000_000 == 0 for t in stamps)
    assert shaft[0].name == ["propeller_shaft"]
    assert len(shaft[0].velocity) == 1
    assert len(shaft[0].effort) == 1
    clocks = [stamp_to_ns(m.clock) for m in clock]
    assert clocks == sorted(clocks)
    assert set(clocks) & set(stamps)
    assert setpoint[0].data == 40.0
    status = diag[0].status[0]
    assert status.name == "plant_simulator: plant"
    assert stamp_to_ns(diag[0].header.stamp) % 1_000_000_000 == 0  # at whole simulated seconds
    assert {kv.key for kv in status.values} >= {"scenario", "sim_time_s", "rate_hz", "omega_rad_s"}


def test_refuses_a_bad_parameter_and_keeps_publishing(scenario_file: str) -> None:
    with RosHarness() as ros:
        shaft = ros.collect("shaft/state", JointState)
        node = _node(ros, scenario_file, rate_hz=100.0, real_time_factor=5.0)
        assert ros.spin_until(lambda: len(shaft) >= 5)
        for param in [_param("rate_hz", -5.0), _param("shaft.inertia", 0.0)]:  # outside the declared range
            (outside,) = node.set_parameters(
                [param]
            )  # refused by rclpy, in its words, before the node's rule
            assert not outside.successful
            assert param.name in outside.reason, outside.reason
        bad = [  # inside the declared ranges, refused by the node's rules (in their words)
            _param("rate_hz", 0.5),  # in the declared range (> 0), refused by the node's rule [1, 1000]
            _param("drive.mode", "warp"),
            _param("scenario", "no_such_scenario"),
        ]
        for param in bad:
            (result,) = node.set_parameters([param])
            assert not result.successful
            assert result.reason.startswith(f"{param.name} = "), result.reason
            assert "\n" not in result.reason
        assert node.get_parameter("rate_hz").value == 100.0
        assert node.config.plant.rate_hz == 100.0
        refused_at = len(shaft)
        assert ros.spin_until(lambda: len(shaft) >= refused_at + 20)  # still publishing at 100 Hz
        n = len(shaft)  # the samples before the accepted change
        (ok,) = node.set_parameters([_param("rate_hz", 50.0)])
        assert ok.successful
        m = len(shaft)
        assert ros.spin_until(lambda: len(shaft) >= m + 20)
    stamps = [stamp_to_ns(msg.header.stamp) for msg in shaft]
    assert all(b > a for a, b in itertools.pairwise(stamps))
    steps = [b - a for a, b in itertools.pairwise(stamps)]
    assert all(s % 10_000_000 == 0 for s in steps[: n - 1])
    assert min(steps[: n - 1]) == 10_000_000  # where none was lost: still 100 Hz
    assert all(s % 20_000_000 == 0 for s in steps[-10:])  # the accepted new rate
    assert 20_000_000 in steps[-10:]


def test_torque_commands_change_omega(scenario_file: str) -> None:
    with RosHarness() as ros:
        shaft = ros.collect("shaft/state", JointState)
        _node(ros, scenario_file, rate_hz=100.0, real_time_factor=5.0)
        pub = ros.publisher("motor/torque_command", Float64)
        assert ros.spin_until(lambda: len(shaft) >= 20)
        before = shaft[-1].velocity[0]
        assert abs(before) < 1e-6  # no command, no torque profile: the shaft stays at rest
        assert shaft[-1].effort[0] == 0.0

        def pushing() -> bool:
            pub.publish(Float64(data=2.0))
            return bool(len(shaft) > 0 and shaft[-1].velocity[0] > 5.0)

        assert ros.spin_until(pushing, timeout=20.0)
        assert shaft[-1].effort[0] == pytest.approx(2.0)

        def braking() -> bool:
            pub.publish(Float64(data=-2.0))
            return bool(shaft[-1].velocity[0] < 0.0)

        assert ros.spin_until(braking, timeout=20.0)
