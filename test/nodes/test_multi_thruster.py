"""Two thrusters, one set of nodes each: /port and /stbd share /joint_states, no cross-talk.

Each namespace runs plant simulator, controller and estimator from the shipped YAML files
unchanged (their node keys ``/**/<node>`` apply under any namespace); ``joint_name`` picks
the thruster's joint, every node's ``shaft/state`` is remapped to the one ``/joint_states``,
so each node also sees the other thruster's JointStates and must ignore them. Port follows
20 N, starboard 40 N; in the last simulated seconds each true thrust holds its own demand
and each estimate its own true thrust.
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


def _one_thread_parameters(joint: str) -> dict[str, dict[str, Any]]:
    """Six nodes on one executor: sized so that a starved thread delays samples, never drops them.

    Both plants' samples share /joint_states (every node takes both): an input queue of 200, a
    lockstep step that waits up to 5 s for its command, and a silence of 2 s
    of port's clock (which runs ahead of starboard's samples whenever port is served first)
    before a controller's input is stale.
    """
    p = _parameters(joint, True)
    p["plant_simulator"]["lockstep_timeout"] = 5.0
    p["estimator"]["input_depth"] = 200
    p["controller"].update(input_depth=200, input_timeout=2.0)
    return p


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
    """One thread runs six nodes: on /clock (port's plant), each plant in lockstep with its controller.

    So a loaded machine slows the simulation instead of letting a controller's input time out.
    How closely each loop tracks its demand is asserted by the test with one process per node:
    with one thread for six nodes on a machine loaded by three to six busy processes the tracking error
    was seen at +10 to +80 % (estimates still within 5 % of the true thrust); here each estimate
    follows its own thruster's thrust and port's thrust stays below starboard's.
    """
    port = te_make_graph(
        namespace="port", remaps=SHARED, parameters=_one_thread_parameters("port"), use_sim_time=True
    )
    stbd_params = _one_thread_parameters("stbd")
    stbd_params["plant_simulator"]["publish_clock"] = False  # one clock: port's plant
    stbd = te_make_graph(
        namespace="stbd", remaps=SHARED, parameters=stbd_params, use_sim_time=True, ros=port.ros
    )
    _run_two_loops(port.ros, tracking=False)
    for graph, other in ((port, "stbd"), (stbd, "port")):
        values = graph.estimator.diagnostic_values()
        assert int(str(values["other_joints"])) > 0, f"the {other} JointStates reach this estimator"
        assert not [k for k in values if k.startswith("malformed.")], "another joint is not malformed"
        controls = graph.controller.diagnostic_values()
        assert int(str(controls["other_joints"])) > 0
        assert controls["malformed"] == 0
        assert graph.plant.joint_names == [graph.namespace.strip("/")]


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
