"""``thrust-estimator demo``: the full closed loop on the 000 case study (:data:`DESCRIPTION`)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from thrust_estimator.cli import SUMMARIES
from thrust_estimator.runs.demo import MODES, ModeResult, run_mode

__all__ = ["DESCRIPTION", "register", "run"]

DESCRIPTION = """\
The full closed loop on the 000 case study. Runs the plant (the free-running UUV of
config/scenarios/thrust_step.yaml), the shaft-speed controller and the thrust estimator together,
with no ROS graph, once per controller mode, and prints for each thrust step the demanded and
achieved thrust (mean over the last quarter of the step), the steady error, the standard
deviation of the motor-torque command there, the RMS error of the axial-flow estimate u_p_hat
(000 Fig. 5) and the thrust-estimation NRMSE of the estimator (001 scheme, RMS error over peak
|T| after the first 2 s). --output DIR also writes one bag per mode."""


def register(subparsers: Any) -> None:
    """Add the ``demo`` subcommand."""
    p = subparsers.add_parser(
        "demo",
        help=SUMMARIES["demo"],
        description=DESCRIPTION,
    )
    p.add_argument("--scenario", default="thrust_step", help="scenario name or file (default thrust_step)")
    p.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES), help="controller modes to run")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    p.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    p.add_argument("--output", type=Path, default=None, help="folder to write one bag per mode into")
    p.set_defaults(func=run)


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
