#!/usr/bin/env python3
"""Benchmark of the shaft-speed controller on the thrust_step scenario (000 section VIII, Figs. 5-9).

    .venv/bin/python benchmarks/bench_controller.py [--rate 200] [--seed 0] [--plot docs/img/thrust_step.png]

Runs the package's plant (config/plant_simulator.yaml + config/scenarios/thrust_step.yaml) in closed
loop with the controller of config/controller.yaml in the modes nonlinear, pi and thrust_feedback
(the latter fed by the 001 thrust estimator of config/estimator.yaml), then thrust_feedback and
nonlinear again on a variant whose wake fraction (w = 0.35) the controller's inflow model (w = 0.2)
does not know.  Prints, per mode and per step of T_d, the steady-state thrust error (mean over the
last 10 s of each step, % of T_d), the std of the motor torque command there, and the u_p estimation
error (mean, RMS over the run after the first 5 s); saves a plot (Agg backend).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import itertools
import math
import platform
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from thrust_estimator.config.factory import build_controller_for, build_estimator_for
from thrust_estimator.config.scenario import load_plant_params, load_scenario
from thrust_estimator.runs.simulation import SimulationStep, run_simulation

SCENARIO = "thrust_step"
STEADY_WINDOW = 10.0  # [s] at the end of each step of T_d
TARGET_NONLINEAR = 2.0  # [%]
TARGET_PI_RATIO = 5.0
WRONG_WAKE = 0.35


@dataclass
class Trace:
    t: list[float] = field(default_factory=list)
    t_d: list[float] = field(default_factory=list)
    thrust: list[float] = field(default_factory=list)
    n: list[float] = field(default_factory=list)
    n_d: list[float] = field(default_factory=list)
    torque: list[float] = field(default_factory=list)
    u_p: list[float] = field(default_factory=list)
    u_p_hat: list[float] = field(default_factory=list)
    estimate: list[float] = field(default_factory=list)

    def add(self, step: SimulationStep) -> None:
        s, c = step.sample, step.control
        self.t.append(s.t)
        self.t_d.append(s.thrust_setpoint)
        self.thrust.append(s.thrust)
        self.n.append(s.omega / (2.0 * math.pi))
        self.n_d.append(c.n_ref if c is not None else math.nan)
        self.torque.append(step.torque_command if step.torque_command is not None else math.nan)
        self.u_p.append(s.axial_flow_speed)
        self.u_p_hat.append(c.u_p_hat if c is not None else math.nan)
        self.estimate.append(step.estimate.thrust if step.estimate is not None else math.nan)

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=np.float64) for k, v in self.__dict__.items()}


def run(mode: str, *, rate: float, seed: int, wake: float | None = None) -> dict[str, np.ndarray]:
    scenario = load_scenario(SCENARIO)
    overrides: dict[str, Any] = copy.deepcopy(dict(scenario.plant_overrides))
    if wake is not None:
        overrides.setdefault("inflow", {}).update({"wake_forward": wake, "wake_reverse": wake})
    # the Plant merges scenario.plant_overrides over the params itself: override there
    scenario = dataclasses.replace(scenario, plant_overrides=overrides)
    params = load_plant_params(overrides=overrides)
    controller = build_controller_for(mode)
    estimator = build_estimator_for() if mode == "thrust_feedback" else None
    trace = Trace()
    run_simulation(
        params,
        scenario,
        rate_hz=rate,
        seed=seed,
        controller=controller,
        estimator=estimator,
        on_sample=trace.add,
    )
    return trace.arrays()


def steps_of(t_d: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) of constant T_d."""
    edges: list[int] = [0, *(int(i) + 1 for i in np.flatnonzero(np.diff(t_d) != 0.0)), len(t_d)]
    return list(itertools.pairwise(edges))


def metrics(tr: dict[str, np.ndarray], rate: float) -> dict[str, Any]:
    win = round(STEADY_WINDOW * rate)
    errs, stds, levels, bias = [], [], [], []
    for i0, i1 in steps_of(tr["t_d"]):
        sl = slice(max(i0, i1 - win), i1)
        td = float(tr["t_d"][i0])
        levels.append(td)
        errs.append(100.0 * (float(np.mean(tr["thrust"][sl])) - td) / td)
        stds.append(float(np.std(tr["torque"][sl])))
        est = tr["estimate"][sl]
        bias.append(
            100.0 * float(np.mean(est - tr["thrust"][sl])) / td if np.isfinite(est).all() else math.nan
        )
    late = tr["t"] > 5.0
    e_up = tr["u_p"][late] - tr["u_p_hat"][late]
    return {
        "levels": levels,
        "errors": errs,
        "torque_std": stds,
        "estimate_bias": bias,
        "up_mean": float(np.mean(e_up)),
        "up_rms": float(np.sqrt(np.mean(e_up**2))),
    }


def plot(results: dict[str, dict[str, np.ndarray]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    colors = {"nonlinear": "tab:blue", "pi": "tab:red", "thrust_feedback": "tab:green"}
    alpha = {"nonlinear": 1.0, "pi": 1.0, "thrust_feedback": 0.6}
    first = next(iter(results.values()))
    axes[0].plot(first["t"], first["t_d"], "k--", lw=1.2, label="T_d")
    for mode, tr in results.items():
        c = colors[mode]
        axes[0].plot(tr["t"], tr["thrust"], color=c, lw=0.8, alpha=alpha[mode], label=f"T ({mode})")
        axes[1].plot(tr["t"], tr["n"], color=c, lw=0.4, alpha=0.6)
        axes[1].plot(tr["t"], tr["n_d"], color=c, lw=1.2, ls="--", label=f"n_d ({mode})")
        axes[2].plot(tr["t"], tr["torque"], color=c, lw=0.4, alpha=alpha[mode], label=mode)
    axes[0].set_ylabel("thrust [N]")
    axes[1].set_ylabel("n (thin), n_d (dashed) [rev/s]")
    axes[2].set_ylabel("torque command [N m]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    fig.suptitle("thrust_step (000 case study): nonlinear vs PI vs thrust feedback")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=200.0, help="plant and controller rate [Hz]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", type=Path, default=Path("docs/img/thrust_step.png"))
    args = ap.parse_args(argv)
    print(
        f"machine: {platform.node()} {platform.machine()} {platform.processor() or ''}"
        f" python {platform.python_version()}"
    )
    results: dict[str, dict[str, np.ndarray]] = {}
    table: dict[str, dict[str, Any]] = {}
    for mode in ("nonlinear", "pi", "thrust_feedback"):
        results[mode] = run(mode, rate=args.rate, seed=args.seed)
        table[mode] = metrics(results[mode], args.rate)
    for mode in ("nonlinear", "thrust_feedback"):
        table[f"{mode} (w={WRONG_WAKE})"] = metrics(
            run(mode, rate=args.rate, seed=args.seed, wake=WRONG_WAKE), args.rate
        )
    levels = table["nonlinear"]["levels"]
    head = " | ".join(f"err @{lv:g} N [%]" for lv in levels)
    std_head = " | ".join(f"std Q @{lv:g} N [N m]" for lv in levels)
    bias_head = "T_hat - T [% of T_d]"
    print(f"| mode | {head} | {std_head} | u_p err mean [m/s] | u_p err RMS [m/s] | {bias_head} |")
    print("|" + " --- |" * (4 + 2 * len(levels)))
    for name, m in table.items():
        errs = " | ".join(f"{e:+.2f}" for e in m["errors"])
        stds = " | ".join(f"{s:.3f}" for s in m["torque_std"])
        bias = ", ".join(f"{b:+.2f}" for b in m["estimate_bias"]) if name.startswith("thrust") else "-"
        print(f"| {name} | {errs} | {stds} | {m['up_mean']:+.4f} | {m['up_rms']:.4f} | {bias} |")
    nl = max(abs(e) for e in table["nonlinear"]["errors"])
    pi = min(abs(e) for e in table["pi"]["errors"])
    nl_std = max(table["nonlinear"]["torque_std"])
    pi_std = min(table["pi"]["torque_std"])
    print(
        f"nonlinear: worst steady error {nl:.2f} % (target <= {TARGET_NONLINEAR:g} %): "
        + ("met" if nl <= TARGET_NONLINEAR else "MISSED")
    )
    ratio = pi / nl if nl > 0 else math.inf
    print(
        f"PI: smallest offset {pi:.2f} % = {ratio:.1f}x the nonlinear's worst"
        f" (target >= {TARGET_PI_RATIO:g}x): " + ("met" if ratio >= TARGET_PI_RATIO else "MISSED")
    )
    print(
        f"torque std: nonlinear worst {nl_std:.3f} N m vs PI best {pi_std:.3f} N m: "
        + ("nonlinear quieter" if nl_std < pi_std else "nonlinear NOT quieter")
    )
    plot(results, args.plot)
    print(f"plot: {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
