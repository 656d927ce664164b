"""Whole-process timing: one command, or two commands run alternately as pairs; prints a table.

    .venv/bin/python benchmarks/bench_process.py [-n 5] -- CMD [ARG ...]
    .venv/bin/python benchmarks/bench_process.py [-n 5] --vs "BASELINE COMMAND" -- CMD [ARG ...]
    .venv/bin/python benchmarks/bench_process.py        # thrust-estimator --help vs python -c pass

Each run is a child process; its wall time is taken with the monotonic clock around the run and
its CPU time (user + system, children included) from ``os.wait4``. With ``--vs`` the two commands
alternate (which one runs first alternates too, so neither always meets a warm cache), and the
table adds the ratio CMD / BASELINE of each pair: the median of the per-pair ratios is the figure
to quote. The output of the commands is discarded; a command that exits non-zero stops the run
with its status.

Not run by ``make test``; it measures wall-clock speed, which tests never assert.
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

from _common import cpu_model

__all__ = ["Timing", "main", "time_command"]


@dataclass(frozen=True, slots=True)
class Timing:
    """One run of a command: wall and CPU seconds."""

    wall_s: float
    cpu_s: float


def time_command(argv: list[str]) -> Timing:
    """Run ``argv`` once (output discarded) and return its wall and CPU time."""
    start = time.monotonic()
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.monotonic() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"error: {shlex.join(argv)} exited with status {proc.returncode}")
    return Timing(wall, usage.ru_utime + usage.ru_stime)


def _row(label: str, values: list[float], unit: str) -> str:
    return f"{label:<22} {min(values):>10.3f} {statistics.median(values):>10.3f} {max(values):>10.3f}  {unit}"


def main(argv: list[str] | None = None) -> int:
    """Time the command (and the baseline), print min / median / max and the paired ratios."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-n", "--runs", type=int, default=5, help="runs of each command (default 5)")
    ap.add_argument("--vs", metavar="BASELINE", help="a second command, run alternately with CMD")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- CMD [ARG ...]")
    args = ap.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:  # the start-up of the command line against the interpreter's own
        command = [sys.executable, "-m", "thrust_estimator", "--help"]
        args.vs = args.vs or shlex.join([sys.executable, "-c", "pass"])
    if args.runs < 1:
        ap.error(f"--runs {args.runs}: must be at least 1")
    baseline = shlex.split(args.vs) if args.vs else None
    runs: list[Timing] = []
    base_runs: list[Timing] = []
    for i in range(args.runs):
        if baseline is None:
            runs.append(time_command(command))
        elif i % 2 == 0:
            runs.append(time_command(command))
            base_runs.append(time_command(baseline))
        else:
            base_runs.append(time_command(baseline))
            runs.append(time_command(command))
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    print(f"command: {shlex.join(command)}")
    if baseline is not None:
        print(f"baseline: {shlex.join(baseline)}")
    print(f"{'':<22} {'min':>10} {'median':>10} {'max':>10}")
    print(_row("command wall", [r.wall_s for r in runs], "s"))
    print(_row("command CPU", [r.cpu_s for r in runs], "s"))
    if baseline is not None:
        print(_row("baseline wall", [r.wall_s for r in base_runs], "s"))
        print(_row("baseline CPU", [r.cpu_s for r in base_runs], "s"))
        wall = [a.wall_s / b.wall_s for a, b in zip(runs, base_runs, strict=True)]
        cpu = [a.cpu_s / b.cpu_s for a, b in zip(runs, base_runs, strict=True)]
        print(_row("ratio wall (pairs)", wall, "x"))
        print(_row("ratio CPU (pairs)", cpu, "x"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
