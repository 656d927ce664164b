"""The sample bags shipped in bags/ replay through the estimator with the shipped parameters."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from thrust_estimator.bagio import bag_topics, read_messages
from thrust_estimator.cli import main

REPO = Path(__file__).resolve().parents[2]
BAGS = sorted(p for p in (REPO / "bags").iterdir() if (p / "metadata.yaml").is_file())


def test_there_are_sample_bags_of_both_storages() -> None:
    kinds = {next(p.glob("*.mcap"), None) is not None for p in BAGS}
    assert kinds == {True, False}, [p.name for p in BAGS]


@pytest.mark.parametrize("bag", BAGS, ids=[p.name for p in BAGS])
def test_replay_of_sample_bag_tracks_truth(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est"
    params = REPO / "config" / "estimator.yaml"
    assert main(["replay", str(bag), "--params", str(params), "--output", str(out), "--no-progress"]) == 0
    assert "accuracy" in capsys.readouterr().out
    assert bag_topics(out)["/thrust/estimate"] == "geometry_msgs/msg/WrenchStamped"
    truth = {stamp: msg.wrench.force.x for _, stamp, msg in read_messages(bag, ["/truth/thrust"])}
    shaft = [stamp for _, stamp, _ in read_messages(bag, ["/shaft/state"])]
    est = {stamp: msg.wrench.force.x for _, stamp, msg in read_messages(out, ["/thrust/estimate"])}
    assert sorted(est) == shaft  # one estimate per sample, same stamps
    start = shaft[0] + 2_000_000_000
    errors = [est[s] - truth[s] for s in shaft if s >= start]
    peak = max(abs(truth[s]) for s in shaft if s >= start)
    nrmse = math.sqrt(sum(e * e for e in errors) / len(errors)) / peak
    assert nrmse < 0.05
