"""A topic recorded from two connections holds two series: replay and report refuse it, naming both,
or read the one ``--connection TOPIC=N`` chooses."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bag"))
from two_sources import write_two_source_bag

from thrust_estimator.bag import BagError, read_messages
from thrust_estimator.bag.reader import connection_choice
from thrust_estimator.cli import main


@pytest.fixture(scope="module")
def two(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_two_source_bag(tmp_path_factory.mktemp("two") / "two", n=200)


def _err(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err, err
    return err


@pytest.mark.parametrize("command", ["replay", "report"])
def test_two_connections_on_the_state_topic_are_refused(
    two: Path, tmp_path: Path, command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / ("out" if command == "replay" else "out.png")
    args = [command, str(two), "--output" if command == "replay" else "--png", str(out)]
    assert main(args) == 2
    err = _err(capsys)
    for needle in (
        "'/shaft/state'",
        "2 connections",
        "#1",
        "#2",
        "200 messages",
        "--connection /shaft/state=N",
    ):
        assert needle in err, (needle, err)
    assert not out.exists()


@pytest.mark.parametrize(("number", "sign"), [(1, 1.0), (2, -1.0)])
def test_connection_option_reads_the_chosen_series_only(
    two: Path, tmp_path: Path, number: int, sign: float, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    args = [
        "replay",
        str(two),
        "--output",
        str(out),
        "--no-progress",
        "--connection",
        f"shaft/state={number}",
    ]
    assert main(args) == 0
    assert "200 shaft/state samples -> 200 thrust/estimate" in capsys.readouterr().out
    thrust = [m.wrench.force.x for topic, _t, m in read_messages(out) if topic == "/thrust/estimate"]
    assert len(thrust) == 200
    assert all(sign * t > 0 for t in thrust[20:])  # one drive only: the sign of its omega throughout


def test_connection_choice_rejects_bad_texts_and_numbers(two: Path, tmp_path: Path) -> None:
    assert connection_choice(["shaft/state=2"]) == {"/shaft/state": 2}
    for text in ("shaft/state", "=1", "shaft/state=0", "shaft/state=x"):
        with pytest.raises(BagError, match="TOPIC=N"):
            connection_choice([text])
    assert main(["replay", str(two), "-o", str(tmp_path / "o"), "--connection", "shaft/state=3"]) == 2
    assert not (tmp_path / "o").exists()
