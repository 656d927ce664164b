"""The three nodes take a propeller by name (``propeller.series``) and switch to it at run time."""

from __future__ import annotations

from typing import Any

import pytest
from harness import RosHarness
from rclpy.parameter import Parameter as _Parameter

from thrust_estimator.core.series import four_quadrant_set, series_fit
from thrust_estimator.nodes.controller import ControllerNode
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode

Parameter: Any = _Parameter  # rclpy's constructor is untyped

pytestmark = pytest.mark.ros

B4_55 = {"propeller.series": "B4-55", "propeller.pitch_ratio": 1.0, "propeller.diameter": 0.3}


def _overrides(values: dict[str, Any]) -> list[Any]:
    return [Parameter(k, value=v) for k, v in values.items()]


def test_estimator_controller_and_plant_start_with_a_b4_55() -> None:
    with RosHarness() as ros:
        est = ros.add(EstimatorNode(context=ros.context, parameter_overrides=_overrides(B4_55)))
        ctrl = ros.add(ControllerNode(context=ros.context, parameter_overrides=_overrides(B4_55)))
        plant = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=_overrides(B4_55)))
        assert est.params.propeller.diameter == 0.3
        assert est.params.propeller.forward.kt_at(0.0) == pytest.approx(0.4179, abs=1e-4)
        assert ctrl.params.propeller.alpha1 == pytest.approx(series_fit("B4-55", 1.0).alpha1)
        assert plant.config.plant.propeller == four_quadrant_set("B4-55", 1.0, 0.3, 1000.0)


def test_a_series_set_at_run_time_replaces_the_tables_and_a_bad_one_is_refused() -> None:
    with RosHarness() as ros:
        est = ros.add(EstimatorNode(context=ros.context))
        before = est.params.propeller
        result = est.set_parameters([Parameter("propeller.series", value="B4-70X")])[0]
        assert not result.successful
        assert "propeller.series" in result.reason
        assert est.params.propeller == before
        result = est.set_parameters([Parameter("propeller.series", value="B5-75")])[0]
        assert result.successful, result.reason
        assert est.params.propeller.forward.kt_at(0.0) == pytest.approx(0.4762, abs=1e-4)
        result = est.set_parameters([Parameter("propeller.pitch_ratio", value=0.8)])[0]
        assert not result.successful
        assert "no four-quadrant set of B5-75" in result.reason


def test_a_params_file_with_a_series_and_tables_or_one_direction_stops_the_node(tmp_path: Any) -> None:
    import copy

    import yaml

    from thrust_estimator.config.parameters import node_parameters
    from thrust_estimator.config.ros_args import check_ros_args
    from thrust_estimator.core.errors import ParameterError

    declared = [p.name for p in node_parameters("thrust_estimator")]
    table = {"j": [0.0, 1.0], "kt": [0.4, 0.0], "kq": [0.06, 0.02]}
    for name, prop, text in (
        # a copy for reverse: one object twice would be dumped as an alias, which params files refuse
        ("both", {"series": "B4-55", "forward": table, "reverse": copy.deepcopy(table)}, "names a series"),
        ("one", {"forward": table}, "propeller.reverse = None: is required with propeller.forward"),
    ):
        path = tmp_path / f"{name}.yaml"
        path.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"propeller": prop}}}))
        argv = ["estimator", "--ros-args", "--params-file", str(path)]
        with pytest.raises(ParameterError) as err:
            check_ros_args(argv, "thrust_estimator", declared)
        assert str(err.value).startswith(f"{path}: propeller.")
        assert text in str(err.value)
    ok = tmp_path / "ok.yaml"
    ok.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"propeller": {"series": "B4-55"}}}}))
    assert (
        check_ros_args(["estimator", "--ros-args", "--params-file", str(ok)], "thrust_estimator", declared)
        == []
    )


def test_one_joint_of_several_can_name_its_own_series() -> None:
    from thrust_estimator.config import deep_merge
    from thrust_estimator.config.parameters import build_per_joint, node_defaults
    from thrust_estimator.core.estimator import EstimatorParams

    nested = deep_merge(
        node_defaults("thrust_estimator"), {"joints": {"stbd": {"propeller": {"series": "B4-55"}}}}
    )
    built = build_per_joint(EstimatorParams.from_mapping, nested, ["port", "stbd"])
    assert built["stbd"].propeller.forward.kt_at(0.0) == pytest.approx(0.4179, abs=1e-4)
    assert (
        built["port"].propeller == EstimatorParams.from_mapping(node_defaults("thrust_estimator")).propeller
    )


@pytest.mark.parametrize(
    ("node_class", "name", "value"),
    [
        (EstimatorNode, "propeller.forward.kt", [0.5, 0.0]),
        (ControllerNode, "propeller.alpha1", 0.3),
        (PlantSimulatorNode, "propeller.four_quadrant.a_t", [0.1, 0.2]),
        (PlantSimulatorNode, "propeller.reverse.j", [0.0, 1.0]),
    ],
)
def test_a_table_edit_while_a_series_is_set_is_refused(node_class: Any, name: str, value: Any) -> None:
    with RosHarness() as ros:
        node = ros.add(node_class(context=ros.context, parameter_overrides=_overrides(B4_55)))
        before = node.get_parameter(name).value
        config = node._binder.value
        (result,) = node.set_parameters([Parameter(name, value=value)])
        assert not result.successful
        assert result.reason.startswith(f"{name} = "), result.reason
        assert "propeller.series is set ('B4-55')" in result.reason
        assert "\n" not in result.reason
        assert node.get_parameter(name).value == before
        assert node._binder.value is config  # the node keeps running on its last good configuration
        (ok,) = node.set_parameters([Parameter("propeller.diameter", value=0.31)])
        assert ok.successful, ok.reason  # another key is still accepted


def test_a_table_edit_with_the_series_cleared_in_the_same_request_is_accepted() -> None:
    with RosHarness() as ros:
        est = ros.add(EstimatorNode(context=ros.context, parameter_overrides=_overrides(B4_55)))
        kt = list(est.get_parameter("propeller.forward.kt").value)
        kt[0] += 0.01
        result = est.set_parameters_atomically(
            [Parameter("propeller.series", value=""), Parameter("propeller.forward.kt", value=kt)]
        )
        assert result.successful, result.reason
        assert est.params.propeller.forward.kt[0] == pytest.approx(kt[0])
