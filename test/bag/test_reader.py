"""Tests of thrust_estimator.bag.reader; bags written by BagWriter read back with rosbags and mcap."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bag_samples import SAMPLE_BAG_COUNTS, TS, mcap_messages, write_sample_bag
from rosbags.rosbag2 import Reader

from thrust_estimator import bag as bagpkg
from thrust_estimator.bag import bag_topics, read_messages
from thrust_estimator.core.errors import InputError

# ----------------------------------------------------------------------------- write + read


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bag_readable_by_rosbags_with_right_values(tmp_path: Path, storage: bagpkg.Storage) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path, storage)
    assert (path / "metadata.yaml").is_file()
    with Reader(path) as reader:
        assert reader.message_count == 4 * 5 + 2
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == SAMPLE_BAG_COUNTS
        assert reader.start_time == 1_000_000_000
        assert reader.end_time == 1_000_000_000 + 4 * 5_000_000 + 1
        shaft = [c for c in reader.connections if c.topic == "/shaft/state"]
        msgs = [TS.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages(connections=shaft)]
    assert [m.name for m in msgs] == [["propeller_shaft"]] * 5
    np.testing.assert_array_equal([m.velocity[0] for m in msgs], 10.0 + np.arange(5))
    np.testing.assert_array_equal([m.effort[0] for m in msgs], 2.0 * np.arange(5))
    assert bag_topics(path) == {
        "/shaft/state": bagpkg.JOINT_STATE,
        "/truth/thrust": bagpkg.WRENCH_STAMPED,
        "/vessel/velocity": bagpkg.TWIST_STAMPED,
        "/thrust/setpoint": bagpkg.FLOAT64,
        "/diagnostics": bagpkg.DIAGNOSTIC_ARRAY,
        "/clock": bagpkg.CLOCK,
    }


def test_mcap_bag_readable_by_mcap_ros2(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path, "mcap")
    files = list(path.glob("*.mcap"))
    assert len(files) == 1
    seen: dict[str, list[tuple[int, Any]]] = {}
    for topic, log_time, msg in mcap_messages(files[0]):
        seen.setdefault(topic, []).append((log_time, msg))
    assert {t: len(v) for t, v in seen.items()} == SAMPLE_BAG_COUNTS
    log_time, js = seen["/shaft/state"][2]
    assert list(js.name) == ["propeller_shaft"]
    assert js.velocity[0] == 12.0
    assert js.effort[0] == 4.0
    assert (js.header.stamp.sec, js.header.stamp.nanosec) == (1, 10_000_000)
    assert log_time == 1_010_000_000
    wr = seen["/truth/thrust"][4][1]
    assert (wr.wrench.force.x, wr.wrench.torque.x, wr.wrench.force.y) == (104.0, 7.0, 0.0)
    assert seen["/vessel/velocity"][3][1].twist.linear.x == 1.5
    assert seen["/thrust/setpoint"][0][1].data == -7.5
    diag = seen["/diagnostics"][0][1]
    assert diag.status[0].name == "plant_simulator: plant"
    assert (diag.status[0].values[0].key, diag.status[0].values[0].value) == ("rate_hz", "200")


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_read_messages_filters_and_uses_header_stamp(tmp_path: Path, storage: bagpkg.Storage) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path, storage)
    got = list(read_messages(path, ["shaft/state", "/thrust/setpoint"]))
    assert {t for t, _, _ in got} == {"/shaft/state", "/thrust/setpoint"}
    shaft = [(s, m) for t, s, m in got if t == "/shaft/state"]
    assert [s for s, _ in shaft] == [1_000_000_000 + k * 5_000_000 for k in range(5)]
    assert [float(m.velocity[0]) for _, m in shaft] == [10.0, 11.0, 12.0, 13.0, 14.0]
    setp = [(s, m) for t, s, m in got if t == "/thrust/setpoint"]
    assert [s for s, _ in setp] == [1_000_000_000 + k * 5_000_000 for k in range(5)]  # log time
    assert all(m.data == -7.5 for _, m in setp)
    assert len(list(read_messages(path))) == 22
    assert list(read_messages(path, ["/nothing"])) == []


def test_read_messages_from_bare_mcap_file(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path, "mcap")
    (mcap_file,) = path.glob("*.mcap")
    stamps = [s for _, s, _ in read_messages(mcap_file, ["/truth/thrust"])]
    assert stamps == [1_000_000_000 + k * 5_000_000 for k in range(5)]


def test_not_a_bag_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        read_messages(tmp_path / "missing")
    (tmp_path / "folder").mkdir()
    with pytest.raises(InputError, match="not a rosbag2 bag"):
        read_messages(tmp_path / "folder")
    (tmp_path / "x.txt").write_text("hi")
    with pytest.raises(InputError, match="not a rosbag2 bag"):
        bag_topics(tmp_path / "x.txt")
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "metadata.yaml").write_text("not: [a, bag")
    with pytest.raises(InputError, match="cannot read bag"):
        bag_topics(bad)
