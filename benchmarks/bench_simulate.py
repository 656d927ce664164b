"""Benchmark of the batch simulator (``thrust-estimator simulate``), bag writing included.

Each run is a fresh single-threaded child process (one core; ``--cpu N`` pins it); it loads the
scenario and the plant parameters, opens a temporary MCAP bag, then times
``run_simulation`` streaming every topic to the bag plus the bag's close
(opening the bag is reported apart: an MCAP bag no longer builds the rosbags
typestore, a sqlite3 one does, about 0.1 s once per process).  The peak RSS growth is the
child's peak resident set (``ru_maxrss``) minus its resident set just before the run; the last column
compares the longer runs with the first one, which stays flat when the
runner streams instead of holding the run.

    .venv/bin/python benchmarks/bench_simulate.py [--scenario NAME] [--rates 200,1000] [--durations 60,240]
                                                  [--controller MODE] [--estimator] [--repeat 3] [--cpu N]

Target: 60 s of simulated time at 200 Hz in <= 1.2 s wall (>= 50x real time).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _common import cpu_model

__all__ = ["main"]


def _rss_kib() -> int:
    """The current resident set [KiB] (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") // 1024
    except OSError:
        return 0


def _child(
    scenario_name: str, duration: float, rate: float, controller: str, estimator: bool
) -> dict[str, Any]:
    cpu = os.environ.get("BENCH_SIMULATE_CPU")
    if cpu and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {int(cpu)})
    from thrust_estimator.bag import BagWriter
    from thrust_estimator.config.factory import build_controller_for, build_estimator_for
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.runs.simulation import run_simulation

    scenario = load_scenario(scenario_name)
    params = load_plant_params(None, overrides=scenario.plant_overrides)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        writer = BagWriter(Path(tmp) / "bag")
        writer.open()
        t_open = time.perf_counter() - t0
        rss0 = _rss_kib()
        t1 = time.perf_counter()
        try:
            summary = run_simulation(
                params,
                scenario,
                rate_hz=rate,
                duration=duration,
                writer=writer,
                controller=build_controller_for(controller) if controller else None,
                estimator=build_estimator_for(None) if estimator else None,
            )
        except BaseException:
            writer.abort()
            raise
        writer.close()
        wall = time.perf_counter() - t1
        size = sum(p.stat().st_size for p in (Path(tmp) / "bag").iterdir())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {
        "scenario": scenario.name,
        "rate": rate,
        "sim": summary.duration,
        "wall": wall,
        "open": t_open,
        "messages": sum(summary.messages.values()),
        "bag_mb": size / 1e6,
        "rss0_kib": rss0,
        "peak_kib": peak,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the table; returns 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--scenario", default=None, help="scenario name (default: open_water_trapezoid)")
    ap.add_argument("--rates", default="200", help="comma-separated output rates [Hz]")
    ap.add_argument("--durations", default="60,240", help="comma-separated simulated durations [s]")
    ap.add_argument(
        "--controller", default="", metavar="MODE", help="close the loop with this controller mode"
    )
    ap.add_argument("--estimator", action="store_true", help="run the thrust estimator too")
    ap.add_argument("--repeat", type=int, default=3, help="runs per row (median and best reported)")
    ap.add_argument("--cpu", type=int, default=None, help="pin each run to this CPU (default: any one core)")
    ap.add_argument("--child", nargs=3, metavar=("SCENARIO", "DURATION", "RATE"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child = _child(
            args.child[0], float(args.child[1]), float(args.child[2]), args.controller, args.estimator
        )
        print(json.dumps(child))
        return 0
    name = args.scenario
    if name is None:
        from thrust_estimator.config.scenario import list_scenarios

        names = list_scenarios()
        name = "open_water_trapezoid" if "open_water_trapezoid" in names else names[0]
    rates = [float(r) for r in args.rates.split(",")]
    durations = [float(d) for d in args.durations.split(",")]
    py = platform.python_version()
    print(f"machine: {os.cpu_count()} CPUs ({cpu_model()}), Python {py}; one core per run")
    loop = [f"controller {args.controller}"] if args.controller else []
    loop += ["estimator"] if args.estimator else []
    print("plant" + "".join(f" + {p}" for p in loop) + ", every topic streamed to an MCAP bag")
    print(f"{args.repeat} runs per row: median wall time (best in brackets); RSS of the median run")
    header = (
        f"{'scenario':<22} {'rate Hz':>7} {'sim s':>6} {'wall s (best)':>15} {'x real':>7} {'msgs':>7} "
        f"{'bag MB':>7} {'open s':>6} {'RSS growth MiB':>14} {'vs first MiB':>12}"
    )
    print(header)
    print("-" * len(header))
    extra = [*(["--controller", args.controller] if args.controller else [])]
    extra += ["--estimator"] if args.estimator else []
    # single-threaded children (the runner is pure Python; no BLAS threads)
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    if args.cpu is not None:
        env["BENCH_SIMULATE_CPU"] = str(args.cpu)
    for rate in rates:
        first_growth: float | None = None
        for dur in durations:
            runs = []
            for _ in range(args.repeat):
                cmd = [sys.executable, __file__, "--child", name, str(dur), str(rate), *extra]
                out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env)
                runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
            runs.sort(key=lambda r: float(r["wall"]))
            r = runs[len(runs) // 2]
            growth = (r["peak_kib"] - r["rss0_kib"]) / 1024.0
            if first_growth is None:
                first_growth = growth
            wall = f"{r['wall']:.3f} ({runs[0]['wall']:.3f})"
            print(
                f"{r['scenario']:<22} {r['rate']:>7g} {r['sim']:>6g} {wall:>15} {r['sim'] / r['wall']:>7.1f} "
                f"{r['messages']:>7d} {r['bag_mb']:>7.2f} {r['open']:>6.3f} {growth:>14.2f} "
                f"{growth - first_growth:>12.2f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
