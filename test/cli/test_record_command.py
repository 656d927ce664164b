"""`thrust-estimator record` as a process: SIGTERM ends it with a valid bag; bad input: one line, exit 2."""

from __future__ import annotations

import itertools
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from sensor_msgs.msg import JointState

from thrust_estimator.bag.reader import bag_topics, read_messages
from thrust_estimator.testing import RosHarness, next_domain_id, process_env

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
_DOMAIN = next_domain_id()
_ENV = process_env(_DOMAIN)  # one domain for the module: the plant fixture and the recorders


def _env() -> dict[str, str]:
    return _ENV


def _record(*args: str) -> subprocess.Popen[str]:
    cmd = [sys.executable, "-m", "thrust_estimator", "record", *args]
    return subprocess.Popen(
        cmd, env=_env(), cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


@pytest.fixture(scope="module")
def plant() -> Iterator[None]:
    """A plant_simulator process (waves, 200 Hz) on this module's domain."""
    proc = subprocess.Popen(
        [str(BIN / "plant_simulator"), "--ros-args", "--params-file",
         str(REPO / "config" / "plant_simulator.yaml"), "-p", "scenario:=waves"],
        env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        yield
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=20)


def _started(rec: subprocess.Popen[str]) -> None:
    assert rec.stderr is not None
    line = rec.stderr.readline()  # "record: recording 2 topics ..." once subscribed
    assert "recording 2 topics" in line, line


def _samples_flow(count: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Return once this process has received ``count`` /shaft/state messages of the plant.

    Called after the recorder's ready line, so these are messages published while it records:
    the test ends a recording that holds them, however slowly the machine runs.
    """
    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", _ENV["FASTDDS_BUILTIN_TRANSPORTS"])
    with RosHarness(_DOMAIN, discovery="LOCALHOST") as ros:
        got = ros.collect("/shaft/state", JointState, raw=True)
        assert ros.spin_until(lambda: len(got) >= count, timeout=120.0), f"{len(got)} of {count} messages"


@pytest.mark.usefixtures("plant")
def test_sigterm_ends_a_recording_with_a_valid_bag(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "rec"
    rec = _record(str(out), "--topics", "shaft/state", "truth/thrust", "--wait", "60")
    _started(rec)
    _samples_flow(200, monkeypatch)  # 1 s of the plant's 200 Hz while recording
    rec.send_signal(signal.SIGTERM)
    stdout, stderr = rec.communicate(timeout=30)
    assert rec.returncode == 0, stderr
    assert bag_topics(out) == {
        "/shaft/state": "sensor_msgs/msg/JointState",
        "/truth/thrust": "geometry_msgs/msg/WrenchStamped",
    }
    stamps = [s for _t, s, _m in read_messages(out, ["/shaft/state"])]
    assert len(stamps) > 50
    assert {b - a for a, b in itertools.pairwise(stamps)} == {5_000_000}
    assert not list(tmp_path.glob(".rec.partial-*"))
    assert "messages" in stdout


@pytest.mark.usefixtures("plant")
def test_a_killed_run_leaves_only_its_temporary_folder_which_the_next_run_removes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "rec"
    rec = _record(str(out), "--topics", "shaft/state", "truth/thrust", "--wait", "60")
    _started(rec)
    assert list(tmp_path.glob(".rec.partial-*"))  # the bag is being written when the ready line comes
    _samples_flow(100, monkeypatch)  # killed while recording
    rec.kill()
    rec.communicate(timeout=30)
    partial, lock = sorted(tmp_path.iterdir(), key=lambda p: p.name.endswith(".lock"))
    assert partial.name.startswith(".rec.partial-")
    assert (
        lock.name == ".rec.lock"
    )  # a killed holder's lock is free (flock): the next run takes and removes it
    again = _record(str(out), "--topics", "shaft/state", "truth/thrust", "--wait", "60", "--duration", "0.5")
    _stdout, stderr = again.communicate(timeout=60)
    assert again.returncode == 0, stderr
    assert f"removed {str(partial)!r}, an unfinished bag of a killed run" in stderr
    assert [p.name for p in tmp_path.iterdir()] == ["rec"]


def test_a_missing_topic_is_one_line_exit_2_and_nothing_is_left(tmp_path: Path) -> None:
    rec = _record(str(tmp_path / "rec"), "--topics", "/not/here", "--wait", "0.5")
    _out, err = rec.communicate(timeout=60)
    assert rec.returncode == 2
    assert err.strip().splitlines() == [
        "thrust-estimator: error: topic /not/here did not appear within 0.5 s "
        "(is the publisher running, on this ROS_DOMAIN_ID?)"
    ]
    assert list(tmp_path.iterdir()) == []


def test_an_existing_output_is_one_line_exit_2(tmp_path: Path) -> None:
    (tmp_path / "rec").mkdir()
    rec = _record(str(tmp_path / "rec"), "--topics", "/x", "--wait", "0.1")
    _out, err = rec.communicate(timeout=60)
    assert rec.returncode == 2
    assert len(err.strip().splitlines()) == 1
    assert "exists already" in err
