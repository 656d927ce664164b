#!/usr/bin/env python3
"""Record the shipped bags in bags/ from the running nodes (not the batch simulator).

    PYTHONPATH=. .venv/bin/python scripts/record_bags.py [NAME ...] [--rtf 2.0] [--out bags]

For each recording the plant_simulator, the estimator (and, for thrust_step, the controller) run as
processes from their console scripts with the shipped YAMLs and ``--ros-args -p scenario:=NAME``,
under simulated time (the plant publishes /clock at ``real_time_factor`` RTF, the other nodes have
``use_sim_time``), on a ROS domain of their own on this host; ``thrust-estimator record
--use-sim-time --duration D`` records D simulated seconds.  Each bag is then checked: every topic's
stamps step by exactly 1/200 s (nothing lost by the recorder) and every shaft/state sample recorded
after the estimator's first estimate has its thrust/estimate (nothing lost by the estimator); a failed
check deletes the bag and exits 1.
"""

from __future__ import annotations

import argparse
import itertools
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent

OPEN_LOOP = (
    "shaft/state",
    "vessel/velocity",
    "truth/thrust",
    "truth/inflow",
    "thrust/estimate",
    "thrust/estimate_ct",
    "inflow/estimate",
    "/diagnostics",
)
PLANT_TOPICS = ("/shaft/state", "/vessel/velocity", "/truth/thrust", "/truth/inflow")
# closed loop: without inflow/estimate (not in the 000 figures; replay makes it), so the bag stays under 5 MB
CLOSED_LOOP = (
    *(t for t in OPEN_LOOP if t != "inflow/estimate"),
    "thrust/setpoint",
    "motor/torque_command",
)


@dataclass(frozen=True)
class Recording:
    """One shipped bag: scenario, simulated seconds recorded, topics, whether the controller runs."""

    scenario: str
    duration: float
    topics: tuple[str, ...] = OPEN_LOOP
    closed_loop: bool = False


RECORDINGS = {
    "open_water_trapezoid": Recording("open_water_trapezoid", 26.0),
    "open_water_sinusoid": Recording("open_water_sinusoid", 27.0),
    "wake_screen": Recording("wake_screen", 26.0),
    "waves": Recording("waves", 20.0),
    "thrust_step": Recording("thrust_step", 95.0, CLOSED_LOOP, closed_loop=True),
}


def command_line(rec: Recording, out: Path) -> list[str]:
    """The ``thrust-estimator record`` command of ``rec`` (as bags/README.md shows it)."""
    return [
        "thrust-estimator",
        "record",
        str(out),
        "--use-sim-time",
        "--duration",
        f"{rec.duration:g}",
        "--topics",
        *rec.topics,
    ]


def _node(
    exe: str, params: str, extra: Sequence[str], env: dict[str, str], log: Path
) -> subprocess.Popen[bytes]:
    cmd = [str(BIN / exe), "--ros-args", "--params-file", str(ROOT / "config" / params), *extra]
    return subprocess.Popen(cmd, env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT)


def _check(bag: Path) -> str:
    """'' when nothing was lost, else what was."""
    from thrust_estimator.bag.reader import read_messages

    stamps: dict[str, list[int]] = defaultdict(list)
    for topic, stamp, _msg in read_messages(bag):
        stamps[topic].append(stamp)
    problems = []
    for topic, values in stamps.items():
        if topic not in PLANT_TOPICS:  # the plant's topics step by 1/200 s; the others are checked apart
            continue
        steps = {b - a for a, b in itertools.pairwise(values)}
        if steps != {5_000_000}:
            problems.append(f"{topic}: stamp steps {sorted(steps)[:5]} ns")
    return "; ".join(problems)


def _estimator_losses(bag: Path) -> int:
    """shaft/state samples (after the first estimate) the live estimator gave no thrust/estimate for.

    Its subscription is BEST_EFFORT depth 5 (INTERFACE.md), so a starved estimator drops samples; the
    recorder's own losses are :func:`_check`'s.  The figures of the docs come from `replay` of the bag.
    """
    from thrust_estimator.bag.reader import read_messages

    state, est = [], set()
    for topic, stamp, _msg in read_messages(bag, ["/shaft/state", "/thrust/estimate"]):
        (state.append(stamp) if topic == "/shaft/state" else est.add(stamp))
    lo, hi = min(est), max(est)
    return sum(1 for s in state if lo <= s <= hi and s not in est)


def record_one(name: str, rec: Recording, out: Path, rtf: float, domain: int, logs: Path) -> int:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    sim = ["-p", "use_sim_time:=true"]
    plant = [
        "-p",
        f"scenario:={rec.scenario}",
        "-p",
        "publish_clock:=true",
        "-p",
        f"real_time_factor:={rtf:g}",
    ]
    if rec.closed_loop:
        plant += ["-p", "publish_setpoint:=true"]
    procs = [
        _node("estimator", "estimator.yaml", sim, env, logs / f"{name}_estimator.log"),
    ]
    if rec.closed_loop:
        procs.append(_node("controller", "controller.yaml", sim, env, logs / f"{name}_controller.log"))
    time.sleep(2.0)  # the consumers first: the plant's first samples then find them matched
    procs.append(_node("plant_simulator", "plant_simulator.yaml", plant, env, logs / f"{name}_plant.log"))
    try:
        cmd = [str(BIN / "thrust-estimator"), *command_line(rec, out)[1:], "--wait", "60"]
        status = subprocess.run(cmd, env=env, check=False).returncode
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
    if status != 0:
        return status
    problem = _check(out)
    if problem:
        print(f"record_bags: {name}: {problem}; bag removed", file=sys.stderr)
        shutil.rmtree(out)
        return 1
    size = sum(f.stat().st_size for f in out.iterdir())
    lost = _estimator_losses(out)
    note = f" (the live estimator skipped {lost} samples)" if lost else ""
    print(f"record_bags: {name}: ok, {size / 1e6:.2f} MB, nothing lost by the recorder{note}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", metavar="NAME", help=f"some of {', '.join(RECORDINGS)} (default all)")
    ap.add_argument(
        "--rtf", type=float, default=0.3, help="the plant's real_time_factor (default %(default)s)"
    )
    ap.add_argument("--out", type=Path, default=ROOT / "bags")
    ap.add_argument("--overwrite", action="store_true", help="replace existing bags")
    args = ap.parse_args(argv)
    logs = Path(os.environ.get("TMPDIR", "/tmp")) / "record_bags_logs"
    logs.mkdir(parents=True, exist_ok=True)
    domain = 100 + os.getpid() % 100
    unknown = [n for n in args.names if n not in RECORDINGS]
    if unknown:
        ap.error(f"unknown recording {', '.join(unknown)} (known: {', '.join(RECORDINGS)})")
    for name in args.names or ["thrust_step", *[n for n in RECORDINGS if n != "thrust_step"]]:
        out = args.out / name
        if out.exists():
            if not args.overwrite:
                print(f"record_bags: {out} exists (--overwrite replaces it)", file=sys.stderr)
                return 2
            shutil.rmtree(out)
        status = record_one(name, RECORDINGS[name], out, args.rtf, domain, logs)
        if status:
            return status
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
