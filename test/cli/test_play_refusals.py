"""``thrust-estimator play`` refuses what it cannot play faithfully: one line, exit 2, no traceback.

Two types on one topic (rclpy would end with an RCLError), a corrupt MCAP, data that does not match
the metadata (0 of N messages played, formerly "(done)", exit 0), a negative settle; and the settle
delay is an option of the command.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bag"))
from two_sources import retype_metadata, write_joint_bag, write_two_type_bag

from thrust_estimator.cli import main

pytestmark = pytest.mark.ros  # play creates an rclpy node (a private Context, no discovery)


def _one_line(capsys: pytest.CaptureFixture[str], needle: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err, err
    assert "Traceback" not in err, err
    assert needle in err, err
    return err


def test_two_types_on_one_topic(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_two_type_bag(tmp_path / "two")
    assert main(["play", str(bag), "--settle", "0"]) == 2
    _one_line(capsys, "holds 2 types (sensor_msgs/msg/JointState, geometry_msgs/msg/TwistStamped)")


def test_data_that_does_not_match_the_metadata(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = retype_metadata(
        write_joint_bag(tmp_path / "b", 30), "/shaft/state", "geometry_msgs/msg/TwistStamped"
    )
    assert main(["play", str(bag), "--settle", "0", "--rate", "100"]) == 2
    _one_line(capsys, "messages of /shaft/state its metadata lists: its data does not match its metadata")


def test_corrupt_mcap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_joint_bag(tmp_path / "b", 200)
    mcap = next(bag.glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    for i in range(200, min(len(data) - 200, 1200), 7):  # lengths and payloads garbled, header kept
        data[i] = 0xFF
    mcap.write_bytes(bytes(data))
    status = main(["play", str(bag), "--settle", "0", "--rate", "100"])
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    assert status == 2, err
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err


def test_settle_must_be_a_finite_non_negative_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = write_joint_bag(tmp_path / "b", 5)
    assert main(["play", str(bag), "--settle", "-1"]) == 2
    _one_line(capsys, "--settle = -1.0: must be a finite number >= 0 s")
    shutil.rmtree(bag)
