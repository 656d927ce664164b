"""SIGINT, SIGTERM and SIGKILL mid-run: ``thrust-estimator simulate`` writing a bag.

(The node processes on the same signals: test_shutdown.py.) ``simulate`` interrupted or terminated
leaves neither the bag nor its temporary folder; killed (SIGKILL) it leaves only the temporary folder
``.<name>.partial-<pid>-XXXX``, which holds no finished bag (no metadata.yaml) and which the next run
of the same output removes (bag/writer.py: its pid is gone).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from thrust_estimator.bag.metadata import is_bag
from thrust_estimator.bag.writer import BagWriter, partial_name, stale_partials
from thrust_estimator.testing.env import poll_until, shell_signals

BIN = Path(sys.executable).parent
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGKILL": signal.SIGKILL}


def _partials(folder: Path, name: str) -> list[Path]:
    return sorted(folder.glob(f".{name}.partial-*"))


def _dead_pid() -> int:
    cmd = [sys.executable, "-c", "import os; print(os.getpid())"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return int(proc.stdout)


# -- the bag writer's leftovers (no ROS) ----------------------------------------------------------------
def test_partial_folder_names_its_process_and_stale_ones_go_at_the_next_open(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert partial_name(out, 1234).startswith(".run.partial-1234-")
    dead = tmp_path / partial_name(out, _dead_pid())
    (dead / "run").mkdir(parents=True)
    (dead / "run" / "run_0.mcap").write_bytes(b"\x89MCAP0\r\n")  # what a killed writer leaves
    alive = tmp_path / partial_name(out, os.getpid())  # a writer of this process, still running
    alive.mkdir()
    other = tmp_path / partial_name(tmp_path / "other", _dead_pid())  # another output's: not ours
    other.mkdir()
    assert stale_partials(out) == [dead]
    with BagWriter(out) as bag:
        bag.write_float64("x", 1, 1.0)
    assert is_bag(out)
    assert not dead.exists()
    assert alive.exists()
    assert other.exists()
    assert _partials(tmp_path, "run") == [alive]


# -- thrust-estimator simulate, killed mid-run ----------------------------------------------------------
def _simulate(out: Path, duration: float) -> subprocess.Popen[str]:
    cmd = [str(BIN / "thrust-estimator"), "simulate", "--scenario", "thrust_step",
           "--duration", str(duration), "--rate", "1000", "-o", str(out)]  # fmt: skip
    return subprocess.Popen(
        cmd,
        cwd=out.parent,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=shell_signals,
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SIGNALS))
def test_simulate_killed_mid_run_leaves_no_finished_bag(name: str, tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = _simulate(out, 5000.0)
    try:
        inner = lambda: [f for p in _partials(tmp_path, "run") for f in p.rglob("*") if f.is_file()]  # noqa: E731
        assert poll_until(lambda: any(f.stat().st_size > 0 for f in inner()), 60.0), "no partial bag appeared"
        proc.send_signal(SIGNALS[name])
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert not out.exists()
    assert "Traceback" not in err
    leftovers = _partials(tmp_path, "run")
    if name == "SIGKILL":
        assert proc.returncode == -signal.SIGKILL
        assert [p.name.startswith(f".run.partial-{proc.pid}-") for p in leftovers] == [True]
        assert not list(leftovers[0].rglob("metadata.yaml"))  # nothing that looks like a finished bag
        assert not any(is_bag(p) for p in [leftovers[0], *leftovers[0].iterdir()])
        again = _simulate(out, 0.5)
        _, err2 = again.communicate(timeout=120)
        assert again.returncode == 0, err2
        assert is_bag(out)
        assert _partials(tmp_path, "run") == []  # the next run cleaned the leftover
    else:
        assert proc.returncode == (130 if name == "SIGINT" else 128 + signal.SIGTERM), err
        assert leftovers == []
