"""``thrust-estimator --help`` builds no subcommand: it imports no rclpy, numpy, rosbags or cli module."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from thrust_estimator.cli import SUBCOMMANDS, SUMMARIES, build_parser, main

_PROBE = """
import json, sys
from thrust_estimator.cli import main
status = main(sys.argv[1:])
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "numpy", "rosbags", "yaml")
               or m.startswith("thrust_estimator.cli.") or m.startswith("thrust_estimator.runs"))
print(json.dumps([status, heavy]))
"""


def _probe(*argv: str) -> tuple[int, list[str]]:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, *argv], capture_output=True, text=True, check=True
    ).stdout
    status, heavy = json.loads(out.splitlines()[-1])
    return int(status), list(heavy)


@pytest.mark.parametrize("argv", [("--help",), ("--version",), ()])
def test_top_level_help_imports_nothing_heavy(argv: tuple[str, ...]) -> None:
    status, heavy = _probe(*argv)
    assert status == (2 if not argv else 0)
    assert heavy == []


def test_a_subcommand_imports_its_own_module_only() -> None:
    status, heavy = _probe("simulate", "--list")
    assert status == 0
    assert "thrust_estimator.cli.simulate" in heavy
    others = {f"thrust_estimator.cli.{name}" for name in SUBCOMMANDS if name != "simulate"}
    assert others.isdisjoint(heavy)


def test_the_full_parser_has_the_summaries() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    helps = {choice.dest: choice.help for choice in sub._choices_actions}
    assert helps == SUMMARIES
    assert list(helps) == list(SUBCOMMANDS)


@pytest.mark.parametrize("name", SUBCOMMANDS)
def test_each_subcommand_help(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main([name, "--help"]) == 0
    assert f"thrust-estimator {name}" in capsys.readouterr().out
