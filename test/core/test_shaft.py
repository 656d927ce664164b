"""Tests of thrust_estimator.core.shaft (M11–M12; the M13 fit: test_identification.py)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.shaft import Friction, Shaft
from thrust_estimator.core.validation import describe

# 001 Table II
TRUE = Friction(0.397, 9.28e-3, 6.61e-3, 8.94e-2, 1.0e-3)
J_M = 6.07e-3

Arr = npt.NDArray[np.float64]


def test_friction_m12_values() -> None:
    w = 10.0
    expected = 0.397 * (2 / math.pi) * math.atan(w / 1e-3) + 9.28e-3 * w + 6.61e-3 * math.atan(8.94e-2 * w)
    assert TRUE.torque(w) == pytest.approx(expected)
    assert TRUE.torque(0.0) == 0.0
    np.testing.assert_allclose(TRUE.torque(np.array([-w, w])), [-expected, expected])


def test_sector_bound_is_max_slope() -> None:
    f = Friction(0.2, 0.01, 0.05, 0.3, epsilon=0.5)
    w = np.linspace(-20, 20, 40001)
    nonlinear = f.torque(w) - f.kf2 * w
    slope = np.diff(nonlinear) / np.diff(w)
    assert f.sector_bound() == pytest.approx(2 * 0.2 / (math.pi * 0.5) + 0.05 * 0.3)
    assert slope.max() <= f.sector_bound() + 1e-9
    assert slope.max() == pytest.approx(f.sector_bound(), rel=1e-4)
    assert slope.min() >= 0.0


@given(st.floats(-200.0, 200.0, allow_nan=False))
def test_friction_odd_and_dissipative(w: float) -> None:
    q = TRUE.torque(w)
    assert q == pytest.approx(-TRUE.torque(-w))
    assert q * w >= 0.0


@pytest.mark.parametrize("name", ["kf1", "kf2", "kf3", "kf4", "epsilon"])
def test_friction_refuses_nonpositive(name: str) -> None:
    data = {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1e-3, name: -1.0}
    with pytest.raises(ParameterError) as err:
        Friction.from_mapping(data)
    assert str(err.value).startswith(f"shaft.friction.{name} = -1.0: must be ")
    assert err.value.rule == "must be " + describe(Friction)[name].rule


def test_shaft_acceleration_m11() -> None:
    s = Shaft(J_M, 2.0, TRUE)
    acc = s.acceleration(20.0, 1.0, 0.5)
    assert acc == pytest.approx((2.0 * 1.0 - 0.5 - TRUE.torque(20.0)) / J_M)
    arr = s.acceleration(np.array([20.0, -20.0]), np.array([1.0, -1.0]), np.array([0.5, -0.5]))
    np.testing.assert_allclose(arr, [acc, -acc])


def test_shaft_from_mapping_and_errors() -> None:
    data = {
        "inertia": 6.07e-3,
        "gear_ratio": 1.0,
        "friction": {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1.0e-3},
    }
    s = Shaft.from_mapping(data)
    assert s == Shaft(J_M, 1.0, TRUE)
    assert Shaft.from_mapping(s.to_mapping()) == s
    with pytest.raises(ParameterError) as err:
        Shaft.from_mapping(dict(data, inertia=0.0))
    assert err.value.name == "shaft.inertia"
    with pytest.raises(ParameterError) as err:
        Shaft.from_mapping(dict(data, friction={"kf1": 1.0}))
    assert err.value.name == "shaft.friction.kf2"
    assert "required" in str(err.value)
    with pytest.raises(ParameterError) as err:
        Shaft.from_mapping(dict(data, gear_ratio="one"))
    assert err.value.name == "shaft.gear_ratio"
