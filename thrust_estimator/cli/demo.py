"""``thrust-estimator demo``: the full closed loop on the 000 case study, with figures.

Runs the plant (free-running UUV of ``config/scenarios/thrust_step.yaml``), the
shaft-speed controller and the thrust estimator together, with no ROS graph,
once per controller mode, and prints for each thrust step the demanded and
achieved thrust (mean over the last quarter of the step), the steady error,
the standard deviation of the motor-torque command there, the RMS error of
the axial-flow estimate û_p (000 Fig. 5) and the thrust-estimation NRMSE of
the estimator (001 scheme, RMS error over peak |T| after the first 2 s).
``--output DIR`` also writes one bag per mode.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from thrust_estimator.core.errors import InputError

__all__ = ["ModeResult", "register", "run", "run_mode"]

MODES: tuple[str, ...] = ("nonlinear", "pi", "thrust_feedback")


def register(subparsers: Any) -> None:
    """Add the ``demo`` subcommand."""
    p = subparsers.add_parser(
        "demo",
        help="closed loop on the thrust_step case study: plant + controller + estimator, with figures",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--scenario", default="thrust_step", help="scenario name or file (default thrust_step)")
    p.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES), help="controller modes to run")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--output", type=Path, default=None, help="folder to write one bag per mode into")
    p.set_defaults(func=run)


@dataclass
class _Window:
    """Running sums over the steady part of one thrust step."""

    demand: float
    n: int = 0
    thrust: float = 0.0
    cmd: float = 0.0
    cmd_sq: float = 0.0

    def add(self, thrust: float, cmd: float) -> None:
        self.n += 1
        self.thrust += thrust
        self.cmd += cmd
        self.cmd_sq += cmd * cmd

    @property
    def mean_thrust(self) -> float:
        return self.thrust / self.n if self.n else math.nan

    @property
    def error_pct(self) -> float:
        return 100.0 * (self.mean_thrust - self.demand) / abs(self.demand) if self.demand else math.nan

    @property
    def cmd_std(self) -> float:
        if self.n < 2:
            return math.nan
        mean = self.cmd / self.n
        return math.sqrt(max(self.cmd_sq / self.n - mean * mean, 0.0))


@dataclass
class ModeResult:
    """Figures of one closed-loop run."""

    mode: str
    windows: list[_Window] = field(default_factory=list)
    est_sq: float = 0.0
    est_n: int = 0
    peak_thrust: float = 0.0
    up_sq: float = 0.0
    up_n: int = 0

    @property
    def estimate_nrmse_pct(self) -> float:
        if not self.est_n or self.peak_thrust <= 0.0:
            return math.nan
        return 100.0 * math.sqrt(self.est_sq / self.est_n) / self.peak_thrust

    @property
    def u_p_rms(self) -> float:
        return math.sqrt(self.up_sq / self.up_n) if self.up_n else math.nan


def _steps(prof: Any, duration: float) -> list[tuple[float, float]]:
    """(start, end) of each constant-setpoint interval of a thrust profile."""
    times = [float(t) for t in getattr(prof, "times", (0.0,))]
    ends = [*times[1:], duration]
    return [(a, min(b, duration)) for a, b in zip(times, ends, strict=True) if min(b, duration) > a]


def run_mode(
    mode: str, *, scenario_name: str, duration: float | None, seed: int, output: Path | None
) -> ModeResult:
    """Run one closed loop and return its figures."""
    from thrust_estimator.bagio import BagWriter
    from thrust_estimator.cli.simulate import build_controller_for, build_estimator_for
    from thrust_estimator.scenario import load_plant_params, load_scenario
    from thrust_estimator.simulation import SimulationStep, run_simulation

    scenario = load_scenario(scenario_name)
    profile = scenario.thrust_setpoint
    if profile is None:
        raise InputError(f"scenario '{scenario.name}' has no thrust_setpoint profile: the demo needs one")
    params = load_plant_params(overrides=scenario.plant_overrides)
    total = float(duration if duration is not None else scenario.duration)
    steps = _steps(profile, total)
    result = ModeResult(mode)
    windows = []
    for a, b in steps:
        w = _Window(demand=float(profile(0.5 * (a + b))))
        windows.append((a + 0.75 * (b - a), b, w))
        result.windows.append(w)

    def on_sample(step: SimulationStep) -> None:
        s = step.sample
        t = s.t
        cmd = step.torque_command if step.torque_command is not None else 0.0
        for a, b, w in windows:
            if a <= t <= b:
                w.add(s.thrust, cmd)
        if t > 2.0:
            result.peak_thrust = max(result.peak_thrust, abs(s.thrust))
            if step.estimate is not None:
                result.est_sq += (step.estimate.thrust - s.thrust) ** 2
                result.est_n += 1
            if step.control is not None and math.isfinite(s.axial_flow_speed):
                result.up_sq += (step.control.u_p_hat - s.axial_flow_speed) ** 2
                result.up_n += 1

    kwargs: dict[str, Any] = {
        "duration": total,
        "seed": seed,
        "controller": build_controller_for(mode),
        "estimator": build_estimator_for(None),
        "on_sample": on_sample,
    }
    if output is None:
        run_simulation(params, scenario, **kwargs)
    else:
        output.mkdir(parents=True, exist_ok=True)
        with BagWriter(output / f"demo_{mode}", overwrite=True) as bag:
            run_simulation(params, scenario, writer=bag, **kwargs)
    return result


def _table(results: Sequence[ModeResult]) -> str:
    lines = [
        f"{'mode':<16}{'T_d [N]':>9}{'T [N]':>9}{'error':>9}{'std Q_cmd':>11}{'u_p RMS':>10}{'T^ NRMSE':>10}",
        f"{'':<16}{'':>9}{'':>9}{'[%]':>9}{'[N m]':>11}{'[m/s]':>10}{'[%]':>10}",
    ]
    for r in results:
        for i, w in enumerate(r.windows):
            tail = f"{r.u_p_rms:>10.3f}{r.estimate_nrmse_pct:>10.2f}" if i == 0 else ""
            name = r.mode if i == 0 else ""
            lines.append(
                f"{name:<16}{w.demand:>9.1f}{w.mean_thrust:>9.2f}{w.error_pct:>+9.2f}{w.cmd_std:>11.4f}{tail}"
            )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the demo; print the table."""
    results = []
    for mode in args.modes:
        print(f"running {args.scenario} with the {mode} controller and the thrust estimator ...", flush=True)
        results.append(
            run_mode(
                mode, scenario_name=args.scenario, duration=args.duration, seed=args.seed, output=args.output
            )
        )
    print()
    print("Closed loop (plant + controller + estimator), steady part = last quarter of each thrust step:")
    print(_table(results))
    print()
    print("error: mean thrust vs demand; std Q_cmd: motor-torque command noise; u_p RMS: axial-flow")
    print("estimate error (000 Fig. 5); T^ NRMSE: estimator thrust error / peak |T| after 2 s (001).")
    return 0
