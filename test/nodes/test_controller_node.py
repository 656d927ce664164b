"""Node shaft_speed_controller in a private Context: commands per sample, stale input, parameters, modes."""

from __future__ import annotations

import math
from typing import Any

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from harness import RosHarness
from rclpy.parameter import Parameter as _Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.nodes.controller import ControllerNode

Parameter: Any = _Parameter  # rclpy's constructor is untyped

pytestmark = pytest.mark.ros

SEC = 1_000_000_000
T0 = 1_700_000_000 * SEC


def _state(stamp_ns: int, omega: float) -> Any:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, SEC)
    msg.name = ["propeller_shaft"]
    msg.velocity = [omega]
    msg.effort = [1.5]
    return msg


def _velocity(u: float) -> Any:
    msg = TwistStamped()
    msg.twist.linear.x = u
    return msg


class Rig:
    """The node plus publishers and collectors on the helper node."""

    def __init__(self, ros: RosHarness, **node_kwargs: Any) -> None:
        self.ros = ros
        self.node = ros.add(ControllerNode(context=ros.context, **node_kwargs))
        self.commands = ros.collect("motor/torque_command", Float64)
        self.diagnostics = ros.collect("/diagnostics", DiagnosticArray)
        self.state = ros.publisher("shaft/state", JointState)
        self.setpoint = ros.publisher("thrust/setpoint", Float64)
        self.velocity = ros.publisher("vessel/velocity", TwistStamped)
        for pub in (self.state, self.setpoint, self.velocity):
            assert ros.wait_for_subscribers(pub)
        assert ros.spin_until(lambda: self.node.count_subscribers("motor/torque_command") >= 1)
        self.stamp = T0

    def inputs(self, thrust: float = 40.0, u: float = 1.0) -> None:
        """Publish a set-point and a surge speed; return once the node has taken both."""
        accepted = self.node.diagnostic_values()["setpoint_accepted"]
        self.setpoint.publish(Float64(data=thrust))
        self.velocity.publish(_velocity(u))

        def taken() -> bool:
            values = self.node.diagnostic_values()
            fresh = "vessel/velocity" not in str(values["stale_inputs"])
            return fresh and values["setpoint_accepted"] == accepted + 1  # type: ignore[operator]

        assert self.ros.spin_until(taken, timeout=5.0)

    def samples(self, n: int, omega: float = 45.0) -> list[float]:
        """Publish n samples at 200 Hz (by stamp), one at a time; return the commands they gave."""
        out = []
        for _ in range(n):
            self.stamp += 5_000_000
            before = len(self.commands)
            self.state.publish(_state(self.stamp, omega))

            def arrived(b: int = before) -> bool:
                return len(self.commands) > b

            assert self.ros.spin_until(arrived, timeout=5.0)
            out.append(self.commands[-1].data)
        return out

    def last_status(self) -> Any:
        return self.diagnostics[-1].status[0]


def _values(status: Any) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_one_command_per_sample_then_zero_torque_when_stale() -> None:
    with RosHarness() as ros:
        rig = Rig(ros)
        rig.inputs()
        n0 = len(rig.commands)  # (a zero command if the set-up took longer than input_timeout)
        cmds = rig.samples(20)
        assert len(rig.commands) - n0 == 20
        assert all(math.isfinite(c) for c in cmds)
        assert cmds[-1] > 0.5  # driving the propeller towards 40 N
        assert not rig.node.stale
        # no more samples: within input_timeout (0.2 s) the node commands zero and says so
        assert ros.spin_until(lambda: rig.node.stale, timeout=5.0)
        assert ros.spin_until(lambda: rig.commands[-1].data == 0.0, timeout=5.0)
        n_cmd = len(rig.commands)
        n_diag = len(rig.diagnostics)
        # two more diagnostics (1 s apart on the node's clock): the node's timers ran meanwhile
        assert ros.spin_until(lambda: len(rig.diagnostics) >= n_diag + 2, timeout=10.0)
        assert len(rig.commands) == n_cmd  # one zero command, not a stream
        status = rig.last_status()
        assert status.level == b"\x02"
        assert "shaft/state" in _values(status)["stale_inputs"]
        assert _values(status)["gain_condition"].startswith("ok")
        # samples come back: commands resume (the controller restarts from the sample)
        resumed = rig.samples(3)
        assert not rig.node.stale
        assert all(math.isfinite(c) for c in resumed)


def test_refuses_bad_parameter_and_keeps_running() -> None:
    with RosHarness() as ros:
        rig = Rig(ros)
        rig.inputs()
        rig.samples(5)
        kp = rig.node.params.nonlinear.kp
        result = rig.node.set_parameters([Parameter("nonlinear.kp", value=-1.0)])[0]
        assert not result.successful
        assert "nonlinear.kp" in result.reason
        result = rig.node.set_parameters([Parameter("observer.k2", value=-3.0)])[0]
        assert not result.successful
        assert "gain condition" in result.reason
        assert rig.node.params.nonlinear.kp == kp
        assert rig.node.get_parameter("nonlinear.kp").value == kp
        assert len(rig.samples(5)) == 5
        # an int where a double is wanted is accepted (dynamic typing)
        assert rig.node.set_parameters([Parameter("nonlinear.ki", value=2)])[0].successful
        assert rig.node.params.nonlinear.ki == 2.0


@pytest.mark.slow
def test_mode_switch_at_run_time() -> None:
    with RosHarness() as ros:
        rig = Rig(ros)
        rig.inputs()
        before = rig.samples(40)
        assert rig.node.params.mode == "nonlinear"
        assert rig.node.set_parameters([Parameter("mode", value="pi")])[0].successful
        assert rig.node.params.mode == "pi"
        after = rig.samples(2)
        assert abs(after[0] - before[-1]) < 0.5  # bumpless
        n_diag = len(rig.diagnostics)
        assert ros.spin_until(lambda: len(rig.diagnostics) > n_diag, timeout=5.0)
        assert _values(rig.last_status())["mode"] == "pi"
        assert not rig.node.set_parameters([Parameter("mode", value="bang_bang")])[0].successful
        assert rig.node.params.mode == "pi"
        assert rig.node.set_parameters([Parameter("mode", value="thrust_feedback")])[0].successful
        rig.samples(2)
        n_diag = len(rig.diagnostics)
        assert ros.spin_until(lambda: len(rig.diagnostics) > n_diag, timeout=5.0)
        values = _values(rig.last_status())
        assert values["mode"] == "thrust_feedback"
        assert "thrust/estimate" in values["stale_inputs"]  # none published


def test_refuses_a_nonfinite_or_absurd_setpoint_counts_it_and_keeps_the_last_good_one() -> None:
    """A NaN, an infinite and an absurd set-point are refused and counted; the last good one holds."""
    with RosHarness() as ros:
        rig = Rig(ros)
        rig.inputs(thrust=40.0)
        rig.samples(3)
        for bad in (math.nan, -1.0e12, math.inf):
            rig.setpoint.publish(Float64(data=bad))

        def refused() -> bool:
            values = rig.node.diagnostic_values()
            return values["setpoint_nonfinite"] == 2 and values["setpoint_out_of_range"] == 1

        assert ros.spin_until(refused, timeout=5.0)
        assert rig.node.diagnostic_values()["thrust_setpoint"] == 40.0
        cmds = rig.samples(3)
        assert all(
            math.isfinite(c) and abs(c) < 10.0 for c in cmds
        )  # no torque spike from the refused set-points
        values = rig.node.diagnostic_values()
        assert values["setpoint_nonfinite"] == 2
        assert values["setpoint_out_of_range"] == 1
        assert values["setpoint_accepted"] >= 1
        n_diag = len(rig.diagnostics)
        assert ros.spin_until(lambda: len(rig.diagnostics) > n_diag, timeout=5.0)
        published = _values(rig.last_status())
        assert published["setpoint_nonfinite"] == "2"
        assert published["setpoint_out_of_range"] == "1"


def test_input_depth_is_the_parameter() -> None:
    """The controller's four BEST_EFFORT inputs hold input_depth samples (here 50; default 20)."""
    with RosHarness() as ros:
        node = ros.add(
            ControllerNode(context=ros.context, parameter_overrides=[_Parameter("input_depth", value=50)])
        )
        depths = {s.topic_name: s.qos_profile.depth for s in node.subscriptions}
        assert depths == {
            t: 50 for t in ("/thrust/setpoint", "/shaft/state", "/vessel/velocity", "/thrust/estimate")
        }


def test_refused_shaft_samples_are_counted_under_the_estimators_names() -> None:
    """A non-finite speed and a negative stamp give no command and are counted (rejected.*, the
    estimator's keys); a stamp going back restarts (reinitialised.time_backwards)."""
    with RosHarness() as ros:
        rig = Rig(ros)
        rig.inputs(thrust=40.0)
        rig.samples(3)
        n = len(rig.commands)
        rig.state.publish(_state(rig.stamp + 5_000_000, math.nan))
        rig.state.publish(_state(-5_000_000, 45.0))

        def refused() -> bool:
            values = rig.node.diagnostic_values()
            return values["rejected.nonfinite"] == 1 and values["rejected.negative_stamp"] == 1

        assert ros.spin_until(refused, timeout=5.0)
        rig.stamp -= 1_000_000_000
        after = rig.samples(2)  # the first of them steps back: a restart
        assert len(rig.commands) == n + 2
        assert all(math.isfinite(c) for c in after)
        values = rig.node.diagnostic_values()
        assert values["reinitialised.time_backwards"] == 1
        assert values["reinitialised.gap"] == 0
        assert values["malformed"] == 0
        rig.velocity.publish(_velocity(math.nan))
        assert ros.spin_until(lambda: rig.node.diagnostic_values()["velocity_rejected"] == 1, timeout=5.0)
