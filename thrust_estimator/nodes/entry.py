"""The console scripts of the nodes: a Ctrl-C before a node runs ends it quietly with status 130.

``estimator``, ``controller`` and ``plant_simulator`` start here.  The node modules (and rclpy) are
imported inside :func:`_start`, so that a SIGINT while they import, or while the ``--ros-args`` and
their params files are checked (:func:`thrust_estimator.nodes.run.run_node`), ends the process with
no traceback and exit status 130, as a shell expects of an interrupted command.  Once the node
spins, :func:`~thrust_estimator.nodes.run.run_node` handles the signals itself.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

__all__ = ["INTERRUPTED", "controller", "estimator", "plant_simulator"]

INTERRUPTED = 130
"""Exit status of a node interrupted before it ran (128 + SIGINT)."""


def _start(module: str, args: Sequence[str] | None) -> int:
    try:
        main = importlib.import_module(f"thrust_estimator.nodes.{module}").main
        status: int = main(args)
    except KeyboardInterrupt:
        if "rclpy" in sys.modules:  # rclpy imported: leave its context as rclpy would
            import rclpy

            rclpy.try_shutdown()
        return INTERRUPTED
    return status


def estimator(args: Sequence[str] | None = None) -> int:
    """``ros2 run thrust_estimator estimator``."""
    return _start("estimator", args)


def controller(args: Sequence[str] | None = None) -> int:
    """``ros2 run thrust_estimator controller``."""
    return _start("controller", args)


def plant_simulator(args: Sequence[str] | None = None) -> int:
    """``ros2 run thrust_estimator plant_simulator``."""
    return _start("plant_simulator", args)
