"""The example of docs/testing.md, run as it is printed there (so that it cannot rot)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "testing.md"


def example_source() -> str:
    """The first ```python block of docs/testing.md after the 'A complete example' heading."""
    text = DOC.read_text(encoding="utf-8")
    section = text[text.index("## A complete example") :]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match, "docs/testing.md: no python block in 'A complete example'"
    return match.group(1)


@pytest.mark.slow
def test_the_documented_example_passes(tmp_path: Path) -> None:
    (tmp_path / "conftest.py").write_text(
        "from thrust_estimator.testing.plugin import register\n\n\n"
        "def pytest_configure(config):\n    register(config)\n"
    )
    (tmp_path / "test_my_thruster.py").write_text(example_source())
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH", "")]))
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "--rootdir",
            str(tmp_path),
            str(tmp_path),
        ],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "1 passed" in proc.stdout
