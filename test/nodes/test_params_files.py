"""The node executables with bad params files and -p overrides: one line naming file and key, exit 2.

A misspelt key (``observer.l3``), a params file that does not parse or does not exist: one line, not
an RCLError traceback. Also the type and range of a file's value (refused by the node, the line naming
the file) and a file with no section for the node (one warning, the node runs).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from thrust_estimator.config import config_dir
from thrust_estimator.nodes.run import READY_TEXT
from thrust_estimator.testing.env import next_domain_id, process_env

pytestmark = pytest.mark.ros  # starts the node executables

BIN = Path(sys.executable).parent
NODES = {
    "estimator": "thrust_estimator",
    "controller": "shaft_speed_controller",
    "plant_simulator": "plant_simulator",
}
SHIPPED = {
    "estimator": "estimator.yaml",
    "controller": "controller.yaml",
    "plant_simulator": "plant_simulator.yaml",
}
SECTION_KEY = {"estimator": "observer", "controller": "observer", "plant_simulator": "shaft"}


def _run(exe: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF")
    return subprocess.run(
        [str(BIN / exe), "--ros-args", *args], env=env, cwd=cwd, capture_output=True, text=True, timeout=60,
        check=False,
    )  # fmt: skip


def _one_error(proc: subprocess.CompletedProcess[str], *fragments: str) -> str:
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in proc.stderr
    assert "RCLError" not in proc.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]


def _file(tmp_path: Path, exe: str, body: str) -> Path:
    path = tmp_path / f"{exe}.yaml"
    path.write_text(f"{NODES[exe]}:\n  ros__parameters:\n{body}")
    return path


@pytest.mark.parametrize("exe", list(NODES))
def test_misspelt_key_is_refused_naming_file_and_key(exe: str, tmp_path: Path) -> None:
    section = SECTION_KEY[exe]
    path = _file(tmp_path, exe, f"    {section}:\n      l3_typo: 3.0\n")
    _one_error(
        _run(exe, ["--params-file", str(path)], tmp_path), str(path), f"{section}.l3_typo", "not a known"
    )


@pytest.mark.parametrize("exe", list(NODES))
def test_yaml_syntax_error_and_missing_file(exe: str, tmp_path: Path) -> None:
    path = _file(tmp_path, exe, "    observer: {l1: [\n")
    _one_error(_run(exe, ["--params-file", str(path)], tmp_path), str(path), "line", "not valid YAML")
    missing = tmp_path / "no_such.yaml"
    _one_error(_run(exe, ["--params-file", str(missing)], tmp_path), str(missing), "cannot read")


@pytest.mark.parametrize(
    ("exe", "body", "key"),
    [
        ("estimator", "    observer:\n      l1: three\n", "observer.l1"),  # type
        ("estimator", "    propeller:\n      diameter: -1.0\n", "propeller.diameter"),  # declared range
        ("estimator", "    observer:\n      tau1: 0.0\n", "observer.tau1"),  # the rule (> 0)
        ("controller", "    nonlinear:\n      kp: -1.0\n", "nonlinear.kp"),
    ],
)
def test_bad_type_or_range_in_a_file_names_file_and_key(
    exe: str, body: str, key: str, tmp_path: Path
) -> None:
    path = _file(tmp_path, exe, body)
    _one_error(_run(exe, ["--params-file", str(path)], tmp_path), str(path), key)


@pytest.mark.parametrize("exe", ["estimator", "controller"])
def test_unknown_override_is_refused(exe: str, tmp_path: Path) -> None:
    _one_error(_run(exe, ["-p", "observer.l3:=1.0"], tmp_path), "observer.l3", "not a known parameter")


@pytest.mark.slow
def test_shipped_file_under_a_namespace_is_one_warning_and_the_node_runs(tmp_path: Path) -> None:
    # the shipped file's key is '/**/thrust_estimator' (any namespace): a copy keyed by the plain
    # name 'thrust_estimator' (which means '/thrust_estimator') is the file with no section
    shipped = tmp_path / SHIPPED["estimator"]
    text = (config_dir() / SHIPPED["estimator"]).read_text()
    shipped.write_text(text.replace("/**/thrust_estimator:", "thrust_estimator:", 1))
    env = process_env(next_domain_id())
    proc = subprocess.Popen(
        [str(BIN / "estimator"), "--ros-args", "--params-file", str(shipped), "-r", "__ns:=/boat"],
        env=env, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # the check runs before rclpy.init: the first line
        assert line.startswith(f"warning: {shipped}: no section for node '/boat/thrust_estimator'"), line
        assert "keep their defaults" in line
        while READY_TEXT not in line:  # a warning, not an error: the node comes up and spins
            line = proc.stderr.readline()
            assert line, f"the node ended before spinning (status {proc.wait(timeout=30)})"
    finally:
        proc.send_signal(signal.SIGINT)
        _, rest = proc.communicate(timeout=30)
    assert proc.returncode == 0, rest
    assert "Traceback" not in rest


def test_shipped_files_start_clean(tmp_path: Path) -> None:
    """The shipped files pass the check (no unknown key): the same file replay reads."""
    from thrust_estimator.config.parameters import node_parameters
    from thrust_estimator.config.ros_args import check_ros_args

    for exe, node in NODES.items():
        copy = tmp_path / SHIPPED[exe]
        shutil.copy(config_dir() / SHIPPED[exe], copy)
        declared = [p.name for p in node_parameters(node)]
        assert check_ros_args(["--ros-args", "--params-file", str(copy)], node, declared) == []
