"""RosHarness, make_graph and start_processes: what the fixtures promise, checked on small graphs."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.nodes.run import EXIT_SHUTDOWN_STUCK
from thrust_estimator.nodes.stamps import ns_to_stamp, stamp_to_ns
from thrust_estimator.testing import (
    EXECUTABLES,
    NodeGraph,
    NodeProcesses,
    ProcessExitedError,
    RosHarness,
    find_executable,
    joint_state_msg,
    make_graph,
    next_domain_id,
    ros_args,
    stamp_seconds,
)

pytestmark = pytest.mark.ros


def test_ros_args_are_those_of_a_command_line() -> None:
    args = ros_args(
        namespace="port",
        remaps={"shaft/state": "/joint_states"},
        params_file="/x/estimator.yaml",
        parameters={"rate_hz": 100.0, "scenario": "waves", "publish_clock": True, "seed": 3},
        use_sim_time=True,
    )
    assert args == [
        "--ros-args", "-r", "__ns:=/port", "-r", "shaft/state:=/joint_states",
        "--params-file", "/x/estimator.yaml", "-p", "rate_hz:=100.0", "-p", "scenario:=waves",
        "-p", "publish_clock:=true", "-p", "seed:=3", "-p", "use_sim_time:=true",
    ]  # fmt: skip


def test_joint_state_msg_carries_every_joint() -> None:
    msg = joint_state_msg(1_500_000_000, {"a": (1.0, 2.0), "b": (3.0, 4.0)})
    assert list(msg.name) == ["a", "b"]
    assert list(msg.velocity) == [1.0, 3.0]
    assert list(msg.effort) == [2.0, 4.0]
    assert stamp_seconds(msg) == 1.5


def test_find_executable_finds_the_console_scripts() -> None:
    for exe in ("plant_simulator", "estimator", "controller"):
        assert os.access(find_executable(exe), os.X_OK)
    with pytest.raises(FileNotFoundError, match="no_such_node"):
        find_executable("no_such_node")


def test_spin_until_counts_the_timeout_on_the_given_clock(te_harness: RosHarness) -> None:
    """Under sim time the timeout is sim seconds: a paused clock does not time out; the wall bound does."""
    with RosHarness(discovery="OFF", use_sim_time=True) as ros:
        clock = ros.publisher("/clock", ClockMsg)
        assert ros.wait_for_subscribers(clock)
        clock.publish(ClockMsg(clock=ns_to_stamp(5_000_000_000)))
        assert ros.spin_until(lambda: ros.clock.now().nanoseconds == 5_000_000_000, 2.0)
        # paused at 5 s: a 1 s sim timeout never passes, the 0.3 s wall bound ends the wait
        assert not ros.spin_until(lambda: False, 1.0, clock=ros.clock, wall_timeout=0.3)
        ticks = iter(range(6, 100))

        def advance() -> bool:  # the clock runs 1 s per call: 3 s of sim time pass at once
            clock.publish(ClockMsg(clock=ns_to_stamp(next(ticks) * 1_000_000_000)))
            return False

        assert not ros.spin_until(advance, 3.0, clock=ros.clock, wall_timeout=30.0)
        assert ros.clock.now().nanoseconds * 1e-9 <= 12.0
    assert te_harness.spin_until(lambda: True, 0.0)


def test_te_graph_brings_up_the_three_nodes_in_one_process(te_graph: NodeGraph) -> None:
    ros = te_graph.ros
    assert set(te_graph.nodes) == {"plant_simulator", "estimator", "controller"}
    estimates = ros.collect_until("/thrust/estimate", WrenchStamped, count=20, timeout=10.0)
    assert len(estimates) >= 20
    assert ros.wait_for_topic("/motor/torque_command", Float64)
    ros.publish_setpoint(10.0)
    assert ros.spin_until(lambda: te_graph.controller.diagnostic_values()["thrust_setpoint"] == 10.0)
    with pytest.raises(ValueError, match="finite"):
        ros.publish_setpoint(float("nan"))


def test_make_graph_applies_namespace_remaps_and_params(
    te_make_graph: Callable[..., NodeGraph], tmp_path: Path
) -> None:
    params = tmp_path / "plant.yaml"
    params.write_text("/**/plant_simulator:\n  ros__parameters:\n    rate_hz: 100.0\n")
    graph = te_make_graph(
        executables=("plant_simulator", "estimator"),
        namespace="port",
        remaps={"shaft/state": "/joint_states"},
        params_files={"plant_simulator": params},
    )
    assert graph.plant.config.plant.rate_hz == 100.0
    assert graph.topic("thrust/estimate") == "/port/thrust/estimate"
    states = graph.ros.collect_until("/joint_states", JointState, count=5, timeout=10.0)
    estimates = graph.ros.collect_until(graph.topic("thrust/estimate"), WrenchStamped, count=5)
    assert len(states) >= 5
    assert len(estimates) >= 5
    assert "/port/shaft/state" not in graph.ros.topic_names()


def test_in_process_graphs_of_two_tests_do_not_meet(te_harness: RosHarness) -> None:
    """Discovery OFF: a graph in another Context (as in another test) stays invisible."""
    with RosHarness(discovery="OFF", domain_id=te_harness_domain(te_harness)) as other:
        other.publisher("/leak", Float64)
        assert other.spin_until(lambda: other.helper_node.count_publishers("/leak") == 1)
        # the control: two Contexts that may meet (LOCALHOST, a domain of their own) see each other,
        # so discovery between Contexts of this process has had its time
        domain = next_domain_id()
        with RosHarness(domain, discovery="LOCALHOST") as a, RosHarness(domain, discovery="LOCALHOST") as b:
            a.publisher("/probe", Float64)
            assert b.spin_until(lambda: b.helper_node.count_publishers("/probe") >= 1, timeout=20.0)
        assert te_harness.helper_node.count_publishers("/leak") == 0


def te_harness_domain(ros: RosHarness) -> int:
    return int(ros.context.get_domain_id())


@pytest.mark.slow
def test_processes_start_from_their_executables_and_stop(
    te_start_processes: Callable[..., NodeProcesses],
) -> None:
    nodes = te_start_processes(
        executables=("plant_simulator", "estimator"),
        namespace="stbd",
        parameters={"plant_simulator": {"real_time_factor": 2.0}},
    )
    ros = nodes.ros
    assert ros is not None
    assert nodes.commands["estimator"][1:4] == ["--ros-args", "-r", "__ns:=/stbd"]
    estimates = ros.collect_until(nodes.topic("thrust/estimate"), WrenchStamped, count=10, timeout=30.0)
    nodes.check_running()
    assert len(estimates) >= 10
    codes = nodes.stop()
    assert set(codes) == {"plant_simulator", "estimator"}
    # SIGINT: a clean exit, or the documented status of a shutdown that rclpy kept from finishing
    # (seen under load, once in about six suite runs: blocked in the node's destroy, lock held)
    assert all(code in (0, -2, EXIT_SHUTDOWN_STUCK) for code in codes.values()), codes
    with pytest.raises(ProcessExitedError, match="exited"):
        nodes.check_running()


def test_node_overrides_under_sim_time_give_the_plant_its_clock_and_lockstep() -> None:
    from thrust_estimator.testing.graph import node_overrides

    given = {"plant_simulator": {"real_time_factor": 5.0}}
    assert node_overrides("plant_simulator", EXECUTABLES, given, True) == {
        "real_time_factor": 5.0,
        "publish_clock": True,
        "lockstep": True,
    }
    assert (
        node_overrides("plant_simulator", ("plant_simulator", "estimator"), None, True)["lockstep"] is False
    )
    assert node_overrides("plant_simulator", EXECUTABLES, {"plant_simulator": {"lockstep": False}}, True) == {
        "lockstep": False,
        "publish_clock": True,
    }
    assert node_overrides("plant_simulator", EXECUTABLES, given, False) == {"real_time_factor": 5.0}
    assert node_overrides("estimator", EXECUTABLES, given, True) == {}


def test_sim_time_runs_the_plant_on_its_clock_in_lockstep_with_a_controller() -> None:
    """make_graph(use_sim_time=True): the nodes read /clock, shaft/state is stamped with it, and the
    plant takes one step per torque command (here the test's own, once the controller is gone)."""
    params = {"plant_simulator": {"real_time_factor": 5.0, "lockstep_timeout": 60.0}}
    with make_graph(
        executables=("plant_simulator", "controller"),
        use_sim_time=True,
        parameters=params,
        domain_id=next_domain_id(),
    ) as graph:
        ros = graph.ros
        clocks = ros.collect("/clock", ClockMsg)
        states = ros.collect("/shaft/state", JointState)
        assert ros.spin_until(lambda: len(states) >= 20 and len(clocks) >= 20, timeout=20.0)
        sim_ns = {stamp_to_ns(m.clock) for m in clocks}
        stamps = [stamp_to_ns(m.header.stamp) for m in states]
        assert max(stamps) < 1_000 * 10**9, "shaft/state is stamped in simulated time (from 0 s)"
        assert len(sim_ns.intersection(stamps)) >= len(stamps) // 2, "shaft/state carries /clock's time"
        wall_ns = time.time_ns()
        for node in (graph.controller, ros.helper_node):
            assert node.get_parameter("use_sim_time").value is True
            now = node.get_clock().now().nanoseconds
            assert min(sim_ns) <= now < wall_ns // 2, f"{node.get_name()} reads /clock, not the wall clock"
        settings = graph.plant.config.settings
        assert (settings.publish_clock, settings.lockstep) == (True, True)
        # lockstep: without the controller the plant waits; each command of the test is one more step
        ros.remove(graph.controller)
        command = ros.publisher("/motor/torque_command", Float64)
        assert ros.wait_for_subscribers(command)
        n0 = len(states)
        for k in range(1, 11):
            command.publish(Float64(data=0.5))
            assert ros.spin_until(lambda k=k: len(states) >= n0 + k, timeout=10.0), f"no step for command {k}"
        last = stamp_to_ns(states[-1].header.stamp)
        step_ns = round(1e9 / graph.plant.config.plant.rate_hz)
        assert len(states) <= n0 + 11, f"{len(states) - n0} steps for 10 commands: the plant did not wait"
        assert [stamp_to_ns(m.header.stamp) for m in states[n0:]] == [
            last - step_ns * (len(states) - n0 - 1 - i) for i in range(len(states) - n0)
        ], "one step per command, on the 1 / rate_hz grid"
