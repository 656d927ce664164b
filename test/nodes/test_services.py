"""The nodes' services, called live from a client: ``~/reset`` on the estimator and the controller,
``~/enable`` on the controller (disabled: zero torque, said in the diagnostics)."""

from __future__ import annotations

from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from harness import RosHarness
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

from thrust_estimator.nodes.controller import ControllerNode
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.testing.harness import joint_state_msg

pytestmark = pytest.mark.ros

SEC = 1_000_000_000
T0 = 1_700_000_000 * SEC


class Feed:
    """Publishes shaft/state one sample at a time and waits for its output."""

    def __init__(self, ros: RosHarness, topic: str, msg_type: Any) -> None:
        self.ros = ros
        self.out = ros.collect(topic, msg_type)
        self.state = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(self.state)
        self.stamp = T0

    def sample(self, omega: float = 45.0, torque: float = 1.5) -> Any:
        self.stamp += 5_000_000
        before = len(self.out)
        self.state.publish(joint_state_msg(self.stamp, {"propeller_shaft": (omega, torque)}))
        assert self.ros.spin_until(lambda: len(self.out) > before, timeout=10.0)
        return self.out[-1]


def _values(status: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_controller_disable_commands_zero_torque_and_enable_restarts() -> None:
    with RosHarness() as ros:
        node = ros.add(ControllerNode(context=ros.context))
        feed = Feed(ros, "motor/torque_command", Float64)
        diagnostics = ros.collect("/diagnostics", DiagnosticArray)
        setpoint = ros.publisher("thrust/setpoint", Float64)
        assert ros.wait_for_subscribers(setpoint)
        setpoint.publish(Float64(data=40.0))
        assert ros.spin_until(lambda: node.diagnostic_values()["thrust_setpoint"] == 40.0)
        assert all(feed.sample().data != 0.0 for _ in range(5))
        response = ros.call("/shaft_speed_controller/enable", SetBool, SetBool.Request(data=False))
        assert response.success
        assert "disabled" in response.message
        assert not node.enabled
        assert ros.spin_until(lambda: len(feed.out) > 5 and feed.out[-1].data == 0.0)  # at once
        assert [feed.sample().data for _ in range(5)] == [0.0] * 5
        count = len(diagnostics)
        assert ros.spin_until(lambda: len(diagnostics) > count, timeout=5.0)
        status = diagnostics[-1].status[0]
        assert "disabled" in status.message
        assert _values(status)["enabled"] == "False"
        response = ros.call("/shaft_speed_controller/enable", SetBool, SetBool.Request(data=True))
        assert response.success
        assert node.enabled
        assert feed.sample().data != 0.0


def test_controller_reset_restarts_it() -> None:
    with RosHarness() as ros:
        node = ros.add(ControllerNode(context=ros.context))
        feed = Feed(ros, "motor/torque_command", Float64)
        for _ in range(3):
            feed.sample()
        response = ros.call("/shaft_speed_controller/reset", Trigger, Trigger.Request())
        assert response.success
        assert "reset" in response.message
        assert node.diagnostic_values()["resets"] == 1
        assert "torque_command" not in node.diagnostic_values()  # no output since the reset
        feed.sample()
        assert "torque_command" in node.diagnostic_values()


def test_estimator_reset_restarts_the_observer() -> None:
    from geometry_msgs.msg import WrenchStamped

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        feed = Feed(ros, "thrust/estimate", WrenchStamped)
        for _ in range(20):
            feed.sample(omega=45.0, torque=1.5)
        estimator = node._channels[0].estimator
        assert estimator.last_estimate is not None
        response = ros.call("/thrust_estimator/reset", Trigger, Trigger.Request())
        assert response.success
        assert "reset" in response.message
        assert estimator.last_estimate is None
        assert node.diagnostic_values()["resets"] == 1
        feed.sample(omega=45.0, torque=1.5)
        assert estimator.last_estimate is not None
        assert estimator.last_estimate.reinitialised


def _docs_block() -> str:
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "controller.md").read_text()
    section = text.split("## Without ros2cli", 1)[1]
    return section.split("```python\n", 1)[1].split("```", 1)[0]


def test_the_docs_operator_block_sets_a_setpoint_a_parameter_and_disarms(
    te_domain_id: int, monkeypatch: pytest.MonkeyPatch, tmp_path: Any
) -> None:
    import subprocess
    import sys

    from thrust_estimator.testing.env import process_env

    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    script = tmp_path / "operator.py"
    script.write_text(_docs_block())
    with RosHarness(te_domain_id, discovery="LOCALHOST") as ros:
        node = ros.add(ControllerNode(context=ros.context))
        proc = subprocess.Popen(
            [sys.executable, str(script)],
            env=process_env(te_domain_id),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        try:
            assert ros.spin_until(lambda: proc.poll() is not None, timeout=60.0)
        finally:
            if proc.poll() is None:
                proc.kill()
            out, err = proc.communicate()
        assert proc.returncode == 0, err
        assert "successful=True" in out
        assert "controller disabled" in out
        assert node.params.mode == "pi"
        assert not node.enabled
        assert ros.spin_until(lambda: node.diagnostic_values()["thrust_setpoint"] == 20.0)
