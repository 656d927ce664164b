"""report: the figures of a bag (open and closed loop), their numbers, and bad input."""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np
import pytest

from thrust_estimator.bag.writer import BagWriter
from thrust_estimator.cli import main
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.errors import InputError
from thrust_estimator.runs.report import load_report, make_report, quadrant_of


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("report") / "sim"
    assert (
        main(
            [
                "simulate",
                "--scenario",
                "open_water_sinusoid",
                "--duration",
                "4",
                "--seed",
                "1",
                "--output",
                str(path),
            ]
        )
        == 0
    )
    return path


def test_quadrants_follow_model_m6() -> None:
    assert quadrant_of(np.array([10.0, 100.0, -100.0, -10.0, 0.0, 90.0, -90.0])).tolist() == [
        1,
        2,
        3,
        4,
        1,
        2,
        4,
    ]


def test_open_loop_report_draws_a_small_png_with_the_replay_numbers(sim_bag: Path, tmp_path: Path) -> None:
    png, est = tmp_path / "r.png", tmp_path / "est"
    rep = make_report(sim_bag, png, load_estimator_params(None), estimates=est)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size < 250_000
    width, height = struct.unpack(">II", png.read_bytes()[16:24])  # IHDR: readable at a glance
    assert (width, height) == (1300, 1200)
    assert not rep.closed_loop
    assert not rep.estimates_from_bag
    assert (est / "metadata.yaml").is_file()
    row = rep.row()
    assert row is not None
    assert 0 < row.nrmse < 5  # the estimator tracks the truth
    t, omega_hat = rep.get("omega_hat")
    assert t.size == omega_hat.size > 700
    assert rep.duration == pytest.approx(4.0, abs=0.01)


def test_closed_loop_report_reads_the_controller_topics(tmp_path: Path) -> None:
    bag = tmp_path / "cl"
    with BagWriter(bag) as out:
        for k in range(400):
            ts = k * 5_000_000
            out.write_joint_state("shaft/state", ts, 30.0, 1.0)
            out.write_wrench("truth/thrust", ts, 20.0, 1.0)
            out.write_float64("thrust/setpoint", ts, 20.0)
            out.write_float64("motor/torque_command", ts, 1.0 + k * 1e-3)
    rep = load_report(bag, load_estimator_params(None))
    assert rep.closed_loop
    assert rep.get("torque_command")[1][-1] == pytest.approx(1.399)
    png = tmp_path / "cl.png"
    make_report(bag, png, load_estimator_params(None))
    assert png.stat().st_size > 10_000


def test_report_refuses_a_topic_of_another_type(tmp_path: Path) -> None:
    bag = tmp_path / "bad"
    with BagWriter(bag) as out:
        out.write_joint_state("shaft/state", 0, 30.0, 1.0)
        out.write_float64("truth/thrust", 0, 1.0)
    with pytest.raises(InputError, match="truth/thrust holds std_msgs/msg/Float64"):
        make_report(bag, tmp_path / "x.png", load_estimator_params(None))
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("where", ["inside", "same", "symlink"])
def test_report_refuses_an_output_colliding_with_the_bag(sim_bag: Path, tmp_path: Path, where: str) -> None:
    if where == "inside":
        png = sim_bag / "r.png"
    elif where == "same":
        png = sim_bag
    else:
        png = tmp_path / "link"
        os.symlink(sim_bag, png)
    with pytest.raises(InputError, match=r"exists already|into an input"):
        make_report(sim_bag, png, load_estimator_params(None))
    assert not (sim_bag / "r.png").exists()
