"""The closed loop of the demo: plant, shaft-speed controller and thrust estimator on a thrust-step scenario.

:func:`run_mode` runs the plant of a scenario with a thrust set-point profile
(default ``config/scenarios/thrust_step.yaml``) closed-loop with the
controller in one mode and the estimator, with no ROS graph, and returns its
figures (:class:`ModeResult`): per thrust step the demanded and achieved
thrust (mean over the last quarter of the step), the steady error and the
standard deviation of the motor-torque command there (:class:`StepWindow`),
the RMS error of the axial-flow estimate u_p^ (000 Fig. 5) and the
thrust-estimation NRMSE (001 scheme, RMS error over peak |T| after the first
2 s).  ``thrust-estimator demo`` prints them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from thrust_estimator.config.factory import build_controller_for, build_estimator_for
from thrust_estimator.core.errors import InputError

if TYPE_CHECKING:
    from thrust_estimator.runs.simulation import SimulationStep

__all__ = ["MODES", "ModeResult", "StepWindow", "run_mode"]

MODES: tuple[str, ...] = ("nonlinear", "pi", "thrust_feedback")
"""The controller modes, in the order the demo runs them."""

WARMUP_S = 2.0
"""Samples up to this time [s] are left out of the estimator and u_p^ figures (observer transients)."""


@dataclass
class StepWindow:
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
        """Mean thrust [N] over the window."""
        return self.thrust / self.n if self.n else math.nan

    @property
    def error_pct(self) -> float:
        """Steady thrust error [%] of the demand."""
        return 100.0 * (self.mean_thrust - self.demand) / abs(self.demand) if self.demand else math.nan

    @property
    def cmd_std(self) -> float:
        """Standard deviation [N m] of the motor-torque command over the window."""
        if self.n < 2:
            return math.nan
        mean = self.cmd / self.n
        return math.sqrt(max(self.cmd_sq / self.n - mean * mean, 0.0))


@dataclass
class ModeResult:
    """Figures of one closed-loop run."""

    mode: str
    windows: list[StepWindow] = field(default_factory=list)
    est_sq: float = 0.0
    est_n: int = 0
    peak_thrust: float = 0.0
    up_sq: float = 0.0
    up_n: int = 0

    @property
    def estimate_nrmse_pct(self) -> float:
        """RMS thrust-estimate error over peak |T| [%], after the warm-up."""
        if not self.est_n or self.peak_thrust <= 0.0:
            return math.nan
        return 100.0 * math.sqrt(self.est_sq / self.est_n) / self.peak_thrust

    @property
    def u_p_rms(self) -> float:
        """RMS error [m/s] of the controller's axial-flow estimate u_p^, after the warm-up."""
        return math.sqrt(self.up_sq / self.up_n) if self.up_n else math.nan


def _steps(prof: Any, duration: float) -> list[tuple[float, float]]:
    """(start, end) of each constant-setpoint interval of a thrust profile."""
    times = [float(t) for t in getattr(prof, "times", (0.0,))]
    ends = [*times[1:], duration]
    return [(a, min(b, duration)) for a, b in zip(times, ends, strict=True) if min(b, duration) > a]


def run_mode(
    mode: str, *, scenario_name: str, duration: float | None, seed: int, output: Path | None
) -> ModeResult:
    """Run one closed loop and return its figures; with ``output``, also write ``output/demo_<mode>``."""
    # imported on use: the command line imports this module to build its parser
    from thrust_estimator.bag import BagWriter
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.runs.simulation import run_simulation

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
        w = StepWindow(demand=float(profile(0.5 * (a + b))))
        windows.append((a + 0.75 * (b - a), b, w))
        result.windows.append(w)

    def on_sample(step: SimulationStep) -> None:
        s = step.sample
        t = s.t
        cmd = step.torque_command if step.torque_command is not None else 0.0
        for a, b, w in windows:
            if a <= t <= b:
                w.add(s.thrust, cmd)
        if t > WARMUP_S:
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
