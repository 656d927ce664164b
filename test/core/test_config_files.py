"""The shipped YAML files: config/propellers/b4_70.yaml and the generated config/<node>.yaml files."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.propeller import OpenWaterPropeller
from thrust_estimator.core.shaft import Shaft

ROOT = Path(__file__).resolve().parents[2]
B4_70 = ROOT / "config" / "propellers" / "b4_70.yaml"
ESTIMATOR = ROOT / "config" / "estimator.yaml"
SCRIPT = ROOT / "scripts" / "make_estimator_config.py"
REFERENCE = ROOT / "test" / "data" / "reference"  # published figures, source in its README.md
CONTROLLER = ROOT / "config" / "controller.yaml"
PLANT = ROOT / "config" / "plant_simulator.yaml"


def _load(path: Path) -> Any:
    with path.open(encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def _params() -> dict[str, Any]:
    data = _load(ESTIMATOR)
    assert list(data) == ["/**/thrust_estimator"]
    assert list(data["/**/thrust_estimator"]) == ["ros__parameters"]
    params: dict[str, Any] = data["/**/thrust_estimator"]["ros__parameters"]
    return params


def _walk(node: Any, path: str = "") -> list[tuple[str, Any]]:
    if isinstance(node, dict):
        return [item for k, v in node.items() for item in _walk(v, f"{path}.{k}" if path else str(k))]
    if isinstance(node, list):
        return [item for i, v in enumerate(node) for item in _walk(v, f"{path}[{i}]")]
    return [(path, node)]


@pytest.mark.parametrize("path", [B4_70, ESTIMATOR])
def test_every_number_is_a_float(path: Path) -> None:
    leaves = _walk(_load(path))
    assert leaves
    for name, value in leaves:
        if name.endswith(".enabled"):  # a switch (speed_aid.enabled), not a number
            assert isinstance(value, bool), name
            continue
        assert isinstance(value, float), f"{name} = {value!r} is not a float"
        assert math.isfinite(value), name
    # and written with a decimal point (ROS 2 reads '1e-3' or '1' as another type)
    text = "\n".join(line.split("#", 1)[0] for line in path.read_text(encoding="utf-8").splitlines())
    for token in re.findall(r"(?<![\w.])[-+]?\d[\w.+-]*", text):
        assert "." in token, token


def test_b4_70_file_layout() -> None:
    """The propeller file; its check values are in test_four_quadrant.py (test_published_check_values)."""
    data = _load(B4_70)
    assert data["diameter"] == 0.25
    assert data["water_density"] == 1000.0
    p = FourQuadrantPropeller.from_mapping(data)
    assert p.a_t.shape == (21,)


def test_b4_70_matches_reference_table() -> None:
    table = np.loadtxt(REFERENCE / "four_quadrant_b4_70.tsv", skiprows=1)
    assert table.shape == (21, 5)
    np.testing.assert_array_equal(table[:, 0], np.arange(21))
    fq = _load(B4_70)["four_quadrant"]
    for col, key in enumerate(("a_t", "b_t", "a_q", "b_q"), start=1):
        np.testing.assert_array_equal(np.array(fq[key]), table[:, col])


def test_estimator_file_layout_and_values() -> None:
    params = _params()
    prop = OpenWaterPropeller.from_mapping(params["propeller"])
    assert prop.diameter == 0.25
    assert prop.water_density == 1000.0
    assert prop.forward.j_min == -1.5
    assert prop.forward.j_max == pytest.approx(1.1)
    assert prop.reverse.j_min == -1.5
    assert prop.reverse.j_max == pytest.approx(0.9)
    assert np.max(np.diff(prop.forward.j)) <= 0.05 + 1e-9
    assert np.max(np.diff(prop.reverse.j)) <= 0.05 + 1e-9
    shaft = Shaft.from_mapping(params["shaft"])
    assert shaft.inertia == 6.07e-3
    assert shaft.gear_ratio == 1.0
    f = shaft.friction
    assert (f.kf1, f.kf2, f.kf3, f.kf4, f.epsilon) == (0.397, 9.28e-3, 6.61e-3, 8.94e-2, 1.0e-3)
    assert params["observer"] == {"l1": 3.0, "l2": 80.0, "tau1": 10.0}


def test_estimator_tables_equal_core_computation() -> None:
    prop = OpenWaterPropeller.from_mapping(_params()["propeller"])
    fq = FourQuadrantPropeller.from_mapping(_load(B4_70))
    for curve, reverse in ((prop.forward, False), (prop.reverse, True)):
        kt, kq = fq.kt_kq(curve.j, reverse=reverse)
        np.testing.assert_allclose(curve.kt, kt, rtol=0, atol=1e-6)
        np.testing.assert_allclose(curve.kq, kq, rtol=0, atol=1e-6)


@pytest.mark.parametrize(("script", "shipped"), [("estimator", ESTIMATOR), ("controller", CONTROLLER)])
def test_script_regenerates_the_shipped_file(script: str, shipped: Path, tmp_path: Path) -> None:
    """Values and comments (the parameters' descriptions) are what the generator writes today."""
    out = tmp_path / shipped.name
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / f"make_{script}_config.py"),
            "config/propellers/b4_70.yaml",
            str(out),
        ],
        cwd=ROOT,
        check=True,
        capture_output=True,
    )
    assert out.read_text(encoding="utf-8") == shipped.read_text(encoding="utf-8")


def test_plant_file_comments_are_the_descriptions() -> None:
    script = ROOT / "scripts" / "make_plant_config.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--check", str(PLANT), str(PLANT)],
        cwd=ROOT,
        check=False,
        capture_output=True,
    )
    assert proc.returncode == 0, proc.stderr
