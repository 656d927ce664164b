"""pytest plugin ``thrust_estimator`` (entry point ``pytest11``): fixtures for ROS 2 graph tests.

Installed with the package, it gives every test session these fixtures:

- ``te_domain_id``: a ROS_DOMAIN_ID of this test alone (distinct per pytest-xdist worker);
- ``te_harness``: a :class:`~thrust_estimator.testing.RosHarness` (private Context,
  discovery OFF) to add your own nodes to;
- ``te_make_graph(**kwargs)``: plant simulator, estimator and controller in this process
  (:func:`~thrust_estimator.testing.make_graph` arguments), torn down after the test;
- ``te_graph``: the same on the shipped YAML files;
- ``te_start_processes(**kwargs)``: the nodes as processes
  (:func:`~thrust_estimator.testing.start_processes` arguments; domain and log folder
  filled in), stopped after the test (SIGINT, then SIGKILL; shm files cleaned).

Where the entry point is not installed (a source checkout), register it from a
conftest.py: ``from thrust_estimator.testing.plugin import register`` and
``def pytest_configure(config): register(config)``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import ExitStack
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

from thrust_estimator.testing.env import next_domain_id

if TYPE_CHECKING:  # rclpy and the nodes load with the first fixture, not with pytest
    from thrust_estimator.testing.graph import NodeGraph
    from thrust_estimator.testing.harness import RosHarness
    from thrust_estimator.testing.processes import NodeProcesses

__all__ = [
    "register",
    "te_domain_id",
    "te_graph",
    "te_harness",
    "te_make_graph",
    "te_start_processes",
]

PLUGIN_NAME = "thrust_estimator"


def register(config: pytest.Config) -> None:
    """Register this plugin unless it already is (by its entry point or another conftest)."""
    module = sys.modules[__name__]
    if not config.pluginmanager.is_registered(module):
        config.pluginmanager.register(module, PLUGIN_NAME)


def pytest_configure(config: pytest.Config) -> None:
    """Declare the markers the harness's users put on graph tests."""
    config.addinivalue_line("markers", "ros: needs rclpy (a ROS 2 graph in a private Context)")
    config.addinivalue_line("markers", "slow: takes more than a few seconds")


@pytest.fixture
def te_domain_id() -> int:
    """A ROS_DOMAIN_ID for this test alone."""
    return next_domain_id()


@pytest.fixture
def te_harness(te_domain_id: int) -> Iterator[RosHarness]:
    """A private Context (discovery OFF, own domain) with an executor and a helper node."""
    from thrust_estimator.testing.harness import RosHarness

    with RosHarness(te_domain_id) as ros:
        yield ros


@pytest.fixture
def te_make_graph(te_domain_id: int) -> Iterator[Callable[..., NodeGraph]]:
    """Factory: ``te_make_graph(params_files=..., namespace=..., remaps=..., use_sim_time=...)``.

    Each graph has its own Context; all are torn down after the test.
    """
    from thrust_estimator.testing.graph import make_graph

    with ExitStack() as stack:

        def factory(**kwargs: Any) -> NodeGraph:
            kwargs.setdefault("domain_id", te_domain_id)
            return stack.enter_context(make_graph(**kwargs))

        yield factory


@pytest.fixture
def te_graph(te_make_graph: Callable[..., NodeGraph]) -> NodeGraph:
    """Plant simulator, estimator and controller on the shipped YAML, in this process."""
    return te_make_graph()


@pytest.fixture
def te_start_processes(te_domain_id: int, tmp_path: Path) -> Iterator[Callable[..., NodeProcesses]]:
    """Factory: ``te_start_processes(namespace=..., remaps=..., params_files=..., use_sim_time=...)``.

    Each call starts a group of node processes on this test's domain (logs in
    ``tmp_path/processes<n>/<executable>.log``); all are stopped after the test. The
    first group's ``ros`` is a harness on the same domain.
    """
    from thrust_estimator.testing.processes import start_processes

    with ExitStack() as stack:
        count = 0

        def factory(**kwargs: Any) -> NodeProcesses:
            nonlocal count
            count += 1
            kwargs.setdefault("domain_id", te_domain_id)
            kwargs.setdefault("log_dir", tmp_path / f"processes{count}")
            kwargs.setdefault("harness", count == 1)
            return stack.enter_context(start_processes(**kwargs))

        yield factory
