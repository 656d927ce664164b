"""Two thrusters, controller and estimator each under /port and /stbd, on one /joint_states: no cross-talk.

Every node runs from the shipped YAML files unchanged (their node keys ``/**/<node>`` apply
under any namespace); ``joint_name`` picks the thruster's joint, and every node's
``shaft/state`` is remapped to the one ``/joint_states``. With one process per node, each
namespace has its own plant, so each node also sees the other thruster's JointStates and must
ignore them; in one process, one plant node simulates both and each node reads its own joint
out of every JointState. Port follows 20 N, starboard 40 N; in the last simulated seconds each
true thrust holds its own demand and each estimate its own true thrust.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from geometry_msgs.msg import WrenchStamped

from thrust_estimator.testing import RosHarness, stamp_seconds

pytestmark = [pytest.mark.ros, pytest.mark.slow]

DEMAND = {"port": 20.0, "stbd": 40.0}  # T_d [N]
SETTLED = (5.0, 8.0)  # window of simulated time [s] the means are taken over
SHARED = {"shaft/state": "/joint_states"}


def _parameters(joint: str, lockstep: bool) -> dict[str, dict[str, Any]]:
    plant: dict[str, Any] = {"joint_name": joint, "lockstep": lockstep, "real_time_factor": 2.0}
    return {"plant_simulator": plant, "estimator": {"joint_name": joint}, "controller": {"joint_name": joint}}


def _mean(msgs: list[WrenchStamped]) -> float:
    values = [m.wrench.force.x for m in msgs if SETTLED[0] <= stamp_seconds(m) < SETTLED[1]]
    assert len(values) >= 20, f"only {len(values)} samples in {SETTLED} s"
    return sum(values) / len(values)


def _run_two_loops(
    ros: RosHarness, check: Callable[[], None] = lambda: None, *, tracking: bool = True
) -> None:
    truth = {j: ros.collect(f"/{j}/truth/thrust", WrenchStamped) for j in DEMAND}
    estimate = {j: ros.collect(f"/{j}/thrust/estimate", WrenchStamped) for j in DEMAND}

    def settled() -> bool:
        check()
        for joint, demand in DEMAND.items():
            ros.publish_setpoint(demand, topic=f"/{joint}/thrust/setpoint")
        return all(bool(e) and stamp_seconds(e[-1]) >= SETTLED[1] for e in estimate.values())

    assert ros.spin_until(settled, 120.0), {j: len(e) for j, e in estimate.items()}
    means: dict[str, float] = {}
    for joint, demand in DEMAND.items():
        mean_truth, mean_est = _mean(truth[joint]), _mean(estimate[joint])
        print(f"{joint}: T_d {demand:g} N, T {mean_truth:.2f} N, T^ {mean_est:.2f} N")
        if tracking:
            assert mean_truth == pytest.approx(demand, rel=0.1), (
                f"{joint}: true thrust does not follow its T_d"
            )
        assert mean_est == pytest.approx(mean_truth, rel=0.1), f"{joint}: estimate does not follow its thrust"
        means[joint] = mean_truth
    # each loop drives its own thruster: port's demand is half starboard's, and so is its thrust
    assert means["port"] < 0.8 * means["stbd"], means


def test_two_closed_loops_in_one_process(te_make_graph: Callable[..., Any]) -> None:
    """One thread runs five nodes: one plant node simulates both thrusters (``joint_names``).

    Its one ``/joint_states`` holds both joints, its one ``/clock`` times every node, and each step
    waits for both controllers' commands (lockstep), so a loaded machine slows the simulation
    instead of letting one loop's samples fall behind the other's clock.
    """
    plant = {
        "joint_names": list(DEMAND),
        "lockstep": True,
        "lockstep_timeout": 5.0,
        "real_time_factor": 2.0,
    }
    shared = {**SHARED, "vessel/velocity": "/vessel/velocity"}  # the plant's: the first joint's
    ros = te_make_graph(
        executables=("plant_simulator",),
        remaps=SHARED,
        parameters={"plant_simulator": plant},
        use_sim_time=True,
    ).ros
    graphs = {
        joint: te_make_graph(
            executables=("estimator", "controller"),
            namespace=joint,
            remaps=shared,
            parameters={"estimator": {"joint_name": joint}, "controller": {"joint_name": joint}},
            use_sim_time=True,
            ros=ros,
        )
        for joint in DEMAND
    }
    _run_two_loops(ros)
    for joint, graph in graphs.items():
        values = graph.estimator.diagnostic_values()
        assert values["other_joints"] == 0, f"{joint}: every JointState holds its joint"
        assert not [k for k in values if k.startswith("malformed.")], f"{joint}: two joints are not malformed"
        controls = graph.controller.diagnostic_values()
        assert (controls["other_joints"], controls["malformed"]) == (0, 0), joint


def test_two_closed_loops_as_processes(te_start_processes: Callable[..., Any]) -> None:
    """Six processes on port's /clock, each plant in lockstep with its controller (robust under load)."""
    port = te_start_processes(
        namespace="port", remaps=SHARED, parameters=_parameters("port", True), use_sim_time=True
    )
    stbd_params = _parameters("stbd", True)
    stbd_params["plant_simulator"]["publish_clock"] = False  # one clock: port's plant
    stbd = te_start_processes(namespace="stbd", remaps=SHARED, parameters=stbd_params, use_sim_time=True)
    assert port.ros is not None

    def running() -> None:
        port.check_running()
        stbd.check_running()

    _run_two_loops(port.ros, running)
