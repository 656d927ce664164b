"""The MCAP storage of BagWriter against bags written by rosbags' own Writer, read by three readers.

The same messages (several topics and types, QoS profiles, many chunks, zstd) are written by
:class:`BagWriter` (``McapStorage``) and by ``rosbags.rosbag2.Writer``; ``rosbags``' Reader must
give the same connections (definition, hash, QoS) and the same messages byte for byte, the official
``mcap`` reader must read the file with its CRCs checked, and ``mcap-ros2-support`` must decode it.
"""

from __future__ import annotations

import math
import random
from pathlib import Path
from typing import Any

import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import CompressionFormat, CompressionMode, Reader, StoragePlugin, Writer

from thrust_estimator.bag import BagWriter, mcap_storage
from thrust_estimator.bag.codec import (
    pack_twist_stamped,
    pack_wrench_stamped,
    serialize_float64,
    serialize_joint_state,
)
from thrust_estimator.bag.metadata import FLOAT64, JOINT_STATE, TWIST_STAMPED, WRENCH_STAMPED, typestore

_FOREVER = QosTime(sec=2147483647, nsec=4294967295)
QOS = Qos(
    history=QosHistory(1), depth=10, reliability=QosReliability(2), durability=QosDurability(2),
    deadline=_FOREVER, lifespan=_FOREVER, liveliness=QosLiveliness(1),
    liveliness_lease_duration=_FOREVER, avoid_ros_namespace_conventions=False,
)  # fmt: skip


def _messages(n: int, seed: int) -> list[tuple[str, str, int, bytes]]:
    """(topic, msgtype, stamp [ns], CDR) of n samples on four topics, jittered stamps (seeded)."""
    rng = random.Random(seed)
    out = []
    t = 1_700_000_000_000_000_000
    for k in range(n):
        t += 5_000_000 + rng.randint(-50_000, 50_000)
        w, q = 40.0 * math.sin(0.01 * k), rng.gauss(2.0, 0.1)
        out.append(("/shaft/state", JOINT_STATE, t, serialize_joint_state(t, w, q)))
        out.append(("/thrust/estimate", WRENCH_STAMPED, t, pack_wrench_stamped(t, 3.0 * w, q)))
        out.append(("/vessel/velocity", TWIST_STAMPED, t, pack_twist_stamped(t, 0.1 * k, 0.0)))
        if k % 7 == 0:
            out.append(("/thrust/setpoint", FLOAT64, t, serialize_float64(rng.uniform(-50.0, 50.0))))
    return out


def _write_new(path: Path, msgs: list[tuple[str, str, int, bytes]], compress: bool) -> None:
    with BagWriter(path, compress=compress) as bag:
        bag.declare("/shaft/state", JOINT_STATE, [QOS])
        for topic, msgtype, t, data in msgs:
            bag.write_raw(topic, msgtype, t, data)


def _write_rosbags(path: Path, msgs: list[tuple[str, str, int, bytes]], compress: bool) -> None:
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        conns = {
            "/shaft/state": writer.add_connection(
                "/shaft/state", JOINT_STATE, typestore=typestore(), offered_qos_profiles=[QOS]
            )
        }
        for topic, msgtype, t, data in msgs:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=typestore())
            writer.write(conns[topic], t, data)


def _read(path: Path) -> tuple[list[tuple[Any, ...]], list[tuple[str, int, bytes]]]:
    with Reader(path) as reader:
        conns = [
            (c.topic, c.msgtype, c.msgdef.data, c.digest, c.msgcount, c.ext.offered_qos_profiles)
            for c in reader.connections
        ]
        msgs = [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]
    return conns, msgs


@pytest.fixture
def small_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks of 8 KiB instead of 1 MiB, so that a short bag has many."""
    monkeypatch.setattr(mcap_storage, "CHUNK_SIZE", 8192)


@pytest.mark.parametrize(("n", "compress"), [(0, False), (1, False), (1500, False), (1500, True)])
def test_rosbags_reads_what_rosbags_writes(
    tmp_path: Path, n: int, compress: bool, small_chunks: None
) -> None:
    msgs = _messages(n, seed=n)
    _write_new(tmp_path / "new", msgs, compress)
    _write_rosbags(tmp_path / "old", msgs, compress)
    new_conns, new_msgs = _read(tmp_path / "new")
    old_conns, old_msgs = _read(tmp_path / "old")
    assert new_conns == old_conns
    assert new_msgs == old_msgs
    assert new_msgs == [(topic, t, data) for topic, _, t, data in msgs]
    meta_new = yaml.safe_load((tmp_path / "new" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    meta_old = yaml.safe_load((tmp_path / "old" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for info in (meta_new, meta_old):
        info.pop("ros_distro")
        for key in ("relative_file_paths", "files"):
            info.pop(key)
    assert meta_new == meta_old


@pytest.mark.parametrize("compress", [False, True])
def test_the_official_mcap_reader_checks_and_decodes_it(
    tmp_path: Path, compress: bool, small_chunks: None
) -> None:
    msgs = _messages(1500, seed=5)
    _write_new(tmp_path / "bag", msgs, compress)
    with (tmp_path / "bag" / "bag.mcap").open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None
        stats = summary.statistics
        assert stats is not None
        assert stats.message_count == len(msgs)
        assert stats.message_start_time == msgs[0][2]
        assert stats.message_end_time == msgs[-1][2]
        assert len(summary.chunk_indexes) == stats.chunk_count > 20
        meta = list(reader.iter_metadata())
        assert [m.name for m in meta] == ["rosbag2"]
        got = []
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            assert schema is not None
            got.append((channel.topic, message.log_time, message.publish_time, bytes(message.data)))
            if channel.topic == "/shaft/state":
                assert list(decoded.velocity) == [pytest.approx(_omega(msgs, message.log_time))]
        assert got == [(topic, t, t, data) for topic, _, t, data in msgs]


def _omega(msgs: list[tuple[str, str, int, bytes]], t: int) -> float:
    from thrust_estimator.bag.codec import parse_joint_state

    data = next(d for topic, _, s, d in msgs if s == t and topic == "/shaft/state")
    return float(parse_joint_state(data)[1])
