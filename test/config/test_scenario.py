"""Scenario files and the plant parameters file: loading, running, errors that name file, key, value, rule."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from thrust_estimator.config import config_dir, read_yaml
from thrust_estimator.config.scenario import (
    ParamsFileError,
    UnknownScenarioError,
    list_scenarios,
    load_plant_params,
    load_scenario,
)
from thrust_estimator.core.plant import Plant

SHIPPED = [
    "friction_test",
    "open_water_sinusoid",
    "open_water_test",
    "open_water_trapezoid",
    "wake_screen",
    "waves",
]


def test_shipped_scenarios_are_listed() -> None:
    names = list_scenarios()
    assert set(SHIPPED) <= set(names)
    assert names == sorted(names)


@pytest.mark.parametrize("name", list_scenarios())
def test_every_scenario_loads_and_runs(name: str) -> None:
    sc = load_scenario(name)
    assert sc.name == name
    assert sc.description.strip()
    assert sc.duration > 2.0
    params = load_plant_params(overrides=sc.plant_overrides)
    plant = Plant(params, sc, seed=0)
    samples = [plant.step(0.005) for _ in range(400)]
    assert plant.t == pytest.approx(2.0)
    for s in samples:
        assert math.isfinite(s.omega)
        assert math.isfinite(s.thrust)
        assert math.isfinite(s.torque)
        assert 1 <= s.quadrant <= 4


def test_default_plant_is_the_b4_70_of_the_001_rig() -> None:
    p = load_plant_params()
    b4 = read_yaml(config_dir() / "propellers" / "b4_70.yaml")
    assert p.propeller.diameter == 0.25
    assert p.propeller.water_density == 1000.0
    for key in ("a_t", "b_t", "a_q", "b_q"):
        assert np.array_equal(getattr(p.propeller, key), b4["four_quadrant"][key])
    assert p.shaft.inertia == 6.07e-3
    assert p.rate_hz == 200.0
    assert p.scenario == "thrust_step"
    assert p.scenario in list_scenarios()


def test_scenario_settings_reach_the_plant() -> None:
    sc = load_scenario("wake_screen")
    assert sc.plant_overrides["drive"]["mode"] == "speed"
    p = load_plant_params(overrides=sc.plant_overrides)
    assert p.losses.wake_screen.enabled
    assert p.losses.wake_screen.wake_forward == 0.3
    waves = load_plant_params(overrides=load_scenario("waves").plant_overrides)
    assert waves.losses.ventilation.enabled
    assert waves.inflow.propeller_depth == 0.25


def test_waves_scenario_ventilates() -> None:
    sc = load_scenario("waves")
    plant = Plant(load_plant_params(overrides=sc.plant_overrides), sc)
    samples = [plant.step(0.01) for _ in range(700)]  # the propeller nears the surface at t = 2.5 s
    h = np.array([s.submergence_ratio for s in samples])
    vent = np.array([s.ventilation_factor for s in samples])
    assert h.min() < 1.3
    assert vent.min() < 0.7
    assert abs(np.mean([s.omega for s in samples]) - 38.0) < 0.2


def test_load_by_path(tmp_path: Path) -> None:
    f = tmp_path / "mine.yaml"
    f.write_text("description: mine\nduration: 3.0\nsurge_speed: 0.5\nmotor_torque: 1.0\n", encoding="utf-8")
    sc = load_scenario(f)
    assert sc.name == "mine"
    assert sc.plant_overrides["drive"]["mode"] == "torque"
    assert load_scenario(str(f)).surge_speed is not None


def test_unknown_scenario_lists_the_known_ones() -> None:
    with pytest.raises(UnknownScenarioError) as info:
        load_scenario("open_water_trapezium")
    assert set(SHIPPED) <= set(info.value.known)
    for name in SHIPPED:
        assert name in str(info.value)
    again = pickle.loads(pickle.dumps(info.value))
    assert again.known == info.value.known


@pytest.mark.parametrize(
    ("text", "key", "value", "rule"),
    [
        ("duration: -1.0\n", "duration", "-1.0", "must be > 0"),
        ("duration: 5.0\ncolour: red\n", "colour", "'red'", "is not a known parameter"),
        (
            "duration: 5.0\nsurge_speed: {type: sinusoid, amplitude: 1.0, frequency: -1.0}\n",
            "surge_speed.frequency",
            "-1.0",
            "must be > 0",
        ),
        ("duration: 5.0\nshaft_speed: {type: zigzag}\n", "shaft_speed.type", "'zigzag'", "must be one of"),
        (
            "duration: 5.0\nlosses: {ventilation: {max_loss: 2.0}}\n",
            "losses.ventilation.max_loss",
            "2.0",
            "must be in",
        ),
        ("duration: 5.0\nnoise: {omega_std: -0.5}\n", "noise.omega_std", "-0.5", "must be >= 0"),
        ("duration: 5.0\ndrive_mode: pwm\n", "drive_mode", "'pwm'", "must be one of"),
        ("duration: 5.0\ndrive_mode: speed\n", "shaft_speed", "None", "is required"),
        (
            "duration: 5.0\nplant_overrides: {shaft: {inertia: -1.0}}\n",
            "plant_overrides.shaft.inertia",
            "-1.0",
            "must be in [1e-07, 1e+07]",
        ),
    ],
)
def test_bad_scenario_files_name_file_key_value_rule(
    tmp_path: Path, text: str, key: str, value: str, rule: str
) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("description: a bad one\n" + text, encoding="utf-8")
    with pytest.raises(ParamsFileError) as info:
        load_scenario(f)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(f) + ": ")
    assert f"{key} = {value}" in message
    assert rule in message
    assert info.value.path == str(f)


def test_bad_plant_params_file_names_file_key_value_rule(tmp_path: Path) -> None:
    text = (config_dir() / "plant_simulator.yaml").read_text(encoding="utf-8")
    f = tmp_path / "plant.yaml"
    f.write_text(text.replace("kf1: 0.397", "kf1: -0.397"), encoding="utf-8")
    with pytest.raises(ParamsFileError) as info:
        load_plant_params(f)
    assert str(info.value) == f"{f}: shaft.friction.kf1 = -0.397: must be in (0, 1e+07]"
    g = tmp_path / "plant2.yaml"
    g.write_text(text.replace("mode: torque", "mode: pwm"), encoding="utf-8")
    with pytest.raises(ParamsFileError, match=r"drive\.mode = 'pwm': must be one of"):
        load_plant_params(g)
    with pytest.raises(ParamsFileError, match=r"plant\.yaml: inflow\.propeller_depth = 0\.0: must be > 0"):
        load_plant_params(
            f.with_name("plant.yaml"),
            overrides={"shaft": {"friction": {"kf1": 0.4}}, "inflow": {"propeller_depth": 0.0}},
        )


def test_a_partial_params_file_is_merged_over_the_shipped_plant(tmp_path: Path) -> None:
    f = tmp_path / "mine.yaml"
    f.write_text("plant_simulator:\n  ros__parameters:\n    shaft:\n      inertia: 0.02\n")
    p = load_plant_params(f)
    assert p.shaft.inertia == 0.02
    assert p.propeller.diameter == load_plant_params().propeller.diameter
