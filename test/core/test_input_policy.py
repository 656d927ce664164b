"""The input policy shared by the estimator and the controller node, without rclpy."""

from __future__ import annotations

import math

import pytest

from thrust_estimator.core.input_policy import (
    DROPPED,
    RESTART_DT,
    RESTARTS,
    STAMP_KINDS,
    ControllerInput,
    StampPolicy,
)

MS = 1_000_000  # ns


def test_kinds_partition() -> None:
    assert DROPPED | RESTARTS | {"step"} == set(STAMP_KINDS)
    assert not DROPPED & RESTARTS


def test_stamp_policy_table() -> None:
    p = StampPolicy(max_gap=0.1, max_backstep=1.0)
    assert p.admit(10.0) == "first"
    assert math.isnan(p.dt)
    assert p.admit(10.01) == "step"
    assert p.dt == pytest.approx(0.01)
    assert p.admit(10.01) == "duplicate"
    assert p.last_stamp == 10.01
    assert p.admit(9.5) == "out_of_order"
    assert p.last_stamp == 10.01
    assert p.admit(10.02) == "step"
    assert p.admit(10.5) == "gap"
    assert p.last_stamp == 10.5
    assert p.admit(8.0) == "time_backwards"
    assert p.last_stamp == 8.0
    p.reset()
    assert p.last_stamp is None
    assert p.admit(3.0) == "first"


def test_stamp_policy_edges() -> None:
    p = StampPolicy(max_gap=0.1, max_backstep=1.0)
    p.admit(0.0)
    assert p.admit(0.1) == "step"  # exactly max_gap: still a step
    assert p.admit(-0.9) == "out_of_order"  # exactly max_backstep back: out of order
    assert p.admit(-0.9000001) == "time_backwards"


def test_stamp_policy_nanoseconds_without_backstep() -> None:
    p = StampPolicy(max_gap=0.2, max_backstep=0.0, scale=1e-9)
    assert p.admit(5 * MS) == "first"
    assert p.admit(10 * MS) == "step"
    assert p.dt == (5 * MS) * 1e-9
    assert p.admit(9 * MS) == "time_backwards"  # no out-of-order band: any step back restarts
    assert p.admit(300 * MS) == "gap"


def test_controller_input_repeat_restart_step() -> None:
    inp = ControllerInput(input_timeout=0.2, estimate_timeout=0.5, now_ns=0)
    assert inp.state(1000 * MS, 1 * MS, have_output=False) == ("restart", RESTART_DT)
    assert inp.state(1000 * MS, 2 * MS, have_output=True) == ("repeat", pytest.approx(math.nan, nan_ok=True))
    action, dt = inp.state(1005 * MS, 3 * MS, have_output=True)
    assert action == "step"
    assert dt == (5 * MS) * 1e-9
    assert inp.state(1004 * MS, 4 * MS, have_output=True) == ("restart", RESTART_DT)  # stamp went back
    assert inp.state(1300 * MS, 5 * MS, have_output=True) == ("restart", RESTART_DT)  # gap > input_timeout
    assert inp.last_stamp == 1300 * MS
    # a duplicate with no command to repeat restarts from it
    assert inp.state(1300 * MS, 6 * MS, have_output=False) == ("restart", RESTART_DT)


def test_controller_input_stale_once_then_restart() -> None:
    inp = ControllerInput(input_timeout=0.2, estimate_timeout=0.5, now_ns=0)
    assert not inp.check_stale(200 * MS)  # the start counts as an arrival
    assert inp.check_stale(201 * MS)
    assert inp.stale
    assert inp.check_stale(400 * MS)  # still stale
    assert inp.state(5000 * MS, 401 * MS, have_output=False)[0] == "restart"
    assert not inp.stale
    assert inp.state(5005 * MS, 402 * MS, have_output=True)[0] == "step"
    assert inp.check_stale(700 * MS)
    assert inp.last_stamp is None
    assert inp.state(5010 * MS, 701 * MS, have_output=False)[0] == "restart"


def test_controller_input_estimate_freshness_and_reconfigure() -> None:
    inp = ControllerInput(input_timeout=0.2, estimate_timeout=0.5, now_ns=0)
    assert inp.fresh_estimate(1000 * MS) is None
    inp.estimate(1000 * MS, 12.5)
    inp.estimate(1001 * MS, math.nan)  # ignored
    assert inp.fresh_estimate(1500 * MS) == 12.5
    assert inp.fresh_estimate(1501 * MS) is None
    assert inp.fresh_estimate(None) is None
    inp.configure(input_timeout=1.0, estimate_timeout=0.6)
    assert inp.fresh_estimate(1501 * MS) == 12.5
    inp.state(0, 0, have_output=False)
    assert inp.state(900 * MS, 1, have_output=True)[0] == "step"  # 0.9 s < the new input_timeout
    assert inp.arrived_since(0, 1000 * MS)
    assert not inp.arrived_since(0, 1001 * MS)
    assert not inp.arrived_since(None, 0)
