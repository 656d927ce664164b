"""The plant's parameters: validation with dotted names, overrides, defaults, describe()."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import pytest
from plant_helpers import (
    params,
)

from thrust_estimator.config import config_dir, read_yaml
from thrust_estimator.config.parameters import PLANT_SIMULATOR_ONLY, SimulatorSettings
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.plant import NODE_KEYS, PlantParams
from thrust_estimator.core.validation import describe


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"shaft": {"friction": {"kf1": -1.0}}}, "shaft.friction.kf1"),
        ({"shaft": {"inertia": 0.0}}, "shaft.inertia"),
        ({"drive": {"mode": "pwm"}}, "drive.mode"),
        ({"drive": {"speed_loop": {"kp": -1.0}}}, "drive.speed_loop.kp"),
        ({"drive": {"max_torque": 0.0}}, "drive.max_torque"),
        ({"vessel": {"mass": -5.0}}, "vessel.mass"),
        ({"losses": {"ventilation": {"max_loss": 1.5}}}, "losses.ventilation.max_loss"),
        ({"noise": {"enabled": 1}}, "noise.enabled"),
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"max_substep": 1.0}, "max_substep"),
        ({"seed": -1}, "seed"),
        ({"turbo": True}, "turbo"),
    ],
)
def test_bad_params_name_the_dotted_parameter(overrides: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        params(**overrides)
    assert info.value.name == name
    assert str(info.value).startswith(name + " = ")


def test_overrides_apply_to_params_built_directly() -> None:
    p = params(losses={"ventilation": {"enabled": True}})
    direct = PlantParams(propeller=p.propeller, shaft=p.shaft, losses=p.losses)
    assert not direct.source
    assert PlantParams.from_mapping(direct.to_mapping()) == direct
    merged = direct.with_overrides({"drive": {"mode": "speed"}})
    assert merged.drive.mode == "speed"
    assert merged.losses.ventilation.enabled


def test_params_defaults_are_001_table_ii() -> None:
    p = params()
    assert p.shaft.inertia == 6.07e-3
    assert p.shaft.friction.kf1 == 0.397
    assert p.shaft.friction.epsilon == 1e-3
    assert p.drive.mode == "torque"
    assert p.with_overrides({"drive": {"mode": "speed"}}).drive.mode == "speed"


# ------------------------------------------------------------ one source per parameter


def _dotted_keys(tree: Mapping[str, Any], prefix: str = "") -> set[str]:
    keys: set[str] = set()
    for key, value in tree.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        keys |= _dotted_keys(value, name) if isinstance(value, Mapping) else {name}
    return keys


SHIPPED = _dotted_keys(  # the shipped file applies under any namespace
    read_yaml(config_dir() / "plant_simulator.yaml")["/**/plant_simulator"]["ros__parameters"]
)
OTHER_OWNERS = ("propeller.", "shaft.")  # core.four_quadrant / core.shaft describe their own fields


def test_describe_yields_every_key_of_the_shipped_plant_file() -> None:
    model = set(describe(PlantParams))
    node = set(describe(SimulatorSettings))
    assert not model & node
    described = model | node
    assert {k for k in described if not k.startswith(OTHER_OWNERS)} == {
        k for k in SHIPPED if not k.startswith(OTHER_OWNERS)
    } | set(PLANT_SIMULATOR_ONLY) - {"joint_names"}  # the node's own extensions are not in the file
    assert {k for k in described if k.startswith(OTHER_OWNERS)} <= SHIPPED
    for key, spec in describe(PlantParams).items():
        assert spec.doc, key


def test_the_model_ignores_exactly_the_node_keys() -> None:
    assert set(NODE_KEYS) - {"use_sim_time"} <= set(describe(SimulatorSettings))
    p = params(publish_clock="not a bool", real_time_factor=-1.0, use_sim_time=True)
    assert p == params()
    with pytest.raises(ParameterError) as info:
        params(publish_setpoint=True)  # the node takes it out before PlantParams sees the rest
    assert str(info.value) == "publish_setpoint = True: is not a known parameter"


@pytest.mark.parametrize(
    ("overrides", "name"),
    [
        ({"drive": {"turbo": 1}}, "drive.turbo"),
        ({"drive": {"speed_loop": {"kd": 1.0}}}, "drive.speed_loop.kd"),
        ({"losses": {"fouling": {}}}, "losses.fouling"),
        ({"losses": {"waves": {"height": 1.0}}}, "losses.waves.height"),
        ({"inflow": {"axial_flow": {"lam": 0.0}}}, "inflow.axial_flow.lam"),
        ({"vessel": {"draft": 1.0}}, "vessel.draft"),
        ({"noise": {"u_std": 1.0}}, "noise.u_std"),
    ],
)
def test_unknown_keys_have_the_one_wording(overrides: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        params(**overrides)
    assert info.value.name == name
    assert info.value.rule == "is not a known parameter"


def test_to_mapping_round_trips_every_section() -> None:
    p = params(
        drive={"mode": "speed", "speed_loop": {"kp": 0.7}},
        losses={"waves": {"enabled": True, "phase": 0.5}},
        inflow={"axial_flow": {"enabled": True}},
        vessel={"mode": "free_running"},
        noise={"enabled": True},
    )
    again = PlantParams.from_mapping(p.to_mapping())
    assert again == p
    assert _dotted_keys(p.to_mapping()) >= set(describe(PlantParams))
