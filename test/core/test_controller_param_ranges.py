"""Any controller parameter set is either refused with a ParameterError or gives finite commands."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator import config
from thrust_estimator.core.controller import build_controller
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.errors import ParameterError

DEFAULTS: dict[str, Any] = config.load_default_params("shaft_speed_controller")


def _leaves(data: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out: list[tuple[str, ...]] = []
    for key, value in data.items():
        path = (*prefix, key)
        if isinstance(value, dict):
            out += _leaves(value, path)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append(path)
    return out


LEAVES = _leaves(DEFAULTS)
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 5e-324, 1e-300, -1e-300, 1e300, -1e300, 1e15]),
)


@st.composite
def _changed(draw: st.DrawFn) -> dict[str, Any]:
    data = copy.deepcopy(DEFAULTS)
    for path in draw(st.lists(st.sampled_from(LEAVES), min_size=1, max_size=3, unique=True)):
        target = data
        for key in path[:-1]:
            target = target[key]
        old = target[path[-1]]
        how = draw(st.integers(min_value=0, max_value=2))
        if how == 0:
            target[path[-1]] = draw(NUMBERS)
        elif how == 1:
            target[path[-1]] = old * draw(st.floats(min_value=0.3, max_value=3.0))
        else:
            target[path[-1]] = old * 10.0 ** draw(st.integers(min_value=-300, max_value=300))
    data["mode"] = draw(st.sampled_from(["pi", "nonlinear", "thrust_feedback"]))
    return data


@given(_changed(), st.integers(min_value=0, max_value=2**31))
def test_controller_parameters_are_refused_or_give_finite_commands(data: dict[str, Any], seed: int) -> None:
    try:
        cfg = ControllerConfig.from_mapping(data)
    except ParameterError:
        return
    ctl = build_controller(cfg)
    rng = np.random.default_rng(seed)
    for i in range(200):
        out = ctl.update(0.005, 50.0 * math.sin(i / 30.0), rng.uniform(-100.0, 100.0), 1.0, 40.0)
        assert math.isfinite(out.torque_command), (i, out)
