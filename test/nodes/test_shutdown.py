"""SIGINT, SIGTERM, SIGKILL, and a second signal during shutdown: a node process neither hangs nor crashes.

A node process waited on until it says it is running ends with status 0 and no traceback on SIGINT
and on SIGTERM, and SIGKILL ends it.

Each try starts a node process, waits until it says it is running, sends SIGINT and then, after a
seeded delay of 0 to 0.6 s (during its shutdown, or just after it), SIGTERM. Every process must end
by itself (a generous wait is the failure condition, not a pacing sleep) with status 0, or with
:data:`~thrust_estimator.nodes.run.EXIT_SHUTDOWN_STUCK` when its watchdog had to end a shutdown
that did not finish; never by a signal (a crash) and never with a traceback.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import thrust_estimator
from thrust_estimator.nodes.run import EXIT_SHUTDOWN_STUCK, READY_TEXT, SHUTDOWN_TIMEOUT_S
from thrust_estimator.testing.env import DISCOVERY_ENV, shell_signals
from thrust_estimator.testing.processes import find_executable, wait_for_text

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROOT = Path(thrust_estimator.__file__).resolve().parents[1]
TRIES = 10
BATCH = 5  # processes started together (a 2-core machine)
END_BOUND_S = 30.0 + SHUTDOWN_TIMEOUT_S  # far beyond a clean shutdown: reaching it is the failure
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM, "SIGKILL": signal.SIGKILL}


def _env(**extra: str) -> dict[str, str]:
    """This process's environment with discovery off and this checkout's code first on the path."""
    env = dict(os.environ, **{DISCOVERY_ENV: "OFF"}, **extra)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


def _start(exe: str, env: dict[str, str], log: Path) -> subprocess.Popen[bytes]:
    """Start node executable ``exe`` as a shell would, its output into ``log``."""
    with log.open("wb") as out:
        return subprocess.Popen(
            [str(find_executable(exe))],
            env=env,
            cwd=log.parent,
            stdout=out,
            stderr=subprocess.STDOUT,
            preexec_fn=shell_signals,
        )


@pytest.mark.parametrize("exe", ["estimator", "controller"])
def test_sigint_then_sigterm_during_shutdown_ends_the_node_cleanly(exe: str, tmp_path: Path) -> None:
    rng = random.Random(20261222)
    env = _env(FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
    outcomes: list[tuple[float, int]] = []
    for start in range(0, TRIES, BATCH):
        batch = []
        for i in range(start, min(start + BATCH, TRIES)):
            log = tmp_path / f"{exe}-{i}.log"
            batch.append((_start(exe, env, log), log, rng.uniform(0.0, 0.6)))
        try:
            for proc, log, _ in batch:
                wait_for_text(log, proc, READY_TEXT)
            for proc, _, delay in batch:
                proc.send_signal(signal.SIGINT)
                time.sleep(delay)  # the timing under test: SIGTERM this long after SIGINT
                if proc.poll() is None:
                    proc.send_signal(signal.SIGTERM)
            for proc, log, delay in batch:
                try:
                    code = proc.wait(timeout=END_BOUND_S)
                except subprocess.TimeoutExpired:
                    pytest.fail(f"{exe} hung after SIGINT + SIGTERM {delay:.2f} s later: {log.read_text()}")
                text = log.read_text(encoding="utf-8", errors="replace")
                assert code in (0, EXIT_SHUTDOWN_STUCK), (delay, code, text)
                assert "Traceback" not in text, text
                outcomes.append((delay, code))
        finally:
            for proc, _, _ in batch:
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
    assert len(outcomes) == TRIES
    print(f"{exe}: {TRIES} tries, exit codes {sorted(c for _, c in outcomes)}")


# -- one signal -----------------------------------------------------------------------------------
@pytest.mark.parametrize("exe", ["estimator", "controller", "plant_simulator"])
def test_node_processes_end_cleanly_on_sigint_and_sigterm(exe: str, tmp_path: Path) -> None:
    env = _env()  # talks to nobody
    for name, sig in SIGNALS.items():
        log = tmp_path / f"{exe}-{name}.log"
        proc = _start(exe, env, log)
        try:
            wait_for_text(log, proc, READY_TEXT)  # imports, rclpy.init, the node spinning
            proc.send_signal(sig)
            proc.wait(timeout=END_BOUND_S)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        err = log.read_text(encoding="utf-8", errors="replace")
        if name == "SIGKILL":
            assert proc.returncode == -signal.SIGKILL
        else:
            assert proc.returncode == 0, f"{exe} {name}: {err}"
            assert "Traceback" not in err, err


# -- a shutdown that does not finish --------------------------------------------------------------
_STUCK = """
import ctypes, time
from thrust_estimator.nodes import run
run.SHUTDOWN_TIMEOUT_S = 0.5
class Stuck:
    def destroy_node(self):
        {block}
run._bounded_shutdown(Stuck())
print("returned")
"""


@pytest.mark.parametrize(
    ("block", "watchdog_line"),
    [
        ("time.sleep(60)", True),  # the interpreter lock released: the watchdog thread ends it
        ("ctypes.PyDLL(None).sleep(60)", False),  # blocked in C holding the lock: the timer ends it
    ],
    ids=["lock-released", "lock-held"],
)
def test_a_shutdown_that_does_not_finish_ends_with_the_stuck_status(block: str, watchdog_line: bool) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _STUCK.format(block=block)],
        env=_env(),
        capture_output=True,
        text=True,
        timeout=END_BOUND_S,
    )
    assert proc.returncode == EXIT_SHUTDOWN_STUCK, proc.stderr
    assert "returned" not in proc.stdout
    assert ("error: shutdown did not finish within 0.5 s" in proc.stderr) is watchdog_line, proc.stderr
    if not watchdog_line:
        assert "most recent call first" in proc.stderr, "faulthandler wrote the stacks before the end"
