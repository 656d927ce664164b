"""The nodes as separate processes, started from their executables (no launch system).

:func:`start_processes` runs each executable (``plant_simulator``,
``estimator``, ``controller``) with ``--ros-args`` (namespace, remaps,
``--params-file``, ``-p`` overrides) on a domain of its own with discovery
kept on this host (:func:`~thrust_estimator.testing.env.process_env`); each
writes its output to a log file. On exit every process still running gets
SIGINT, then SIGKILL after a grace period, and the shared-memory files of
the processes that are gone are removed (:func:`~thrust_estimator.testing.env.clean_shm`).
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

from thrust_estimator.testing.env import clean_shm, poll_until, process_env, shell_signals
from thrust_estimator.testing.graph import (
    EXECUTABLES,
    ParamValue,
    node_overrides,
    ros_args,
    ros_args_namespace,
)
from thrust_estimator.testing.harness import RosHarness

__all__ = [
    "NodeProcesses",
    "ProcessExitedError",
    "find_executable",
    "start_processes",
    "wait_for_text",
]


class ProcessExitedError(AssertionError):
    """A node process ended while the test still needed it (the message holds its log's tail)."""


def find_executable(name: str) -> Path:
    """The console script ``name``: beside this Python (a venv's bin/), then on PATH, then colcon's lib/.

    A colcon install puts ament_python executables in ``<prefix>/lib/thrust_estimator/``.
    """
    candidates = [Path(sys.executable).parent / name, Path(sys.prefix) / "bin" / name]
    found = shutil.which(name)
    if found:
        candidates.append(Path(found))
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "lib" / "thrust_estimator" / name)
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return path
    raise FileNotFoundError(f"executable {name!r} not found (looked in {[str(c) for c in candidates]})")


def wait_for_text(log: Path, proc: subprocess.Popen[bytes], text: str, bound_s: float = 120.0) -> None:
    """Return once ``text`` appears in ``log`` (``proc``'s output file).

    Fails (AssertionError with the log) when ``proc`` ends first or ``text`` has not appeared after
    ``bound_s``: a generous bound that only a broken process reaches, not a pacing delay.
    """

    def printed() -> bool:
        assert proc.poll() is None, f"exited with {proc.returncode}: {log.read_text(errors='replace')}"
        return text in log.read_text(encoding="utf-8", errors="replace")

    assert poll_until(printed, bound_s), (
        f"{text!r} not printed in {bound_s} s: {log.read_text(errors='replace')}"
    )


@dataclass
class NodeProcesses:
    """Running node processes by executable name, with their log files and domain."""

    domain_id: int
    log_dir: Path
    namespace: str = ""
    ros: RosHarness | None = None
    procs: dict[str, subprocess.Popen[bytes]] = field(default_factory=dict)
    commands: dict[str, list[str]] = field(default_factory=dict)
    _logs: dict[str, IO[bytes]] = field(default_factory=dict)

    def log(self, executable: str) -> str:
        """What ``executable`` printed so far."""
        return (self.log_dir / f"{executable}.log").read_text(errors="replace")

    def check_running(self) -> None:
        """Raise :class:`ProcessExitedError` (with the log's tail) if a process has ended."""
        for exe, proc in self.procs.items():
            if proc.poll() is not None:
                raise ProcessExitedError(f"{exe} exited with {proc.returncode}:\n{self.log(exe)[-2000:]}")

    def topic(self, name: str) -> str:
        """``name`` under the namespace of the processes."""
        if name.startswith("/"):
            return name
        return f"{self.namespace.rstrip('/')}/{name}" if self.namespace else f"/{name}"

    def stop(self, grace_s: float = 10.0) -> dict[str, int]:
        """SIGINT every process, SIGKILL what is left after ``grace_s``; clean shm; return exit codes."""
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        codes: dict[str, int] = {}
        for exe, proc in self.procs.items():
            try:
                codes[exe] = proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                codes[exe] = proc.wait()
            log = self._logs.pop(exe, None)
            if log is not None:
                log.close()
        clean_shm()
        return codes


@contextmanager
def start_processes(
    *,
    domain_id: int,
    log_dir: Path,
    executables: Sequence[str] = EXECUTABLES,
    params_files: Mapping[str, Path | str] | None = None,
    parameters: Mapping[str, Mapping[str, ParamValue]] | None = None,
    namespace: str | None = None,
    remaps: Mapping[str, str] | None = None,
    use_sim_time: bool = False,
    transports: str | None = "UDPv4",
    grace_s: float = 10.0,
    harness: bool = True,
) -> Iterator[NodeProcesses]:
    """Start ``executables`` as processes on ``domain_id``; yield :class:`NodeProcesses`; stop them.

    Without a params file a node runs on its shipped YAML. With ``use_sim_time`` the
    plant publishes ``/clock`` and the other nodes follow it. With ``harness`` the
    yielded group's ``ros`` is a :class:`RosHarness` of this process on the same domain
    (discovery LOCALHOST, the same transports, its clock on ``/clock`` under sim time)
    to talk to them.
    """
    from thrust_estimator.testing.graph import shipped_params_file

    log_dir.mkdir(parents=True, exist_ok=True)
    env = process_env(domain_id, transports=transports)
    group = NodeProcesses(domain_id, log_dir, namespace=ros_args_namespace(namespace))
    try:
        for exe in executables:
            params = node_overrides(exe, executables, parameters, use_sim_time)
            cmd = [
                str(find_executable(exe)),
                *ros_args(
                    namespace=namespace,
                    remaps=remaps,
                    params_file=(params_files or {}).get(exe, shipped_params_file(exe)),
                    parameters=params,
                    use_sim_time=use_sim_time and exe != "plant_simulator",
                ),
            ]
            group._logs[exe] = (log_dir / f"{exe}.log").open("wb")
            group.commands[exe] = cmd
            group.procs[exe] = subprocess.Popen(
                cmd, env=env, stdout=group._logs[exe], stderr=subprocess.STDOUT, preexec_fn=shell_signals
            )
        if not harness:
            yield group
            return
        saved = os.environ.get("FASTDDS_BUILTIN_TRANSPORTS")
        if transports is not None:
            os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = transports
        try:
            ros = RosHarness(domain_id, discovery="LOCALHOST", use_sim_time=use_sim_time)
            ros.__enter__()
        finally:
            if transports is not None:
                if saved is None:
                    os.environ.pop("FASTDDS_BUILTIN_TRANSPORTS", None)
                else:
                    os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = saved
        group.ros = ros
        try:
            yield group
        finally:
            ros.__exit__(None, None, None)
    finally:
        group.stop(grace_s)
