"""The bags shipped in bags/: each replays to the accuracy bags/README.md states and reads with every reader.

The recordings (made by `thrust-estimator record` from the running nodes, scripts/record_bags.py) have a
row in the table of bags/README.md with their replay accuracy; the figures of the docs are made of the
same numbers (docs/recordings.md links that table), so this test holds the docs to the bags.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from bagcheck import thrust_nrmse

from thrust_estimator.bag import bag_topics
from thrust_estimator.bag.reader import open_bag_reader
from thrust_estimator.cli import main
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.runs.replay import replay_bag

REPO = Path(__file__).resolve().parents[2]
README = REPO / "bags" / "README.md"
BAGS = sorted(p for p in (REPO / "bags").iterdir() if (p / "metadata.yaml").is_file())
MCAP_BAGS = [p for p in BAGS if next(p.glob("*.mcap"), None) is not None]
_ROW = re.compile(r"^\| `(?P<bag>[a-z_0-9]+)/` \|(?P<cells>.*)\|\s*$")


def recordings() -> dict[str, dict[str, str]]:
    """The rows of the recordings table of bags/README.md, by bag name, cells by column header."""
    lines = README.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("| recording |"))
    headers = [h.strip() for h in lines[start].strip("|").split("|")]
    rows = {}
    for line in lines[start + 2 :]:
        m = _ROW.match(line)
        if m is None:
            break
        cells = [m["bag"], *(c.strip() for c in m["cells"].split("|"))]
        rows[m["bag"]] = dict(zip(headers, cells, strict=True))
    return rows


RECORDINGS = recordings()
SCENARIOS = {"open_water_trapezoid", "open_water_sinusoid", "wake_screen", "waves", "thrust_step"}


def _size(paths: list[Path]) -> int:
    return sum(f.stat().st_size for p in paths for f in p.iterdir())


def test_every_001_scenario_and_the_closed_loop_has_a_recording_in_the_budget() -> None:
    assert set(RECORDINGS) == SCENARIOS
    assert _size([REPO / "bags" / n for n in SCENARIOS]) <= 20_000_000
    assert {next(p.glob("*.mcap"), None) is not None for p in BAGS} == {True, False}  # sqlite3 kept too


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_replay_of_a_recording_gives_the_accuracy_of_the_table(name: str, tmp_path: Path) -> None:
    row = RECORDINGS[name]
    result = replay_bag(REPO / "bags" / name, load_estimator_params(None), tmp_path / "est")
    (all_,) = [r for r in result.accuracy if r.label == "all"]
    assert f"{all_.nrmse:.2f} %" == row["T̂ NRMSE"]
    assert f"{all_.nrmse_ct:.2f} %" == row["C_T NRMSE"]
    reader = open_bag_reader(REPO / "bags" / name)
    try:
        seconds = reader.duration * 1e-9
        topics = len(reader.connections)
    finally:
        reader.close()
    assert f"{seconds:.0f} s" == row["duration"]
    assert row["topics"].startswith(f"{topics} ")
    assert thrust_nrmse(REPO / "bags" / name, tmp_path / "est") < 0.05


@pytest.mark.parametrize("bag", [p for p in BAGS if p.name not in SCENARIOS], ids=lambda p: p.name)
def test_replay_of_a_batch_sample_bag_tracks_truth(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est"
    params = REPO / "config" / "estimator.yaml"
    assert main(["replay", str(bag), "--params", str(params), "--output", str(out), "--no-progress"]) == 0
    assert "accuracy" in capsys.readouterr().out
    assert bag_topics(out)["/thrust/estimate"] == "geometry_msgs/msg/WrenchStamped"
    assert thrust_nrmse(bag, out) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("bag", BAGS, ids=lambda p: p.name)
def test_every_shipped_bag_reads_with_rosbags(bag: Path) -> None:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        n = 0
        for conn, _t, raw in reader.messages():
            reader.deserialize(raw, conn.msgtype)
            n += 1
        assert n == reader.message_count > 0


@pytest.mark.slow
@pytest.mark.parametrize("bag", MCAP_BAGS, ids=lambda p: p.name)
def test_every_shipped_mcap_bag_reads_with_mcap_and_mcap_ros2(bag: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    (path,) = bag.glob("*.mcap")
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics is not None
        expected = summary.statistics.message_count
        decoded = {}
        for _schema, channel, _message, ros_msg in reader.iter_decoded_messages():
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
            assert ros_msg is not None
    assert sum(decoded.values()) == expected
    assert set(decoded) == set(bag_topics(bag))


def test_the_docs_show_each_recording_with_the_numbers_of_the_table() -> None:
    text = (REPO / "docs" / "recordings.md").read_text(encoding="utf-8")
    for name, row in RECORDINGS.items():
        section = text.split(f"## {name} ")[1].split("\n## ")[0]
        assert f"img/report_{name}.png" in section
        assert (REPO / "docs" / "img" / f"report_{name}.png").stat().st_size < 250_000
        assert row["paper figure"] in section
        assert f"T̂ NRMSE {row['T̂ NRMSE']}" in section
        assert f"{row['C_T NRMSE']} for the C_T baseline" in section.replace("\n", " ")
