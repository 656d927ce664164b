"""Closed loop under sim time: the plant publishes /clock at 5x real time, the others follow it.

``thrust_step`` (T_d 20 -> 60 -> 30 N at 0, 40, 80 s, from the plant's own
``thrust/setpoint``) runs to its end (120 simulated s) in one process and as
three processes; in the last 10 s of each step the true thrust holds the demand
and the estimate holds the true thrust. The windows are taken on the message
stamps (simulated time); every wait is on the sim clock with a wall-clock bound.
A clock that jumps back restarts the estimator's observer and the controller.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.nodes.stamps import ns_to_stamp
from thrust_estimator.testing import RosHarness, make_graph, next_domain_id, stamp_seconds, start_processes

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STALL_S = 30.0  # wall seconds without a tick of the sim clock: the graph has stopped
WALL_BOUND_S = 1800.0  # the whole run at 1/14 of real time
RTF = 5.0  # the plant runs in lockstep with the controller: a loaded machine slows it, drops nothing
DURATION_S = 120.0  # config/scenarios/thrust_step.yaml
PHASES = ((30.0, 40.0, 20.0), (70.0, 80.0, 60.0), (110.0, 120.0, 30.0))  # window [s], T_d [N]
TRACKING = 0.03  # |mean T - T_d| / T_d
ESTIMATION = 0.02  # |mean T^ - mean T| / mean T


@contextmanager
def _graph(kind: str, tmp_path: Path) -> Iterator[tuple[RosHarness, Any]]:
    domain = next_domain_id()
    params = {"plant_simulator": {"real_time_factor": RTF, "publish_setpoint": True}}
    if kind == "in_process":
        with make_graph(use_sim_time=True, parameters=params, domain_id=domain) as graph:
            yield graph.ros, lambda: None
    else:
        with start_processes(
            domain_id=domain, log_dir=tmp_path, use_sim_time=True, parameters=params
        ) as nodes:
            assert nodes.ros is not None
            yield nodes.ros, nodes.check_running


def _mean(msgs: list[WrenchStamped], start: float, end: float) -> float:
    values = [m.wrench.force.x for m in msgs if start <= stamp_seconds(m) < end]
    assert len(values) >= 20, f"only {len(values)} samples in [{start}, {end}) s"
    return sum(values) / len(values)


@pytest.mark.parametrize("kind", ["in_process", "processes"])
def test_thrust_step_under_sim_time(kind: str, tmp_path: Path) -> None:
    with _graph(kind, tmp_path) as (ros, check_running):
        truth = ros.collect("/truth/thrust", WrenchStamped)
        estimate = ros.collect("/thrust/estimate", WrenchStamped)

        progress = {"sim_ns": -1, "wall": time.monotonic()}

        def done() -> bool:
            check_running()
            now_ns = int(ros.clock.now().nanoseconds)
            if now_ns > progress["sim_ns"]:
                progress["sim_ns"], progress["wall"] = now_ns, time.monotonic()
            assert time.monotonic() - progress["wall"] < STALL_S, (
                f"the sim clock stalled at {now_ns * 1e-9:.1f} s: {len(truth)} truth/thrust, "
                f"{len(estimate)} thrust/estimate"
            )
            return bool(estimate) and stamp_seconds(estimate[-1]) >= DURATION_S

        # on the sim clock: the scenario's 120 s and a margin. A loaded machine runs it slower than
        # real time; the failure is a clock that stops (STALL_S), the wall bound only a last resort
        assert ros.spin_until(done, DURATION_S + 10.0, clock=ros.clock, wall_timeout=WALL_BOUND_S), (
            f"thrust_step did not finish: {len(truth)} truth/thrust, {len(estimate)} thrust/estimate, "
            f"sim clock {ros.clock.now().nanoseconds * 1e-9:.1f} s"
        )
    for start, end, demand in PHASES:
        mean_truth, mean_est = _mean(truth, start, end), _mean(estimate, start, end)
        print(f"{kind} [{start:g}, {end:g}) s: T_d {demand:g} N, T {mean_truth:.2f} N, T^ {mean_est:.2f} N")
        assert mean_truth == pytest.approx(demand, rel=TRACKING), "true thrust does not follow T_d"
        assert mean_est == pytest.approx(mean_truth, rel=ESTIMATION), "thrust/estimate does not track T"


def test_a_clock_jumping_back_restarts_the_filters() -> None:
    """/clock and shaft/state go from 10 s back to 2 s: observer re-initialised, controller restarted."""
    with make_graph(
        executables=("estimator", "controller"), use_sim_time=True, domain_id=next_domain_id()
    ) as graph:
        ros = graph.ros
        clock = ros.publisher("/clock", ClockMsg)
        estimates = ros.collect("/thrust/estimate", WrenchStamped)
        commands = ros.collect("/motor/torque_command", Float64)

        def run(t0: float, seconds: float) -> None:
            for k in range(round(seconds * 200)):
                ns = round((t0 + k / 200) * 1e9)
                clock.publish(ClockMsg(clock=ns_to_stamp(ns)))
                ros.publish_joint_state(ns, {"propeller_shaft": (30.0, 1.0)})
                ros.executor.spin_once(timeout_sec=0.001)

        assert ros.wait_for_subscribers(ros.publisher("/shaft/state", JointState), count=2)
        run(10.0, 2.0)
        before = len(estimates)
        assert before > 0
        assert commands
        run(2.0, 2.0)  # the clock and the stamps jump back 10 s
        assert ros.spin_until(lambda: len(estimates) > before + 10)
        assert stamp_seconds(estimates[-1]) < 5.0, "estimates after the jump carry the new stamps"
        values = graph.estimator.diagnostic_values()
        assert int(str(values["reinitialised.time_backwards"])) == 1
        assert float(str(values["staleness_s"])) < 1.0, "staleness is measured on the node's clock"
        assert not graph.controller.stale, "a jump back must not read as stale shaft/state"
        assert all(abs(c.data) < 1e6 for c in commands)


def _commands_matched(ros: RosHarness) -> bool:
    """True once the collector of motor/torque_command has matched the controller's publisher."""
    (sub,) = [s for s in ros.helper_node.subscriptions if s.topic_name == "/motor/torque_command"]
    return bool(sub.get_publisher_count() >= 1)


def _feeder(ros: RosHarness, controller: Any, commands: list[Float64]) -> Any:
    """Feed /clock and shaft/state as a drive does: each sample taken by the controller, and its
    command by ``commands``, before the next.

    One ``spin_once`` per sample would starve the executor (three clock subscriptions, the
    estimator's output and this harness share it): the controller's input queue (``input_depth``
    deep) would fill, and samples published before the clock stops would be taken after it
    stopped, a backlog no drive makes. The silence the tests time is that of the stream.
    """
    clock = ros.publisher("/clock", ClockMsg)

    def taken() -> int:
        return int(str(controller.diagnostic_values()["samples"]))

    def publish_state(ns: int) -> None:
        before, sent = taken(), len(commands)
        ros.publish_joint_state(ns, {"propeller_shaft": (30.0, 1.0)})
        assert ros.spin_until(lambda: taken() > before and len(commands) > sent, timeout=5.0), (
            "shaft/state not taken, or no command for it"
        )

    def run(t0: float, seconds: float, *, states: bool = True) -> None:
        """Publish /clock (and shaft/state when ``states``) every 5 ms of [t0, t0 + seconds)."""
        for k in range(round(seconds * 200)):
            ns = round((t0 + k / 200) * 1e9)
            clock.publish(ClockMsg(clock=ns_to_stamp(ns)))
            if states:
                publish_state(ns)
            ros.executor.spin_once(timeout_sec=0.001)

    return run


def test_a_paused_clock_times_nothing_out() -> None:
    """/clock stops: wall seconds pass, but no timeout of the controller or the estimator fires."""
    with make_graph(
        executables=("estimator", "controller"), use_sim_time=True, domain_id=next_domain_id()
    ) as graph:
        ros = graph.ros
        commands = ros.collect("/motor/torque_command", Float64)
        run = _feeder(ros, graph.controller, commands)
        assert ros.wait_for_subscribers(ros.publisher("/shaft/state", JointState), count=2)
        assert ros.spin_until(lambda: _commands_matched(ros))
        run(10.0, 1.0)
        assert commands
        ros.spin_for(1.5)  # wall time: longer than input_timeout (0.2 s) and the estimator's 1 s
        assert not graph.controller.stale, "a paused clock is no reason to declare shaft/state stale"
        assert all(c.data != 0.0 for c in commands), "no zero command while the clock stands still"
        assert float(str(graph.estimator.diagnostic_values()["staleness_s"])) < 0.1
        run(11.0, 0.5, states=False)  # the clock goes on without shaft/state: now it is stale
        assert ros.spin_until(lambda: graph.controller.stale, timeout=5.0)
        assert commands[-1].data == 0.0
        assert float(str(graph.estimator.diagnostic_values()["staleness_s"])) >= 0.4


def test_a_clock_jumping_back_restarts_the_stale_check() -> None:
    """After a jump back the stale check (and its warning) counts from the jump, not the old time."""
    with make_graph(
        executables=("estimator", "controller"), use_sim_time=True, domain_id=next_domain_id()
    ) as graph:
        ros = graph.ros
        commands = ros.collect("/motor/torque_command", Float64)
        run = _feeder(ros, graph.controller, commands)
        assert ros.wait_for_subscribers(ros.publisher("/shaft/state", JointState), count=2)
        assert ros.spin_until(lambda: _commands_matched(ros))
        run(10.0, 1.0)
        run(11.0, 0.5, states=False)
        assert ros.spin_until(lambda: graph.controller.stale, timeout=5.0)
        warnings = int(str(graph.controller.diagnostic_values()["stale_warnings"]))
        assert warnings == 1
        run(2.0, 1.0)  # the clock and the samples jump back 9.5 s: fresh input
        assert not graph.controller.stale
        zeros = sum(1 for c in commands if c.data == 0.0)
        run(3.0, 0.5, states=False)  # 0.5 s of the new clock without samples: stale again, warned again
        assert ros.spin_until(lambda: graph.controller.stale, timeout=5.0)
        assert sum(1 for c in commands if c.data == 0.0) == zeros + 1
        values = graph.controller.diagnostic_values()
        assert values["clock_jumps_back"] == 1
        assert values["stale_warnings"] == warnings + 1, "the warning's throttle must not outlast a jump back"
        assert float(str(graph.estimator.diagnostic_values()["staleness_s"])) < 1.0
