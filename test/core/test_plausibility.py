"""Rejection by the dynamics (core/plausibility.py and its use in ThrustEstimator.update)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrust_estimator import config
from thrust_estimator.bag.reader import read_messages
from thrust_estimator.core.estimator import EstimatorParams, ThrustEstimator
from thrust_estimator.core.plausibility import (
    RobustScale,
    ShaftSampleTest,
    SpeedResidualTest,
    extrapolated_speed,
)

ROOT = Path(__file__).resolve().parents[2]
PARAMS = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
OFF = dataclasses.replace(PARAMS, input=dataclasses.replace(PARAMS.input, spike_sigmas=math.inf))

Sample = tuple[float, float, float]


def _bag(name: str) -> tuple[list[Sample], dict[int, float]]:
    shaft: list[Sample] = []
    truth: dict[int, float] = {}
    for topic, stamp, msg in read_messages(ROOT / "bags" / name, ["shaft/state", "truth/thrust"]):
        if topic == "/shaft/state":
            shaft.append((stamp * 1e-9, float(msg.velocity[0]), float(msg.effort[0])))
        else:
            truth[stamp] = float(msg.wrench.force.x)
    return shaft, truth


WAVES, WAVES_TRUTH = _bag("waves_10s")


def _run(params: EstimatorParams, samples: list[Sample]) -> tuple[list[float | None], dict[str, int]]:
    est = ThrustEstimator(params)
    out: list[float | None] = []
    for s in samples:
        e = est.update(*s)
        out.append(None if e is None else e.thrust)
    return out, est.counters


def _truth(samples: list[Sample]) -> list[float]:
    return [WAVES_TRUTH[round(t * 1e9)] for t, _, _ in samples]


Glitch = Callable[[float, float], tuple[float, float]]
GLITCHES: dict[str, tuple[Glitch, str]] = {
    "omega x2": (lambda w, q: (2.0 * w, q), "spike_omega"),
    "omega x5": (lambda w, q: (5.0 * w, q), "spike_omega"),
    "omega zero": (lambda w, q: (0.0, q), "spike_omega"),
    "omega sign": (lambda w, q: (-w, q), "spike_omega"),
    "torque x9": (lambda w, q: (w, 9.0 * q), "spike_torque"),
}


def _altered(glitch: Glitch, at: float, count: int) -> list[Sample]:
    k = min(range(len(WAVES)), key=lambda i: abs(WAVES[i][0] - WAVES[0][0] - at))
    out = list(WAVES)
    for i in range(k, k + count):
        t, w, q = out[i]
        out[i] = (t, *glitch(w, q))
    return out


def test_the_unaltered_bag_is_the_same_with_the_test_on_and_off() -> None:
    on, c = _run(PARAMS, WAVES)
    off, _ = _run(OFF, WAVES)
    assert on == off  # bit-identical: the test never fires on the clean recording
    assert c["spike_omega"] == c["spike_torque"] == c["spike_restart"] == 0


def test_without_the_dynamic_test_one_altered_sample_gives_absurd_thrust() -> None:
    samples = _altered(GLITCHES["omega x5"][0], 5.0, 1)
    out, c = _run(OFF, samples)
    assert min(v for v in out if v is not None) < -400.0  # the true thrust is about 63 N
    assert c["spike_omega"] == 0


@pytest.mark.parametrize("count", [1, 3])
@pytest.mark.parametrize("name", list(GLITCHES))
def test_a_glitch_inside_the_limits_is_rejected_counted_and_harmless(name: str, count: int) -> None:
    glitch, key = GLITCHES[name]
    samples = _altered(glitch, 5.0, count)
    out, c = _run(PARAMS, samples)
    truth = _truth(samples)
    peak = max(abs(v) for v in truth)
    err = max(abs(v - tr) for v, tr in zip(out, truth, strict=True) if v is not None)
    assert err < 0.25 * peak
    assert c[key] == count
    assert c["spike_restart"] == 0
    others = {"spike_omega", "spike_torque"} - {key}
    assert all(c[k] == 0 for k in others)


def test_clean_noisy_samples_are_not_rejected() -> None:
    """Seeded noise of 0.3 rad/s on omega and 10 % on Q_m: at most 0.1 % of the samples rejected."""
    rng = np.random.default_rng(17)
    noisy = [(t, w + rng.normal(0.0, 0.3), q * (1.0 + rng.normal(0.0, 0.1))) for t, w, q in WAVES]
    out, c = _run(PARAMS, noisy)
    rejected = c["spike_omega"] + c["spike_torque"] + c["spike_restart"]
    assert rejected <= 0.001 * len(noisy)
    assert sum(v is None for v in out) == c["spike_omega"]


@pytest.mark.parametrize(
    ("first", "second", "noise"), [(3.6, -1.6, 0.1), (3.0, -1.0, 0.1), (5.0, -3.0, 0.0), (3.6, -1.6, 0.2)]
)
def test_a_torque_glitch_pair_of_opposite_signs_is_not_taken_for_a_step(
    first: float, second: float, noise: float
) -> None:
    """Two torque glitches in a row whose mean is close to the true torque (x first, x second): the
    shaft cannot tell the step hypothesis from the glitch over the second interval, so the held
    jump is a glitch, both are counted and T_hat stays close (seeded noise on omega and Q_m)."""
    rng = np.random.default_rng(17)
    base = [
        (t, w + rng.normal(0.0, 0.3 * (noise > 0)), q * (1.0 + rng.normal(0.0, noise))) for t, w, q in WAVES
    ]
    k = min(range(len(base)), key=lambda i: abs(base[i][0] - base[0][0] - 5.0))
    samples = list(base)
    for i, factor in ((k, first), (k + 1, second)):
        t, w, q = samples[i]
        samples[i] = (t, w, factor * q)
    out, c = _run(PARAMS, samples)
    truth = _truth(samples)
    peak = max(abs(v) for v in truth)
    err = max(
        abs(v - tr) for v, tr in zip(out[k - 5 : k + 40], truth[k - 5 : k + 40], strict=True) if v is not None
    )
    assert err < (0.12 if noise < 0.2 else 0.25) * peak
    assert c["spike_torque"] == 2
    assert c["spike_omega"] == c["spike_restart"] == 0


def test_the_torque_jump_is_judged_against_the_median_of_the_recent_torques() -> None:
    """(D3): a noisy reading accepted as noise does not move the reference of the next one; a
    second reading farther on the same side is a jump against the median, though not against it."""
    rng = np.random.default_rng(11)
    test = ShaftSampleTest(8.0, 1.0, 0.5, 0.02, PARAMS.shaft.gear_ratio, PARAMS.shaft.inertia)
    test.restart(40.0, 3.0)
    for _ in range(600):  # learn the scale of a torque signal with 0.1 N m of white noise
        q = 3.0 + float(rng.normal(0.0, 0.1))
        assert not test.torque_jump(q)
        test.accept(40.0, q, 0.005)
    thr = test.torque_threshold()
    noisy = 3.0 + 0.45 * thr
    assert not test.torque_jump(noisy)
    test.accept(40.0, noisy, 0.005)
    glitch = noisy + 0.9 * thr  # within the bound of the last reading, beyond it of the median
    assert abs(test.q_median - 3.0) < 0.1 * thr
    assert test.torque_jump(glitch)


def test_a_jump_after_a_noisy_reading_is_held_with_the_recent_median() -> None:
    """A reading 0.8 bounds off passes as noise; the jump after it is held with the median of the
    recent torques, not with that reading, and is counted (seeded noise: 0.3 rad/s, 10 % of Q_m)."""
    rng = np.random.default_rng(17)
    samples = [(t, w + rng.normal(0.0, 0.3), q * (1.0 + rng.normal(0.0, 0.1))) for t, w, q in WAVES]
    k = min(range(len(samples)), key=lambda i: abs(samples[i][0] - samples[0][0] - 5.0))
    est = ThrustEstimator(PARAMS)
    out: list[float | None] = []
    for i, (t, w, q) in enumerate(samples):
        if i in (k, k + 1):  # sized by the bound the test holds at that sample
            q = WAVES[i][2] + (0.8 if i == k else -1.5) * est._dyn.torque_threshold()
        e = est.update(t, w, q)
        out.append(None if e is None else e.thrust)
    c = est.counters
    assert c["spike_torque"] == 1
    assert c["spike_omega"] == c["spike_restart"] == 0
    truth = _truth(samples)
    peak = max(abs(v) for v in truth)
    window = zip(out[k - 5 : k + 40], truth[k - 5 : k + 40], strict=True)
    assert max(abs(v - tr) for v, tr in window if v is not None) < 0.22 * peak


def _shaft_with_torque_steps(rate: float = 200.0, duration: float = 3.0) -> list[Sample]:
    """M11 with Q_p = c omega |omega| (RK4, 20 sub-steps a sample), Q_m stepping 2 -> 5 -> 1 N m
    between samples; omega with seeded noise of 0.01 rad/s."""
    shaft = PARAMS.shaft
    c = 2.0 / 40.0**2
    rng = np.random.default_rng(3)

    def q_m(t: float) -> float:
        return 2.0 if t < 1.0023 else (5.0 if t < 2.0031 else 1.0)

    def f(t: float, w: float) -> float:
        return float(shaft.acceleration(w, q_m(t), c * w * abs(w)))

    w, t, dt = 40.0, 0.0, 1.0 / rate
    h = dt / 20
    out: list[Sample] = []
    for _ in range(int(duration * rate)):
        out.append((t, w + float(rng.normal(0.0, 0.01)), q_m(t)))
        for _ in range(20):
            k1 = f(t, w)
            k2 = f(t + h / 2, w + h / 2 * k1)
            k3 = f(t + h / 2, w + h / 2 * k2)
            k4 = f(t + h, w + h * k3)
            w += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            t += h
    return out


def test_a_real_step_of_the_drive_torque_is_accepted() -> None:
    samples = _shaft_with_torque_steps()
    on, c = _run(PARAMS, samples)
    off, _ = _run(OFF, samples)
    assert c["spike_omega"] == c["spike_torque"] == c["spike_restart"] == 0
    assert all(v is not None for v in on)
    steps = [i for i in range(1, len(samples)) if samples[i][2] != samples[i - 1][2]]
    assert len(steps) == 2
    # the sample of the step is held one sample; from the next one on the run is the unfiltered one
    for i, (a, b) in enumerate(zip(on, off, strict=True)):
        assert a is not None
        assert b is not None
        if i in steps:
            assert a == pytest.approx(b, abs=0.05 * max(abs(v) for v in off if v is not None))
        else:
            assert a == b


@pytest.mark.parametrize("rate", [200.0, 1000.0])
def test_a_real_step_on_a_noisy_torque_signal_is_taken_at_once(rate: float) -> None:
    """Torque steps with 10 % seeded noise on Q_m and 0.05 rad/s on omega, at 200 Hz and 1 kHz
    (where one interval's response to the step is within omega's bound): no sample is counted and
    T_hat never departs from the unfiltered estimator's by more than 5 % of the peak."""
    rng = np.random.default_rng(0)
    samples = [
        (t, w + float(rng.normal(0.0, 0.05)), q * (1.0 + float(rng.normal(0.0, 0.1))))
        for t, w, q in _shaft_with_torque_steps(rate)
    ]
    on, c = _run(PARAMS, samples)
    off, _ = _run(OFF, samples)
    assert c["spike_omega"] == c["spike_torque"] == c["spike_restart"] == 0
    peak = max(abs(v) for v in off if v is not None)
    assert (
        max(abs(a - b) for a, b in zip(on, off, strict=True) if a is not None and b is not None) < 0.05 * peak
    )


def test_a_torque_glitch_on_the_stepping_shaft_is_counted() -> None:
    samples = _shaft_with_torque_steps()
    t, w, q = samples[300]
    samples[300] = (t, w, 9.0 * q)
    on, c = _run(PARAMS, samples)
    off, _ = _run(OFF, _shaft_with_torque_steps())
    assert c["spike_torque"] == 1
    assert c["spike_omega"] == 0
    peak = max(abs(v) for v in off if v is not None)
    assert (
        max(abs(a - b) for a, b in zip(on, off, strict=True) if a is not None and b is not None) < 0.1 * peak
    )


def test_a_run_of_rejections_restarts_from_the_new_level() -> None:
    """An encoder that jumps for good is not rejected for ever: after spike_max_time the observer restarts."""
    samples = [(t, w + (30.0 if t > 5.0 else 0.0), q) for t, w, q in WAVES]
    out, c = _run(PARAMS, samples)
    assert c["spike_omega"] == round(PARAMS.input.spike_max_time / 0.005) - 1
    assert c["spike_restart"] == 1
    assert out[-1] is not None


@settings(max_examples=50, deadline=None)
@given(
    st.floats(-200.0, 200.0),
    st.floats(-20.0, 20.0),
    st.floats(-30.0, 30.0),
    st.floats(-30.0, 30.0),
    st.floats(1e-4, 0.05),
)
def test_the_prediction_is_m11_differenced(omega: float, qp: float, q0: float, q1: float, dt: float) -> None:
    """(D1): with the propeller and friction torques of the last interval, the extrapolation is
    omega + dt * Shaft.acceleration (M11) at the new motor torque."""
    shaft = PARAMS.shaft
    slope = float(shaft.acceleration(omega, q0, qp))
    got = extrapolated_speed(omega, slope, q0, q1, dt, shaft.gear_ratio, shaft.inertia)
    want = omega + dt * float(shaft.acceleration(omega, q1, qp))
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_the_robust_scale_learns_the_median_and_ignores_outliers() -> None:
    rng = np.random.default_rng(5)
    s = RobustScale(1.0)
    for x in rng.normal(0.0, 0.2, 5000):
        s.update(float(x))
    assert s.sigma == pytest.approx(0.2, rel=0.25)
    before = s.sigma
    for _ in range(3):
        s.update(1e6)
    assert s.sigma < 1.1 * before


def test_the_controller_form_rejects_a_jump_and_follows_a_ramp() -> None:
    test = SpeedResidualTest(8.0, 0.5, 0.02)
    for k in range(400):
        assert test.plausible(10.0 + 0.05 * k, 0.005)  # a ramp: the extrapolation explains it
    assert not test.plausible(50.0, 0.005)
    assert test.plausible(10.0 + 0.05 * 401, 0.01)
    off = SpeedResidualTest(math.inf, 0.5, 0.02)
    off.plausible(1.0, 0.005)
    assert off.plausible(1e6, 0.005)
