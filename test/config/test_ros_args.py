"""config/ros_args.py: --ros-args read before rclpy.init (rcl's section matching, unknown keys; no rclpy)."""

from __future__ import annotations

from pathlib import Path

import pytest

from thrust_estimator.config.parameters import node_parameters
from thrust_estimator.config.ros_args import (
    check_ros_args,
    file_of,
    fully_qualified_name,
    parse_ros_args,
    section_applies,
)
from thrust_estimator.core.errors import InputError, ParameterError

NODE = "thrust_estimator"
DECLARED = [p.name for p in node_parameters(NODE)]


@pytest.mark.parametrize(
    ("key", "fqn", "applies"),
    [
        ("thrust_estimator", "/thrust_estimator", True),
        ("thrust_estimator", "/boat/thrust_estimator", False),  # rcl: a bare name is /name
        ("/boat/thrust_estimator", "/boat/thrust_estimator", True),
        ("/**", "/a/b/thrust_estimator", True),
        ("/**/thrust_estimator", "/thrust_estimator", True),
        ("/**/thrust_estimator", "/a/b/thrust_estimator", True),
        ("/*/thrust_estimator", "/a/thrust_estimator", True),
        ("/*/thrust_estimator", "/thrust_estimator", False),
        ("/thrust_*", "/thrust_estimator", True),
        ("plant_simulator", "/thrust_estimator", False),
    ],
)
def test_section_matching_follows_rcl(key: str, fqn: str, applies: bool) -> None:
    assert section_applies(key, fqn) is applies


def test_parse_ros_args() -> None:
    argv = ["estimator", "--foo", "--ros-args", "--params-file", "a.yaml", "-p", "x.y:=1",
            "-r", "__ns:=/boat", "--", "--params-file", "ignored",
            "--ros-args", "--param", "n:z:=2", "-r", "__node:=est2"]  # fmt: skip
    args = parse_ros_args(argv)
    assert args.params_files == ["a.yaml"]
    assert args.overrides == [("", "x.y", "1"), ("n", "z", "2")]
    assert fully_qualified_name(NODE, args) == "/boat/est2"
    assert fully_qualified_name(NODE, parse_ros_args([])) == "/thrust_estimator"


def _write(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


def test_unknown_key_in_the_node_section_names_file_and_key(tmp_path: Path) -> None:
    f = _write(tmp_path / "p.yaml", "/**:\n  ros__parameters:\n    use_sim_time: true\n"
               "thrust_estimator:\n  ros__parameters:\n    observer: {l3: 3.0, tau1: 2.0}\n"
               "plant_simulator:\n  ros__parameters:\n    whatever: 1\n")  # fmt: skip
    with pytest.raises(ParameterError) as info:
        check_ros_args(["--ros-args", "--params-file", f], NODE, DECLARED)
    assert str(info.value) == f"{f}: observer.l3 = 3.0: is not a known parameter"
    assert info.value.name == "observer.l3"
    # the section of another node is not this node's concern; qos_overrides and use_sim_time are rclpy's
    ok = _write(tmp_path / "ok.yaml", "thrust_estimator:\n  ros__parameters:\n    observer: {tau1: 2.0}\n"
                "    qos_overrides: {/x: {publisher: {depth: 3}}}\nplant_simulator:\n  ros__parameters:\n"
                "    whatever: 1\n")  # fmt: skip
    assert check_ros_args(["--ros-args", "--params-file", ok], NODE, DECLARED) == []
    assert file_of(["--ros-args", "--params-file", ok], NODE, "observer.tau1") == ok
    assert (
        file_of(["--ros-args", "--params-file", ok, "-p", "observer.tau1:=3.0"], NODE, "observer.tau1")
        is None
    )


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (None, "cannot read"),
        ("thrust_estimator:\n  ros__parameters:\n    observer: {l1: [\n", "is not valid YAML"),
        ("- a\n- b\n", "top level must be a mapping"),
        ("thrust_estimator:\n  observer: 1\n", "'thrust_estimator' must hold a 'ros__parameters' mapping"),
    ],
)
def test_unreadable_files_are_input_errors_naming_the_file(
    tmp_path: Path, text: str | None, fragment: str
) -> None:
    path = tmp_path / "bad.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(InputError, match=fragment) as info:
        check_ros_args(["--ros-args", "--params-file", str(path)], NODE, DECLARED)
    assert str(info.value).startswith(str(path))


def test_no_section_for_the_node_is_one_warning(tmp_path: Path) -> None:
    f = _write(tmp_path / "p.yaml", "thrust_estimator:\n  ros__parameters:\n    observer: {tau1: 2.0}\n")
    warnings = check_ros_args(["--ros-args", "--params-file", f, "-r", "__ns:=/boat"], NODE, DECLARED)
    assert warnings == [
        f"warning: {f}: no section for node '/boat/thrust_estimator'"
        " (node keys in the file: thrust_estimator); its parameters keep their defaults"
    ]


def test_unknown_override_is_refused_and_another_nodes_is_not_ours() -> None:
    with pytest.raises(ParameterError, match=r"^observer\.l3 = '1\.0': is not a known parameter$"):
        check_ros_args(["--ros-args", "-p", "observer.l3:=1.0"], NODE, DECLARED)
    assert (
        check_ros_args(
            ["--ros-args", "-p", "plant_simulator:foo:=1", "-p", "observer.tau1:=2.0"], NODE, DECLARED
        )
        == []
    )
