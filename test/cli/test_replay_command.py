"""thrust-estimator replay: replays of simulated bags through the command, bad input, exit codes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from replay_samples import state_stamps, write_sim_bag
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from thrust_estimator.bag import iter_estimates, typestore
from thrust_estimator.cli import main

TS = typestore()


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_sim_bag(tmp_path_factory.mktemp("sim") / "run")


def test_replay_one_estimate_per_sample_same_stamps(
    sim_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est"
    assert main(["replay", str(sim_bag), "--output", str(out), "--no-progress"]) == 0
    stamps = state_stamps(sim_bag)
    est = list(iter_estimates(out))
    assert len(stamps) == 3000
    assert [e[1] for e in est] == stamps
    assert all(np.isfinite([e[2] for e in est]))
    text = capsys.readouterr().out
    assert "accuracy" in text
    assert "all" in text


def test_replay_sqlite3_input_gives_the_same_estimates(
    sim_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    db = tmp_path / "run_sqlite"
    with Reader(sim_bag) as reader, Writer(db, version=9, storage_plugin=StoragePlugin.SQLITE3) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=TS) for c in reader.connections}
        for c, t, raw in reader.messages():
            writer.write(conns[c.id], t, raw)
    out_a, out_b = tmp_path / "a", tmp_path / "b"
    assert main(["replay", str(sim_bag), "--output", str(out_a), "--no-progress"]) == 0
    assert main(["replay", str(db), "--output", str(out_b)]) == 0
    assert capsys.readouterr().err == ""  # no progress bar: stderr is not a terminal
    a, b = list(iter_estimates(out_a)), list(iter_estimates(out_b))
    assert len(a) == len(state_stamps(sim_bag))
    assert a == b


def test_replay_bad_input_exits_2_and_writes_nothing(
    sim_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est"
    assert main(["replay", str(tmp_path / "missing"), "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:")
    assert "missing" in err
    assert "\n" not in err
    bad = tmp_path / "bad.yaml"
    bad.write_text("thrust_estimator:\n  ros__parameters:\n    propeller: {diameter: -1.0}\n")
    assert main(["replay", str(sim_bag), "--params", str(bad), "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "propeller.diameter" in err
    assert "\n" not in err
    not_a_bag = tmp_path / "notabag"
    not_a_bag.mkdir()
    (not_a_bag / "x.txt").write_text("x")
    assert main(["replay", str(not_a_bag), "--output", str(out)]) == 2
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    # an existing output is kept unless --overwrite
    out.mkdir()
    assert main(["replay", str(sim_bag), "--output", str(out), "--no-progress"]) == 2
    assert list(out.iterdir()) == []


def test_replay_of_a_plant_scenario_tracks_the_truth(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A bag of `thrust-estimator simulate` (four quadrants): same stamps, table with quadrant rows."""
    bag = tmp_path / "trapezoid"
    assert (
        main(["simulate", "--scenario", "open_water_trapezoid", "--duration", "12", "--output", str(bag)])
        == 0
    )
    capsys.readouterr()
    out = tmp_path / "est"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert [e[1] for e in iter_estimates(out)] == state_stamps(bag)
    assert len(list(iter_estimates(out, "/thrust/estimate_ct"))) > 0
    rows = {line.split()[0]: line.split() for line in text.splitlines() if line[:2] in ("al", "Q1", "Q2")}
    assert "all" in rows
    assert float(rows["all"][2]) < 15.0  # thrust NRMSE [% of peak] of the estimator
