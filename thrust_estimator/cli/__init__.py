"""The ``thrust-estimator`` command line (no ROS graph needed).

Subcommands live in their own modules (``thrust_estimator.cli.<name>``), each
exposing ``register(subparsers)``, which adds its parser and sets
``func=run``; ``run(args) -> int`` returns the exit status: 0 success, 1 a
failed run, 2 bad input or usage. A :class:`ThrustEstimatorError` raised by a
subcommand is printed as one line, ``thrust-estimator: error: <message>``,
with exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from thrust_estimator import __version__
from thrust_estimator.core.errors import ThrustEstimatorError

__all__ = ["SUBCOMMANDS", "SUMMARIES", "build_parser", "main"]

SUMMARIES: dict[str, str] = {
    "simulate": "run a plant scenario and write a rosbag2 bag",
    "replay": "run the thrust estimator over a rosbag2 bag, write the estimates as an MCAP bag",
    "identify": "identify shaft friction (M13) or open-water K_T/K_Q tables from a bag",
    "demo": "closed loop on the thrust_step case study: plant + controller + estimator, with figures",
    "record": "record live ROS 2 topics into a rosbag2 bag (MCAP or sqlite3)",
    "play": "publish a rosbag2 bag's messages on their topics, with the recorded timing",
    "report": "draw a bag's estimator (or closed-loop) figures as a PNG",
}
"""Each subcommand's one-line help (its parser's ``help``), in the order ``--help`` lists them."""

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS: tuple[str, ...] = tuple(SUMMARIES)

PROG = "thrust-estimator"


def _chosen(argv: Sequence[str]) -> str | None:
    """The subcommand ``argv`` runs (its first word that is not an option), or None."""
    for word in argv:
        if not word.startswith("-"):
            return word if word in SUMMARIES else None
    return None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """Return the top-level parser with every available subcommand registered.

    Given the ``argv`` it will parse, only the subcommand that ``argv`` runs is registered in
    full (its module imported); the others get a parser with their one-line help only, so that
    ``thrust-estimator --help`` imports no subcommand (nor rclpy, numpy, rosbags).
    """
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Four-quadrant propeller thrust estimation and shaft-speed control: "
        "simulate a plant, replay bags through the estimator, identify parameters.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    chosen = None if argv is None else _chosen(argv)
    for name in SUBCOMMANDS:
        if argv is not None and name != chosen:
            sub.add_parser(name, help=SUMMARIES[name])
            continue
        try:
            module = importlib.import_module(f"thrust_estimator.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"thrust_estimator.cli.{name}":
                raise
            continue
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status (also used by tests in-process)."""
    words = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(words)
    try:
        args = parser.parse_args(words)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    try:
        status: int = args.func(args)
    except ThrustEstimatorError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `thrust-estimator ... | head`: the reader left, not an error of ours
        sys.stderr.close()
        return 0
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
