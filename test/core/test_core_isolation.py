"""Layering: `thrust_estimator.core` imports and runs with numpy alone, and no package layer above it;
library modules (everything outside `thrust_estimator.cli`) import no CLI."""

from __future__ import annotations

import ast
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
LAYERS = ("thrust_estimator.cli", "thrust_estimator.nodes", "thrust_estimator.bag", "thrust_estimator.bagio")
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


PACKAGE = REPO / "thrust_estimator"


def _imported_names(src: Path, root: Path = REPO) -> set[str]:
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


def _within(name: str, layers: tuple[str, ...]) -> bool:
    return any(name == layer or name.startswith(layer + ".") for layer in layers)


def test_core_sources_import_no_upper_layer() -> None:
    """No core module names thrust_estimator.cli, .nodes, .bag or .bagio, even in a function body."""
    layers = (
        "thrust_estimator.cli",
        "thrust_estimator.nodes",
        "thrust_estimator.bag",
        "thrust_estimator.bagio",
    )
    sources = sorted((PACKAGE / "core").rglob("*.py"))
    assert PACKAGE / "core" / "identification.py" in sources
    bad = {
        str(p.relative_to(REPO)): sorted(n for n in _imported_names(p) if _within(n, layers)) for p in sources
    }
    assert {k: v for k, v in bad.items() if v} == {}


def test_library_modules_import_no_cli() -> None:
    """Only thrust_estimator/cli/ (and the ``python -m`` entry point) may import thrust_estimator.cli."""
    entry = {PACKAGE / "__main__.py"}
    sources = sorted(p for p in PACKAGE.rglob("*.py") if "cli" not in p.relative_to(PACKAGE).parts[:1])
    sources = [p for p in sources if p not in entry]
    assert PACKAGE / "factory.py" in sources
    assert not any(p.is_relative_to(PACKAGE / "cli") for p in sources)
    bad = {
        str(p.relative_to(REPO)): sorted(
            n for n in _imported_names(p) if _within(n, ("thrust_estimator.cli",))
        )
        for p in sources
    }
    assert {k: v for k, v in bad.items() if v} == {}


def test_import_scan_sees_function_level_and_relative_imports(tmp_path: Path) -> None:
    """The scanner above is not blind: a lazy import in a function body and a relative import are seen."""
    pkg = tmp_path / "thrust_estimator" / "core"
    pkg.mkdir(parents=True)
    src = pkg / "x.py"
    src.write_text(
        "def f():\n    from thrust_estimator.cli import main\n\n"
        "from ..nodes import common\nfrom .. import bag\n"
    )
    names = _imported_names(src, root=tmp_path)
    assert "thrust_estimator.cli" in names
    assert "thrust_estimator.nodes" in names
    assert "thrust_estimator.bag" in names
