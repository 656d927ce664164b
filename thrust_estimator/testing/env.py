"""Hermetic ROS 2 settings for tests: a domain id per test, discovery kept local, shm clean-up.

No rclpy here: these are environment variables and files. A domain id comes
from :func:`next_domain_id`: the pytest-xdist worker (``PYTEST_XDIST_WORKER``,
``gw0``, ``gw1``...) owns a block of ids of its own and a counter walks it, so
two workers never share an id; the run's id (``PYTEST_XDIST_TESTRUNUID``, one
per ``pytest`` command) or the process id shifts the blocks, so that two
``pytest`` commands on one machine rarely share one either.

Fast DDS keeps its shared-memory transport in ``/dev/shm/fastrtps_*`` files;
a process killed with SIGKILL leaves them behind (``fastdds shm clean`` is not
on PyPI). Each segment has a lock file (``<segment>_el``) that its live owner
holds with ``flock``: :func:`clean_shm` removes the segments whose lock nobody
holds any more.
"""

from __future__ import annotations

import fcntl
import itertools
import os
import re
import signal
import time
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

__all__ = [
    "DISCOVERY_ENV",
    "DOMAIN_ID_MAX",
    "DOMAIN_ID_MIN",
    "SHM_DIR",
    "clean_shm",
    "domain_id_block",
    "next_domain_id",
    "poll_until",
    "process_env",
    "shell_signals",
    "worker_index",
]

DOMAIN_ID_MIN = 1  # 0 is everybody's default domain: never used by a test
DOMAIN_ID_MAX = 232  # the highest domain id Fast DDS maps to valid UDP ports
DISCOVERY_ENV = "ROS_AUTOMATIC_DISCOVERY_RANGE"
SHM_DIR = Path("/dev/shm")
_COUNTER: Iterator[int] = itertools.count()
_LOCK_SUFFIXES = ("_el", "_sl")


def worker_index(worker: str | None = None) -> int:
    """The pytest-xdist worker number (``gw3`` -> 3); 0 without xdist."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "") if worker is None else worker
    match = re.fullmatch(r"gw(\d+)", worker)
    return int(match.group(1)) if match else 0


def domain_id_block(worker: int, workers: int, run_key: int = 0) -> range:
    """The domain ids of xdist worker ``worker`` of ``workers``: disjoint blocks, shifted by ``run_key``.

    The ids wrap round inside [DOMAIN_ID_MIN, DOMAIN_ID_MAX]; the block is given as the
    unwrapped range, reduce each id with :func:`_wrap`.
    """
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    size = max(span // max(workers, 1), 1)
    start = (run_key % span) + (worker % max(workers, 1)) * size
    return range(start, start + size)


def _wrap(offset: int) -> int:
    span = DOMAIN_ID_MAX - DOMAIN_ID_MIN + 1
    return DOMAIN_ID_MIN + offset % span


def _run_key() -> int:
    uid = os.environ.get("PYTEST_XDIST_TESTRUNUID", "")
    if re.fullmatch(r"[0-9a-fA-F]+", uid):
        return int(uid[:8], 16)
    return os.getpid() * 7919  # no xdist: this process


def next_domain_id() -> int:
    """A fresh ROS_DOMAIN_ID for the next test of this process (never the one of another xdist worker)."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1") or "1")
    block = domain_id_block(worker_index(), workers, _run_key())
    return _wrap(block[next(_COUNTER) % len(block)])


def process_env(
    domain_id: int, *, base: Mapping[str, str] | None = None, transports: str | None = "UDPv4"
) -> dict[str, str]:
    """The environment of a node process: ``domain_id``, discovery on this host only.

    ``transports`` sets ``FASTDDS_BUILTIN_TRANSPORTS`` (UDPv4 by default: no
    shared-memory files to leave behind; ``None`` keeps Fast DDS's default).
    """
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(int(domain_id))
    env[DISCOVERY_ENV] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    if transports is not None:
        env["FASTDDS_BUILTIN_TRANSPORTS"] = transports
    return env


def _unowned(lock_file: Path) -> bool:
    """True when no process holds ``lock_file``'s flock (its owner is gone)."""
    try:
        fd = os.open(lock_file, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False  # a live process holds it
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    finally:
        os.close(fd)


def clean_shm(directory: Path = SHM_DIR, *, min_age_s: float = 1.0) -> list[str]:
    """Remove Fast DDS shared-memory files whose owner process is gone; return the names removed.

    A segment ``fastrtps_X`` goes with its lock files (``X_el``, ``X_sl``) and its
    semaphore (``sem.fastrtps_X_mutex``) when none of its lock files is held and it
    is at least ``min_age_s`` old (a segment being created has no lock yet).
    """
    removed: list[str] = []
    if not directory.is_dir():
        return removed
    now = time.time()
    for segment in sorted(directory.glob("fastrtps_*")):
        name = segment.name
        if name.endswith(_LOCK_SUFFIXES):
            continue
        locks = [directory / f"{name}{s}" for s in _LOCK_SUFFIXES if (directory / f"{name}{s}").exists()]
        try:
            if now - segment.stat().st_mtime < min_age_s:
                continue
        except OSError:
            continue
        if not locks or not all(_unowned(lock) for lock in locks):
            continue
        for path in [segment, *locks, directory / f"sem.{name}_mutex"]:
            try:
                path.unlink()
                removed.append(path.name)
            except OSError:
                pass
    return removed


def shell_signals() -> None:
    """``preexec_fn`` of a child that is sent SIGINT: it starts as a shell starts a command.

    SIGINT and SIGTERM at their default disposition and unblocked, whatever the test runner's own
    process has set (an ignored or blocked signal is inherited across exec, and a Python child
    whose SIGINT is ignored at start never raises KeyboardInterrupt).
    """
    stop = (signal.SIGINT, signal.SIGTERM)
    for sig in stop:
        signal.signal(sig, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, stop)


def poll_until(condition: Callable[[], bool], bound_s: float) -> bool:
    """True once ``condition()`` holds, False if it has not after ``bound_s`` [s].

    For what no ROS callback reports (a file, another process): ``condition`` is asked every
    50 ms. ``bound_s`` is a generous bound that only a failure reaches, not a pacing delay.
    """
    deadline = time.monotonic() + bound_s
    while not condition():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.05)  # polling; the condition ends the wait
    return True
