"""The plant simulator's joints: ``joint_name`` names its JointState; ``joint_names`` simulates several."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode
from thrust_estimator.testing import RosHarness

pytestmark = pytest.mark.ros

SCENARIO = """\
description: "test: towed at U = 0, torque mode, no torque profile"
duration: 100.0
drive_mode: torque
surge_speed: 0.0
thrust_setpoint: {value}
"""


def _scenario(tmp_path: Path, name: str, value: float) -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(SCENARIO.format(value=value))
    return str(path)


def _node(ros: RosHarness, **params: Any) -> PlantSimulatorNode:
    overrides = [Parameter(k, value=v) for k, v in params.items()]  # type: ignore[no-untyped-call]
    node: PlantSimulatorNode = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=overrides))
    return node


def test_joint_name_names_the_joint_state(tmp_path: Path) -> None:
    with RosHarness() as ros:
        shaft = ros.collect("shaft/state", JointState)
        _node(ros, scenario=_scenario(tmp_path, "a", 10.0), joint_name="port_propeller", real_time_factor=5.0)
        assert ros.spin_until(lambda: len(shaft) >= 3, timeout=10.0)
        assert all(list(m.name) == ["port_propeller"] for m in shaft)


def test_several_thrusters_in_one_joint_state(tmp_path: Path) -> None:
    """port is driven by its commands, stbd by none; each has its own scenario and truth topics."""
    with RosHarness() as ros:
        shaft = ros.collect("shaft/state", JointState)
        truth = {j: ros.collect(f"{j}/truth/thrust", WrenchStamped) for j in ("port", "stbd")}
        setpoints = {j: ros.collect(f"{j}/thrust/setpoint", Float64) for j in ("port", "stbd")}
        diags = ros.collect("/diagnostics", DiagnosticArray)
        node = _node(
            ros,
            joint_names=["port", "stbd"],
            scenario=_scenario(tmp_path, "port", 10.0),
            **{"joints.stbd.scenario": _scenario(tmp_path, "stbd", 30.0)},
            publish_setpoint=True,
            real_time_factor=5.0,
        )
        assert node.joint_names == ["port", "stbd"]
        command = ros.publisher("port/motor/torque_command", Float64)

        def spun_up() -> bool:
            command.publish(Float64(data=2.0))
            port = truth["port"]
            return (
                bool(shaft) and shaft[-1].velocity[0] > 5.0 and bool(port) and port[-1].wrench.force.x > 1.0
            )

        def every_topic_arrived() -> bool:  # each topic asserted on below, for both joints
            return all(truth.values()) and all(setpoints.values())

        assert ros.spin_until(spun_up, timeout=20.0)
        assert ros.spin_until(every_topic_arrived, timeout=20.0), {
            **{f"{j}/truth/thrust": len(m) for j, m in truth.items()},
            **{f"{j}/thrust/setpoint": len(m) for j, m in setpoints.items()},
        }
        last = shaft[-1]
        assert list(last.name) == ["port", "stbd"]
        assert abs(last.velocity[1]) < 1.0, "stbd has no command: port's does not reach it"
        assert truth["stbd"]
        assert all(abs(m.wrench.force.x) < 0.5 for m in truth["stbd"]), "stbd's shaft stands still"
        assert setpoints["port"][-1].data == 10.0
        assert setpoints["stbd"][-1].data == 30.0
        assert ros.spin_until(lambda: bool(diags), timeout=10.0)
        assert sorted(s.name for s in diags[-1].status) == [
            "plant_simulator: plant port",
            "plant_simulator: plant stbd",
        ]


def test_per_joint_plant_parameters_are_checked(tmp_path: Path) -> None:
    with RosHarness() as ros:
        with pytest.raises(ParameterError, match="is not a known parameter"):
            _node(ros, joint_names=["port"], **{"joints.port.rate_hz": 100.0})  # node-wide, not per joint
        with pytest.raises(ParameterError, match="not one of joint_names"):
            _node(ros, joint_names=["port"], **{"joints.stbd.seed": 3})


def test_lockstep_waits_for_the_command_of_each_step(tmp_path: Path) -> None:
    """With lockstep, after the first command every step waits for one command (5 ms at 200 Hz)."""
    with RosHarness() as ros:
        node = _node(
            ros,
            scenario=_scenario(tmp_path, "a", 10.0),
            lockstep=True,
            lockstep_timeout=30.0,
            real_time_factor=50.0,
        )
        command = ros.publisher("motor/torque_command", Float64)
        assert ros.wait_for_subscribers(command)
        assert ros.spin_until(
            lambda: node.stamp_ns >= 50_000_000, timeout=10.0
        )  # free-running until a command
        command.publish(Float64(data=1.0))
        assert ros.spin_until(lambda: node.torque_commands == 1, timeout=10.0)
        # at 50x a step is due every 0.1 ms: the plant waits for the command instead of taking it
        held = node.stamp_ns
        assert ros.spin_until(lambda: node._waiting_since is not None, timeout=10.0)
        assert node.stamp_ns <= held + 5_000_000, "no step without a command (but the one commanded)"
        for k in range(5):
            before = node.stamp_ns
            command.publish(Float64(data=1.0))
            assert ros.spin_until(lambda before=before: node.stamp_ns > before, timeout=10.0)
            assert ros.spin_until(lambda: node._waiting_since is not None, timeout=10.0)  # the next is due
            assert node.stamp_ns == before + 5_000_000, f"one step per command (command {k})"
