"""Each node parameter's description and range come from describe(): descriptors, YAML comments, docs.

No rclpy here (``node_parameters`` is pure data); test/nodes/test_binder.py reads the descriptors back
from the three live nodes.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

from thrust_estimator.config import flatten, unflatten
from thrust_estimator.config import parameters as node_params
from thrust_estimator.config.parameters import (
    NODES,
    JointSettings,
    NodeParameter,
    node_defaults,
    node_parameters,
    node_specs,
)
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import ParamSpec, describe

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
    # the plant's joint name may change at run time; the set of joints it simulates may not
    assert [p.name for p in node_parameters("plant_simulator") if p.read_only] == ["joint_names"]
    assert [p.name for p in node_parameters("thrust_estimator") if p.read_only] == [
        "joint_name",
        "input_depth",
        "joint_names",
    ]
    for node in ("thrust_estimator", "shaft_speed_controller"):
        (depth,) = [p for p in node_parameters(node) if p.name == "input_depth"]
        assert depth.read_only
        assert depth.default == 20
        assert depth.spec is describe(JointSettings)["input_depth"]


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


def _build(node: str) -> Any:
    from thrust_estimator.config.parameters import build_simulator_config
    from thrust_estimator.core.controller import ControllerConfig
    from thrust_estimator.core.estimator import EstimatorParams

    return {
        "thrust_estimator": EstimatorParams.from_mapping,
        "shaft_speed_controller": ControllerConfig.from_mapping,
        "plant_simulator": build_simulator_config,
    }[node]


@pytest.mark.parametrize("node", sorted(NODES))
def test_a_value_beyond_a_declared_range_is_refused_by_the_build_too(node: str) -> None:
    """rclpy enforces the declared range; the build must agree (and holds the defaults)."""
    params = [p for p in node_parameters(node) if not p.read_only]
    values = {p.name: p.default for p in params}
    build = _build(node)
    build(unflatten(values))
    for p in params:
        if p.bounds is None:
            continue
        low, high = p.bounds
        assert low <= p.default <= high, p.name
        step = 1.0 if p.integer else 1e-3
        candidates = (low - step * (1.0 + abs(low)), high + step * (1.0 + abs(high)))
        for value in [v for v in candidates if math.isfinite(v)]:
            with pytest.raises(ParameterError) as info:
                build(unflatten({**values, p.name: round(value) if p.integer else value}))
            assert info.value.name == p.name
