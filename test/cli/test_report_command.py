"""`thrust-estimator report`: one line on stderr and exit 2 for bad input, nothing left behind."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "bags" / "waves_10s"


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    cmd = [sys.executable, "-m", "thrust_estimator", "report", *args]
    return subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=REPO, timeout=120)


def _one_line_error(done: subprocess.CompletedProcess[str], pattern: str) -> None:
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr, done.stderr
    assert pattern in lines[0], lines[0]


def _truncated(tmp_path: Path) -> Path:
    bag = tmp_path / "cut"
    shutil.copytree(SAMPLE, bag)
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    return bag


def _corrupt(tmp_path: Path) -> Path:
    bag = tmp_path / "junk"
    shutil.copytree(SAMPLE, bag)
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(b"\x89MCAP0\r\n" + b"\x00garbage" * 100)
    return bag


def test_report_writes_the_png(tmp_path: Path) -> None:
    done = _cli(str(SAMPLE), "--png", str(tmp_path / "r.png"))
    assert done.returncode == 0, done.stderr
    assert "thrust NRMSE" in done.stdout
    assert (tmp_path / "r.png").stat().st_size < 250_000


@pytest.mark.parametrize(
    ("make", "pattern"),
    [
        (lambda p: p / "missing", "does not exist"),
        (_truncated, "cannot read bag"),
        (_corrupt, "cannot read bag"),
        (lambda p: (p / "empty").mkdir() or p / "empty", "is not a rosbag2 bag"),
    ],
    ids=["missing", "truncated", "corrupt", "not-a-bag"],
)
def test_bad_bags_give_one_line_and_exit_2(tmp_path: Path, make: object, pattern: str) -> None:
    bag = make(tmp_path)  # type: ignore[operator]
    png = tmp_path / "r.png"
    _one_line_error(_cli(str(bag), "--png", str(png)), pattern)
    assert not png.exists()
    assert not list(tmp_path.glob(".r.png*"))


def test_an_existing_png_is_refused(tmp_path: Path) -> None:
    png = tmp_path / "r.png"
    png.write_bytes(b"keep")
    _one_line_error(_cli(str(SAMPLE), "--png", str(png)), "exists already")
    assert png.read_bytes() == b"keep"


def test_estimates_inside_the_bag_are_refused(tmp_path: Path) -> None:
    bag = tmp_path / "b"
    shutil.copytree(SAMPLE, bag)
    _one_line_error(
        _cli(str(bag), "--png", str(tmp_path / "r.png"), "--estimates", str(bag / "est")), "into an input"
    )
    assert sorted(p.name for p in bag.iterdir()) == sorted(p.name for p in SAMPLE.iterdir())
    assert not (tmp_path / "r.png").exists()
