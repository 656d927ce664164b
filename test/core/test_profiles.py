"""Time profiles: values, periodicity, validation with dotted names."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.profiles import (
    ConstantProfile,
    PiecewiseLinearProfile,
    SinusoidProfile,
    StepsProfile,
    SumProfile,
    TrapezoidProfile,
    profile_from_mapping,
)


def test_constant_and_bare_number() -> None:
    assert ConstantProfile(2.5)(123.0) == 2.5
    p = profile_from_mapping(-1.5, "scenario.surge_speed")
    assert p(0.0) == -1.5
    assert p(1e6) == -1.5


def test_trapezoid_shape_and_period() -> None:
    p = TrapezoidProfile(low=-1.0, high=1.0, rise=2.0, hold=3.0, fall=2.0, period=10.0, delay=1.0)
    assert p(0.0) == -1.0  # before the delay
    assert p(2.0) == pytest.approx(0.0)  # half-way up
    assert p(3.0) == pytest.approx(1.0)
    assert p(5.5) == 1.0  # holding
    assert p(7.0) == pytest.approx(0.0)  # half-way down
    assert p(9.5) == -1.0  # low part
    assert p(12.0) == pytest.approx(p(2.0))  # periodic


@given(st.floats(min_value=0.0, max_value=200.0))
def test_trapezoid_stays_within_its_levels(t: float) -> None:
    p = TrapezoidProfile(low=-60.0, high=60.0, rise=2.0, hold=5.0, fall=2.0, period=16.0)
    assert -60.0 <= p(t) <= 60.0


def test_sinusoid() -> None:
    p = SinusoidProfile(amplitude=2.0, frequency=0.5, offset=1.0, phase=0.0)
    assert p(0.0) == pytest.approx(1.0)
    assert p(0.5) == pytest.approx(3.0)  # quarter period
    assert p(1.5) == pytest.approx(-1.0)


def test_steps_and_piecewise_linear() -> None:
    s = StepsProfile((0.0, 10.0, 20.0), (1.0, 2.0, 3.0))
    assert [s(-1.0), s(0.0), s(9.99), s(10.0), s(25.0)] == [1.0, 1.0, 1.0, 2.0, 3.0]
    p = PiecewiseLinearProfile((0.0, 2.0, 4.0), (0.0, 4.0, 0.0))
    assert [p(-1.0), p(1.0), p(2.0), p(3.0), p(9.0)] == [0.0, 2.0, 4.0, 2.0, 0.0]


def test_sum_and_nested_mapping() -> None:
    p = profile_from_mapping(
        {
            "type": "sum",
            "terms": [
                {"type": "constant", "value": 1.0},
                {"type": "sinusoid", "amplitude": 1.0, "frequency": 0.25},
            ],
        },
        "scenario.motor_torque",
    )
    assert isinstance(p, SumProfile)
    assert p(1.0) == pytest.approx(2.0)
    assert math.isfinite(p(1234.5))


@pytest.mark.parametrize(
    ("data", "name", "fragment"),
    [
        ({"type": "wobble"}, "x.type", "must be one of"),
        ({"type": "sinusoid", "amplitude": 1.0}, "x.frequency", "is required"),
        ({"type": "sinusoid", "amplitude": 1.0, "frequency": -2.0}, "x.frequency", "must be > 0"),
        ({"type": "constant", "value": 1.0, "colour": 3}, "x.colour", "is not a key"),
        ({"type": "steps", "times": [0.0, 2.0, 1.0], "values": [1.0, 2.0, 3.0]}, "x.times[2]", "increasing"),
        ({"type": "steps", "times": [0.0, 1.0], "values": [1.0]}, "x.values", "as many values"),
        (
            {"type": "trapezoid", "low": 0, "high": 1, "rise": 5, "hold": 5, "fall": 5, "period": 10},
            "x.period",
            ">=",
        ),
        ({"type": "sum", "terms": [{"type": "constant", "value": "a"}]}, "x.terms[0].value", "number"),
        ("fast", "x", "mapping"),
    ],
)
def test_bad_profiles_name_the_dotted_key(data: object, name: str, fragment: str) -> None:
    with pytest.raises(ParameterError) as info:
        profile_from_mapping(data, "x")
    assert info.value.name == name
    assert fragment in info.value.rule
    assert name in str(info.value)
