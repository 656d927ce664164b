"""``thrust-estimator play``: publish a rosbag2 bag's messages on their topics (raw bytes, recorded QoS).

``thrust-estimator play BAG [--rate X] [--clock] [--topics T ...] [--loop]``

Argument parsing and printing only; the player is :func:`thrust_estimator.live.play.play`.
SIGINT and SIGTERM stop it.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from thrust_estimator.cli import SUMMARIES

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``play`` subcommand to the dispatcher's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "play",
        help=SUMMARIES["play"],
        description=(
            "Publish the messages of BAG (MCAP or sqlite3) on their topics, paced by the recorded log "
            "times scaled by --rate; --clock also publishes /clock for nodes under use_sim_time."
        ),
    )
    p.add_argument("bag", type=Path, metavar="BAG", help="rosbag2 folder (or .mcap/.db3 file)")
    p.add_argument("--rate", type=float, default=1.0, metavar="X", help="speed factor (default %(default)s)")
    p.add_argument("--clock", action="store_true", help="publish /clock with the bag's time")
    p.add_argument("--topics", nargs="+", metavar="T", default=None, help="play only these topics")
    p.add_argument("--loop", action="store_true", help="play again from the start until stopped")
    p.add_argument(
        "--wait-subscribers",
        type=float,
        default=0.0,
        metavar="S",
        help="first wait up to S s until every topic has a subscriber",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``play``; 0 ok (ThrustEstimatorError propagates to the dispatcher: exit 2)."""
    from thrust_estimator.live.play import play

    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        result = play(
            args.bag,
            rate=args.rate,
            clock=args.clock,
            topics=args.topics,
            loop=args.loop,
            stop=stop,
            wait_subscribers=args.wait_subscribers,
        )
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    total = sum(result.counts.values())
    how = "stopped" if result.stopped else "done"
    print(
        f"play: {total} messages on {len(result.counts)} topics in {result.seconds:.1f} s ({how})"
        + (f", {result.clock_messages} /clock" if result.clock_messages else ""),
        file=sys.stdout,
    )
    for topic in sorted(result.counts):
        print(f"  {topic:<28} {result.counts[topic]:>8d}")
    return 0
