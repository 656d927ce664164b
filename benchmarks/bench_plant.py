"""Benchmark of the plant alone (core.plant.Plant.step): steps/s and real-time factor per scenario and rate.

Run: ``.venv/bin/python benchmarks/bench_plant.py [--seconds 60] [--repeat 3]``.  Every
scenario in config/scenarios is run for ``--seconds`` simulated seconds (not
its full duration) at 50, 200 and 1000 Hz, with the shipped plant
parameters and the scenario's overrides; the best of ``--repeat`` runs is
reported.  No bag, no controller, no estimator: that is bench_simulate.py.
"""

from __future__ import annotations

import argparse
import time

from thrust_estimator.core.plant import Plant
from thrust_estimator.scenario import list_scenarios, load_plant_params, load_scenario

__all__ = ["bench", "main"]


def bench(name: str, rate: float, seconds: float, repeat: int) -> tuple[float, float, int]:
    """Best wall-clock and CPU times [s] of ``repeat`` runs of ``seconds`` simulated seconds, and the steps.

    The CPU time (``time.process_time``) is the figure to compare on a shared machine.
    """
    sc = load_scenario(name)
    params = load_plant_params(overrides=sc.plant_overrides)
    steps = round(seconds * rate)
    dt = 1.0 / rate
    best = best_cpu = float("inf")
    for _ in range(repeat):
        plant = Plant(params, sc, seed=0)
        step = plant.step
        t0 = time.perf_counter()
        c0 = time.process_time()
        for _ in range(steps):
            step(dt)
        best_cpu = min(best_cpu, time.process_time() - c0)
        best = min(best, time.perf_counter() - t0)
    return best, best_cpu, steps


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per run (default 60)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per cell, best reported (default 3)")
    ap.add_argument("--rates", type=float, nargs="+", default=[50.0, 200.0, 1000.0])
    args = ap.parse_args()
    print(f"plant only, {args.seconds:g} s simulated, best of {args.repeat}")
    print(
        f"{'scenario':22s} {'rate [Hz]':>9s} {'steps':>7s} {'wall [s]':>9s} {'cpu [s]':>8s}"
        f" {'steps/s (cpu)':>13s} {'x real time':>11s}"
    )
    for name in list_scenarios():
        for rate in args.rates:
            wall, cpu, steps = bench(name, rate, args.seconds, args.repeat)
            print(
                f"{name:22s} {rate:9.0f} {steps:7d} {wall:9.3f} {cpu:8.3f}"
                f" {steps / cpu:13.0f} {args.seconds / cpu:11.0f}"
            )


if __name__ == "__main__":
    main()
