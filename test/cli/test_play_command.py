"""`thrust-estimator play`: bad input gives one line on stderr and exit 2; a short bag plays to the end."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "bags" / "waves_10s"


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    env = dict(
        os.environ, ROS_DOMAIN_ID=str(150 + os.getpid() % 50), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"
    )
    cmd = [sys.executable, "-m", "thrust_estimator", "play", *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=REPO, env=env, timeout=120)


def test_play_publishes_every_message_of_the_topics(tmp_path: Path) -> None:
    done = _cli(str(SAMPLE), "--topics", "/diagnostics", "--rate", "20", "--clock")
    assert done.returncode == 0, done.stderr
    assert "/diagnostics" in done.stdout
    assert " 10 messages on 1 topics" in done.stdout


@pytest.mark.parametrize(
    ("args", "pattern"),
    [
        (["MISSING"], "does not exist"),
        (["SAMPLE", "--topics", "/nope"], "no topic /nope"),
        (["SAMPLE", "--rate", "0"], "--rate = 0.0: must be a finite number > 0"),
        (["TRUNCATED"], "cannot read bag"),
    ],
    ids=["missing", "no-topic", "rate", "truncated"],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path: Path, args: list[str], pattern: str) -> None:
    cut = tmp_path / "cut"
    shutil.copytree(SAMPLE, cut)
    mcap = next(cut.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:1000])
    paths = {"MISSING": str(tmp_path / "missing"), "SAMPLE": str(SAMPLE), "TRUNCATED": str(cut)}
    done = _cli(*[paths.get(a, a) for a in args])
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert pattern in lines[0], done.stderr
    assert "Traceback" not in done.stderr, done.stderr
