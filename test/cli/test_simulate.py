"""``thrust-estimator simulate`` through the dispatcher, in-process."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from thrust_estimator import config
from thrust_estimator.bag import bag_topics, read_messages
from thrust_estimator.cli import main
from thrust_estimator.cli import simulate as simulate_cli
from thrust_estimator.config.scenario import list_scenarios

SCENARIO = """\
description: "cli test: towed U sinusoid, motor torque sinusoid, constant thrust set-point"
duration: 60.0
surge_speed: {type: sinusoid, offset: 0.3, amplitude: 1.0, frequency: 0.5}
motor_torque: {type: sinusoid, offset: 0.0, amplitude: 8.0, frequency: 0.4}
thrust_setpoint: 80.0
"""


def _names() -> list[str]:
    return list_scenarios()


@pytest.fixture
def scenario(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A small torque-mode scenario file with a thrust set-point (independent of the shipped ones)."""
    path = tmp_path_factory.mktemp("scenario") / "cli_test.yaml"
    path.write_text(SCENARIO)
    return str(path)


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--list"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split() == ["scenario", "dur", "[s]", "description"]
    for name in _names():
        assert name in out


def test_unknown_scenario_exit_2_with_the_list(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--scenario", "no_such_scenario", "--output", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "no_such_scenario" in err
    assert "known scenarios:" in err
    assert all(name in err for name in _names())
    assert list(tmp_path.iterdir()) == []


def test_success_writes_a_bag_readable_by_both_readers(
    scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "run"
    name = scenario
    assert (
        main(["simulate", "--scenario", name, "--duration", "1.5", "--seed", "4", "--output", str(bag)]) == 0
    )
    out = capsys.readouterr().out
    assert "omega range" in out
    assert "thrust range" in out
    assert "quadrants visited" in out
    with Reader(bag) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    for topic in ("/shaft/state", "/vessel/velocity", "/truth/thrust", "/truth/inflow"):
        assert counts[topic] == 300
    assert counts["/diagnostics"] == 1
    (mcap_file,) = bag.glob("*.mcap")
    with mcap_file.open("rb") as f:
        mcap_reader = make_reader(f, decoder_factories=[DecoderFactory()])
        shaft = [
            (m.log_time, ros)
            for _, ch, m, ros in mcap_reader.iter_decoded_messages()
            if ch.topic == "/shaft/state"
        ]
    assert len(shaft) == 300
    assert shaft[0][0] == 5_000_000
    assert all(math.isfinite(ros.velocity[0]) and math.isfinite(ros.effort[0]) for _, ros in shaft)
    assert [t for t, _ in shaft] == [k * 5_000_000 for k in range(1, 301)]


def test_sqlite3_storage_and_rate(scenario: str, tmp_path: Path) -> None:
    bag = tmp_path / "run"
    args = [
        "simulate",
        "--scenario",
        scenario,
        "--duration",
        "0.5",
        "--rate",
        "100",
        "--storage",
        "sqlite3",
    ]
    assert main([*args, "--output", str(bag)]) == 0
    assert list(bag.glob("*.db3"))
    stamps = [s for _, s, _ in read_messages(bag, ["/shaft/state"])]
    assert stamps == [k * 10_000_000 for k in range(1, 51)]


def test_existing_output_refused_unless_overwrite(
    scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "run"
    name = scenario
    assert main(["simulate", "--scenario", name, "--duration", "0.2", "--output", str(bag)]) == 0
    capsys.readouterr()
    assert main(["simulate", "--scenario", name, "--duration", "0.2", "--output", str(bag)]) == 2
    err = capsys.readouterr().err
    assert str(bag) in err
    assert "exists" in err
    assert (
        main(["simulate", "--scenario", name, "--duration", "0.4", "--output", str(bag), "--overwrite"]) == 0
    )
    assert len(list(read_messages(bag, ["/shaft/state"]))) == 80


def test_bad_params_file_names_file_key_value_rule(
    scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    nested = config.load_default_params("plant_simulator")
    nested = config.deep_merge(nested, {"shaft": {"inertia": -1.5}})
    params = config.write_params_file(tmp_path / "bad.yaml", "plant_simulator", nested)
    bag = tmp_path / "run"
    code = main(["simulate", "--scenario", scenario, "--params", str(params), "--output", str(bag)])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:")
    assert "bad.yaml" in err
    assert "shaft.inertia" in err
    assert "-1.5" in err
    assert "must be" in err
    assert len(err.splitlines()) == 1
    assert not bag.exists()


def test_invalid_scenario_file_names_file_key_value_rule(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bad_scenario.yaml"
    bad.write_text(SCENARIO.replace("duration: 60.0", "duration: -2.5"))
    assert main(["simulate", "--scenario", str(bad), "--output", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert "bad_scenario.yaml" in err
    assert "duration" in err
    assert "-2.5" in err
    assert "must be > 0" in err
    assert not (tmp_path / "run").exists()


def test_clock_option(scenario: str, tmp_path: Path) -> None:
    bag = tmp_path / "run"
    assert (
        main(["simulate", "--scenario", scenario, "--duration", "0.1", "--clock", "--output", str(bag)]) == 0
    )
    clocks = [(s, m) for _, s, m in read_messages(bag, ["/clock"])]
    assert [s for s, _ in clocks] == [k * 5_000_000 for k in range(1, 21)]
    assert clocks[-1][1].clock.nanosec == 100_000_000


def test_failing_run_leaves_no_bag(scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = tmp_path / "run"
    assert main(["simulate", "--scenario", scenario, "--rate", "5000", "--output", str(bag)]) == 2
    assert "rate_hz" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@dataclass(frozen=True)
class _Out:
    torque_command: float


class _HoldController:
    def __init__(self) -> None:
        self.calls = 0

    def update(
        self, dt: float, thrust_setpoint: float, omega: float, surge_speed: float, thrust_estimate: Any = None
    ) -> _Out:
        self.calls += 1
        return _Out(1.0)


def test_controller_wiring(scenario: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    ctl = _HoldController()
    modes: list[str] = []

    def fake_build(mode: str, params_file: str | None = None) -> _HoldController:
        modes.append(mode)
        assert params_file is None
        return ctl

    monkeypatch.setattr(simulate_cli, "build_controller_for", fake_build)
    bag = tmp_path / "run"
    name = scenario
    assert (
        main(
            ["simulate", "--scenario", name, "--duration", "0.5", "--controller", "pi", "--output", str(bag)]
        )
        == 0
    )
    assert modes == ["pi"]
    assert ctl.calls == 101  # the initial state + 100 samples
    commands = [m.data for _, _, m in read_messages(bag, ["/motor/torque_command"])]
    assert commands == [1.0] * 100
    assert "/motor/torque_command" in bag_topics(bag)


def test_no_bag_prints_summary(
    scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--scenario", scenario, "--duration", "0.2", "--no-bag"]) == 0
    assert "samples" in capsys.readouterr().out
    assert list(tmp_path.iterdir()) == []


def test_scenario_required(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate"]) == 2
    assert "--scenario" in capsys.readouterr().err


def test_real_controller_and_estimator(
    scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = tmp_path / "run"
    args = ["simulate", "--scenario", scenario, "--duration", "1.0", "--controller", "thrust_feedback"]
    assert main([*args, "--estimator", "--output", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "closed loop" in out
    assert "estimates" in out
    got: dict[str, list[tuple[int, Any]]] = {}
    for topic, stamp, msg in read_messages(
        bag, ["/shaft/state", "/thrust/estimate", "/motor/torque_command"]
    ):
        got.setdefault(topic, []).append((stamp, msg))
    assert len(got["/motor/torque_command"]) == 200
    assert all(math.isfinite(m.data) for _, m in got["/motor/torque_command"])
    shaft_stamps = {s for s, _ in got["/shaft/state"]}
    assert 0 < len(got["/thrust/estimate"]) <= 200
    assert {s for s, _ in got["/thrust/estimate"]} <= shaft_stamps


def test_bad_controller_mode_exit_2(
    scenario: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["simulate", "--scenario", scenario, "--controller", "warp", "--output", str(tmp_path / "r")])
    assert code == 2
    err = capsys.readouterr().err
    assert "warp" in err
    assert "mode" in err
    assert list(tmp_path.iterdir()) == []


def test_thrust_feedback_runs_the_estimator(tmp_path: Path) -> None:
    from thrust_estimator.bag import bag_topics

    out = tmp_path / "tf"
    args = ["simulate", "--scenario", "thrust_step", "--duration", "1", "--controller", "thrust_feedback"]
    assert main([*args, "--output", str(out)]) == 0
    topics = bag_topics(out)
    assert "/thrust/estimate" in topics
    assert "/motor/torque_command" in topics


def test_controller_params_file_is_used(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ctl = config.load_default_params("shaft_speed_controller")
    bad = config.deep_merge(ctl, {"nonlinear": {"kp": -1.0}})
    path = tmp_path / "controller.yaml"
    config.write_params_file(path, "shaft_speed_controller", bad)
    args = [
        "simulate",
        "--scenario",
        "thrust_step",
        "--duration",
        "0.5",
        "--no-bag",
        "--controller",
        "nonlinear",
    ]
    assert main([*args, "--controller-params", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err
    assert "nonlinear.kp" in err
    assert main(["simulate", "--scenario", "thrust_step", "--no-bag", "--controller-params", str(path)]) == 2
    assert "needs --controller" in capsys.readouterr().err


def test_partial_controller_file_is_merged_over_the_shipped_one(tmp_path: Path) -> None:
    from thrust_estimator.config.factory import build_controller_for

    path = tmp_path / "ctl.yaml"
    config.write_params_file(path, "shaft_speed_controller", {"nonlinear": {"kp": 0.7}})
    ctl = build_controller_for("nonlinear", str(path))
    assert ctl.config.nonlinear.kp == 0.7
    assert ctl.config.nonlinear.ki == config.load_default_params("shaft_speed_controller")["nonlinear"]["ki"]
