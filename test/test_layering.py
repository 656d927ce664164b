"""The layers of the package, read off its folder names: a module imports only from its own layer
or the layers below it, never from a layer above it or from a sibling of its own layer.

``LAYERS`` lists the package prefixes from the bottom up; a tuple of several prefixes is one layer
of siblings that do not import each other (``runs`` and ``live``). Every module of the package
belongs to exactly one layer (nothing loose at the top besides ``__init__`` and ``__main__``).
The layers below the nodes are ROS-free: they import no rclpy and no message package.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "thrust_estimator"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("thrust_estimator.core",),
    ("thrust_estimator.config",),
    ("thrust_estimator.bag",),
    ("thrust_estimator.runs", "thrust_estimator.live"),
    ("thrust_estimator.nodes",),
    ("thrust_estimator.cli",),
    ("thrust_estimator.testing", "thrust_estimator.__main__"),
)
"""Package prefixes, bottom layer first."""

ROS_FREE = (
    "thrust_estimator.core",
    "thrust_estimator.config",
    "thrust_estimator.bag",
    "thrust_estimator.runs",
)
"""The packages that import no rclpy, no message or interface package (they run without ROS 2)."""

ROS_ONLY = ("thrust_estimator.nodes",)
"""Packages whose every module imports rclpy or a message package (ROS-free code lives below)."""


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def _is_ros(name: str) -> bool:
    root = name.split(".")[0]
    return root == "rclpy" or root.startswith(("rosidl", "rmw")) or root.endswith(("_msgs", "_interfaces"))


def module_name(src: Path, root: Path = REPO) -> str:
    parts = src.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_names(src: Path, root: Path = REPO) -> set[str]:
    """Every module an ``import``/``from`` statement of ``src`` names, at any depth (function-level too)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(src.read_text(), filename=str(src))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:  # relative: resolve against the module's package
                package = src.relative_to(root).parent.parts
                base = ".".join(package[: len(package) - node.level + 1])
                module = f"{base}.{module}" if module else base
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def layer_of(name: str) -> tuple[int, str] | None:
    """(layer index, prefix) of the package module ``name``, or None (``thrust_estimator`` itself)."""
    for i, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if _within(name, prefix):
                return i, prefix
    return None


def violations(root: Path = REPO) -> dict[str, list[str]]:
    """``{module: [the imports it may not make]}`` over every module of the package under ``root``."""
    bad: dict[str, list[str]] = {}
    for src in sorted((root / "thrust_estimator").rglob("*.py")):
        name = module_name(src, root)
        own = layer_of(name)
        wrong: list[str] = []
        if own is None:
            if name != "thrust_estimator":
                wrong.append("(in no layer)")
        else:
            for imported in sorted(imported_names(src, root)):
                if any(_within(name, p) for p in ROS_FREE) and _is_ros(imported):
                    wrong.append(imported)
                    continue
                theirs = layer_of(imported)
                if theirs is None:
                    continue
                if theirs[0] > own[0] or (theirs[0] == own[0] and theirs[1] != own[1]):
                    wrong.append(imported)
        if wrong:
            bad[name] = wrong
    return bad


def test_every_module_sits_in_a_layer_and_imports_none_above_it() -> None:
    names = {module_name(p) for p in PACKAGE.rglob("*.py")}
    for prefixes in LAYERS:  # every prefix names a package or module that exists
        for prefix in prefixes:
            assert any(_within(n, prefix) for n in names), prefix
    assert "thrust_estimator.runs.replay" in names
    assert "thrust_estimator.config.parameters" in names
    assert violations() == {}


def test_the_nodes_are_rclpy_only() -> None:
    for prefix in ROS_ONLY:
        folder = PACKAGE.joinpath(*prefix.split(".")[1:])
        sources = sorted(p for p in folder.glob("*.py") if p.name != "__init__.py")
        assert sources
        plain = [module_name(p) for p in sources if not any(_is_ros(n) for n in imported_names(p))]
        assert plain == [], f"modules without rclpy belong below {prefix}"


def _write(root: Path, rel: str, text: str) -> None:
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


@pytest.mark.parametrize(
    ("rel", "text", "expect"),
    [
        (
            "core/x.py",
            "def f():\n    from thrust_estimator.config import read_yaml\n",
            "thrust_estimator.config",
        ),
        ("core/x.py", "from ..nodes import binder\n", "thrust_estimator.nodes"),
        ("config/x.py", "from thrust_estimator import bag\n", "thrust_estimator.bag"),
        ("config/x.py", "import rclpy\n", "rclpy"),
        ("bag/x.py", "from thrust_estimator.runs.replay import replay_bag\n", "thrust_estimator.runs.replay"),
        ("runs/x.py", "from thrust_estimator.live.record import record\n", "thrust_estimator.live.record"),
        ("live/x.py", "from thrust_estimator.runs import replay\n", "thrust_estimator.runs"),
        ("runs/x.py", "from sensor_msgs.msg import JointState\n", "sensor_msgs.msg"),
        ("nodes/x.py", "from thrust_estimator.cli.errors import in_file\n", "thrust_estimator.cli.errors"),
        ("cli/x.py", "from thrust_estimator.testing import RosHarness\n", "thrust_estimator.testing"),
        ("loose.py", "x = 1\n", "(in no layer)"),
    ],
)
def test_a_violation_of_each_rule_is_seen(tmp_path: Path, rel: str, text: str, expect: str) -> None:
    """The scan is not blind: an upward, sibling, ROS or lazy/relative import, and a loose module."""
    for prefixes in LAYERS:
        for prefix in prefixes:
            if prefix.count(".") == 1 and not prefix.endswith("__main__"):
                _write(tmp_path, prefix.replace(".", "/") + "/__init__.py", "")
    _write(tmp_path, "thrust_estimator/__init__.py", "")
    _write(tmp_path, "thrust_estimator/" + rel, text)
    bad = violations(tmp_path)
    assert len(bad) == 1
    ((module, wrong),) = bad.items()
    assert module == "thrust_estimator." + rel.removesuffix(".py").replace("/", ".")
    assert expect in wrong


_PROBE = """
import importlib, sys
for name in sys.argv[2:]:
    importlib.import_module(name)
above = tuple(sys.argv[1].split(","))
loaded = sorted(m for m in sys.modules if any(m == p or m.startswith(p + ".") for p in above))
print("loaded above:", ",".join(loaded))
"""


def _modules_of(prefix: str) -> list[str]:
    folder = PACKAGE.joinpath(*prefix.split(".")[1:])
    return sorted(module_name(p) for p in folder.rglob("*.py"))


@pytest.mark.parametrize(
    "index",
    [
        pytest.param(i, id=LAYERS[i][0].split(".")[1], marks=[pytest.mark.ros] if i >= 3 else [])
        for i in range(len(LAYERS) - 1)
    ],
)
def test_importing_a_layer_loads_no_module_of_a_layer_above(index: int) -> None:
    """In a fresh interpreter: importing every module of a layer loads nothing from above it."""
    modules = [m for prefix in LAYERS[index] for m in _modules_of(prefix)]
    above = [p for prefixes in LAYERS[index + 1 :] for p in prefixes]
    out = subprocess.check_output(
        [sys.executable, "-c", _PROBE, ",".join(above), *modules], cwd=REPO, text=True, timeout=120
    )
    assert out.strip() == "loaded above:"
