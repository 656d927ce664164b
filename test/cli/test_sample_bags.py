"""The sample bags shipped in bags/ replay through the estimator with the shipped parameters."""

from __future__ import annotations

from pathlib import Path

import pytest
from bagcheck import thrust_nrmse

from thrust_estimator.bag import bag_topics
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
    assert thrust_nrmse(bag, out) < 0.05
