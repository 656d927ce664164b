"""Tests of the speed aid's settings (YAML ``speed_aid.*``): defaults, ranges, the mapping both ways."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import EstimatorParams
from thrust_estimator.core.speed_aid_params import SpeedAidParams

SHIPPED = Path(__file__).resolve().parents[2] / "config" / "estimator.yaml"


def _shipped() -> dict[str, Any]:
    """The ``ros__parameters`` of the shipped estimator file."""
    (node,) = yaml.safe_load(SHIPPED.read_text(encoding="utf-8")).values()
    params: dict[str, Any] = node["ros__parameters"]
    return params


def test_an_absent_section_gives_the_defaults_with_the_aid_off() -> None:
    p = SpeedAidParams.from_mapping(None)
    assert p == SpeedAidParams.from_mapping({}) == SpeedAidParams()
    assert p.enabled is False
    without = {k: v for k, v in _shipped().items() if k != "speed_aid"}
    assert EstimatorParams.from_mapping(without).speed_aid == p


def test_the_shipped_estimator_file_holds_the_defaults() -> None:
    assert EstimatorParams.from_mapping(_shipped()).speed_aid == SpeedAidParams()


def test_to_mapping_is_the_inverse_of_from_mapping_and_names_every_field() -> None:
    p = SpeedAidParams.from_mapping({"enabled": True, "sigma_torque": 0.008, "rise_time": 0.5})
    data = p.to_mapping()
    assert set(data) == {f.name for f in dataclasses.fields(SpeedAidParams)}
    assert SpeedAidParams.from_mapping(data) == p
    assert data["enabled"] is True
    assert data["sigma_torque"] == 0.008


@given(
    st.floats(1e-6, 1.0),
    st.floats(0.0, 1.0),
    st.floats(1e-6, 1.0),
    st.floats(0.0, 100.0),
    st.floats(0.0, 10.0),
    st.floats(1e-6, 10.0),
)
def test_values_in_range_survive_the_round_trip(
    sigma_torque: float, sigma_wake: float, sigma_inflow: float, learning: float, fall: float, fade: float
) -> None:
    data = {
        "sigma_torque": sigma_torque,
        "sigma_wake": sigma_wake,
        "sigma_inflow": sigma_inflow,
        "inflow_learning_time": learning,
        "fall_time": fall,
        "fade_time": fade,
    }
    p = SpeedAidParams.from_mapping(data)
    assert {k: p.to_mapping()[k] for k in data} == data


@pytest.mark.parametrize(
    ("key", "value", "rule"),
    [
        ("sigma_torque", 0.0, "must be > 0"),  # S4 divides by it
        ("sigma_inflow", 0.0, "must be > 0"),
        ("fade_time", 0.0, "must be > 0"),
        ("sigma_wake", -0.1, "must be >= 0"),
        ("inflow_learning_time", -1.0, "must be >= 0"),
        ("torque_drift", -0.5, "must be >= 0"),
        ("torque_drift", math.inf, "must be finite"),
        ("fall_time", -0.5, "must be >= 0"),
        ("rise_time", -0.5, "must be >= 0"),
        ("speed_filter", -0.01, "must be >= 0"),
        ("sigma_inflow", math.nan, "must be finite"),
        ("rise_time", math.inf, "must be finite"),
        ("speed_filter", True, "must be a number"),
        ("sigma_wake", "0.1", "must be a number"),
        ("enabled", "yes", "must be true or false"),
        ("enabled", 1, "must be true or false"),
        ("sigma", 0.1, "is not a known parameter"),
    ],
)
def test_a_bad_value_is_refused_with_its_dotted_key_and_rule(key: str, value: Any, rule: str) -> None:
    with pytest.raises(ParameterError) as err:
        SpeedAidParams.from_mapping({key: value})
    assert err.value.name == f"speed_aid.{key}"
    assert err.value.rule == rule
    assert str(err.value).startswith(f"speed_aid.{key} = ")


def test_zero_is_allowed_where_it_switches_a_stage_off() -> None:
    p = SpeedAidParams.from_mapping(
        {
            "sigma_wake": 0.0,
            "inflow_learning_time": 0.0,
            "torque_drift": 0.0,
            "fall_time": 0.0,
            "rise_time": 0.0,
            "speed_filter": 0.0,
        }
    )
    assert (p.sigma_wake, p.inflow_learning_time, p.rise_time, p.speed_filter) == (0.0, 0.0, 0.0, 0.0)
    assert p.torque_drift == 0.0


def test_the_error_names_the_key_under_the_given_prefix_and_inside_the_estimator_file() -> None:
    with pytest.raises(ParameterError, match=r"^estimator\.speed_aid\.sigma_torque = 0\.0: must be > 0$"):
        SpeedAidParams.from_mapping({"sigma_torque": 0.0}, prefix="estimator.speed_aid")
    with pytest.raises(ParameterError) as err:
        EstimatorParams.from_mapping({**_shipped(), "speed_aid": {"fade_time": -1.0}})
    assert err.value.name == "speed_aid.fade_time"
    with pytest.raises(ParameterError, match="must be a mapping"):
        SpeedAidParams.from_mapping(["enabled"])  # type: ignore[arg-type]


def test_the_settings_are_frozen_and_checked_when_built_directly() -> None:
    p = SpeedAidParams()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.enabled = True  # type: ignore[misc]
    with pytest.raises(ParameterError, match=r"sigma_torque = -1\.0: must be > 0"):
        SpeedAidParams(sigma_torque=-1.0)
    assert dataclasses.replace(p, enabled=True).enabled is True
