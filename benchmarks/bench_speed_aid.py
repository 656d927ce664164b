"""Accuracy of the speed-aided thrust map against the 001 scheme and the C_T baseline; prints a table.

    .venv/bin/python benchmarks/bench_speed_aid.py [--cases a,b,...] [--rate 200] [--seed 0]
                                                  [--set speed_aid.KEY=VALUE ...] [--jobs 1]

Each case runs a scenario of ``config/scenarios/`` on the plant (``simulation.run_simulation``;
thrust_step in closed loop with the shipped nonlinear controller) and feeds the measured omega, Q_m
and U to three estimators on the same run: the 001 scheme (``ThrustEstimator``), the C_T baseline
(its ``thrust_ct``) and the speed-aided map (``SpeedAidedEstimator``, ``speed_aid.enabled: true``).
Both the baseline and the aid are told the wake of the case (the plant's true wake, or a wrong one).
Thrust NRMSE = RMS(T_est - T_p) / max|T_p| over t >= 2 s, as in bench_estimator.py.

Cases: every open-water, wake-screen, waves and thrust-step scenario; ``@other``: on the other
propeller and shaft of test/cli/test_generality.py; ``!w+0.2``: told a wake wrong by +0.2;
``~inflow``: the plant's ``inflow`` section of config/scenarios/inflow_dynamics.yaml (the disc
inflow lagging (1 - w) U by 0.3 s, Ornstein-Uhlenbeck turbulence of 0.04 m/s, correlation 0.5 s)
over the scenario, told the scenario's true wake; ``~wakevar``: that of
config/scenarios/wake_varying.yaml (w(t) = 0.2 + 0.1 sin(2 pi t / 15 s) for U >= 0, 0.1 + the same
for U < 0), told a constant 0.  open_water_trapezoid~inflow and ~wakevar are those two scenario
files exactly.  The plant does it natively (``inflow.disc_lag``, ``inflow.turbulence``,
``inflow.wake_variation``, docs/plant.md); the estimators read the carriage speed U it logs.

Objectives (docs/benchmarks.md): NRMSE <= 3 %, never above 001, never > min(001, C_T) + 1 point; waves with
ventilation <= 0.2 x C_T; with a wake told wrong by 0.2 <= 3 %.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from collections.abc import Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from _common import cpu_model

from thrust_estimator import config
from thrust_estimator.core.estimator import BaselineParams, EstimatorParams, ThrustEstimator
from thrust_estimator.core.speed_aid import SpeedAidedEstimator, SpeedAidParams
from thrust_estimator.testing.other_plant import other_estimator_overrides, other_plant_overrides

FloatArray = npt.NDArray[np.float64]
SETTLE_S = 2.0
SCENARIOS = (
    "open_water_trapezoid",
    "open_water_sinusoid",
    "open_water_test",
    "wake_screen",
    "waves",
    "thrust_step",
)
INFLOW_SCENARIOS = {"inflow": "inflow_dynamics", "wakevar": "wake_varying"}
"""Case tag -> the scenario file whose ``plant_overrides.inflow`` the case puts over its scenario."""
TOLD_WAKE = {"wakevar": (0.0, 0.0)}
"""Case tag -> the constant (wrong) wake told to the estimators; other cases are told the true one."""


@dataclass(frozen=True)
class Case:
    """A scenario, the plant it runs on, the wake error told, and an optional inflow section."""

    name: str
    scenario: str
    other: bool = False
    wake_error: float = 0.0
    inflow: str = ""  # "", "inflow" (lag + turbulence), "wakevar" (time-varying wake): INFLOW_SCENARIOS


def all_cases() -> list[Case]:
    out = [Case(s, s) for s in SCENARIOS]
    out += [Case(s + "@other", s, other=True) for s in SCENARIOS]
    out += [Case(s + "!w+0.2", s, wake_error=0.2) for s in SCENARIOS]
    for s in ("open_water_trapezoid", "open_water_sinusoid", "wake_screen"):
        out.append(Case(s + "~inflow", s, inflow="inflow"))
    for s in ("open_water_trapezoid", "open_water_sinusoid"):
        out.append(Case(s + "~wakevar", s, inflow="wakevar"))
    return out


def inflow_section(kind: str) -> dict[str, Any]:
    """The ``inflow`` plant overrides of the scenario file of the case tag ``kind``."""
    from thrust_estimator.config.scenario import load_scenario

    overrides = load_scenario(INFLOW_SCENARIOS[kind]).plant_overrides
    return {"inflow": config.deep_merge({}, overrides.get("inflow", {}))}


def record(case: Case, rate: float, seed: int) -> tuple[dict[str, FloatArray], float, float]:
    """Run the case's plant; arrays of the samples and the wake (forward, reverse) told to the estimators."""
    from thrust_estimator.config.factory import build_controller_for
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.runs.simulation import SimulationStep, run_simulation

    spec = load_scenario(case.scenario)
    params = load_plant_params()
    if case.other:
        params = params.with_overrides(other_plant_overrides())
    if case.inflow:
        spec = replace(
            spec, plant_overrides=config.deep_merge(spec.plant_overrides, inflow_section(case.inflow))
        )
    merged = params.with_overrides(spec.plant_overrides)
    inflow, screen = merged.inflow, merged.losses.wake_screen
    wf = 1.0 - (1.0 - inflow.wake_forward) * ((1.0 - screen.wake_forward) if screen.enabled else 1.0)
    wr = 1.0 - (1.0 - inflow.wake_reverse) * ((1.0 - screen.wake_reverse) if screen.enabled else 1.0)
    wf, wr = TOLD_WAKE.get(case.inflow, (wf, wr))
    needs_controller = spec.motor_torque is None and spec.shaft_speed is None
    controller = build_controller_for("nonlinear") if needs_controller else None
    rows: list[tuple[float, ...]] = []

    def collect(step: SimulationStep) -> None:
        s = step.sample
        t = step.stamp_ns * 1e-9
        rows.append((t, s.omega_meas, s.motor_torque_meas, s.surge_speed_meas, s.thrust, float(s.quadrant)))

    run_simulation(params, spec, rate_hz=rate, seed=seed, controller=controller, on_sample=collect)
    arr = np.array(rows, dtype=np.float64)
    keys = ("t", "omega_meas", "motor_torque_meas", "surge_speed_meas", "thrust", "quadrant")
    data = {k: arr[:, i] for i, k in enumerate(keys)}
    return data, min(0.95, wf + case.wake_error), min(0.95, wr + case.wake_error)


def estimator_params(case: Case, base: Mapping[str, Any], wf: float, wr: float) -> EstimatorParams:
    nested: Mapping[str, Any] = base
    if case.other:
        nested = config.deep_merge(base, other_estimator_overrides())
    p = EstimatorParams.from_mapping(nested)
    return replace(p, baseline=BaselineParams(True, wf, wr, p.baseline.max_age))


def run(est: ThrustEstimator | SpeedAidedEstimator, data: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    n = data["t"].size
    out = np.full((n, 3), np.nan)
    t, w, q, u = data["t"], data["omega_meas"], data["motor_torque_meas"], data["surge_speed_meas"]
    aided = isinstance(est, SpeedAidedEstimator)
    for i in range(n):
        ti = float(t[i])
        est.update_velocity(ti, float(u[i]))
        e = est.update(ti, float(w[i]), float(q[i]))
        if e is not None:
            out[i] = (e.thrust, e.thrust_ct, est.aid.weight if aided else math.nan)  # type: ignore[union-attr]
    return {"thrust": out[:, 0], "thrust_ct": out[:, 1], "weight": out[:, 2]}


def nrmse(est: FloatArray, true: FloatArray, mask: npt.NDArray[np.bool_], peak: float) -> float:
    if not mask.any():
        return math.nan
    return float(np.sqrt(np.mean((est[mask] - true[mask]) ** 2)) / peak)


def pct(x: float) -> str:
    return "    -" if not math.isfinite(x) else f"{100.0 * x:5.2f}"


def verdict(case: Case, e001: float, ect: float, eaid: float) -> str:
    fails = []
    if eaid > 0.03:
        fails.append(">3%")
    if eaid > e001:
        fails.append(">001")
    if eaid > min(e001, ect) + 0.01:
        fails.append(">min+1")
    if case.scenario == "waves" and not case.wake_error and not case.inflow and eaid > 0.2 * ect:
        fails.append(">0.2CT")
    return "ok" if not fails else "MISSED " + ",".join(fails)


@dataclass(frozen=True)
class CaseResult:
    """One case's figures: the wakes told, NRMSE of 001, C_T and the aid, the aid's mean weight, and
    the CPU time of the two estimators' loops over ``samples`` samples."""

    wf: float
    wr: float
    e001: float
    ect: float
    eaid: float
    weight: float
    cost_001: float
    cost_aid: float
    samples: int


def _evaluate(job: tuple[Case, float, int, SpeedAidParams]) -> CaseResult:
    """Record one case and run the two estimators on it."""
    case, rate, seed, aid = job
    data, wf, wr = record(case, rate, seed)
    p = estimator_params(case, config.load_default_params("thrust_estimator"), wf, wr)
    t0 = time.perf_counter()
    plain = run(ThrustEstimator(p), data)
    t1 = time.perf_counter()
    aided = run(SpeedAidedEstimator(p, aid), data)
    t2 = time.perf_counter()
    mask = data["t"] >= SETTLE_S
    true = data["thrust"]
    peak = float(np.max(np.abs(true[mask])))
    return CaseResult(
        wf,
        wr,
        nrmse(plain["thrust"], true, mask, peak),
        nrmse(plain["thrust_ct"], true, mask, peak),
        nrmse(aided["thrust"], true, mask, peak),
        float(np.nanmean(aided["weight"][mask])),
        t1 - t0,
        t2 - t1,
        int(data["t"].size),
    )


def _parse_set(items: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        key, _, value = item.partition("=")
        key = key.removeprefix("speed_aid.")
        out[key] = value.lower() == "true" if value.lower() in ("true", "false") else float(value)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("--cases", default="", help="comma-separated case names (default: all)")
    ap.add_argument("--rate", type=float, default=200.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], help="speed_aid.KEY=VALUE (repeatable)")
    ap.add_argument(
        "--jobs", type=int, default=1, help="worker processes (default 1; > 1: the cost line is not a timing)"
    )
    args = ap.parse_args(argv)
    aid = SpeedAidParams.from_mapping({"enabled": True, **_parse_set(args.set)})
    cases = all_cases()
    if args.cases:
        wanted = args.cases.split(",")
        cases = [c for c in cases if c.name in wanted]
    print("bench_speed_aid: " + " ".join(["benchmarks/bench_speed_aid.py", *(argv or sys.argv[1:])]))
    print(f"machine: {cpu_model()}, Python {platform.python_version()}, numpy {np.__version__}")
    print(f"speed_aid: {aid.to_mapping()}; {args.rate:g} Hz, seed {args.seed}")
    print("\nThrust NRMSE [% of max|T_p|], t >= 2 s; weight = mean weight of the measured ratio\n")
    head = f"{'case':<34}{'told w':>12}{'001':>7}{'C_T':>7}{'aided':>7}{'min+1':>7}{'weight':>8}  verdict"
    print(head)
    print("-" * len(head))
    worst = 0.0
    missed = 0
    cost = [0.0, 0.0]
    samples = 0
    jobs = [(case, args.rate, args.seed, aid) for case in cases]
    if args.jobs > 1:
        with ProcessPoolExecutor(max_workers=args.jobs) as pool:
            results = list(pool.map(_evaluate, jobs))
    else:
        results = [_evaluate(j) for j in jobs]
    for case, r in zip(cases, results, strict=True):
        cost[0] += r.cost_001
        cost[1] += r.cost_aid
        samples += r.samples
        v = verdict(case, r.e001, r.ect, r.eaid)
        missed += v != "ok"
        worst = max(worst, r.eaid)
        told = f"{r.wf:.2f}/{r.wr:.2f}"
        print(
            f"{case.name:<34}{told:>12}{pct(r.e001):>7}{pct(r.ect):>7}{pct(r.eaid):>7}"
            f"{pct(min(r.e001, r.ect) + 0.01):>7}{r.weight:8.2f}  {v}"
        )
    print(f"\nworst aided NRMSE {100 * worst:.2f} %; {missed} case(s) missed a target")
    if samples:
        us = [1e6 * c / samples for c in cost]
        print(
            f"cost per sample (update_velocity + update, this loop): ThrustEstimator {us[0]:.1f} us, "
            f"SpeedAidedEstimator {us[1]:.1f} us (+{us[1] - us[0]:.1f} us)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
