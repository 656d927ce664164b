"""Test-wide settings: deterministic Hypothesis, hermetic ROS 2 discovery, the ``ros`` marker rule.

The rule: every test in a module that imports ROS 2 (rclpy, a message or
interface package) -- itself, or through a module of this package or a test
helper beside it (``harness``), at any depth of their module-level imports --
carries ``@pytest.mark.ros`` (a module-level ``pytestmark = pytest.mark.ros``
will do). A module that breaks it fails the whole run at collection, so that
``-m "not ros"`` is a run without ROS. The rule reads import statements, so it
cannot see a node started as a subprocess (test_node_startup.py,
test_colcon_layout.py): those modules carry the marker by hand.
"""

from __future__ import annotations

import ast
import functools
import os
from collections import deque
from pathlib import Path

import pytest
from hypothesis import settings

# Hermetic: no DDS traffic leaves this machine; set before any rclpy.init().
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")

settings.register_profile("ci", derandomize=True, max_examples=60, deadline=None, print_blob=True)
settings.load_profile("ci")

REPO = Path(__file__).resolve().parents[1]
PACKAGE = "thrust_estimator"


def is_ros_module(name: str) -> bool:
    """True for a module of a ROS 2 installation (rclpy, rosidl/rmw, *_msgs, *_interfaces)."""
    root = name.split(".")[0]
    return root == "rclpy" or root.startswith(("rosidl", "rmw")) or root.endswith(("_msgs", "_interfaces"))


@functools.cache
def _imports(path: Path, package: str, *, on_import: bool) -> tuple[str, ...]:
    """The modules the imports of ``path`` may load (``from m import x``: m and m.x).

    ``on_import``: only the statements that run when the module is imported (not in
    function or class bodies, not under ``if TYPE_CHECKING``); else all of them.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    nodes: list[ast.AST] = []
    todo: list[ast.AST] = list(tree.body) if on_import else list(ast.walk(tree))
    while todo:
        node = todo.pop()
        nodes.append(node)
        if not on_import:
            continue
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            todo.extend(node.orelse)
        elif isinstance(node, ast.If | ast.Try | ast.With | ast.ExceptHandler):
            for field in ("body", "orelse", "finalbody", "handlers"):
                todo.extend(getattr(node, field, []))
    names: list[str] = []
    for node in nodes:
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the package of ``path``
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            names += [base, *(f"{base}.{alias.name}" for alias in node.names)]
    return tuple(dict.fromkeys(names))


def _source(name: str, helpers: Path) -> Path | None:
    """The file of ``name`` if it is a module of this package or a test helper in ``helpers``."""
    parts = name.split(".")
    if parts[0] == PACKAGE:
        base = REPO.joinpath(*parts)
        return next((p for p in (base.with_suffix(".py"), base / "__init__.py") if p.is_file()), None)
    helper = helpers / f"{name}.py"
    return helper if len(parts) == 1 and helper.is_file() else None


@functools.cache
def ros_import_chain(test_file: Path) -> tuple[str, ...]:
    """The shortest import chain from a test module to ROS 2, e.g. ``("harness", "rclpy")``; () if none.

    The test module counts all its imports (its tests run them); the modules of this
    package and the test helpers beside it that it imports count the imports that
    run on import, followed to any depth.
    """
    queue: deque[tuple[Path, str, tuple[str, ...]]] = deque([(test_file, "", ())])
    seen = {test_file}
    while queue:
        path, name, chain = queue.popleft()
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for imported in _imports(path, package, on_import=path != test_file):
            if is_ros_module(imported):
                return (*chain, imported)
            parts = imported.split(".")
            for depth in range(1, len(parts) + 1):  # importing a.b.c runs a, a.b and a.b.c
                prefix = ".".join(parts[:depth])
                source = _source(prefix, test_file.parent)
                if source is not None and source not in seen:
                    seen.add(source)
                    queue.append((source, prefix, (*chain, prefix)))
    return ()


@pytest.hookimpl(tryfirst=True)  # before -m deselects anything
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Refuse the run if a test of a module that imports ROS 2 lacks the ``ros`` marker."""
    unmarked: dict[Path, list[str]] = {}
    for item in items:
        ros = item.get_closest_marker("ros") is not None
        if not ros and item.path.suffix == ".py" and ros_import_chain(item.path):
            unmarked.setdefault(item.path, []).append(item.name)
    if unmarked:
        lines = [
            f"{path.relative_to(REPO)} imports {' -> '.join(ros_import_chain(path))}"
            f" but lacks @pytest.mark.ros on: {', '.join(names)}"
            for path, names in unmarked.items()
        ]
        raise pytest.UsageError("\n".join(["the ros marker rule of test/conftest.py:", *lines]))


def pytest_configure(config: pytest.Config) -> None:
    """Register the harness plugin where its pytest11 entry point is not installed (a no-op if it is)."""
    from thrust_estimator.testing.plugin import register

    register(config)
