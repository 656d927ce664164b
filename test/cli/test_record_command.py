"""`thrust-estimator record` as a process: SIGTERM ends it with a valid bag; bad input: one line, exit 2."""

from __future__ import annotations

import itertools
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from thrust_estimator.bag.reader import bag_topics, read_messages
from thrust_estimator.testing import next_domain_id, process_env

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
_ENV = process_env(next_domain_id())  # one domain for the module: the plant fixture and the recorders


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


@pytest.mark.usefixtures("plant")
def test_sigterm_ends_a_recording_with_a_valid_bag(tmp_path: Path) -> None:
    out = tmp_path / "rec"
    rec = _record(str(out), "--topics", "shaft/state", "truth/thrust", "--wait", "60")
    _started(rec)
    time.sleep(2.0)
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
def test_a_killed_run_leaves_only_its_temporary_folder_which_the_next_run_removes(tmp_path: Path) -> None:
    out = tmp_path / "rec"
    rec = _record(str(out), "--topics", "shaft/state", "truth/thrust", "--wait", "60")
    _started(rec)
    time.sleep(1.0)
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
