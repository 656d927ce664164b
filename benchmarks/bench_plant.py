"""Benchmark of the plant alone (core.plant.Plant.step): steps/s and real-time factor per scenario and rate.

Run: ``.venv/bin/python benchmarks/bench_plant.py [--seconds 60] [--repeat 3] [--physics]``.  Every
scenario in config/scenarios is run for ``--seconds`` simulated seconds (not
its full duration) at 50, 200 and 1000 Hz, with the shipped plant
parameters and the scenario's overrides; the best of ``--repeat`` runs is
reported.  No bag, no controller, no estimator: that is bench_simulate.py.
``--physics`` prints, instead, the physics figures of the shipped scenarios
(friction identified by M13 from friction_test, K_T/K_Q of open_water_test
against the configured curves, the wake-screen effect, the ventilation drop
in waves, and the substep convergence).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time

import numpy as np

from thrust_estimator.config.scenario import list_scenarios, load_plant_params, load_scenario
from thrust_estimator.core.identification import identify_friction
from thrust_estimator.core.plant import Plant, PlantSample
from thrust_estimator.core.validation import deep_merge

__all__ = ["bench", "main", "physics"]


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


def _run(
    name: str, rate: float = 200.0, seconds: float | None = None, **overrides: object
) -> list[PlantSample]:
    sc = load_scenario(name)
    sc = dataclasses.replace(sc, plant_overrides=deep_merge(sc.plant_overrides, overrides))
    plant = Plant(load_plant_params(overrides=sc.plant_overrides), sc, seed=0)
    steps = round((sc.duration if seconds is None else seconds) * rate)
    return [plant.step(1.0 / rate) for _ in range(steps)]


def _col(samples: list[PlantSample], name: str) -> np.ndarray:
    return np.array([getattr(s, name) for s in samples])


def physics() -> None:
    """Print the physics figures of the shipped scenarios."""
    params = load_plant_params()
    fr = params.shaft.friction
    # M13 from friction_test (truth Q_p, as the rig's torque transducer); omega_dot by central differences
    s = _run("friction_test")
    w, qm, qp = _col(s, "omega"), _col(s, "motor_torque"), _col(s, "torque")
    wdot = np.gradient(w, 1.0 / 200.0)
    keep = np.abs(w) > 2.0  # the difference quotient across the Coulomb switch at omega = 0 is meaningless
    fit = identify_friction(w[keep], wdot[keep], qm[keep], qp[keep])
    print("M13 friction identification from friction_test (60 s, 200 Hz, truth Q_p, |omega| > 2 rad/s):")
    for key, true in (("kf1", fr.kf1), ("kf2", fr.kf2), ("kf3", fr.kf3), ("kf4", fr.kf4)):
        got = getattr(fit.friction, key)
        print(f"  {key}: identified {got:.4g}  configured {true:.4g}  ({100 * (got / true - 1):+.1f} %)")
    ji = params.shaft.inertia
    print(
        f"  J_m: identified {fit.inertia:.4g}  configured {ji:.4g}  ({100 * (fit.inertia / ji - 1):+.1f} %)"
    )
    print(f"  residual rms {fit.residual_rms:.3g} N m over {fit.samples} samples")
    # open-water test: level means against the configured curves (M10)
    s = _run("open_water_test")
    t, w, ua = _col(s, "t"), _col(s, "omega"), _col(s, "u_a")
    thrust, torque = _col(s, "thrust"), _col(s, "torque")
    sc = load_scenario("open_water_test")
    times = sc.surge_speed.times  # type: ignore[union-attr]
    d, rho = params.propeller.diameter, params.propeller.water_density
    worst_t = worst_q = 0.0
    levels = 0
    for k in range(1, len(times), 2):
        sel = (t > times[k] - 1.0) & (t <= times[k])
        wm, um = w[sel].mean(), ua[sel].mean()
        j = 2.0 * math.pi * um / (wm * d)
        kt = thrust[sel].mean() * 4.0 * math.pi**2 / (rho * abs(wm) * wm * d**4)
        kq = torque[sel].mean() * 4.0 * math.pi**2 / (rho * abs(wm) * wm * d**5)
        kt_ref, kq_ref = params.propeller.kt_kq(j, wm < 0.0)
        worst_t, worst_q = max(worst_t, abs(kt - kt_ref)), max(worst_q, abs(kq - kq_ref))
        levels += 1
    print(
        f"open_water_test: {levels} levels, max |K_T - K_T(J)| = {worst_t:.2e},"
        f" max |K_Q - K_Q(J)| = {worst_q:.2e}"
    )
    # wake screen at the trapezoid's forward hold
    clean = _run("wake_screen", seconds=8.0, losses={"wake_screen": {"enabled": False}})[-1]
    screen = _run("wake_screen", seconds=8.0)[-1]
    print(
        f"wake_screen at t = 8 s (U = {screen.surge_speed:.2f} m/s, omega = {screen.omega:.1f} rad/s):"
        f" u_a {clean.u_a:.3f} -> {screen.u_a:.3f} m/s, T {clean.thrust:.1f} -> {screen.thrust:.1f} N,"
        f" Q_p {clean.torque:.2f} -> {screen.torque:.2f} N m"
    )
    # waves and ventilation
    wet = _run("waves")
    dry = _run("waves", losses={"ventilation": {"enabled": False}})
    rt = _col(wet, "thrust") / _col(dry, "thrust")
    rq = _col(wet, "torque") / _col(dry, "torque")
    print(
        f"waves: h/R min {_col(wet, 'submergence_ratio').min():.2f}; thrust {_col(wet, 'thrust').min():.1f}.."
        f"{_col(wet, 'thrust').max():.1f} N; ventilation keeps min {rt.min():.2f} of the thrust and"
        f" {rq.min():.2f} of the torque; omega {_col(wet, 'omega').min():.2f}.."
        f"{_col(wet, 'omega').max():.2f} rad/s"
    )
    # substep convergence
    for rate, ms in ((50.0, 5e-3), (200.0, 5e-3), (1000.0, 1e-3)):
        a = _run("open_water_trapezoid", rate, 20.0, max_substep=ms)
        b = _run("open_water_trapezoid", rate, 20.0, max_substep=ms / 2.0)
        rel = [
            np.max(np.abs(_col(a, k) - _col(b, k))) / np.max(np.abs(_col(b, k))) for k in ("omega", "thrust")
        ]
        print(
            f"open_water_trapezoid 20 s at {rate:g} Hz, substep {1e3 * min(ms, 1 / rate):g} ms vs half:"
            f" max change omega {100 * rel[0]:.3f} %, thrust {100 * rel[1]:.3f} %"
        )


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per run (default 60)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per cell, best reported (default 3)")
    ap.add_argument("--rates", type=float, nargs="+", default=[50.0, 200.0, 1000.0])
    ap.add_argument("--physics", action="store_true", help="print the physics figures instead")
    args = ap.parse_args()
    if args.physics:
        physics()
        return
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
