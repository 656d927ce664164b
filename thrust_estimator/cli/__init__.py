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

__all__ = ["SUBCOMMANDS", "build_parser", "main"]

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS: tuple[str, ...] = ("simulate", "replay", "identify", "demo", "record", "play", "report")

PROG = "thrust-estimator"


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Four-quadrant propeller thrust estimation and shaft-speed control: "
        "simulate a plant, replay bags through the estimator, identify parameters.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in SUBCOMMANDS:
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
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a usage error (2)
        return int(exc.code) if isinstance(exc.code, int) else 2
    try:
        status: int = args.func(args)
    except ThrustEstimatorError as exc:  # one line, whatever the message holds
        text = " ".join(line.strip() for line in str(exc).splitlines() if line.strip())
        print(f"{PROG}: error: {text or type(exc).__name__}", file=sys.stderr)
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
