"""`thrust_estimator.nodes.*` import nothing from `thrust_estimator.cli` (nodes never import the CLI)."""

from __future__ import annotations

import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import thrust_estimator.nodes

REPO = Path(__file__).resolve().parents[2]

_PROBE = """
import importlib, sys
for name in sys.argv[1:]:
    importlib.import_module(name)
cli = sorted(m for m in sys.modules if m == "thrust_estimator.cli" or m.startswith("thrust_estimator.cli."))
print("cli modules:", ",".join(cli))
"""


def _node_modules() -> list[str]:
    path = [str(p) for p in thrust_estimator.nodes.__path__]
    return ["thrust_estimator.nodes"] + [
        f"thrust_estimator.nodes.{m.name}" for m in pkgutil.iter_modules(path)
    ]


@pytest.mark.ros
def test_importing_the_nodes_loads_no_cli_module() -> None:
    modules = _node_modules()
    assert "thrust_estimator.nodes.estimator" in modules
    # a fresh interpreter: this test session may have imported the CLI already
    out = subprocess.check_output([sys.executable, "-c", _PROBE, *modules], cwd=REPO, text=True, timeout=120)
    assert out.strip() == "cli modules:"


def test_node_sources_do_not_name_the_cli() -> None:
    nodes_dir = Path(thrust_estimator.nodes.__file__).parent
    pattern = re.compile(
        r"^\s*(from\s+thrust_estimator\.cli\b|import\s+thrust_estimator\.cli\b"
        r"|from\s+thrust_estimator\s+import\s+.*\bcli\b)",
        re.M,
    )
    sources = sorted(nodes_dir.glob("*.py"))
    assert any(src.name == "estimator.py" for src in sources)
    for src in sources:
        match = pattern.search(src.read_text())
        assert match is None, f"{src.name} imports {match.group(0).strip()!r}"
