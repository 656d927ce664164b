"""Tests of thrust_estimator.bagio: writing, reading, atomicity and the fast CDR layouts."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from thrust_estimator import bagio
from thrust_estimator.bagio import BagWriter, DiagnosticEntry, bag_topics, read_messages
from thrust_estimator.core.errors import InputError

TS = bagio.typestore()
T = TS.types


def _header(stamp_ns: int, frame_id: str = "") -> object:
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame_id
    )


def _vec(x: float, y: float = 0.0, z: float = 0.0) -> object:
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def _mcap_messages(path: Path) -> list[tuple[str, int, Any]]:
    """(topic, log time, decoded message) by the independent ``mcap`` + ``mcap_ros2`` readers."""
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(ch.topic, m.log_time, ros) for _, ch, m, ros in reader.iter_decoded_messages()]


def _mcap_chunks(path: Path) -> int:
    """Number of chunks in the MCAP summary (by the ``mcap`` reader)."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return len(summary.chunk_indexes)


SAMPLE_BAG_COUNTS = {
    "/shaft/state": 5,
    "/truth/thrust": 5,
    "/vessel/velocity": 5,
    "/thrust/setpoint": 5,
    "/diagnostics": 1,
    "/clock": 1,
}
"""Messages per topic that :func:`_write_sample_bag` writes."""


def _write_sample_bag(path: Path, storage: bagio.Storage = "mcap", n: int = 5) -> None:
    with BagWriter(path, storage=storage) as bag:
        for k in range(n):
            stamp = 1_000_000_000 + k * 5_000_000
            bag.write_joint_state("shaft/state", stamp, 10.0 + k, 2.0 * k)
            bag.write_wrench("truth/thrust", stamp, 100.0 + k, 3.0 + k)
            bag.write_twist("vessel/velocity", stamp, 0.5 * k)
            bag.write_float64("thrust/setpoint", stamp, -7.5)
        bag.write_diagnostics(
            1_000_000_000, [DiagnosticEntry("plant_simulator: plant", "ok", 0, "sim", {"rate_hz": "200"})]
        )
        bag.write_clock(1_000_000_000)


# ----------------------------------------------------------------------------- fast CDR


@pytest.mark.parametrize("frame_id", ["", "b", "base_link", "propeller"])
@pytest.mark.parametrize("stamp_ns", [0, 5_000_000, 1_234_567_890_123])
def test_fast_cdr_equals_rosbags(frame_id: str, stamp_ns: int) -> None:
    rng = np.random.default_rng(7)
    v, e = rng.normal(size=2) * 100
    js = T[bagio.JOINT_STATE](
        header=_header(stamp_ns, frame_id),
        name=["propeller_shaft"],
        position=np.array([], dtype=np.float64),
        velocity=np.array([v]),
        effort=np.array([e]),
    )
    assert bagio.serialize_joint_state(stamp_ns, v, e, frame_id=frame_id) == bytes(
        TS.serialize_cdr(js, bagio.JOINT_STATE)
    )
    f, q = rng.normal(size=(2, 3))
    wr = T[bagio.WRENCH_STAMPED](
        header=_header(stamp_ns, frame_id),
        wrench=T["geometry_msgs/msg/Wrench"](force=_vec(*f), torque=_vec(*q)),
    )
    assert bagio.serialize_wrench(stamp_ns, f, q, frame_id=frame_id) == bytes(
        TS.serialize_cdr(wr, bagio.WRENCH_STAMPED)
    )
    tw = T[bagio.TWIST_STAMPED](
        header=_header(stamp_ns, frame_id),
        twist=T["geometry_msgs/msg/Twist"](linear=_vec(*f), angular=_vec(*q)),
    )
    assert bagio.serialize_twist(stamp_ns, f, q, frame_id=frame_id) == bytes(
        TS.serialize_cdr(tw, bagio.TWIST_STAMPED)
    )
    assert bagio.serialize_float64(v) == bytes(TS.serialize_cdr(T[bagio.FLOAT64](data=v), bagio.FLOAT64))
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    clk = T[bagio.CLOCK](clock=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec))
    assert bagio.serialize_clock(stamp_ns) == bytes(TS.serialize_cdr(clk, bagio.CLOCK))


@pytest.mark.parametrize("frame_id", ["", "base_link"])
def test_fast_diagnostics_cdr_equals_rosbags(frame_id: str) -> None:
    entries = [
        DiagnosticEntry("plant_simulator: plant", "running", 0, "sim", {"omega": "1.5", "quadrant": "1"}),
        DiagnosticEntry("x", "", 2, "", {}),
        DiagnosticEntry("ünïcode", "warn ü", 1, "h", {"kéy": "välue", "": ""}),
    ]
    t = T
    msg = t[bagio.DIAGNOSTIC_ARRAY](
        header=_header(1_500_000_001, frame_id),
        status=[
            t["diagnostic_msgs/msg/DiagnosticStatus"](
                level=e.level,
                name=e.name,
                message=e.message,
                hardware_id=e.hardware_id,
                values=[t["diagnostic_msgs/msg/KeyValue"](key=k, value=v) for k, v in e.values.items()],
            )
            for e in entries
        ],
    )
    expected = bytes(TS.serialize_cdr(msg, bagio.DIAGNOSTIC_ARRAY))
    assert bagio.serialize_diagnostics(1_500_000_001, entries, frame_id=frame_id) == expected
    empty = t[bagio.DIAGNOSTIC_ARRAY](header=_header(0, frame_id), status=[])
    assert bagio.serialize_diagnostics(0, [], frame_id=frame_id) == bytes(
        TS.serialize_cdr(empty, bagio.DIAGNOSTIC_ARRAY)
    )


def test_diagnostic_level_checked() -> None:
    with pytest.raises(InputError, match="diagnostic level = 7"):
        DiagnosticEntry("x", level=7)


def test_joint_state_other_joint_name_matches_rosbags() -> None:
    js = T[bagio.JOINT_STATE](
        header=_header(3),
        name=["abc"],
        position=np.array([], dtype=np.float64),
        velocity=np.array([1.0]),
        effort=np.array([2.0]),
    )
    assert bagio.serialize_joint_state(3, 1.0, 2.0, name="abc") == bytes(
        TS.serialize_cdr(js, bagio.JOINT_STATE)
    )


# ----------------------------------------------------------------------------- write + read


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_bag_readable_by_rosbags_with_right_values(tmp_path: Path, storage: bagio.Storage) -> None:
    path = tmp_path / "bag"
    _write_sample_bag(path, storage)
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
        "/shaft/state": bagio.JOINT_STATE,
        "/truth/thrust": bagio.WRENCH_STAMPED,
        "/vessel/velocity": bagio.TWIST_STAMPED,
        "/thrust/setpoint": bagio.FLOAT64,
        "/diagnostics": bagio.DIAGNOSTIC_ARRAY,
        "/clock": bagio.CLOCK,
    }


def test_mcap_bag_readable_by_mcap_ros2(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    _write_sample_bag(path, "mcap")
    files = list(path.glob("*.mcap"))
    assert len(files) == 1
    seen: dict[str, list[tuple[int, Any]]] = {}
    for topic, log_time, msg in _mcap_messages(files[0]):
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
def test_read_messages_filters_and_uses_header_stamp(tmp_path: Path, storage: bagio.Storage) -> None:
    path = tmp_path / "bag"
    _write_sample_bag(path, storage)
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
    _write_sample_bag(path, "mcap")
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


# ----------------------------------------------------------------------------- atomicity


def test_existing_path_refused(tmp_path: Path) -> None:
    path = tmp_path / "bag"
    _write_sample_bag(path)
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
    _write_sample_bag(path, n=5)
    _write_sample_bag_overwrite = BagWriter(path, overwrite=True)
    with _write_sample_bag_overwrite as bag:
        bag.write_float64("thrust/setpoint", 7, 1.0)
    assert bag_topics(path) == {"/thrust/setpoint": bagio.FLOAT64}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag"]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_exception_leaves_no_bag_and_no_temp_folder(tmp_path: Path, storage: bagio.Storage) -> None:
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
    _write_sample_bag(path)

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


def test_many_messages_span_several_mcap_chunks(tmp_path: Path) -> None:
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
    assert _mcap_chunks(next(path.glob("*.mcap"))) >= 2
    assert len(_mcap_messages(next(path.glob("*.mcap")))) == n


# ----------------------------------------------------------------------------- group writer

_GROUP = [
    ("shaft/state", bagio.JOINT_STATE),
    ("vessel/velocity", bagio.TWIST_STAMPED),
    ("truth/thrust", bagio.WRENCH_STAMPED),
    ("thrust/setpoint", bagio.FLOAT64),
    ("/clock", bagio.CLOCK),
]


def _raw(path: Path) -> list[tuple[str, int, bytes]]:
    with Reader(path) as reader:
        return [(c.topic, t, bytes(raw)) for c, t, raw in reader.messages()]


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_group_writes_the_same_bytes_as_single_writes(tmp_path: Path, storage: bagio.Storage) -> None:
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
        assert _mcap_chunks(mcap_file) >= 2
        msgs = _mcap_messages(mcap_file)
        assert len(msgs) == 5 * len(values)
        js = [m for t, _, m in msgs if t == "/shaft/state"]
        assert js[-1].effort[0] == values[-1][1]
        assert [m for t, _, m in msgs if t == "/truth/thrust"][7].wrench.torque.x == values[7][4]


def test_group_refuses_other_types_and_bad_stamps(tmp_path: Path) -> None:
    def run(spec: list[tuple[str, str]], stamp: int) -> None:
        with BagWriter(tmp_path / "b") as bag:
            bag.group(spec)(stamp, 1.0)

    with pytest.raises(InputError, match="no fixed layout"):
        run([("/diagnostics", bagio.DIAGNOSTIC_ARRAY)], 1)
    with pytest.raises(InputError, match="stamp_ns = -1"):
        run([("x", bagio.FLOAT64)], -1)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_writes_after_close_refused(tmp_path: Path, storage: bagio.Storage) -> None:
    bag = BagWriter(tmp_path / "b", storage=storage)
    with bag:
        bag.write_float64("x", 1, 1.0)
        write = bag.group([("y", bagio.FLOAT64)])
        write(2, 2.0)
    with pytest.raises(InputError, match="is not open"):
        bag.write_float64("x", 3, 1.0)
    with pytest.raises(InputError, match="is not open"):
        write(4, 2.0)
    with pytest.raises(InputError, match="is not open"):
        bag.write_twist("z", 5, 1.0)
    assert bag_topics(tmp_path / "b") == {"/x": bagio.FLOAT64, "/y": bagio.FLOAT64}
