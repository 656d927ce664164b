"""Tests of thrust_estimator.core.validation and core.errors."""

from __future__ import annotations

import math
import pickle
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import InputError, ParameterError, ThrustEstimatorError
from thrust_estimator.core.validation import (
    ParamSpec,
    as_float,
    build_section,
    check_fields,
    describe,
    finite,
    float_array,
    in_range,
    nonnegative,
    one_of,
    param,
    positive,
    prefixed,
    require,
    same_length,
    section,
    strictly_increasing,
    unknown_key,
)


def test_parameter_error_is_one_line_with_name_value_rule() -> None:
    err = ParameterError("propeller.diameter", -0.25, "must be > 0")
    assert str(err) == "propeller.diameter = -0.25: must be > 0"
    assert (err.name, err.value, err.rule) == ("propeller.diameter", -0.25, "must be > 0")
    assert isinstance(err, ValueError)
    assert isinstance(err, ThrustEstimatorError)
    assert isinstance(InputError("x"), ThrustEstimatorError)
    long = ParameterError("p", list(range(100)), "rule")
    assert "\n" not in str(long)
    assert len(str(long)) < 120
    copy = pickle.loads(pickle.dumps(err))
    assert str(copy) == str(err)
    assert copy.name == err.name


@pytest.mark.parametrize("bad", [True, "1.0", None, [1.0]])
def test_as_float_refuses_non_numbers(bad: object) -> None:
    with pytest.raises(ParameterError) as err:
        as_float("x.y", bad)
    assert err.value.name == "x.y"
    assert err.value.rule == "must be a number"


def test_as_float_accepts_numpy_and_int() -> None:
    assert as_float("a", np.float32(1.5)) == 1.5
    assert as_float("a", np.int64(3)) == 3.0
    assert isinstance(as_float("a", 2), float)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_finite_refuses_nan_inf(bad: float) -> None:
    with pytest.raises(ParameterError, match="must be finite"):
        finite("a", bad)


def test_positive_and_nonnegative() -> None:
    assert positive("a", 1e-12) == 1e-12
    with pytest.raises(ParameterError, match=r"^a = 0.0: must be > 0$"):
        positive("a", 0.0)
    assert nonnegative("a", 0.0) == 0.0
    with pytest.raises(ParameterError, match=r"^a = -1: must be >= 0$"):
        nonnegative("a", -1)


def test_in_range_open_and_closed_ends() -> None:
    assert in_range("a", 0.0, 0.0, 1.0) == 0.0
    with pytest.raises(ParameterError, match=r"must be in \(0, 1\]"):
        in_range("a", 0.0, 0.0, 1.0, low_open=True)
    with pytest.raises(ParameterError, match=r"must be in \[0, 1\)"):
        in_range("a", 1.0, 0.0, 1.0, high_open=True)
    with pytest.raises(ParameterError):
        in_range("a", 2.0, 0.0, 1.0)


def test_one_of() -> None:
    assert one_of("mode", "torque", ["torque", "voltage"]) == "torque"
    with pytest.raises(ParameterError) as err:
        one_of("mode", "speed", ["torque", "voltage"])
    assert str(err.value) == "mode = 'speed': must be one of 'torque', 'voltage'"


def test_float_array_read_only_float64() -> None:
    arr = float_array("j", [0, 1, 2])
    assert arr.dtype == np.float64
    assert not arr.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        arr[0] = 5.0
    with pytest.raises(ParameterError) as err:
        float_array("p.j", [0.0, 1.0, math.nan])
    assert err.value.name == "p.j[2]"
    with pytest.raises(ParameterError, match="at least 2"):
        float_array("p.j", [1.0], min_len=2)
    with pytest.raises(ParameterError, match="1-D"):
        float_array("p.j", [[1.0, 2.0]])
    with pytest.raises(ParameterError, match="1-D"):
        float_array("p.j", "abc")
    with pytest.raises(ParameterError, match="1-D"):
        float_array("p.j", ["a", "b"])


def test_strictly_increasing_names_first_bad_index() -> None:
    arr = float_array("j", [0.0, 1.0, 2.0, 1.5, 1.0])
    with pytest.raises(ParameterError) as err:
        strictly_increasing("propeller.forward.j", arr)
    assert err.value.name == "propeller.forward.j[3]"
    assert err.value.value == 1.5
    assert "previous value 2" in err.value.rule


@given(st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=30, unique=True))
def test_strictly_increasing_accepts_sorted(values: list[float]) -> None:
    arr = float_array("j", sorted(values))
    assert strictly_increasing("j", arr) is arr


def test_same_length() -> None:
    a, b = float_array("a", [1.0, 2.0]), float_array("b", [1.0, 2.0, 3.0])
    same_length(a=a, c=a)
    with pytest.raises(ParameterError) as err:
        same_length(j=a, kt=b)
    assert err.value.name == "kt"
    assert "as many values as j (2)" in err.value.rule


def test_prefixed_puts_the_section_in_front_of_the_name() -> None:
    with pytest.raises(ParameterError) as info, prefixed("shaft"), prefixed("friction"):
        positive("kf1", -1.0)
    assert (info.value.name, info.value.value, info.value.rule) == ("shaft.friction.kf1", -1.0, "must be > 0")
    with prefixed("shaft"):
        assert positive("inertia", 2) == 2.0  # no error: nothing changes
    with pytest.raises(InputError), prefixed("shaft"):
        raise InputError("not a ParameterError: passes unchanged")


def test_require_returns_the_value_or_names_the_missing_key() -> None:
    assert require({"inertia": 0.5}, "inertia", "shaft") == 0.5
    with pytest.raises(ParameterError) as info:
        require({}, "inertia", "shaft")
    assert (info.value.name, info.value.value, info.value.rule) == ("shaft.inertia", None, "is required")
    with pytest.raises(ParameterError) as info:
        require([1.0], "inertia", "shaft")
    assert (info.value.name, info.value.value, info.value.rule) == ("shaft", [1.0], "must be a mapping")


@dataclass(frozen=True, slots=True)
class _Gains:
    kp: float = 1.0
    ki: float = 0.0
    inner: Any = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", positive("kp", self.kp))


def test_build_section_defaults_unknown_keys_nested_and_names() -> None:
    assert build_section(_Gains, None, "pi") == _Gains()
    assert build_section(_Gains, {"kp": 2}, "pi") == _Gains(kp=2.0)
    nested = {"inner": lambda data, name: (name, data)}
    assert build_section(_Gains, {"inner": 5}, "pi", nested).inner == ("pi.inner", 5)
    for data, name, rule in (
        ({"kp": -1.0}, "pi.kp", "must be > 0"),
        ({"kd": 1.0}, "pi.kd", "is not a known parameter"),
        ([1.0], "pi", "must be a mapping"),
    ):
        with pytest.raises(ParameterError) as info:
            build_section(_Gains, data, "pi")
        assert (info.value.name, info.value.rule) == (name, rule)


# -- ParamSpec / param / section / check_fields / describe -----------------------------------------


@dataclass(frozen=True, slots=True)
class _Inner:
    kf1: float = param(1.0, doc="Coulomb friction", unit="N m", low=0.0, low_open=True)
    mode: str = param("torque", doc="drive input", kind="str", choices=("torque", "voltage"))

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class _Outer:
    inner: _Inner = section(_Inner, doc="friction", default_factory=_Inner)
    wake: float = param(0.0, doc="wake fraction w", unit="-", low=0.0, high=1.0, high_open=True)
    enabled: bool = param(True, doc="publish", kind="bool")
    table: Any = param(
        default_factory=lambda: [0.0, 1.0], doc="J table", unit="-", kind="float_array", min_len=2
    )
    not_a_param: int = 3

    def __post_init__(self) -> None:
        check_fields(self)


def test_describe_walks_sections_and_skips_plain_fields() -> None:
    specs = describe(_Outer)
    assert list(specs) == ["inner.kf1", "inner.mode", "wake", "enabled", "table"]
    assert specs["inner.kf1"].describe() == "Coulomb friction [N m], > 0"
    assert specs["wake"].describe() == "wake fraction w [-], in [0, 1)"
    assert specs["inner.mode"].rule == "one of 'torque', 'voltage'"
    assert specs["enabled"].rule == "true or false"
    assert specs["wake"].bounds == (0.0, 1.0)
    assert specs["inner.kf1"].bounds == (0.0, math.inf)


def test_check_fields_converts_and_refuses_with_the_rule() -> None:
    o = _Outer(wake=0, table=[0, 2])
    assert isinstance(o.wake, float)
    assert isinstance(o.table, np.ndarray)
    assert not o.table.flags.writeable
    with pytest.raises(ParameterError, match=r"wake = 1\.0: must be in \[0, 1\)"):
        _Outer(wake=1.0)
    with pytest.raises(ParameterError, match="kf1 = 0: must be > 0"):
        _Inner(kf1=0)
    with pytest.raises(ParameterError, match="mode"):
        _Inner(mode="current")
    with pytest.raises(ParameterError, match="enabled = 1: must be true or false"):
        _Outer(enabled=1)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="must hold at least 2 values"):
        _Outer(table=[1.0])
    with pytest.raises(ParameterError, match="inner"):
        _Outer(inner="x")  # type: ignore[arg-type]


def test_paramspec_rule_text_overrides_and_kinds_are_checked() -> None:
    assert ParamSpec(doc="l1", rule_text="l1 > -kf2").describe() == "l1, l1 > -kf2"
    with pytest.raises(ValueError, match="kind"):
        ParamSpec(doc="x", kind="complex")


def test_unknown_key_wording() -> None:
    err = unknown_key("observer.l3", 2.0)
    assert str(err) == "observer.l3 = 2.0: is not a known parameter"


def test_paramspec_floats_are_finite_unless_a_bound_is_infinite() -> None:
    free = ParamSpec(doc="x")
    assert free.check("x", -3) == -3.0
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ParameterError, match=r"x = .*: must be finite"):
            free.check("x", bad)
    limit = ParamSpec(doc="rate limit", low=0.0, low_open=True, high=math.inf)
    assert limit.check("r", math.inf) == math.inf
    with pytest.raises(ParameterError, match="must be finite"):
        limit.check("r", math.nan)
    with pytest.raises(ParameterError, match="must be > 0"):
        limit.check("r", 0.0)


@dataclass(frozen=True, slots=True)
class _Leaf:
    a: float = param(doc="a", low=0.0, low_open=True)
    b: float = param(2.0, doc="b")

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class _Tree:
    leaf: _Leaf = section(_Leaf, doc="required section")
    extra: _Leaf | None = section(_Leaf, doc="optional section", optional=True)
    spare: _Gains = field(default_factory=_Gains)

    def __post_init__(self) -> None:
        check_fields(self)


def test_build_section_required_keys_and_declared_sections() -> None:
    tree = build_section(_Tree, {"leaf": {"a": 1}}, "root")
    assert tree == _Tree(_Leaf(1.0), None)
    assert build_section(_Tree, {"leaf": {"a": 1}, "extra": None}, "root").extra is None
    assert build_section(_Tree, {"leaf": {"a": 1}, "extra": {"a": 3, "b": 4}}, "").extra == _Leaf(3.0, 4.0)
    for data, prefix, name, rule in (
        ({}, "root", "root.leaf", "is required"),
        ({"leaf": {}}, "root", "root.leaf.a", "is required"),
        ({"leaf": {"a": -1}}, "root", "root.leaf.a", "must be > 0"),
        ({"leaf": {"a": 1, "c": 0}}, "", "leaf.c", "is not a known parameter"),
        ({"leaf": None}, "", "leaf.a", "is required"),
        (3, "", "<root>", "must be a mapping"),
    ):
        with pytest.raises(ParameterError) as info:
            build_section(_Tree, data, prefix)
        assert (info.value.name, info.value.rule) == (name, rule)


def test_param_mapping_is_the_inverse_of_build_section() -> None:
    """Round trips through the generic inverse, keys in the YAML order (the params files written)."""
    from thrust_estimator.core.shaft import Friction, Shaft
    from thrust_estimator.core.speed_aid_params import SpeedAidParams
    from thrust_estimator.core.validation import param_mapping

    friction = Friction(kf1=0.4, kf2=0.02, kf3=0.1, kf4=0.3, epsilon=2e-3)
    assert list(friction.to_mapping().items()) == [
        ("kf1", 0.4), ("kf2", 0.02), ("kf3", 0.1), ("kf4", 0.3), ("epsilon", 2e-3)
    ]  # fmt: skip
    shaft = Shaft(inertia=0.05, gear_ratio=2.0, friction=friction)
    assert shaft.to_mapping() == {"inertia": 0.05, "gear_ratio": 2.0, "friction": friction.to_mapping()}
    assert list(shaft.to_mapping()) == ["inertia", "gear_ratio", "friction"]
    aid = SpeedAidParams(enabled=True, sigma_wake=0.2)
    assert list(aid.to_mapping()) == [
        "enabled", "sigma_torque", "sigma_wake", "sigma_inflow", "inflow_learning_time", "torque_drift",
        "fall_time", "rise_time", "rise_noise", "fade_time", "speed_filter", "torque_noise_gain",
        "calibration_time", "inflow_calibration_time", "fault_torque", "loss_torque",
    ]  # fmt: skip
    for value in (friction, shaft, aid):
        assert type(value).from_mapping(value.to_mapping()) == value
        assert param_mapping(value) == value.to_mapping()
