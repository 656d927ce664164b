"""``thrust-estimator replay``: run the estimator offline over a recorded rosbag2 bag.

``thrust-estimator replay BAG --params FILE --output OUT [--overwrite] [--no-progress]``

Argument parsing and printing only; the replay itself is :func:`thrust_estimator.runs.replay.replay_bag`
(what it reads and writes is described there).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from thrust_estimator.bag.metadata import SHAFT_JOINT
from thrust_estimator.bag.reader import connection_choice, one_line
from thrust_estimator.cli import SUMMARIES
from thrust_estimator.cli.errors import in_file
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.errors import InputError, ParameterError, ThrustEstimatorError
from thrust_estimator.runs.replay import TopicNames, format_accuracy_table, format_counts, replay_bag

__all__ = ["add_connection_option", "register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``replay`` subcommand to the dispatcher's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "replay",
        help=SUMMARIES["replay"],
        description=(
            "Run the estimator over every shaft/state sample of BAG (MCAP or sqlite3) and write OUT "
            "(MCAP) with thrust/estimate (+ inflow/estimate, + thrust/estimate_ct with the CT baseline, "
            "+ thrust/estimate_smoothed with output.smoothing_time_constant > 0). "
            "Prints the accuracy table where BAG holds truth/thrust."
        ),
    )
    p.add_argument("bag", type=Path, metavar="BAG", help="input rosbag2 folder (or .mcap/.db3 file)")
    p.add_argument(
        "--params",
        type=Path,
        metavar="FILE",
        default=None,
        help="estimator parameters (ROS params YAML, node thrust_estimator); default config/estimator.yaml",
    )
    p.add_argument("--output", "-o", type=Path, metavar="OUT", required=True, help="output bag folder (MCAP)")
    p.add_argument("--overwrite", action="store_true", help="replace OUT if it exists")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (it only shows on a terminal)")
    names = TopicNames()
    p.add_argument("--state-topic", default=names.state, help="JointState topic (default %(default)s)")
    p.add_argument("--velocity-topic", default=names.velocity, help="TwistStamped surge speed topic")
    p.add_argument("--truth-topic", default=names.truth, help="WrenchStamped true thrust/torque topic")
    p.add_argument("--inflow-topic", default=names.inflow, help="TwistStamped true advance speed topic")
    p.add_argument("--joint", default=SHAFT_JOINT, help="joint name in JointState.name (default %(default)s)")
    add_connection_option(p)
    p.set_defaults(func=run)


def add_connection_option(p: argparse.ArgumentParser) -> None:
    """``--connection TOPIC=N``: the connection to read of a topic recorded from several."""
    p.add_argument(
        "--connection",
        action="append",
        default=[],
        metavar="TOPIC=N",
        help="read connection N (1, 2, ...) of a topic recorded from several sources (refused otherwise)",
    )


def run(args: argparse.Namespace) -> int:
    """Execute ``replay``; 0 ok, 2 bad input (ThrustEstimatorError propagates to the dispatcher)."""
    try:
        params = load_estimator_params(args.params)
    except ParameterError as exc:
        raise in_file(str(args.params or "config/estimator.yaml"), exc) from None
    progress = sys.stderr if (not args.no_progress and sys.stderr.isatty()) else None
    topics = TopicNames(args.state_topic, args.velocity_topic, args.truth_topic, args.inflow_topic)
    try:
        result = replay_bag(
            args.bag,
            params,
            args.output,
            overwrite=args.overwrite,
            topics=topics,
            joint=args.joint,
            progress=progress,
            inputs=[args.params] if args.params is not None else [],
            connections=connection_choice(args.connection),
        )
    except ThrustEstimatorError:
        raise
    except OSError as err:
        raise InputError(f"replay: {one_line(err)}") from None
    rate = result.samples / result.seconds if result.seconds > 0 else math.inf
    print(
        f"replay: {result.samples} shaft/state samples -> {result.written} thrust/estimate"
        + (f", {result.written_ct} thrust/estimate_ct" if result.written_ct else "")
        + (f", {result.written_smoothed} thrust/estimate_smoothed" if result.written_smoothed else "")
        + f" in {str(args.output)!r} ({result.seconds:.2f} s, {rate:,.0f} samples/s)"
    )
    if math.isfinite(result.thrust_noise):
        print(
            f"noise of T_hat (robust RMS of T_hat - its low-pass, last samples): {result.thrust_noise:.3g} N"
        )
    if result.rejected:
        print("rejected by the estimator (no output message): " + format_counts(result.rejected))
    if result.reinitialised:
        print("observer re-initialised (estimate still written): " + format_counts(result.reinitialised))
    if result.diagnosed:
        print("diagnosed (estimate still written): " + format_counts(result.diagnosed))
    if result.malformed:
        print("malformed messages dropped: " + format_counts(result.malformed))
    if result.aid_in_use >= 0:
        print(
            f"speed aid: in use for {result.aid_in_use} of {result.written} estimates,"
            f" mean weight of the measured ratio {result.aid_weight_mean:.2f}"
        )
    if result.accuracy:
        print(format_accuracy_table(result.accuracy))
    return 0
