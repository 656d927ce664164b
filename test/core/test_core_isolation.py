"""`thrust_estimator.core` imports and runs with numpy alone: no ROS 2, rosbags or yaml, no layer above it
(the order of the layers is test/test_layering.py's)."""

from __future__ import annotations

import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import thrust_estimator.core

REPO = Path(__file__).resolve().parents[2]

_BLOCKER = """
import importlib.abc, sys
BLOCKED = ("rclpy", "rosbags", "yaml", "rosidl", "rmw", "builtin_interfaces", "mcap")
LAYERS = tuple("thrust_estimator." + p for p in ("config", "bag", "runs", "live", "nodes", "cli", "testing"))
class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        root = name.split(".")[0]
        if root in BLOCKED or root.endswith("_msgs") or root.endswith("_interfaces"):
            raise ImportError(f"blocked in this test: {name}")
        if any(name == layer or name.startswith(layer + ".") for layer in LAYERS):
            raise ImportError(f"blocked in this test (a layer above the core): {name}")
        return None
sys.meta_path.insert(0, _Block())
import importlib
for name in sys.argv[1:]:
    importlib.import_module(name)
print("imported", len(sys.argv) - 1)
"""


def _core_modules() -> list[str]:
    path = [str(p) for p in thrust_estimator.core.__path__]
    return ["thrust_estimator.core"] + [f"thrust_estimator.core.{m.name}" for m in pkgutil.iter_modules(path)]


def test_core_imports_with_ros_yaml_and_the_upper_layers_blocked() -> None:
    """Every core module imports with rclpy, rosbags, yaml, the CLI, the nodes and bag I/O blocked."""
    modules = _core_modules()
    assert "thrust_estimator.core.errors" in modules
    proc = subprocess.run(
        [sys.executable, "-c", _BLOCKER, *modules],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip() == f"imported {len(modules)}"


def test_core_sources_do_not_name_ros_packages() -> None:
    core_dir = Path(thrust_estimator.core.__file__).parent
    pattern = re.compile(r"^\s*(import|from)\s+(rclpy|rosbags|yaml|\w+_msgs|\w+_interfaces)\b", re.M)
    for src in core_dir.glob("*.py"):
        match = pattern.search(src.read_text())
        assert match is None, f"{src.name} imports {match.group(0).strip()!r}"
