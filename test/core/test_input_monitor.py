"""InputMonitor: rate against the expected one, losses in the stamps, two sources interleaved."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.estimator import COUNTER_KEYS, DROP_KEYS, EstimatorParams, ThrustEstimator
from thrust_estimator.core.health import ERROR, OK, WARN
from thrust_estimator.core.input_monitor import InputMonitor


def _stamps(rate_hz: float, n: int, seed: int, jitter: float = 0.1, t0: int = 10**9) -> np.ndarray:
    """Stamps [ns] of a source at ``rate_hz`` with a jitter of ``jitter`` periods (seeded)."""
    rng = np.random.default_rng(seed)
    period = 1e9 / rate_hz
    return (t0 + period * (np.arange(n) + rng.uniform(-jitter / 2, jitter / 2, n))).astype(np.int64)


def _run(mon: InputMonitor, stamps: np.ndarray, seconds: float, publishers: tuple[str, ...] = ()) -> object:
    mon.report(0.0, publishers)
    for t in stamps.tolist():
        mon.stamp(t)
    return mon.report(seconds, publishers)


def test_a_clean_jittered_stream_is_ok() -> None:
    mon = InputMonitor("shaft/state")
    mon.report(0.0)
    for t in _stamps(200.0, 40, 1)[:20].tolist():
        mon.stamp(t)
    mon.report(0.1)  # learns the period
    rep = _run(mon, _stamps(200.0, 400, 2, t0=2 * 10**9), 2.0)
    assert rep.level == OK, rep.message
    assert rep.values["input_expected_hz"] == pytest.approx(200.0, rel=0.06)
    assert rep.values["lost"] == 0


@pytest.mark.parametrize("seed", [3, 4, 5])
def test_losses_are_counted_from_the_stamps_and_warned(seed: int) -> None:
    """At 5 kHz about half the samples never arrive: each gap of k periods is k - 1 lost."""
    rng = np.random.default_rng(seed)
    stamps = _stamps(5000.0, 10_000, seed, jitter=0.05)
    kept = stamps[rng.uniform(size=stamps.size) < 0.5]
    kept = np.concatenate([stamps[:2], kept[kept > stamps[1]]])  # the first step is one period
    mon = InputMonitor("shaft/state")
    mon.report(0.0)
    for t in kept[:200].tolist():
        mon.stamp(t)
    mon.report(0.04)
    before = mon.lost
    rep = _run(mon, kept[200:], 2.0)
    missing = int(np.searchsorted(stamps, kept[-1]) - np.searchsorted(stamps, kept[199])) - (kept.size - 200)
    assert mon.lost - before == missing
    assert rep.level == WARN
    assert "samples lost" in rep.message
    assert rep.values["input_expected_hz"] == pytest.approx(5000.0, rel=0.05)


def test_an_input_slower_than_its_stamps_is_warned() -> None:
    """Under load: stamps 5 ms apart, 131 of them per second of the node's clock."""
    mon = InputMonitor("shaft/state")
    stamps = _stamps(200.0, 262, 6)
    rep = _run(mon, stamps[:20], 0.15)
    rep = _run(mon, stamps[20:151], 1.0)  # 131 arrivals in 1 s
    assert rep.level == WARN
    assert rep.message == "shaft/state at 131 Hz of 200 Hz expected (66 %)"
    assert rep.values["input_rate_ratio"] == pytest.approx(0.655, abs=0.02)


def test_an_expected_rate_given_replaces_the_learnt_one() -> None:
    mon = InputMonitor("shaft/state", expected_rate_hz=500.0)
    rep = _run(mon, _stamps(200.0, 200, 7), 1.0)
    assert rep.values["input_expected_hz"] == pytest.approx(500.0)
    assert rep.level == WARN  # 200 of 500 Hz; each 5 ms step is 2.5 periods: losses too
    assert mon.period_ns == 2_000_000


def test_two_interleaved_series_are_an_error_naming_the_publishers() -> None:
    a = _stamps(200.0, 200, 8)
    b = _stamps(200.0, 200, 9, t0=10**9 + 37_000_000)  # another drive's clock, 37 ms ahead
    merged = np.ravel(np.column_stack([a, b]))  # sample by sample
    mon = InputMonitor("shaft/state")
    rep = _run(mon, merged, 2.0, ("/port/drive", "/stbd/drive"))
    assert rep.level == ERROR
    assert "interleaved stamps from 2 publishers (/port/drive, /stbd/drive)" in rep.message
    assert rep.values["stamp_backsteps"] >= 190


def test_two_publishers_are_warned_unless_the_topic_is_shared() -> None:
    mon = InputMonitor("shaft/state")
    stamps = _stamps(200.0, 400, 10)
    _run(mon, stamps[:100], 0.5)
    mon.report(0.5, ("/a", "/b"))
    for t in stamps[100:300].tolist():
        mon.stamp(t)
    rep = mon.report(1.5, ("/a", "/b"))
    assert rep.level == WARN
    assert rep.message == "2 publishers on shaft/state: /a, /b"
    for t in stamps[300:].tolist():
        mon.stamp(t)
    assert mon.report(2.0, ("/a", "/b"), shared=True).level == OK


# -- the estimator's drop counters are exactly its DROP_KEYS -------------------------------------------
_SAMPLE = st.tuples(
    st.sampled_from(["step", "same", "back", "far_back", "gap", "nan", "spike_w", "spike_q"]),
    st.floats(min_value=-40.0, max_value=40.0),
)


@given(st.lists(_SAMPLE, min_size=1, max_size=60))
def test_an_update_returns_none_exactly_when_a_drop_key_counts(samples: list[tuple[str, float]]) -> None:
    from thrust_estimator import config

    params = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
    est = ThrustEstimator(params)
    assert set(DROP_KEYS) <= set(COUNTER_KEYS)
    t = 1.0
    for kind, w in samples:
        step = {"step": 0.005, "same": 0.0, "back": -0.002, "far_back": -5.0, "gap": 1.0}.get(kind, 0.005)
        t += step
        omega = {"nan": float("nan"), "spike_w": 1e6}.get(kind, w)
        torque = 1e9 if kind == "spike_q" else 2.0
        before = est.counters
        out = est.update(t, omega, torque)
        after = est.counters
        grew = {k for k in COUNTER_KEYS if after[k] > before[k]}
        dropped = grew & set(DROP_KEYS)
        if out is None:
            assert len(dropped) == 1, (kind, grew)
        else:
            assert not dropped, (kind, grew)
            assert "accepted" in grew
