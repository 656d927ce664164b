"""Tests of thrust_estimator.config: params files without rclpy."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from thrust_estimator.config import (
    DEFAULT_FILES,
    config_dir,
    deep_merge,
    flatten,
    load_params_file,
    read_yaml,
    render_params_file,
    unflatten,
    write_params_file,
    yaml_float,
)
from thrust_estimator.core.errors import InputError


def test_the_package_exports_params_file_names_from_its_one_list() -> None:
    import thrust_estimator.config as config
    from thrust_estimator.config import params_file

    assert config.__all__ == params_file.__all__
    assert all(getattr(config, name) is getattr(params_file, name) for name in params_file.__all__)


def test_flatten_unflatten_round_trip() -> None:
    nested = {"a": {"b": 1.0, "c": {"d": [1.0, 2.0]}}, "e": "x"}
    flat = flatten(nested)
    assert flat == {"a.b": 1.0, "a.c.d": [1.0, 2.0], "e": "x"}
    assert unflatten(flat) == nested


def test_unflatten_refuses_clash() -> None:
    with pytest.raises(InputError, match="clashes"):
        unflatten({"a": 1.0, "a.b": 2.0})


def test_deep_merge_overrides_leaves_and_keeps_inputs() -> None:
    base = {"a": {"b": 1, "c": 2}, "d": 3}
    over = {"a": {"c": 20}, "e": 5}
    merged = deep_merge(base, over)
    assert merged == {"a": {"b": 1, "c": 20}, "d": 3, "e": 5}
    assert base == {"a": {"b": 1, "c": 2}, "d": 3}


def test_load_params_file_node_keys(tmp_path: Path) -> None:
    f = tmp_path / "p.yaml"
    f.write_text(
        "/**:\n  ros__parameters:\n    x: 1.0\n    y: 2.0\n"
        "/thruster_port/thrust_estimator:\n  ros__parameters:\n    y: 3.0\n"
    )
    assert load_params_file(f, "/thruster_port/thrust_estimator") == {"x": 1.0, "y": 3.0}
    assert load_params_file(f, "plant_simulator") == {"x": 1.0, "y": 2.0}


def test_load_params_file_errors_name_the_file(tmp_path: Path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("a: [1, 2\n")
    with pytest.raises(InputError, match=r"bad\.yaml.*not valid YAML"):
        read_yaml(f)
    g = tmp_path / "other.yaml"
    g.write_text("someone:\n  ros__parameters: {a: 1.0}\n")
    with pytest.raises(InputError, match=r"other\.yaml: no parameters for node 'thrust_estimator'"):
        load_params_file(g, "thrust_estimator")
    with pytest.raises(InputError, match="cannot read"):
        load_params_file(tmp_path / "missing.yaml", "x")


def test_write_params_file_atomic_and_refuses_existing(tmp_path: Path) -> None:
    f = tmp_path / "out.yaml"
    write_params_file(f, "thrust_estimator", {"shaft": {"inertia": np.float64(6.07e-3), "j": np.arange(2.0)}})
    assert load_params_file(f, "thrust_estimator") == {"shaft": {"inertia": 6.07e-3, "j": [0.0, 1.0]}}
    with pytest.raises(InputError, match="exists"):
        write_params_file(f, "thrust_estimator", {"a": 1.0})
    write_params_file(f, "thrust_estimator", {"a": 1.0}, overwrite=True)
    assert load_params_file(f, "thrust_estimator") == {"a": 1.0}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.yaml"]


def test_config_dir_holds_the_shipped_files() -> None:
    d = config_dir()
    for name in DEFAULT_FILES.values():
        assert (d / name).is_file(), name
    assert (d / "propellers" / "b4_70.yaml").is_file()
    assert list((d / "scenarios").glob("*.yaml"))


def test_yaml_float_always_has_a_decimal_point_and_reads_back() -> None:
    for x, text in (
        (1e-5, "1.0e-05"),
        (0.0, "0.0"),
        (6.07e-3, "0.00607"),
        (200.0, "200.0"),
        (1e20, "1.0e+20"),
    ):
        assert yaml_float(x) == text
        assert yaml.safe_load(text) == x
    assert yaml_float(1.5382284512345678, digits=10) == "1.538228451"
    assert (yaml_float(float("inf")), yaml_float(float("-inf")), yaml_float(float("nan"))) == (
        ".inf",
        "-.inf",
        ".nan",
    )


def test_render_params_file_comments_every_key_and_reads_back() -> None:
    nested = {
        "rate_hz": 200.0,
        "scenario": "thrust_step",
        "seed": 0,
        "propeller": {"j": [i / 7 for i in range(8)], "zone": [], "mode": "a: b", "on": True, "word": "true"},
    }
    text = render_params_file(
        "/ns/node",
        nested,
        {"rate_hz": "output rate [Hz], > 0", "propeller.j": "advance ratios J [-]", "seed": "seed"},
        sections={"propeller": "the propeller"},
        header="first\n\nsecond",
        per_line=3,
    )
    assert load_params_file_text(text, "/ns/node") == nested
    lines = text.splitlines()
    assert lines[:3] == ["# first", "#", "# second"]
    assert lines[3:5] == ["/ns/node:", "  ros__parameters:"]
    assert lines[5] == "    rate_hz: 200.0                  # output rate [Hz], > 0"
    assert lines[6] == "    scenario: thrust_step"
    assert "" in lines  # a blank line before the top-level section
    assert "    propeller:                      # the propeller" in lines
    j = lines.index("      # advance ratios J [-]")  # a value over several lines: the comment above it
    assert lines[j + 1].startswith("      j: [0.0, ")
    assert lines[j + 2].startswith("          0.42857")
    assert '      mode: "a: b"' in lines
    assert '      word: "true"' in lines


def load_params_file_text(text: str, node: str) -> object:
    data = yaml.safe_load(text)
    return data[node]["ros__parameters"]
