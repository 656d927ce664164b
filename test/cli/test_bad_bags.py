"""Bad bags through replay and identify: wrong message types, bad stamps, missing/empty/truncated/corrupt."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from thrust_estimator.bag import JOINT_STATE, BagWriter, iter_estimates, serialize_joint_state
from thrust_estimator.cli import main
from thrust_estimator.config import config_dir

REPO = config_dir().parent
NS = 1_000_000_000


def _err(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


def _states(bag: BagWriter, n: int, start: int = NS, omega: float = 20.0) -> None:
    for k in range(n):
        bag.write_joint_state("shaft/state", start + k * 5_000_000, omega, 1.0)


def test_state_topic_of_another_type_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "wrong"
    with BagWriter(bag) as w:
        for k in range(10):
            w.write_wrench("shaft/state", NS + k * 5_000_000, 1.0, 2.0)
    out = tmp_path / "est"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 2
    _err(capsys, "/shaft/state", "geometry_msgs/msg/WrenchStamped", "sensor_msgs/msg/JointState")
    assert not out.exists()


@pytest.mark.parametrize("topic", ["vessel/velocity", "truth/thrust", "truth/inflow"])
def test_every_input_topic_type_is_checked(
    tmp_path: Path, topic: str, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "wrong"
    with BagWriter(bag) as w:
        _states(w, 10)
        w.write_float64(topic, NS, 1.0)
    assert main(["replay", str(bag), "--output", str(tmp_path / "est"), "--no-progress"]) == 2
    _err(capsys, topic, "std_msgs/msg/Float64")


def test_identify_checks_the_types_too(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "wrong"
    with BagWriter(bag) as w:
        _states(w, 10)
        w.write_float64("truth/thrust", NS, 1.0)
    assert main(["identify", "friction", str(bag)]) == 2
    _err(capsys, "/truth/thrust", "std_msgs/msg/Float64")


def test_a_negative_stamp_is_one_bad_sample(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "neg"
    with BagWriter(bag) as w:
        _states(w, 20)
        # header stamp -1 s (a driver glitch); the log time of a bag cannot be negative
        w.write_raw("shaft/state", JOINT_STATE, NS + 101 * 5_000_000, serialize_joint_state(-NS, 20.0, 1.0))
        _states(w, 20, start=NS + 102 * 5_000_000)
    out = tmp_path / "est"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "negative_stamp: 1" in text
    stamps = [e[1] for e in iter_estimates(out)]
    assert len(stamps) == 40
    assert min(stamps) >= 0


def test_wrong_joint_name_rejects_every_sample(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "joint"
    with BagWriter(bag) as w:
        for k in range(10):
            w.write_joint_state("shaft/state", NS + k * 5_000_000, 20.0, 1.0, name="other_joint")
    out = tmp_path / "est"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "-> 0 thrust/estimate" in text
    assert "joint 'propeller_shaft' not in name: 10" in text


def test_missing_and_empty_bags(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "est"
    assert main(["replay", str(tmp_path / "nope"), "--output", str(out)]) == 2
    _err(capsys, "does not exist")
    empty = tmp_path / "empty"
    with BagWriter(empty):
        pass
    assert main(["replay", str(empty), "--output", str(out)]) == 2
    _err(capsys, "no topic '/shaft/state'")
    zero = tmp_path / "zero.mcap"
    zero.write_bytes(b"")
    assert main(["replay", str(zero), "--output", str(out)]) == 2
    _err(capsys, "zero.mcap")
    assert not out.exists()


def _damaged(tmp_path: Path, how: str) -> Path:
    bag = tmp_path / "damaged"
    shutil.copytree(REPO / "bags" / "waves_10s", bag)
    data = bag / "waves_10s.mcap"
    raw = bytearray(data.read_bytes())
    if how == "truncated":
        raw = raw[: len(raw) // 2]
    else:  # corrupt: garbage over the middle third
        third = len(raw) // 3
        raw[third : 2 * third] = bytes((i * 37 + 11) % 256 for i in range(third))
    data.write_bytes(bytes(raw))
    return bag


@pytest.mark.parametrize("how", ["truncated", "corrupt"])
def test_truncated_or_corrupt_bag_one_line(
    tmp_path: Path, how: str, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = _damaged(tmp_path, how)
    out = tmp_path / "est"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 2
    _err(capsys, "damaged")
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    assert main(["identify", "friction", str(bag)]) == 2
    _err(capsys, "damaged")


def _spiked_copy(src: Path, dst: Path, spikes: dict[int, tuple[float, float]]) -> list[float]:
    """``src`` with shaft/state sample k replaced by (omega, Q_m) = spikes[k]; returns the true omegas."""
    from rosbags.rosbag2 import Reader

    from thrust_estimator.bag import parse_joint_state

    omegas = []
    with Reader(src) as reader, BagWriter(dst) as out:
        k = 0
        for conn, t_log, raw in reader.messages():
            if conn.topic == "/shaft/state":
                stamp, w, _q = parse_joint_state(raw)
                omegas.append(w)
                if k in spikes:
                    raw = serialize_joint_state(stamp, *spikes[k])
                k += 1
            out.write_raw(conn.topic, conn.msgtype, t_log, bytes(raw))
    return omegas


def test_replay_rejects_spikes_and_keeps_the_estimate_physical(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A sample of 1e6 rad/s or 1e6 N m is rejected (unfiltered: T_hat ~ -2e9 N for half a second)."""
    src = REPO / "bags" / "waves_10s"
    clean_out, spiked, spiked_out = tmp_path / "clean_est", tmp_path / "spiked", tmp_path / "spiked_est"
    _spiked_copy(src, spiked, {700: (1.0e6, 5.0), 1300: (38.0, 1.0e6), 1500: (-1.0e6, -1.0e6)})
    assert main(["replay", str(src), "--output", str(clean_out), "--no-progress"]) == 0
    assert main(["replay", str(spiked), "--output", str(spiked_out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "spike_omega: 1, spike_torque: 2" in text  # the torque is tested first
    clean = {e[1]: e[2] for e in iter_estimates(clean_out)}
    got = {e[1]: e[2] for e in iter_estimates(spiked_out)}
    assert len(got) == len(clean) - 3
    peak = max(abs(v) for v in clean.values())
    # every other sample's estimate is (nearly) the clean one: the spike never reached the observer
    assert max(abs(got[s] - clean[s]) for s in got) < 0.01 * peak


def test_nonfinite_duplicate_jumping_and_gapped_stamps_are_counted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "faults"
    step = 5_000_000
    with BagWriter(bag) as w:
        t, log = 10 * NS, 10 * NS  # header stamp, record time (as ros2 bag record: on arrival)

        def put(omega: float) -> None:
            w.write_raw("shaft/state", JOINT_STATE, log, serialize_joint_state(t, omega, 1.0))

        for k in range(200):
            omega = float("nan") if k in (10, 11) else (float("inf") if k == 12 else 20.0 + 0.01 * k)
            if k == 50:
                t += 2 * NS  # a gap of 2 s
                log += 2 * NS
            if k == 100:
                put(omega)  # a duplicate stamp
            if k == 150:
                t -= 5 * NS  # the header stamps jump back 5 s (a restarted driver clock)
            put(omega)
            t += step
            log += step
    out = tmp_path / "est"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "rejected by the estimator (no output message): duplicate: 1, nonfinite: 3" in text
    assert "observer re-initialised (estimate still written): gap: 1, time_backwards: 1" in text
    assert "-> 197 thrust/estimate" in text
