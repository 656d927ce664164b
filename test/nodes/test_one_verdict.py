"""One params file, one verdict: replay and a node process read a file with the same loader.

``6e-3`` (a string in YAML 1.1) is the float rcl reads; an alias or merge (rcl: "Will not support
aliasing"), an empty file, a binary file and a key the node does not declare
(``propeller.four_quadrant``) are refused by both with the same line, exit 2.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from thrust_estimator.cli import main
from thrust_estimator.config import config_dir, load_params_file
from thrust_estimator.config.factory import load_estimator_params

pytestmark = pytest.mark.ros  # starts the estimator executable; reads a file through rclpy

BIN = Path(sys.executable).parent
BAG = config_dir().parent / "bags" / "waves_10s"
SECTION = "thrust_estimator:\n  ros__parameters:\n"

REFUSED = {
    "merge": (b"base: &b\n  ros__parameters:\n    shaft: {inertia: 0.006}\nthrust_estimator:\n  <<: *b\n"),
    "merge_only": (SECTION + "    shaft:\n      <<: {inertia: 0.006}\n").encode(),
    "empty": b"",
    "binary": b"\xff\xfe\x00\x01thrust_estimator",
    "four_quadrant": (SECTION + "    propeller:\n      four_quadrant: {a_t: [0.1], b_t: [0.0]}\n").encode(),
}
NEEDLE = {
    "merge": "aliases are not supported",
    "merge_only": "merges are not supported",
    "empty": "is empty",
    "binary": "is not a text file",
    "four_quadrant": "propeller.four_quadrant.a_t = [0.1]: is not a known parameter",
}


def _node(path: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF")
    return subprocess.run(
        [str(BIN / "estimator"), "--ros-args", "--params-file", str(path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_refused_by_replay_and_by_the_node_with_the_same_line(
    tmp_path: Path, case: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / f"{case}.yaml"
    path.write_bytes(REFUSED[case])
    out = tmp_path / "out"
    assert main(["replay", str(BAG), "--params", str(path), "--output", str(out), "--no-progress"]) == 2
    replay_line = capsys.readouterr().err.strip()
    assert "\n" not in replay_line
    assert not out.exists()
    proc = _node(path)
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), lines[0]
    text = lines[0].removeprefix("error: ")
    assert replay_line == f"thrust-estimator: error: {text}"
    assert text.startswith(f"{path}: "), text
    assert NEEDLE[case] in text, text


def test_exponent_without_point_is_the_float_rcl_reads(tmp_path: Path) -> None:
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node

    path = tmp_path / "exp.yaml"
    path.write_text(SECTION + "    shaft:\n      inertia: 6e-3\n")
    assert load_params_file(path, "thrust_estimator")["shaft"]["inertia"] == 6e-3
    assert load_estimator_params(path).shaft.inertia == 6e-3
    ctx = Context()
    try:
        rclpy.init(args=["x", "--ros-args", "--params-file", str(path)], context=ctx)
        node = Node("thrust_estimator", context=ctx, automatically_declare_parameters_from_overrides=True)
        value = node.get_parameter("shaft.inertia").value
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
    assert isinstance(value, float)
    assert value == 6e-3
