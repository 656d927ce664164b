"""core.surge: the wake selection of M5 and the freshness of the measured surge speed."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.axial_flow import VehicleModel
from thrust_estimator.core.surge import SurgeSpeed, wake_advance_speed
from thrust_estimator.core.vessel import InflowParams, advance_speed

_U = st.floats(-20.0, 20.0, allow_nan=False)
_W = st.floats(0.0, 0.9)


def test_wake_by_the_sign_of_u() -> None:
    assert wake_advance_speed(2.0, 0.25, 0.5) == 1.5
    assert wake_advance_speed(-2.0, 0.25, 0.5) == -1.0
    assert wake_advance_speed(0.0, 0.25, 0.5) == 0.0


@given(u=_U, w_f=_W, w_r=_W)
def test_the_plant_and_the_controller_select_the_same_wake(u: float, w_f: float, w_r: float) -> None:
    """The plant's M5 with a constant wake and the controller's vehicle model give the same u_a."""
    ref = wake_advance_speed(u, w_f, w_r)
    assert advance_speed(InflowParams(wake_forward=w_f, wake_reverse=w_r), u) == ref
    vehicle = VehicleModel(100.0, -10.0, -20.0, -30.0, wake_fraction=w_f, wake_fraction_reverse=w_r)
    assert vehicle.advance_speed(u) == ref


def test_fresh_within_max_age_either_side() -> None:
    s = SurgeSpeed()
    assert not s.fresh(0.0, math.inf)  # nothing yet
    s.set(10.0, 1.5)
    assert s.speed == 1.5
    assert s.fresh(10.5, 0.5)
    assert s.fresh(9.5, 0.5)
    assert not s.fresh(10.51, 0.5)
    assert not s.fresh(9.49, 0.5)


def test_forget_time_keeps_the_speed_but_it_is_not_fresh() -> None:
    s = SurgeSpeed()
    s.set(1_000_000_000, -0.5)  # an integer-nanosecond arrival works the same
    assert s.fresh(1_500_000_000, 0.5e9)
    s.forget_time()
    assert s.speed == -0.5
    assert not s.fresh(1_000_000_000, math.inf)
    s.set(2.0, 1.0)
    s.reset()
    assert math.isnan(s.speed)
    assert not s.fresh(2.0, 1.0)
