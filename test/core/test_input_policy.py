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
    # gap > input_timeout, not found stale (samples lost, the drive held the command): go on from it
    assert inp.state(1300 * MS, 5 * MS, have_output=True) == ("resume", RESTART_DT)
    assert inp.state(1600 * MS, 6 * MS, have_output=False) == ("restart", RESTART_DT)  # ... no command
    assert inp.last_stamp == 1600 * MS
    # a duplicate with no command to repeat restarts from it
    assert inp.state(1600 * MS, 7 * MS, have_output=False) == ("restart", RESTART_DT)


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


def test_a_late_timer_tick_defers_the_stale_verdict_to_the_next_tick() -> None:
    """tick: a check more than two timer periods after the last (the node starved, samples maybe
    queued) decides nothing; an on-time one judges; once stale, every tick says so."""
    inp = ControllerInput(input_timeout=0.2, estimate_timeout=0.5, now_ns=0)
    period = 50 * MS
    assert not inp.tick(50 * MS, period)
    assert not inp.tick(400 * MS, period)  # 350 ms late: silent 400 ms, yet no verdict
    assert inp.state(1000 * MS, 401 * MS, have_output=False)[0] == "restart"  # the queued sample
    assert not inp.tick(450 * MS, period)  # on time, 49 ms after that sample
    assert inp.tick(700 * MS, period + 200 * MS)  # on time for a slower timer: stale
    assert inp.stale
    assert inp.tick(2000 * MS, period)  # late, but already stale: still stale
    assert inp.state(1005 * MS, 2001 * MS, have_output=False)[0] == "restart"
    # a node late at every tick defers once, then judges: a silent input is still found stale
    assert not inp.tick(2300 * MS, period)
    assert inp.tick(2600 * MS, period)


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


def test_controller_input_refuses_and_counts_bad_setpoints() -> None:
    """A NaN and an absurd set-point (-1e12) are both refused and counted."""
    from thrust_estimator.core.input_policy import SETPOINT_COUNTER_KEYS

    inp = ControllerInput(0.2, 0.5, 0, max_thrust=1711.0)
    assert set(inp.counters) == set(SETPOINT_COUNTER_KEYS)
    assert inp.thrust_setpoint == 0.0
    assert inp.setpoint(40.0)
    for bad in (math.nan, math.inf, -math.inf, "x"):
        assert not inp.setpoint(bad)  # type: ignore[arg-type]
    for absurd in (-1.0e12, 1711.5):
        assert not inp.setpoint(absurd)
    assert inp.setpoint(-1711.0)
    assert inp.thrust_setpoint == -1711.0
    assert inp.counters == {"setpoint_accepted": 2, "setpoint_nonfinite": 4, "setpoint_out_of_range": 2}
    inp.configure(0.2, 0.5, max_thrust=100.0)
    assert not inp.setpoint(-1000.0)
    assert inp.thrust_setpoint == -1711.0  # the last accepted stays in force


def test_spike_filter_range_and_rate() -> None:
    from thrust_estimator.core.input_policy import SpikeFilter

    f = SpikeFilter(max_abs=100.0, max_rate=1000.0, noise=0.5)
    assert f.plausible(50.0, math.nan)
    assert not f.plausible(150.0, math.nan)
    f.accept(50.0)
    assert f.plausible(50.0 + 1000.0 * 0.01 + 1.0, 0.01)  # at the bound: rate dt + 2 noise
    assert not f.plausible(50.0 + 1000.0 * 0.01 + 1.01, 0.01)
    assert not f.plausible(-80.0, 0.01)
    assert f.plausible(-80.0, math.nan)  # a restart: the range only
    f.reset()
    assert math.isnan(f.last)
    assert f.plausible(99.0, 0.001)
    assert SpikeFilter().plausible(1e300, 1e-9)  # infinite bounds: off


def test_stamp_policy_peek_does_not_accept() -> None:
    p = StampPolicy(0.1, 1.0)
    assert p.peek(1.0) == ("first", pytest.approx(math.nan, nan_ok=True))
    assert p.admit(1.0) == "first"
    assert p.peek(1.01)[0] == "step"
    assert p.peek(1.01)[0] == "step"  # nothing accepted by peek
    assert p.peek(1.0) == ("duplicate", 0.0)
    assert p.admit(1.01) == "step"
    assert p.last_stamp == 1.01


def _gappy_stream(rate_hz: float, seconds: float, seed: int) -> list[int]:
    """Stamps [ns] of a ``rate_hz`` stream with +-2 % jitter, 30 % of the samples lost at random
    and bursts of up to 8 lost in a row (a loaded reader), seeded."""
    import random

    rng = random.Random(seed)
    period = 1e9 / rate_hz
    out: list[int] = []
    k, n = 0, round(seconds * rate_hz)
    while k < n:
        if rng.random() < 0.05:
            k += rng.randint(2, 8)  # a burst lost
            continue
        if rng.random() >= 0.3:
            out.append(round((k + rng.uniform(-0.02, 0.02)) * period))
        k += 1
    return out


@pytest.mark.parametrize("rate_hz", [10.0, 50.0, 200.0, 1000.0])
def test_silence_timeout_is_n_periods_and_at_least_the_floor(rate_hz: float) -> None:
    """max(input_timeout, N periods): lost samples shorter than that never read as silence, and the
    controller steps over them; a longer silence is stale at once (the period from the stamps)."""
    from thrust_estimator.core.input_monitor import InputMonitor

    timeout, periods = 0.2, 10.0
    expected = max(timeout, periods / rate_hz)
    inp = ControllerInput(timeout, 0.5, now_ns=0, timeout_periods=periods)
    assert inp.silence_timeout == timeout  # the period unknown: the floor alone
    monitor = InputMonitor("shaft/state")
    stamps = _gappy_stream(rate_hz, 60.0, seed=int(rate_hz))
    have = False
    gaps = 0
    report_at = 1_000_000_000
    for prev, stamp in zip([None, *stamps], stamps, strict=False):
        monitor.stamp(stamp)
        if stamp >= report_at:  # the node's diagnostics period: the monitor learns the period
            monitor.report(stamp * 1e-9)
            inp.period_ns = monitor.period_ns
            report_at += 1_000_000_000
        if prev is not None and inp.period_ns:
            silence = stamp - prev  # the reader took each sample as it was stamped
            stale = inp.check_stale(stamp - 1)  # just before the sample that ends the silence
            assert stale == (silence - 1 > inp.silence_timeout * 1e9), (silence, inp.silence_timeout)
            gaps += silence > 1.5e9 / rate_hz
        action, _dt = inp.state(stamp, stamp, have_output=have)
        if prev is not None and inp.period_ns and stamp - prev <= inp.silence_timeout * 1e9:
            assert action == "step", "a loss shorter than the silence timeout is stepped over"
        have = True
    assert gaps > 100, "the stream has many gaps"
    assert inp.silence_timeout == pytest.approx(expected, rel=0.03)
    silence_ns = round(inp.silence_timeout * 1e9)
    assert not inp.check_stale(stamps[-1] + silence_ns)
    assert inp.check_stale(stamps[-1] + silence_ns + MS), "a longer silence is stale"
    assert inp.state(stamps[-1] + silence_ns + 2 * MS, stamps[-1] + silence_ns + 2 * MS, True)[0] == "restart"


def test_silence_timeout_follows_reconfigure() -> None:
    inp = ControllerInput(0.2, 0.5, now_ns=0, timeout_periods=10.0)
    inp.period_ns = 100 * MS  # 10 Hz: ten periods are 1 s
    inp.state(1000 * MS, 0, have_output=False)
    assert not inp.check_stale(1000 * MS)
    assert inp.check_stale(1001 * MS)
    inp.configure(0.2, 0.5, timeout_periods=1.0)
    assert inp.silence_timeout == 0.2
    inp.configure(2.0, 0.5)
    assert inp.silence_timeout == 2.0


def test_the_sample_pipeline_counts_every_key_of_its_groups_once() -> None:
    """SAMPLE_DROP_KEYS, REINIT_KEYS, DIAGNOSED_KEYS are disjoint keys of the pipeline's counters;
    a negative stamp is counted and never reaches the estimator."""
    from thrust_estimator.config.factory import load_estimator_params
    from thrust_estimator.core.pipeline import DIAGNOSED_KEYS, REINIT_KEYS, SAMPLE_DROP_KEYS, SamplePipeline
    from thrust_estimator.core.speed_aid import build_estimator

    pipe = SamplePipeline(build_estimator(load_estimator_params(None)))
    groups = (*SAMPLE_DROP_KEYS, *REINIT_KEYS, *DIAGNOSED_KEYS)
    assert len(set(groups)) == len(groups)
    assert set(groups) <= set(pipe.counters)
    assert pipe.state(-1, 30.0, 1.0) is None
    assert pipe.state(1_000_000_000, 30.0, 1.0) is not None
    assert pipe.counters["negative_stamp"] == 1
    assert pipe.counters["accepted"] == 1
