"""A run that would write an empty output is refused: one line, exit 2, nothing written.

A misspelt ``--joint``, a bag whose every sample is malformed, a state topic with no message, a
bag with no topic at all: replay and report (which replays) refuse, naming the counts.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bag"))
from two_sources import write_empty_bag, write_joint_bag

from thrust_estimator.bag import BagWriter
from thrust_estimator.bag.metadata import JOINT_STATE
from thrust_estimator.cli import main


def _malformed_bag(path: Path) -> Path:
    with BagWriter(path) as bag:
        for k in range(30):
            bag.write_raw("/shaft/state", JOINT_STATE, 1_000_000_000 + k * 5_000_000, b"\x00\x01\x00\x00\x07")
    return path


def _no_topic_bag(path: Path) -> Path:
    with BagWriter(path):
        pass
    return path


CASES = {
    "misspelt_joint": (lambda p: write_joint_bag(p, 50), ["--joint", "propeller_shat"], "not in name: 50"),
    "all_malformed": (_malformed_bag, [], "truncated message: 30"),
    "no_message": (write_empty_bag, [], "holds no message"),
    "no_topic": (_no_topic_bag, [], "topics: none"),
}


@pytest.mark.parametrize(
    ("case", "command"),
    [(c, "replay") for c in sorted(CASES)] + [(c, "report") for c in sorted(CASES) if not CASES[c][1]],
)
def test_empty_output_is_refused(
    tmp_path: Path, case: str, command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    make, extra, needle = CASES[case]
    bag = make(tmp_path / "in")
    out = tmp_path / ("out" if command == "replay" else "out.png")
    option = "--output" if command == "replay" else "--png"
    assert main([command, str(bag), option, str(out), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err, err
    assert needle in err, err
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in"]
