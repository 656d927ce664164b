"""``thrust-estimator record``: record live topics into a rosbag2 bag (raw CDR bytes, offered QoS kept).

``thrust-estimator record OUT --topics T [T ...] [--storage mcap|sqlite3] [--duration S]``

Argument parsing and printing only; the recording is :func:`thrust_estimator.live.record.record`.
SIGINT and SIGTERM end the recording with a valid bag.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import Any

from thrust_estimator.cli import SUMMARIES
from thrust_estimator.live.record import DEFAULT_WAIT_S

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``record`` subcommand to the dispatcher's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "record",
        help=SUMMARIES["record"],
        description=(
            "Record TOPICS from the running graph into the new bag OUT, the messages' bytes as they "
            "arrived and the publishers' QoS in the metadata. Ctrl-C, SIGTERM or --duration ends it."
        ),
    )
    p.add_argument("output", type=Path, metavar="OUT", help="new bag folder (must not exist)")
    p.add_argument("--topics", nargs="+", required=True, metavar="T", help="topics to record")
    p.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap", help="default %(default)s")
    p.add_argument(
        "--duration",
        type=float,
        metavar="S",
        default=None,
        help="stop after S seconds (of /clock with --use-sim-time)",
    )
    p.add_argument(
        "--use-sim-time",
        action="store_true",
        help="log times and --duration from /clock (nodes under use_sim_time)",
    )
    p.add_argument("--no-compress", action="store_true", help="MCAP: write uncompressed chunks")
    p.add_argument(
        "--wait",
        type=float,
        metavar="S",
        default=DEFAULT_WAIT_S,
        help="wait for the topics (default %(default)s s)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``record``; 0 ok (ThrustEstimatorError propagates to the dispatcher: exit 2)."""
    from thrust_estimator.live.record import record

    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}

    def ready(types: dict[str, str]) -> None:
        print(f"record: recording {len(types)} topics into {str(args.output)!r}", file=sys.stderr, flush=True)

    try:
        result = record(
            args.output,
            args.topics,
            storage=args.storage,
            compress=not args.no_compress,
            duration=args.duration,
            stop=stop,
            wait_s=args.wait,
            on_ready=ready,
            ros_args=["-p", "use_sim_time:=true"] if args.use_sim_time else None,
        )
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    for path in result.cleaned:
        print(f"record: removed {str(path)!r}, an unfinished bag of a killed run", file=sys.stderr)
    total = sum(result.counts.values())
    print(f"record: {total} messages in {result.seconds:.1f} s -> {str(result.path)!r}")
    for topic in sorted(result.counts):
        print(f"  {topic:<28} {result.types.get(topic, ''):<38} {result.counts[topic]:>8d}")
    return 0
