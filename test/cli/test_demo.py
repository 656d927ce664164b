"""`thrust-estimator demo`: the closed loop runs and prints figures that show the 000 claim."""

from __future__ import annotations

from pathlib import Path

import pytest

from thrust_estimator.cli import main
from thrust_estimator.runs.demo import run_mode


def test_demo_prints_the_table(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--duration", "12", "--modes", "nonlinear", "pi"]) == 0
    out = capsys.readouterr().out
    assert "Closed loop (plant + controller + estimator)" in out
    rows = [line.split() for line in out.splitlines() if line.startswith(("nonlinear", "pi "))]
    assert [r[0] for r in rows] == ["nonlinear", "pi"]
    assert float(rows[0][1]) == 20.0


def test_nonlinear_tracks_and_pi_leaves_an_offset(tmp_path: Path) -> None:
    nl = run_mode("nonlinear", scenario_name="thrust_step", duration=16.0, seed=0, output=tmp_path)
    pi = run_mode("pi", scenario_name="thrust_step", duration=16.0, seed=0, output=None)
    assert abs(nl.windows[0].error_pct) < 2.0
    assert abs(pi.windows[0].error_pct) > 5.0 * abs(nl.windows[0].error_pct)
    assert nl.estimate_nrmse_pct < 20.0
    assert (tmp_path / "demo_nonlinear" / "metadata.yaml").is_file()


@pytest.mark.parametrize(
    "command",
    [
        ["demo"],
        ["simulate"],
        ["replay"],
        ["report"],
        ["identify"],
        ["identify", "bollard"],
        ["identify", "open-water"],
    ],
)
def test_help_is_plain_text(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """--help shows no reStructuredText markup (double back-quotes, roles)."""
    assert main([*command, "--help"]) == 0
    text = capsys.readouterr().out
    assert "usage: thrust-estimator" in text
    assert "``" not in text
    assert ":func:" not in text
    assert ":data:" not in text
