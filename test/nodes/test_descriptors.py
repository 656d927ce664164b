"""Each node parameter's description and range come from describe(): descriptors, YAML comments, docs.

Most of these run without rclpy (``node_parameters`` is pure data); the last one reads the
descriptors back from the three live nodes.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from thrust_estimator.config import flatten
from thrust_estimator.core.validation import ParamSpec, describe
from thrust_estimator.nodes import parameters as node_params
from thrust_estimator.nodes.parameters import (
    NODES,
    JointSettings,
    NodeParameter,
    node_defaults,
    node_parameters,
    node_specs,
)

ROOT = Path(__file__).resolve().parents[2]


def _script(name: str) -> ModuleType:
    """Import scripts/<name>.py as a module (the scripts are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


tables = _script("make_param_tables")


@pytest.mark.parametrize("node", sorted(NODES))
def test_every_parameter_has_a_description_and_the_range_of_its_spec(node: str) -> None:
    params = node_parameters(node)
    names = [p.name for p in params]
    assert names == list(flatten(node_defaults(node)))
    assert len(set(names)) == len(names)
    specs = node_specs(node)
    for p in params:
        assert p.description, f"{node}: {p.name} has no description"
        spec = specs.get(p.name)
        if spec is None:
            continue
        assert p.spec is spec
        assert p.description == spec.describe()
        if spec.kind in ("float", "int") and (spec.low is not None or spec.high is not None):
            assert p.bounds == spec.bounds, p.name
            assert p.integer == (spec.kind == "int")
        else:
            assert p.bounds is None, p.name


@pytest.mark.xfail(strict=True, reason="until the estctl and plant branches give every class param() fields")
@pytest.mark.parametrize("node", sorted(NODES))
def test_describe_covers_every_parameter(node: str) -> None:
    missing = [name for name in flatten(node_defaults(node)) if name not in node_specs(node)]
    assert not missing, f"{node}: no ParamSpec for {missing}"


def test_joint_name_is_a_read_only_node_setting() -> None:
    for node in ("thrust_estimator", "shaft_speed_controller"):
        (joint,) = [p for p in node_parameters(node) if p.name == "joint_name"]
        assert joint.read_only
        assert joint.default == "propeller_shaft"
        assert joint.spec is describe(JointSettings)["joint_name"]
    assert not any(p.read_only for p in node_parameters("plant_simulator"))


def test_node_parameters_module_imports_no_rclpy() -> None:
    source = Path(node_params.__file__).read_text(encoding="utf-8")
    assert "rclpy" not in source.replace("no rclpy", "")


# -- docs tables -----------------------------------------------------------------------------------

_FIXTURE = [
    NodeParameter("joint_name", "shaft", "joint", read_only=True),
    NodeParameter.of(
        "observer.tau1",
        10.0,
        ParamSpec(doc="time constant", unit="s", low=0.0, low_open=True),
    ),
    NodeParameter("table", [1.0, 2.0, 3.0, 4.0, 5.0], "a | b"),
]


def test_parameter_table_rows() -> None:
    text = tables.parameter_table(_FIXTURE)
    assert text.splitlines() == [
        "| key | default | unit | rule | description |",
        "| --- | --- | --- | --- | --- |",
        "| `joint_name` | `shaft` |  | read-only | joint |",
        "| `observer.tau1` | 10.0 | s | > 0 | time constant |",
        "| `table` | 5 values |  |  | a \\| b |",
    ]


def test_fill_replaces_only_the_block_of_the_node() -> None:
    est, plant = "thrust_estimator", "plant_simulator"
    page = (
        "# Estimator\n\nintro\n\n"
        f"{tables.begin_marker(est)}\n| old | table |\n{tables.end_marker(est)}\n"
        f"\n{tables.begin_marker(plant)}\nkept\n{tables.end_marker(plant)}\n\nafter\n"
    )
    new = tables.fill(page, "thrust_estimator", "| new |\n")
    assert new == page.replace("| old | table |\n", "| new |\n")
    assert tables.blocks(new) == {"thrust_estimator": "| new |\n", "plant_simulator": "kept\n"}
    assert tables.fill(new, "thrust_estimator", "| new |\n") == new
    with pytest.raises(ValueError, match="no block"):
        tables.fill("# no markers\n", "thrust_estimator", "| new |\n")
    with pytest.raises(ValueError, match="is not a node"):
        tables.render_page(f"{tables.begin_marker('nobody')}\n{tables.end_marker('nobody')}\n")
    filled = tables.render_page(page)
    assert tables.blocks(filled)["thrust_estimator"] == tables.parameter_table(
        node_parameters("thrust_estimator")
    )


@pytest.mark.parametrize("node", sorted(NODES))
def test_docs_tables_are_up_to_date(node: str) -> None:
    page = ROOT / "docs" / tables.PAGES[node]
    if not page.is_file():  # the page is not written yet: nothing can be out of date
        assert not any(
            node in tables.blocks(p.read_text(encoding="utf-8")) for p in (ROOT / "docs").glob("*.md")
        )
        return
    found = tables.blocks(page.read_text(encoding="utf-8"))
    assert node in found, f"{page.name} has no {tables.begin_marker(node)} block"
    assert found[node] == tables.parameter_table(node_parameters(node)), (
        f"{page.name}: run scripts/make_param_tables.py"
    )


# -- the live nodes ----------------------------------------------------------------------------------


_ROS_OWN = {"use_sim_time", "start_type_description_service"}  # declared by rclpy itself


def _node(name: str, context: Any) -> Any:
    if name == "thrust_estimator":
        from thrust_estimator.nodes.estimator import EstimatorNode

        return EstimatorNode(context=context)
    if name == "shaft_speed_controller":
        from thrust_estimator.nodes.controller import ControllerNode

        return ControllerNode(context=context)
    from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode

    return PlantSimulatorNode(context=context)


@pytest.mark.ros
@pytest.mark.parametrize("node_name", sorted(NODES))
def test_live_descriptors_equal_the_specs(node_name: str) -> None:
    from harness import RosHarness
    from rclpy.parameter import Parameter

    with RosHarness() as ros:
        node = ros.add(_node(node_name, ros.context))
        expected = {p.name: p for p in node_parameters(node_name)}
        declared = set(node.get_parameters_by_prefix("")) - _ROS_OWN
        assert declared == set(expected)
        for name, p in expected.items():
            d = node.describe_parameter(name)
            assert d.description == p.description, name
            assert d.read_only == p.read_only, name
            if p.bounds is None:
                assert not d.floating_point_range, name
                assert not d.integer_range, name
            elif p.integer:
                low, high = p.bounds
                r = d.integer_range[0]
                assert r.from_value == (int(low) if math.isfinite(low) else -(2**63)), name
                assert r.to_value == (int(high) if math.isfinite(high) else 2**63 - 1), name
            else:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == p.bounds, name
        result = node.set_parameters([Parameter("no_such.parameter", value=1.0)])[0]
        assert not result.successful
        assert result.reason == "no_such.parameter = 1.0: is not a known parameter"
