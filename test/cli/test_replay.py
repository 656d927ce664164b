"""thrust-estimator replay: codec, accuracy table, replay of simulated bags, bad input."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from thrust_estimator.cli import main
from thrust_estimator.cli.replay import (
    accuracy_table,
    iter_estimates,
    load_estimator_params,
    pack_twist_stamped,
    pack_wrench_stamped,
    parse_joint_state,
    parse_vector_stamped,
    replay_bag,
)

TS = get_typestore(Stores.ROS2_JAZZY)
JointState = TS.types["sensor_msgs/msg/JointState"]
Header = TS.types["std_msgs/msg/Header"]
Time = TS.types["builtin_interfaces/msg/Time"]


def _joint_state(names: list[str], vel: list[float], eff: list[float], frame: str = "", pos: Any = ()) -> Any:
    return JointState(
        header=Header(stamp=Time(sec=12, nanosec=345), frame_id=frame),
        name=names,
        position=np.array(pos, dtype=np.float64),
        velocity=np.array(vel, dtype=np.float64),
        effort=np.array(eff, dtype=np.float64),
    )


@pytest.mark.parametrize("little_endian", [True, False])
@pytest.mark.parametrize(
    ("names", "pos", "vel", "eff", "frame", "expected"),
    [
        ([], [], [1.5], [2.5], "", (1.5, 2.5)),
        (["a", "propeller_shaft"], [1.0, 2.0], [3.0, 4.0], [5.0, 6.0], "abc", (4.0, 6.0)),
        (["propeller_shaft"], [], [7.0], [8.0], "frame_xyz_1", (7.0, 8.0)),
        ([], [1.0, 2.0, 3.0], [9.0], [10.0, 11.0], "x" * 7, (9.0, 10.0)),
    ],
)
def test_parse_joint_state_matches_rosbags(
    little_endian: bool,
    names: list[str],
    pos: list[float],
    vel: list[float],
    eff: list[float],
    frame: str,
    expected: tuple[float, float],
) -> None:
    raw = bytes(
        TS.serialize_cdr(
            _joint_state(names, vel, eff, frame, pos), JointState.__msgtype__, little_endian=little_endian
        )
    )
    assert parse_joint_state(raw) == (12_000_000_345, *expected)


@pytest.mark.parametrize(
    ("msg", "reason"),
    [
        (_joint_state(["other"], [1.0], [2.0]), "not in name"),
        (_joint_state([], [], [2.0]), "no velocity"),
        (_joint_state([], [1.0], []), "no effort"),
    ],
)
def test_parse_joint_state_refuses_malformed(msg: Any, reason: str) -> None:
    raw = bytes(TS.serialize_cdr(msg, JointState.__msgtype__))
    with pytest.raises(ValueError, match=reason):
        parse_joint_state(raw)
    with pytest.raises((ValueError, __import__("struct").error)):
        parse_joint_state(raw[:20])


@pytest.mark.parametrize("frame", ["", "a", "abcd", "abcdefgh"])
def test_pack_matches_rosbags(frame: str) -> None:
    raw = pack_wrench_stamped(12_000_000_345, 1.25, -3.5, frame.encode())
    msg = TS.deserialize_cdr(raw, "geometry_msgs/msg/WrenchStamped")
    assert (msg.header.frame_id, msg.wrench.force.x, msg.wrench.torque.x) == (frame, 1.25, -3.5)
    assert bytes(TS.serialize_cdr(msg, "geometry_msgs/msg/WrenchStamped")) == raw
    assert parse_vector_stamped(raw) == (12_000_000_345, (1.25, 0.0, 0.0, -3.5, 0.0, 0.0))
    tw = TS.deserialize_cdr(pack_twist_stamped(5, 0.75, frame.encode()), "geometry_msgs/msg/TwistStamped")
    assert (tw.header.stamp.nanosec, tw.twist.linear.x) == (5, 0.75)


def test_accuracy_table_known_errors() -> None:
    rng = np.random.default_rng(7)
    n = 4000
    stamps = np.arange(n, dtype=np.int64) * 1_000_000  # 1 kHz, 4 s
    omega = np.where(np.arange(n) < n // 2, 10.0, -10.0)
    truth = 100.0 * np.sin(np.linspace(0.0, 6.0, n))
    err = rng.normal(0.0, 2.0, n)
    rows = accuracy_table(
        stamps,
        omega,
        truth + err,
        err,
        np.full(n, np.nan),
        truth + 5.0,
        stamps,
        truth,
        np.zeros(n),
        stamps,
        np.where(np.arange(n) % 2 == 0, 1.0, -1.0),
    )
    by = {r.label: r for r in rows}
    keep = stamps >= 2_000_000_000
    peak = np.max(np.abs(truth[keep]))
    assert by["all"].samples == int(keep.sum())
    assert by["all"].nrmse == pytest.approx(100 * np.sqrt(np.mean(err[keep] ** 2)) / peak)
    assert by["all"].nrmse_static == pytest.approx(500.0 / peak)
    assert np.isnan(by["all"].nrmse_ct)
    assert by["all"].rms_torque == pytest.approx(np.sqrt(np.mean(err[keep] ** 2)))
    # after 2 s only omega < 0 remains: quadrants 2 and 3 only
    assert {r.label.split()[0] for r in rows} == {"all", "Q2", "Q3"}
    assert sum(r.samples for r in rows if r.label != "all") == by["all"].samples


# ---------------------------------------------------------------------------
# Replays of simulated bags (the plant's scenarios through `thrust-estimator simulate`).
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 6 s, 500 Hz run of M11 with a four-quadrant propeller load (B4-70) and truth topics."""
    import yaml

    from thrust_estimator import config
    from thrust_estimator.bagio import BagWriter
    from thrust_estimator.core.four_quadrant import FourQuadrantPropeller

    prop = FourQuadrantPropeller.from_mapping(
        yaml.safe_load((config.config_dir() / "propellers" / "b4_70.yaml").read_text())
    )
    rng = np.random.default_rng(4)
    out = tmp_path_factory.mktemp("sim") / "run"
    dt, n = 0.002, 3000
    t = np.arange(n) * dt
    omega = 40.0 * np.sin(2 * np.pi * 0.12 * t + 0.3)
    u_a = 0.6 * np.cos(2 * np.pi * 0.1 * t)
    thrust, torque = prop.thrust_torque(u_a, omega)
    qm = torque + 0.4 * np.sign(omega) + 0.01 * omega  # quasi-static shaft
    with BagWriter(out) as bag:
        for i in range(n):
            stamp = 1_700_000_000 * 1_000_000_000 + i * 2_000_000
            bag.write_joint_state("shaft/state", stamp, omega[i] + rng.normal(0.0, 0.01), qm[i])
            bag.write_twist("vessel/velocity", stamp, u_a[i])
            bag.write_wrench("truth/thrust", stamp, thrust[i], torque[i])
            bag.write_twist("truth/inflow", stamp, u_a[i])
    return out


def _state_stamps(bag: Path) -> list[int]:
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == "/shaft/state"]
        return [parse_joint_state(raw)[0] for _c, _t, raw in reader.messages(connections=conns)]


def test_replay_one_estimate_per_sample_same_stamps(
    sim_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est"
    assert main(["replay", str(sim_bag), "--output", str(out), "--no-progress"]) == 0
    stamps = _state_stamps(sim_bag)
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
    assert len(a) == len(_state_stamps(sim_bag))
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
    assert [e[1] for e in iter_estimates(out)] == _state_stamps(bag)
    assert len(list(iter_estimates(out, "/thrust/estimate_ct"))) > 0
    rows = {line.split()[0]: line.split() for line in text.splitlines() if line[:2] in ("al", "Q1", "Q2")}
    assert "all" in rows
    assert float(rows["all"][2]) < 15.0  # thrust NRMSE [% of peak] of the estimator


def test_progress_bar_reaches_100_percent(sim_bag: Path, tmp_path: Path) -> None:
    import io

    stream = io.StringIO()
    res = replay_bag(sim_bag, load_estimator_params(None), tmp_path / "p", progress=stream)
    assert res.written == res.samples == 3000
    text = stream.getvalue()
    assert text.startswith("\rreplay [")
    assert "100.0% " in text.rsplit("\r", 1)[-1]
    assert text.endswith("\n")
