"""The plant_simulator node takes open-water tables, as batch ``simulate --params`` does."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import yaml
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter as _Parameter

import thrust_estimator
from thrust_estimator.config.parameters import node_parameters
from thrust_estimator.config.ros_args import check_ros_args
from thrust_estimator.config.scenario import load_plant_params, load_scenario
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.series import series_tables, tables_to_four_quadrant
from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode
from thrust_estimator.nodes.stamps import stamp_to_ns
from thrust_estimator.runs.simulation import SimulationStep, run_simulation
from thrust_estimator.testing import RosHarness, make_graph

Parameter: Any = _Parameter  # rclpy's constructor is untyped

pytestmark = pytest.mark.ros

BIN = Path(sys.executable).parent
SCENARIO = "open_water_test"  # speed mode: no command needed, the node and the batch run alike
SEED = 3
D, RHO = 0.25, 1000.0


def _tables(series: str, pitch_ratio: float = 1.0) -> dict[str, Any]:
    tables = series_tables(series, pitch_ratio, D, RHO).to_mapping()
    return {"forward": tables["forward"], "reverse": tables["reverse"]}


def _params_file(path: Path, propeller: dict[str, Any], **params: Any) -> Path:
    body = {"propeller": {"diameter": D, "water_density": RHO, **propeller}, **params}
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": body}}))
    return path


@pytest.mark.slow
def test_a_plant_node_given_b4_55_tables_runs_as_batch_simulate(tmp_path: Path) -> None:
    path = _params_file(tmp_path / "b4_55.yaml", _tables("B4-55"), scenario=SCENARIO, seed=SEED)
    declared = [p.name for p in node_parameters("plant_simulator")]
    assert (
        check_ros_args(
            ["plant_simulator", "--ros-args", "--params-file", str(path)], "plant_simulator", declared
        )
        == []
    )
    scenario = load_scenario(SCENARIO)
    params = load_plant_params(path, overrides=scenario.plant_overrides)
    assert params.propeller == tables_to_four_quadrant(series_tables("B4-55", 1.0, D, RHO))
    batch: dict[int, tuple[float, float]] = {}

    def keep(step: SimulationStep) -> None:
        batch[step.stamp_ns] = (step.sample.thrust, step.sample.torque)

    # 20 s of the batch: a reader matching the node's writer late (a loaded machine) still sees 100 of them
    run_simulation(params, scenario, rate_hz=200.0, duration=20.0, seed=SEED, on_sample=keep)
    with make_graph(
        executables=["plant_simulator"],
        params_files={"plant_simulator": path},
        parameters={"plant_simulator": {"real_time_factor": 4.0}},
    ) as graph:
        truth = graph.ros.collect("truth/thrust", WrenchStamped)
        plant = graph.plant
        assert plant.config.plant.propeller == params.propeller  # the same fit of the same tables
        assert plant.get_parameter("propeller.four_quadrant.a_t").value == []  # the tables replace it
        on_grid = lambda: [m for m in truth if stamp_to_ns(m.header.stamp) in batch]  # noqa: E731
        assert graph.ros.spin_until(lambda: len(on_grid()) >= 100, timeout=60.0), len(truth)
        received = on_grid()
    got = [(stamp_to_ns(m.header.stamp), m.wrench.force.x, m.wrench.torque.x) for m in received]
    assert len(got) >= 100  # a best-effort reader may miss a few; the rest lie on the batch grid
    for ts, thrust, torque in got:
        assert (thrust, torque) == pytest.approx(batch[ts], rel=1e-9, abs=1e-9), ts
    assert max(abs(t) for _, t, _ in got) > 1.0  # the propeller is loaded: a real comparison


def test_tables_and_coefficients_or_a_series_in_one_file_are_refused(tmp_path: Path) -> None:
    shipped = load_plant_params().propeller.to_mapping()["four_quadrant"]
    both = _params_file(tmp_path / "both.yaml", {**_tables("B4-55"), "four_quadrant": shipped})
    checkout = str(Path(thrust_estimator.__file__).resolve().parents[1])  # the package under test
    path = os.pathsep.join(p for p in (checkout, os.environ.get("PYTHONPATH", "")) if p)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF", PYTHONPATH=path)
    proc = subprocess.run(
        [str(BIN / "plant_simulator"), "--ros-args", "--params-file", str(both)],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    rule = "give either propeller.four_quadrant or the tables, not both"
    assert lines == [f"error: {both}: propeller.forward = '...': {rule}"]
    series = _params_file(tmp_path / "series.yaml", {**_tables("B4-55"), "series": "B4-55"})
    declared = [p.name for p in node_parameters("plant_simulator")]
    with pytest.raises(ParameterError, match=r"names a series; give either the series or propeller\.forward"):
        check_ros_args(
            ["plant_simulator", "--ros-args", "--params-file", str(series)], "plant_simulator", declared
        )


def _table_params(tables: dict[str, Any]) -> list[Any]:
    return [
        Parameter(f"propeller.{d}.{k}", value=list(tables[d][k]))
        for d in ("forward", "reverse")
        for k in ("j", "kt", "kq")
    ]


@pytest.mark.slow
def test_a_table_set_at_run_time_is_refitted_and_applied_as_one(tmp_path: Path) -> None:
    with RosHarness() as ros:
        overrides = [
            Parameter("propeller.diameter", value=D),
            Parameter("propeller.water_density", value=RHO),
        ]
        plant = ros.add(
            PlantSimulatorNode(
                context=ros.context, parameter_overrides=overrides + _table_params(_tables("B4-55"))
            )
        )
        truth = ros.collect("truth/thrust", WrenchStamped)
        assert ros.spin_until(lambda: len(truth) >= 3)
        before = plant.config.plant.propeller
        request = SetParameters.Request(
            parameters=[p.to_parameter_msg() for p in _table_params(_tables("B4-70", 0.8))]
        )  # one service request, as a client without rclpy's node API sends it
        response = ros.call("/plant_simulator/set_parameters", SetParameters, request)
        assert response is not None
        assert all(r.successful for r in response.results), [r.reason for r in response.results]
        assert plant.config.plant.propeller == tables_to_four_quadrant(series_tables("B4-70", 0.8, D, RHO))
        assert plant.config.plant.propeller != before
        n = len(truth)
        assert ros.spin_until(lambda: len(truth) >= n + 3)  # running on the new propeller
        result = plant.set_parameters_atomically(_table_params(_tables("B4-55")))
        assert result.successful, result.reason
        assert plant.config.plant.propeller == before
        now = plant.config.plant.propeller
        (short,) = plant.set_parameters([Parameter("propeller.forward.j", value=[0.0, 0.5, 1.0])])
        assert not short.successful  # one key of a table alone: the lengths disagree
        assert short.reason.startswith("propeller.forward.kt = "), short.reason
        assert plant.config.plant.propeller == now
        (both,) = plant.set_parameters([Parameter("propeller.four_quadrant.a_t", value=[0.1, 0.2])])
        assert not both.successful
        assert "give either propeller.four_quadrant or the tables, not both" in both.reason
        assert plant.config.plant.propeller == now

        shipped = ros.add(PlantSimulatorNode(context=ros.context))  # the shipped coefficients
        result = shipped.set_parameters_atomically(_table_params(_tables("B4-55")))
        assert not result.successful
        assert "give either propeller.four_quadrant or the tables, not both" in result.reason
        assert shipped.config.plant.propeller == load_plant_params().propeller
