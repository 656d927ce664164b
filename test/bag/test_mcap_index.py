"""The chunk-by-chunk MCAP reading of open_bag_reader against rosbags' own Reader.

Same messages (connection, log time, bytes), same order, for the package's bags, the shipped
sample bags, zstd chunks, messages out of order inside chunks, a selection of connections; and
rosbags' path where the fast one does not apply (overlapping chunks, sqlite3).
"""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from thrust_estimator.bag import BagWriter, mcap_storage
from thrust_estimator.bag.codec import pack_wrench_stamped, serialize_joint_state
from thrust_estimator.bag.mcap_index import read_index
from thrust_estimator.bag.metadata import JOINT_STATE, WRENCH_STAMPED, typestore
from thrust_estimator.bag.reader import open_bag_reader

SAMPLES = Path(__file__).resolve().parents[2] / "bags"


def _rosbags(path: Path, topics: set[str] | None = None) -> list[tuple[str, int, bytes]]:
    with Reader(path) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages(connections=conns)]


def _ours(path: Path, topics: set[str] | None = None) -> tuple[list[tuple[str, int, bytes]], bool]:
    reader = open_bag_reader(path)
    try:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        fast = reader._fast_plan() is not None
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages(connections=conns)], fast
    finally:
        reader.close()


def _write(path: Path, stamps: list[int], compress: bool = False) -> None:
    with BagWriter(path, compress=compress) as bag:
        for k, t in enumerate(stamps):
            bag.write_raw("/shaft/state", JOINT_STATE, t, serialize_joint_state(t, 0.1 * k, 1.0))
            bag.write_raw("/truth/thrust", WRENCH_STAMPED, t, pack_wrench_stamped(t, float(k), 0.0))


@pytest.fixture
def small_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mcap_storage, "CHUNK_SIZE", 4096)


@pytest.mark.parametrize("compress", [False, True])
@pytest.mark.parametrize("topics", [None, {"/truth/thrust"}])
def test_same_messages_as_rosbags(
    tmp_path: Path, small_chunks: None, compress: bool, topics: set[str] | None
) -> None:
    rng = random.Random(2)
    stamps = sorted(10**9 + 5_000_000 * k + rng.randint(-50_000, 50_000) for k in range(2000))
    _write(tmp_path / "b", stamps, compress)
    got, fast = _ours(tmp_path / "b", topics)
    assert fast
    assert got == _rosbags(tmp_path / "b", topics)
    assert len(got) == (2 if topics is None else 1) * len(stamps)


def test_out_of_order_inside_chunks_sorted_as_rosbags(tmp_path: Path) -> None:
    """One big chunk with stamps out of order and repeated: sorted stably by log time."""
    rng = random.Random(4)
    stamps = [10**9 + rng.randint(0, 50) * 1000 for _ in range(500)]
    _write(tmp_path / "b", stamps)
    got, fast = _ours(tmp_path / "b")
    assert fast
    assert got == _rosbags(tmp_path / "b")


def test_overlapping_chunks_fall_back_to_rosbags(tmp_path: Path, small_chunks: None) -> None:
    rng = random.Random(5)
    stamps = [10**9 + rng.randint(0, 10**9) for _ in range(2000)]  # every chunk spans the run
    _write(tmp_path / "b", stamps)
    index = read_index(tmp_path / "b" / "b.mcap")
    assert index is not None
    assert not index.sequential
    got, fast = _ours(tmp_path / "b")
    assert not fast
    assert got == _rosbags(tmp_path / "b")


def test_rosbags_writers_bags_and_the_samples(tmp_path: Path) -> None:
    out = tmp_path / "rb"
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/shaft/state", JOINT_STATE, typestore=typestore())
        for k in range(3000):
            writer.write(conn, 10**9 + k * 10**6, serialize_joint_state(10**9 + k * 10**6, float(k), 0.0))
    for path in (out, *(p for p in sorted(SAMPLES.iterdir()) if p.is_dir())):
        got, fast = _ours(path)
        assert fast == any(path.glob("*.mcap")), path
        assert got == _rosbags(path), path
