"""``thrust-estimator report``: draw the figures of a bag as a PNG (001 Figs. 13-18 or 000 Figs. 5-9 style).

``thrust-estimator report BAG [--estimates OUT] --png FILE [--params FILE] [--title T] [--overwrite]``

Argument parsing and printing only; the report is :func:`thrust_estimator.runs.report.make_report`.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from thrust_estimator.bag.reader import one_line
from thrust_estimator.cli import SUMMARIES
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.errors import InputError, ThrustEstimatorError

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``report`` subcommand to the dispatcher's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "report",
        help=SUMMARIES["report"],
        description=(
            "Draw the figures of BAG: open loop as 001 Figs. 13-18 (omega, Qp, Tp with T_hat and the C_T "
            "baseline, their errors, the advance angle beta), closed loop as 000 Figs. 5-9 (thrust against "
            "demand, omega, u_p_hat, torque command). The estimator runs over BAG for omega_hat (and for the "
            "estimates when BAG holds none); --estimates keeps that replay's bag."
        ),
    )
    p.add_argument("bag", type=Path, metavar="BAG", help="rosbag2 folder (or .mcap/.db3 file)")
    p.add_argument("--png", type=Path, required=True, metavar="FILE", help="PNG to write (new)")
    p.add_argument("--estimates", type=Path, default=None, metavar="OUT", help="also write the replay's bag")
    p.add_argument("--params", type=Path, default=None, metavar="FILE", help="estimator parameters")
    p.add_argument("--title", default="", help="figure title (default: the bag's name)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing PNG")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``report``; 0 ok (ThrustEstimatorError propagates to the dispatcher: exit 2)."""
    from thrust_estimator.runs.report import make_report

    params = load_estimator_params(args.params)
    try:
        rep = make_report(
            args.bag, args.png, params, estimates=args.estimates, overwrite=args.overwrite, title=args.title
        )
    except ThrustEstimatorError:
        raise
    except OSError as err:
        raise InputError(f"report: {one_line(err)}") from None
    kind = "closed loop" if rep.closed_loop else "open loop"
    print(f"report: {kind}, {rep.duration:.1f} s -> {str(args.png)!r}")
    row = rep.row()
    if row is not None:
        ct = f", C_T baseline {row.nrmse_ct:.2f} %" if math.isfinite(row.nrmse_ct) else ""
        print(f"  thrust NRMSE: T_hat {row.nrmse:.2f} %{ct} (% of peak |T_p|, after 2 s)")
    return 0
