"""Hermetic settings: domain ids per xdist worker, the node processes' environment, shm clean-up."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from thrust_estimator.testing.env import (
    DOMAIN_ID_MAX,
    DOMAIN_ID_MIN,
    clean_shm,
    domain_id_block,
    next_domain_id,
    process_env,
    shell_signals,
    worker_index,
)

pytestmark = pytest.mark.ros  # importing thrust_estimator.testing loads rclpy (its __init__)


def test_worker_index_reads_the_xdist_worker_id() -> None:
    assert worker_index("gw0") == 0
    assert worker_index("gw7") == 7
    assert worker_index("") == 0
    assert worker_index("master") == 0


@pytest.mark.parametrize("workers", [1, 2, 3, 8])
@pytest.mark.parametrize("run_key", [0, 17, 123456789])
def test_workers_never_share_a_domain_id(workers: int, run_key: int) -> None:
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    blocks = [
        {DOMAIN_ID_MIN + i % span for i in domain_id_block(w, workers, run_key)} for w in range(workers)
    ]
    for i, a in enumerate(blocks):
        assert all(DOMAIN_ID_MIN <= d <= DOMAIN_ID_MAX for d in a)
        assert len(a) >= span // workers
        for b in blocks[i + 1 :]:
            assert not a & b


def test_next_domain_id_walks_this_workers_block(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw1")
    monkeypatch.setenv("PYTEST_XDIST_WORKER_COUNT", "2")
    monkeypatch.setenv("PYTEST_XDIST_TESTRUNUID", "00000000")
    ids = [next_domain_id() for _ in range(5)]
    assert len(set(ids)) == 5, "consecutive tests get distinct domains"
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    block0 = {DOMAIN_ID_MIN + i % span for i in domain_id_block(0, 2, 0)}
    assert not set(ids) & block0, "worker gw1 never takes an id of gw0"


def test_process_env_keeps_discovery_on_this_host() -> None:
    env = process_env(42, base={"ROS_DOMAIN_ID": "0", "ROS_STATIC_PEERS": "10.0.0.1", "PATH": "/bin"})
    assert env["ROS_DOMAIN_ID"] == "42"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert "ROS_STATIC_PEERS" not in env
    assert env["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"
    assert env["PATH"] == "/bin"
    assert "FASTDDS_BUILTIN_TRANSPORTS" not in process_env(1, base={}, transports=None)


def _segment(directory: Path, name: str, *, age_s: float = 10.0) -> list[Path]:
    files = [directory / name, directory / f"{name}_el", directory / f"sem.{name}_mutex"]
    for path in files:
        path.write_bytes(b"")
        os.utime(path, (time.time() - age_s, time.time() - age_s))
    return files


def test_clean_shm_removes_only_segments_whose_owner_is_gone(tmp_path: Path) -> None:
    dead = _segment(tmp_path, "fastrtps_dead0001")
    alive = _segment(tmp_path, "fastrtps_alive0002")
    young = _segment(tmp_path, "fastrtps_young0003", age_s=0.0)
    other = tmp_path / "lttng-ust-wait-6"
    other.write_bytes(b"")
    fd = os.open(alive[1], os.O_RDONLY)  # a live owner holds the lock file
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        removed = clean_shm(tmp_path)
    finally:
        os.close(fd)
    assert sorted(removed) == sorted(p.name for p in dead)
    assert not any(p.exists() for p in dead)
    assert all(p.exists() for p in [*alive, *young, other])
    assert clean_shm(tmp_path / "missing") == []


_CHILD_SIGINT = (
    "import signal; print(signal.getsignal(signal.SIGINT) is signal.default_int_handler,"
    " signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []))"
)


def _child_sigint(reset: bool) -> list[str]:
    """What a child sees of SIGINT when its parent had it ignored and blocked (``reset``: shell_signals)."""

    def start() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        if reset:
            shell_signals()

    run = subprocess.run(
        [sys.executable, "-c", _CHILD_SIGINT], preexec_fn=start, capture_output=True, text=True, check=True
    )
    return run.stdout.split()


def test_shell_signals_gives_a_child_the_sigint_of_a_shell() -> None:
    assert _child_sigint(reset=False) == ["False", "True"]  # inherited: no KeyboardInterrupt, blocked
    assert _child_sigint(reset=True) == ["True", "False"]
