"""Tests of thrust_estimator.bag.writer: atomicity, refusals, chunks and the group writer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bag_samples import mcap_chunks, mcap_messages, write_sample_bag
from rosbags.rosbag2 import Reader

from thrust_estimator import bag as bagpkg
from thrust_estimator.bag import BagWriter, bag_topics, read_messages
from thrust_estimator.core.errors import InputError

# ----------------------------------------------------------------------------- atomicity


def test_existing_path_refused(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path)
    with pytest.raises(InputError, match="exists already") as info:
        BagWriter(path)
    assert str(path) in str(info.value)
    other = tmp_path / "data"
    other.mkdir()
    (other / "keep.txt").write_text("precious")
    with pytest.raises(InputError, match="not a rosbag2 bag"):
        BagWriter(other, overwrite=True)
    assert (other / "keep.txt").read_text() == "precious"


def test_overwrite_replaces_bag(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path, n=5)
    _write_sample_bag_overwrite = BagWriter(path, overwrite=True)
    with _write_sample_bag_overwrite as bag:
        bag.write_float64("thrust/setpoint", 7, 1.0)
    assert bag_topics(path) == {"/thrust/setpoint": bagpkg.FLOAT64}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_exception_leaves_no_bag_and_no_temp_folder(tmp_path: Path, storage: bagpkg.Storage) -> None:
    path = tmp_path / "bag"
    seen_during: list[bool] = []

    def failing_run() -> None:
        with BagWriter(path, storage=storage) as bag:
            bag.write_joint_state("shaft/state", 1, 1.0, 2.0)
            seen_during.append(path.exists())
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        failing_run()
    assert seen_during == [False]  # written into a hidden sibling until success
    assert list(tmp_path.iterdir()) == []


def test_interrupt_leaves_old_bag_untouched(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    write_sample_bag(path)

    def interrupted_run() -> None:
        with BagWriter(path, overwrite=True) as bag:
            bag.write_float64("thrust/setpoint", 7, 1.0)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted_run()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]
    assert "/shaft/state" in bag_topics(path)


def test_type_clash_on_topic_refused(tmp_path: Path) -> None:

    def clash() -> None:
        with BagWriter(tmp_path / "b") as bag:
            bag.write_float64("x", 1, 1.0)
            bag.write_twist("/x", 2, 1.0)

    with pytest.raises(InputError, match="holds std_msgs/msg/Float64"):
        clash()
    assert list(tmp_path.iterdir()) == []


def test_bad_storage_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="storage = 'zip'"):
        BagWriter(tmp_path / "b", storage="zip")  # type: ignore[arg-type]


def test_many_messages_span_severalmcap_chunks(tmp_path: Path) -> None:
    path = tmp_path / "big"
    n = 12_000  # 12000 x 107 B > 1 MiB chunk
    with BagWriter(path) as bag:
        for k in range(n):
            bag.write_joint_state("shaft/state", k * 1000 + 1, float(k), 0.0)
        assert bag.message_counts == {"/shaft/state": n}
    with Reader(path) as reader:
        assert reader.message_count == n
    vel = [float(m.velocity[0]) for _, _, m in read_messages(path)]
    assert vel == [float(k) for k in range(n)]
    assert mcap_chunks(next(path.glob("*.mcap"))) >= 2
    assert len(mcap_messages(next(path.glob("*.mcap")))) == n


# ----------------------------------------------------------------------------- group writer

_GROUP = [
    ("shaft/state", bagpkg.JOINT_STATE),
    ("vessel/velocity", bagpkg.TWIST_STAMPED),
    ("truth/thrust", bagpkg.WRENCH_STAMPED),
    ("thrust/setpoint", bagpkg.FLOAT64),
    ("/clock", bagpkg.CLOCK),
]


def _raw(path: Path) -> list[tuple[str, int, bytes]]:
    with Reader(path) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_group_writes_the_same_bytes_as_single_writes(tmp_path: Path, storage: bagpkg.Storage) -> None:
    rng = np.random.default_rng(11)
    values = rng.normal(size=(4_000 if storage == "mcap" else 200, 6)) * 50  # mcap: 1.6 MB, two chunks
    with BagWriter(tmp_path / "group", storage=storage) as bag:
        write = bag.group(_GROUP)
        for k, v in enumerate(values, start=1):
            write(k * 5_000_000, *v)
    with BagWriter(tmp_path / "single", storage=storage) as bag:
        for k, v in enumerate(values, start=1):
            ts = k * 5_000_000
            bag.write_joint_state("shaft/state", ts, v[0], v[1])
            bag.write_twist("vessel/velocity", ts, v[2])
            bag.write_wrench("truth/thrust", ts, v[3], v[4])
            bag.write_float64("thrust/setpoint", ts, v[5])
            bag.write_clock(ts)
    group, single = _raw(tmp_path / "group"), _raw(tmp_path / "single")
    assert len(group) == 5 * len(values)
    assert group == single
    if storage == "mcap":
        (mcap_file,) = (tmp_path / "group").glob("*.mcap")
        assert mcap_chunks(mcap_file) >= 2
        msgs = mcap_messages(mcap_file)
        assert len(msgs) == 5 * len(values)
        js = [m for t, _, m in msgs if t == "/shaft/state"]
        assert js[-1].effort[0] == values[-1][1]
        assert [m for t, _, m in msgs if t == "/truth/thrust"][7].wrench.torque.x == values[7][4]


def test_group_refuses_other_types_and_bad_stamps(tmp_path: Path) -> None:
    def run(spec: list[tuple[str, str]], stamp: int) -> None:
        with BagWriter(tmp_path / "b") as bag:
            bag.group(spec)(stamp, 1.0)

    with pytest.raises(InputError, match="no fixed layout"):
        run([("/diagnostics", bagpkg.DIAGNOSTIC_ARRAY)], 1)
    with pytest.raises(InputError, match="stamp_ns = -1"):
        run([("x", bagpkg.FLOAT64)], -1)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_writes_after_close_refused(tmp_path: Path, storage: bagpkg.Storage) -> None:
    bag = BagWriter(tmp_path / "b", storage=storage)
    with bag:
        bag.write_float64("x", 1, 1.0)
        write = bag.group([("y", bagpkg.FLOAT64)])
        write(2, 2.0)
    with pytest.raises(InputError, match="is not open"):
        bag.write_float64("x", 3, 1.0)
    with pytest.raises(InputError, match="is not open"):
        write(4, 2.0)
    with pytest.raises(InputError, match="is not open"):
        bag.write_twist("z", 5, 1.0)
    assert bag_topics(tmp_path / "b") == {"/x": bagpkg.FLOAT64, "/y": bagpkg.FLOAT64}
