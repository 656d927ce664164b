"""Launch-free test harness for the package's nodes, and for your own packages' tests.

A pytest plugin (:mod:`thrust_estimator.testing.plugin`, fixtures ``te_graph``,
``te_make_graph``, ``te_start_processes``, ``te_harness``, ``te_domain_id``) on top
of these helpers:

- :class:`RosHarness`: a private rclpy Context, one executor the test spins
  (``spin_until``, ``spin_for``), a helper node to ``collect``, ``collect_until``,
  ``wait_for_topic`` and publish (``publish_setpoint``, ``publish_joint_state``);
  timeouts on a graph clock under sim time, the wall clock only as a hard bound;
- :func:`make_graph`: plant simulator, estimator and controller in one process;
- :func:`start_processes`: the same as processes from their executables;
- :func:`next_domain_id`, :func:`process_env`, :func:`clean_shm`: hermetic settings.

Nothing in the package imports this subpackage; it imports the nodes. The guide
with a complete example: docs/testing.md.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names, for type checkers; at run time each loads on first use (no rclpy before)
    from thrust_estimator.testing.env import clean_shm, next_domain_id, process_env
    from thrust_estimator.testing.graph import (
        EXECUTABLES,
        NodeGraph,
        make_graph,
        ros_args,
        shipped_params_file,
    )
    from thrust_estimator.testing.harness import RosHarness, joint_state_msg, stamp_seconds
    from thrust_estimator.testing.processes import (
        NodeProcesses,
        ProcessExitedError,
        find_executable,
        start_processes,
    )

_HOMES = {
    "clean_shm": "env",
    "next_domain_id": "env",
    "process_env": "env",
    "EXECUTABLES": "graph",
    "NodeGraph": "graph",
    "make_graph": "graph",
    "ros_args": "graph",
    "shipped_params_file": "graph",
    "RosHarness": "harness",
    "joint_state_msg": "harness",
    "stamp_seconds": "harness",
    "NodeProcesses": "processes",
    "ProcessExitedError": "processes",
    "find_executable": "processes",
    "start_processes": "processes",
}


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use (importing a submodule needs no rclpy)."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{home}"), name)


__all__ = [
    "EXECUTABLES",
    "NodeGraph",
    "NodeProcesses",
    "ProcessExitedError",
    "RosHarness",
    "clean_shm",
    "find_executable",
    "joint_state_msg",
    "make_graph",
    "next_domain_id",
    "process_env",
    "ros_args",
    "shipped_params_file",
    "stamp_seconds",
    "start_processes",
]
