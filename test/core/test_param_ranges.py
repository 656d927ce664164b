"""Any parameter set is either refused with a ParameterError or gives finite estimates.

The estimator's parameters are validated for what the math needs (physical ranges of density,
diameter, inertia, friction, gains and tables; tables with a non-zero K_T and K_Q), so that no
accepted set divides by zero or overflows later, and validation itself raises nothing but a
ParameterError.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator import config
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import EstimatorParams
from thrust_estimator.core.speed_aid import build_estimator
from thrust_estimator.core.validation import (
    DIAMETER_RANGE,
    INERTIA_RANGE,
    WATER_DENSITY_RANGE,
)

DEFAULTS: dict[str, Any] = config.load_default_params("thrust_estimator")


def _leaves(data: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out: list[tuple[str, ...]] = []
    for key, value in data.items():
        path = (*prefix, key)
        if isinstance(value, dict):
            out += _leaves(value, path)
        elif isinstance(value, (int, float, list)) and not isinstance(value, bool):
            out.append(path)
    return out


LEAVES = _leaves(DEFAULTS)
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, -1e-300, 1e300, -1e300, 1e-7, 1e7, 1e15]),
    st.integers(min_value=-(10**20), max_value=10**20),
)

MILD = st.floats(min_value=0.3, max_value=3.0)
ACCEPTED: list[int] = []


def _set(data: dict[str, Any], path: tuple[str, ...], value: Any) -> None:
    for key in path[:-1]:
        data = data[key]
    data[path[-1]] = value


def _get(data: dict[str, Any], path: tuple[str, ...]) -> Any:
    for key in path:
        data = data[key]
    return data


@st.composite
def _changed(draw: st.DrawFn) -> dict[str, Any]:
    data = copy.deepcopy(DEFAULTS)
    for path in draw(st.lists(st.sampled_from(LEAVES), min_size=1, max_size=3, unique=True)):
        old = _get(data, path)
        if isinstance(old, list):
            how = draw(st.sampled_from(["zeros", "mild", "scale", "one"]))
            if how == "zeros":
                new: Any = [0.0] * len(old)
            elif how == "mild":
                new = [v * draw(MILD) for v in old]
            elif how == "scale":
                factor = 10.0 ** draw(st.integers(min_value=-300, max_value=300))
                new = [v * factor for v in old]
            else:
                new = list(old)
                new[draw(st.integers(min_value=0, max_value=len(old) - 1))] = draw(NUMBERS)
        elif (how := draw(st.integers(min_value=0, max_value=2))) == 0:
            new = draw(NUMBERS)
        elif how == 1:
            new = old * draw(MILD)  # a plausible change: mostly accepted
        else:
            new = old * 10.0 ** draw(st.integers(min_value=-300, max_value=300))
        _set(data, path, new)
    if draw(st.booleans()):
        data["speed_aid"]["enabled"] = True
    return data


def _finite_run(params: EstimatorParams, seed: int) -> None:
    """Feed jittered, noisy samples through zero speed and both directions, with a gap and a step back."""
    rng = np.random.default_rng(seed)
    est = build_estimator(params)
    w_max = min(params.input.max_speed, 300.0)
    t = 0.0
    for i in range(300):
        t += 0.005 * (1.0 + 0.2 * rng.uniform(-1.0, 1.0))
        if i == 150:
            t += 1.0  # a gap
        if i == 200:
            t -= 0.002  # out of order
        omega = w_max * math.sin(i / 40.0) + rng.normal(0.0, 0.5)
        torque = rng.uniform(-1.0, 1.0) * min(params.input.max_motor_torque, 50.0)
        est.update_velocity(t, 2.0 * math.sin(i / 60.0))
        out = est.update(t, omega, torque)
        if out is None:
            continue
        for name in ("thrust", "torque", "omega_hat", "u_a_hat", "thrust_static", "residual"):
            value = getattr(out, name)
            assert math.isfinite(value), (name, value, i)
        assert math.isfinite(out.thrust_ct) or math.isnan(out.thrust_ct)


@given(_changed(), st.integers(min_value=0, max_value=2**31))
def test_parameters_are_refused_or_give_finite_estimates(data: dict[str, Any], seed: int) -> None:
    try:
        params = EstimatorParams.from_mapping(data)
    except ParameterError as err:
        refused = err
    else:
        refused = None
    if refused is not None:
        assert refused.name  # one line naming the key and the rule
        assert refused.rule
        return
    ACCEPTED.append(seed)
    _finite_run(params, seed)


def test_the_shipped_parameters_give_finite_estimates() -> None:
    _finite_run(EstimatorParams.from_mapping(DEFAULTS), 0)


def test_the_random_sets_were_not_all_refused() -> None:
    """The property above is not vacuous: some of its parameter sets were accepted and run."""
    test_parameters_are_refused_or_give_finite_estimates()
    assert len(ACCEPTED) >= 5


@pytest.mark.parametrize(
    ("path", "value", "rule"),
    [
        (("shaft", "inertia"), 1e-300, f"in [{INERTIA_RANGE[0]:g}, {INERTIA_RANGE[1]:g}]"),
        (("propeller", "water_density"), 1e300, "in [{:g}, {:g}]".format(*WATER_DENSITY_RANGE)),
        (("propeller", "diameter"), 1e10, f"in [{DIAMETER_RANGE[0]:g}, {DIAMETER_RANGE[1]:g}]"),
        (("propeller", "forward", "kq"), "zeros", "must not be all 0"),
        (("input", "max_gap"), 1e6, "must be <= 10000 observer.max_substep = 50"),  # 1e8 sub-steps
        (("propeller", "reverse", "kt"), "zeros", "must not be all 0"),
        (("propeller", "forward", "kt"), "huge", "[52] = 1e+300: must be in [-1e+07, 1e+07]"),
    ],
)
def test_absurd_values_are_refused_with_the_rule(path: tuple[str, ...], value: Any, rule: str) -> None:
    data = copy.deepcopy(DEFAULTS)
    data.setdefault("input", {})
    old = _get(data, path) if isinstance(value, str) else None
    if value == "zeros":
        value = [0.0] * len(old)
    elif value == "huge":
        value = [*old[:-1], 1e300]
    _set(data, path, value)
    with pytest.raises(ParameterError) as info:
        EstimatorParams.from_mapping(data)
    assert info.value.name.startswith(".".join(path))
    assert rule in str(info.value)


def test_shipped_sea_and_fresh_water_are_inside_the_density_range() -> None:
    low, high = WATER_DENSITY_RANGE
    for rho in (800.0, 998.0, 1025.0, 1260.0):  # oil, fresh and sea water, glycerine
        assert low <= rho <= high
