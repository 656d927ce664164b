"""Accuracy and cost of the thrust estimator core on every scenario; prints tables.

    .venv/bin/python benchmarks/bench_estimator.py [--scenarios a,b,...] [--rate 200] [--seed 0]
                                                  [--no-tau] [--cost-only] [--estimator-params FILE]

For every scenario of ``config/scenarios/`` the plant (``core.plant.Plant`` via
``simulation.run_simulation``; thrust_step in closed loop with the shipped
nonlinear controller) is run once at ``--rate`` Hz and its measured omega, Q_m
and U are fed to :class:`~thrust_estimator.core.estimator.ThrustEstimator`
with the shipped ``config/estimator.yaml`` (the estimator sees what a sensor
would: noise, friction drift, losses are the plant's and unknown to it).

1. Thrust NRMSE = RMS(T_est - T_p) / max|T_p| over t >= 2 s, of the estimate
   (001's scheme, M17-M23), of the CT baseline with the TRUE wake of the plant
   ((1 - w)(1 - w_screen) per direction) and with w = 0, and of the static
   map; overall and per quadrant (same normaliser); RMS of Qp_hat - Q_p [N m]
   and omega_hat - omega [rad/s].
   Also "open_water_sinusoid+unsteady" and "open_water_trapezoid+unsteady": the same
   with the plant's ring-vortex fluctuation of thrust and torque in quadrants 2 and 4
   (``losses.unsteady_load``), which 001 blames for the CT baseline's errors there.
2. G_QT approximation error per direction of the default propeller (001: 8 %, 13 %).
3. Sensitivity to tau1 from 0.01 s to 100 s (001 Fig. 12) over the open-water scenarios.
4. Cost of ``ThrustEstimator.update`` per sample [us] (wall clock and CPU time; informative only).
5. The same with stamps jittered by +-1 us and +-50 us (uniform, seeded, integer nanoseconds),
   split into the observer (``Observer.step_ns``, step matrices included), the closed-form step
   matrices alone, the thrust map (``CurveMap.evaluate_fast``, the form ``update`` calls) and the
   rest of ``update``.

Targets: NRMSE <= 5 % in open water and with the wake screen, <= 8 % in waves
and at least 2x better than the CT baseline there.
"""

from __future__ import annotations

import argparse
import itertools
import math
import platform
import sys
import time
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from _common import cpu_model

from thrust_estimator.core.estimator import BaselineParams, EstimatorParams, ThrustEstimator
from thrust_estimator.core.observer import ShaftObserverGains
from thrust_estimator.core.thrust_map import g_qt_error

FloatArray = npt.NDArray[np.float64]
OPEN_WATER = ("open_water_sinusoid", "open_water_test", "open_water_trapezoid", "friction_test")
TARGETS = {
    "open_water_sinusoid": 0.05,
    "open_water_test": 0.05,
    "open_water_trapezoid": 0.05,
    "wake_screen": 0.05,
    "waves": 0.08,
}
SETTLE_S = 2.0


UNSTEADY = "+unsteady"
"""Suffix of a scenario variant with the plant's ring-vortex load fluctuation in quadrants 2 and 4 on."""
DRIFT = "+drift+noise"
"""Suffix of a variant with friction drift (Q_f -> 0.8 Q_f, tau 300 s) and measurement noise on."""
VARIANTS: dict[str, dict[str, Any]] = {
    UNSTEADY: {"losses": {"unsteady_load": {"enabled": True}}},
    DRIFT: {
        "losses": {"friction_drift": {"enabled": True, "time_constant": 20.0}},
        "noise": {"enabled": True},
    },
}


def _variant(name: str) -> tuple[str, dict[str, Any]]:
    """(scenario name, plant overrides) of ``name`` with an optional suffix of :data:`VARIANTS`."""
    for suffix, overrides in VARIANTS.items():
        if name.endswith(suffix):
            return name.removesuffix(suffix), overrides
    return name, {}


def record(name: str, rate: float, seed: int) -> tuple[dict[str, FloatArray], tuple[float, float]]:
    """Run scenario ``name`` on the plant; arrays of the samples and the true wake (forward, reverse).

    ``name + "+unsteady"`` runs it with ``losses.unsteady_load.enabled: true`` (the unsteady
    thrust and torque of the 2nd and 4th quadrants that 001 §IV-B and §VI-B describe);
    ``name + "+drift+noise"`` with the friction drifting to 0.8 of the model (time constant
    20 s) and the plant's measurement noise, both unknown to the estimator.
    """
    from thrust_estimator.config.factory import build_controller_for
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.runs.simulation import SimulationStep, run_simulation

    base_name, overrides = _variant(name)
    spec = load_scenario(base_name)
    params = load_plant_params()
    if overrides:
        params = params.with_overrides(overrides)
    merged = params.with_overrides(spec.plant_overrides)
    inflow, screen = merged.inflow, merged.losses.wake_screen
    wf = 1.0 - (1.0 - inflow.wake_forward) * ((1.0 - screen.wake_forward) if screen.enabled else 1.0)
    wr = 1.0 - (1.0 - inflow.wake_reverse) * ((1.0 - screen.wake_reverse) if screen.enabled else 1.0)
    needs_controller = spec.motor_torque is None and spec.shaft_speed is None
    controller = build_controller_for("nonlinear") if needs_controller else None
    keys = (
        "t",
        "omega_meas",
        "motor_torque_meas",
        "surge_speed_meas",
        "omega",
        "thrust",
        "torque",
        "quadrant",
    )
    rows: list[tuple[float, ...]] = []

    def collect(step: SimulationStep) -> None:
        s = step.sample
        rows.append(
            (
                step.stamp_ns * 1e-9,
                s.omega_meas,
                s.motor_torque_meas,
                s.surge_speed_meas,
                s.omega,
                s.thrust,
                s.torque,
                float(s.quadrant),
            )
        )

    run_simulation(params, spec, rate_hz=rate, seed=seed, controller=controller, on_sample=collect)
    arr = np.array(rows, dtype=np.float64)
    return {k: arr[:, i] for i, k in enumerate(keys)}, (wf, wr)


def run_estimator(params: EstimatorParams, data: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    """Feed the recorded measurements; arrays of thrust, torque, omega_hat, thrust_ct, thrust_static."""
    est = ThrustEstimator(params)
    n = data["t"].size
    out = np.full((n, 5), np.nan)
    t, w, q, u = data["t"], data["omega_meas"], data["motor_torque_meas"], data["surge_speed_meas"]
    for i in range(n):
        ti = float(t[i])
        est.update_velocity(ti, float(u[i]))
        e = est.update(ti, float(w[i]), float(q[i]))
        if e is not None:
            out[i] = (e.thrust, e.torque, e.omega_hat, e.thrust_ct, e.thrust_static)
    return {
        k: out[:, j] for j, k in enumerate(("thrust", "torque", "omega_hat", "thrust_ct", "thrust_static"))
    }


def nrmse(est: FloatArray, true: FloatArray, mask: npt.NDArray[np.bool_], peak: float) -> float:
    """RMS(est - true) over ``mask`` divided by ``peak`` (nan when the mask is empty)."""
    if not mask.any():
        return math.nan
    return float(np.sqrt(np.mean((est[mask] - true[mask]) ** 2)) / peak)


def pct(x: float) -> str:
    return "    -" if not math.isfinite(x) else f"{100.0 * x:5.1f}"


def with_wake(params: EstimatorParams, wf: float, wr: float) -> EstimatorParams:
    return replace(params, baseline=BaselineParams(True, wf, wr, params.baseline.max_age))


def table_accuracy(
    base: EstimatorParams, names: list[str], rate: float, seed: int
) -> dict[str, dict[str, FloatArray]]:
    recorded: dict[str, dict[str, FloatArray]] = {}
    print("\n1. Thrust NRMSE [% of max|T_p|], t >= 2 s; RMS errors of Qp_hat [N m] and omega_hat [rad/s]\n")
    head = (
        f"{'scenario':<30}{'T_hat':>7}{'CT(w)':>7}{'CT(0)':>7}{'static':>7}  "
        f"{'T_hat per quadrant 1/2/3/4':<28}{'CT(0) per quadrant 1/2/3/4':<28}"
        f"{'Q rms':>7}{'w rms':>7}{'max|T|':>8}  target"
    )
    print(head)
    print("-" * len(head))
    for name in names:
        data, (wf, wr) = record(name, rate, seed)
        recorded[name] = data
        ours = run_estimator(with_wake(base, wf, wr), data)
        zero = run_estimator(with_wake(base, 0.0, 0.0), data) if (wf or wr) else ours
        mask = data["t"] >= SETTLE_S
        true = data["thrust"]
        peak = float(np.max(np.abs(true[mask])))
        e_hat = nrmse(ours["thrust"], true, mask, peak)
        e_ctw = nrmse(ours["thrust_ct"], true, mask, peak)
        e_ct0 = nrmse(zero["thrust_ct"], true, mask, peak)
        e_st = nrmse(ours["thrust_static"], true, mask, peak)
        quad = data["quadrant"]
        per_hat = "/".join(
            pct(nrmse(ours["thrust"], true, mask & (quad == k), peak)).strip() for k in range(1, 5)
        )
        per_ct = "/".join(
            pct(nrmse(zero["thrust_ct"], true, mask & (quad == k), peak)).strip() for k in range(1, 5)
        )
        q_rms = float(np.sqrt(np.mean((ours["torque"][mask] - data["torque"][mask]) ** 2)))
        w_rms = float(np.sqrt(np.mean((ours["omega_hat"][mask] - data["omega"][mask]) ** 2)))
        target = TARGETS.get(_variant(name)[0])
        verdict = ""
        if target is not None:
            ok = e_hat <= target
            if name == "waves":
                ok = ok and e_ct0 >= 2.0 * e_hat
                verdict = f"<= {100 * target:.0f} % and CT/2: {'met' if ok else 'MISSED'}"
            else:
                verdict = f"<= {100 * target:.0f} %: {'met' if ok else 'MISSED'}"
        if math.isfinite(e_ct0) and e_ct0 < e_hat:
            verdict += " (CT wins)"
        print(
            f"{name:<30}{pct(e_hat):>7}{pct(e_ctw):>7}{pct(e_ct0):>7}{pct(e_st):>7}  "
            f"{per_hat:<28}{per_ct:<28}{q_rms:7.3f}{w_rms:7.3f}{peak:8.1f}  {verdict}"
        )
        if wf or wr:
            print(f"{'':<30}(true wake of the plant: w = {wf:.2f} for U >= 0, {wr:.2f} for U < 0)")
    return recorded


def table_gqt(base: EstimatorParams) -> None:
    print("\n2. G_QT approximation error of the shipped propeller (max over each table, 001: 8 % / 13 %)\n")
    err = g_qt_error(base.propeller, base.thrust_map)
    print(f"{'direction':<10}{'max error':>10}{'at J':>8}   zone 2 [J]")
    for key, e in err.items():
        z = "none" if e.zone2 is None else f"[{e.zone2[0]:.3f}, {e.zone2[1]:.3f}]"
        print(f"{key:<10}{100 * e.max_error:9.1f}%{e.j_at:8.3f}   {z}")


def table_tau(base: EstimatorParams, recorded: Mapping[str, Mapping[str, FloatArray]]) -> None:
    names = [n for n in OPEN_WATER if n in recorded]  # the deterministic open-water runs
    if not names:
        return
    print(f"\n3. Sensitivity to tau1 (001 Fig. 12), l1, l2 as shipped; over {', '.join(names)}\n")
    print(f"{'tau1 [s]':>9}{'omega rms':>11}{'Qp rms':>9}{'T NRMSE %':>11}")
    for tau1 in (0.01, 0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0):
        g = ShaftObserverGains(base.observer.l1, base.observer.l2, tau1)
        params = replace(base, observer=g)
        sw = sq = 0.0
        n = 0
        errs = []
        for name in names:
            data = recorded[name]
            out = run_estimator(params, data)
            mask = data["t"] >= SETTLE_S
            sw += float(np.sum((out["omega_hat"][mask] - data["omega"][mask]) ** 2))
            sq += float(np.sum((out["torque"][mask] - data["torque"][mask]) ** 2))
            n += int(mask.sum())
            errs.append(
                nrmse(out["thrust"], data["thrust"], mask, float(np.max(np.abs(data["thrust"][mask]))))
            )
        print(
            f"{tau1:9.2f}{math.sqrt(sw / n):11.4f}{math.sqrt(sq / n):9.4f}{100 * float(np.mean(errs)):11.2f}"
        )


def table_cost(base: EstimatorParams, recorded: Mapping[str, Mapping[str, FloatArray]], rate: float) -> None:
    print("\n4. Cost of ThrustEstimator.update per sample [us] (wall clock and CPU time, best of 3)\n")
    print(f"{'scenario':<30}{'update':>8}{'cpu':>8}{'+velocity':>11}")
    for name, data in recorded.items():
        t, w, q, u = data["t"], data["omega_meas"], data["motor_torque_meas"], data["surge_speed_meas"]
        n = t.size
        ts, ws, qs, us = (list(map(float, x)) for x in (t, w, q, u))
        best = [math.inf, math.inf, math.inf]
        for _ in range(3):
            est = ThrustEstimator(base)
            t0 = time.perf_counter()
            c0 = time.process_time()
            for i in range(n):
                est.update(ts[i], ws[i], qs[i])
            best[2] = min(best[2], (time.process_time() - c0) / n * 1e6)
            best[0] = min(best[0], (time.perf_counter() - t0) / n * 1e6)
            est = ThrustEstimator(base)
            t0 = time.perf_counter()
            for i in range(n):
                est.update_velocity(ts[i], us[i])
                est.update(ts[i], ws[i], qs[i])
            best[1] = min(best[1], (time.perf_counter() - t0) / n * 1e6)
        print(f"{name:<30}{best[0]:8.1f}{best[2]:8.1f}{best[1]:11.1f}")
    print(
        f"(at {rate:g} Hz, i.e. dt = {1e3 / rate:g} ms; observer.max_substep = {1e3 * base.max_substep:g} ms)"
    )


JITTERS_US = (0.0, 1.0, 50.0)
"""Stamp jitter of table 5 [us]: uniform in +-jitter around the periodic stamp."""


def jittered(t: FloatArray, jitter_us: float, seed: int) -> list[float]:
    """Stamps ``t`` [s] moved by uniform +-``jitter_us`` [us] (seeded), rounded to the nanosecond."""
    rng = np.random.default_rng(seed)
    ns = np.round(t * 1e9).astype(np.int64)
    if jitter_us:
        j = round(jitter_us * 1e3)
        ns = ns + rng.integers(-j, j + 1, ns.size)
    return [float(x) * 1e-9 for x in ns]


def _best_us(run: Any, n: int, repeat: int = 5) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        run()
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def table_cost_jitter(
    base: EstimatorParams, recorded: Mapping[str, Mapping[str, FloatArray]], seed: int
) -> None:
    """Cost of update with jittered stamps, and where it goes, on the first recorded scenario."""
    from thrust_estimator.core.observer import Observer
    from thrust_estimator.core.step_matrices import step_matrices

    name, data = next(iter(recorded.items()))
    ws = list(map(float, data["omega_meas"]))
    qs = list(map(float, data["motor_torque_meas"]))
    n = len(ws)
    print(f"\n5. Cost per sample with stamp jitter [us] (wall clock, best of 5; {name}, {n} samples)\n")
    print(f"{'jitter':>10}{'update':>9}{'observer':>10}{'matrices':>10}{'map':>7}{'rest':>7}")
    for jit in JITTERS_US:
        ts = jittered(data["t"], jit, seed)
        dts = [max(1, round((b - a) * 1e9)) for a, b in itertools.pairwise(ts)]

        def run_update(ts: list[float] = ts) -> None:
            est = ThrustEstimator(base)
            for i in range(n):
                est.update(ts[i], ws[i], qs[i])

        def run_observer(dts: list[int] = dts) -> None:
            obs = Observer(base.shaft, base.observer, base.max_substep)
            obs.initialise(ws[0], qs[0])
            for i in range(1, n):
                obs.step_ns(dts[i - 1], ws[i], qs[i])

        est = ThrustEstimator(base)
        distinct = list({d: None for d in dts})
        m = len(distinct)

        def run_matrices(distinct: list[int] = distinct, a: Any = est._observer._a) -> None:
            for d in distinct:
                step_matrices(a, d * 1e-9)

        def run_map(tmap: Any = est.thrust_map, rho: float = base.propeller.water_density) -> None:
            fwd, rev = tmap.forward, tmap.reverse
            for i in range(n):
                (fwd if ws[i] >= 0.0 else rev).evaluate_fast(ws[i], qs[i], rho)

        t_up = _best_us(run_update, n)
        t_obs = _best_us(run_observer, n)
        t_mat = _best_us(run_matrices, m) * m / n
        t_map = _best_us(run_map, n)
        rest = t_up - t_obs - t_map
        label = f"+-{jit:g} us"
        print(f"{label:>10}{t_up:9.1f}{t_obs:10.1f}{t_mat:10.1f}{t_map:7.1f}{rest:7.1f}")
    print(
        "(observer: Observer.step_ns alone, matrices included; matrices: the closed form on every "
        "distinct step, per sample; map: CurveMap.evaluate_fast, as update calls it; rest: update less "
        "both, i.e. input checks, counters, baselines and the Estimate)"
    )


def main(argv: list[str] | None = None) -> int:
    from thrust_estimator.config.factory import load_estimator_params
    from thrust_estimator.config.scenario import list_scenarios

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("--scenarios", default="", help="comma-separated names (default: all)")
    ap.add_argument("--rate", type=float, default=200.0, help="sample rate [Hz] (default 200, as 001)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-tau", action="store_true", help="skip the tau1 sweep")
    ap.add_argument("--cost-only", action="store_true", help="tables 4 and 5 only, on the scenarios given")
    ap.add_argument("--estimator-params", default=None, help="estimator YAML (default: shipped)")
    args = ap.parse_args(argv)
    base = load_estimator_params(Path(args.estimator_params) if args.estimator_params else None)
    names = [s for s in args.scenarios.split(",") if s] or [
        *list_scenarios(),
        "open_water_sinusoid" + UNSTEADY,
        "open_water_trapezoid" + UNSTEADY,
        "open_water_trapezoid" + DRIFT,
    ]
    print("bench_estimator: " + " ".join(["benchmarks/bench_estimator.py", *(argv or sys.argv[1:])]))
    print(f"machine: {cpu_model()}, Python {platform.python_version()}, numpy {np.__version__}")
    print(f"estimator: {args.estimator_params or 'config/estimator.yaml'}; {base.observer}; {args.rate:g} Hz")
    rep = ThrustEstimator(base).gain_report
    print(f"gains: {rep.summary()}")
    if args.cost_only:
        recorded = {name: record(name, args.rate, args.seed)[0] for name in names}
    else:
        recorded = table_accuracy(base, names, args.rate, args.seed)
        table_gqt(base)
        if not args.no_tau:
            table_tau(base, recorded)
    table_cost(base, recorded, args.rate)
    table_cost_jitter(base, recorded, args.seed)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
