"""A node started with a bad parameter exits with status 2 and one line naming it (no traceback)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros  # starts the node executables

BIN = Path(sys.executable).parent


@pytest.mark.parametrize(
    ("exe", "override", "names"),
    [
        ("estimator", "propeller.diameter:=-1.0", "propeller.diameter"),  # outside the declared range
        ("estimator", "observer.tau1:=0.0", "observer.tau1"),  # in range, refused by the rule (> 0)
        ("controller", "nonlinear.kp:=-1.0", "nonlinear.kp"),
        ("plant_simulator", "scenario:=no_such_scenario", "thrust_step"),  # lists the known scenarios
    ],
)
def test_bad_parameter_at_start_up(exe: str, override: str, names: str, tmp_path: Path) -> None:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF")
    proc = subprocess.run(
        [str(BIN / exe), "--ros-args", "-p", override],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=60, check=False,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ")
    assert names in lines[0]
