"""core.smoothing: the low-pass against a plain reference loop, its lag, restarts, the noise of T_hat."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.smoothing import (
    NOISE_WINDOW,
    LowPass,
    OutputFilter,
    OutputParams,
    clipped_mean_square,
    robust_rms,
)


def _reference(stamps_ns: list[int], xs: list[float], restarts: list[bool], tau: float) -> list[float]:
    """tau dy/dt = x - y with each x held over the interval before its stamp, solved sample by sample."""
    out: list[float] = []
    y = math.nan
    last: int | None = None
    for t, x, restart in zip(stamps_ns, xs, restarts, strict=True):
        if restart or last is None or t <= last:
            y = x
        else:
            dt = (t - last) / 1e9
            decay = math.exp(-dt / tau)
            y = decay * y + (1.0 - decay) * x
        last = t
        out.append(y)
    return out


@settings(max_examples=200, deadline=None)
@given(
    tau=st.floats(1e-3, 10.0),
    steps=st.lists(st.integers(-2_000_000, 50_000_000), min_size=1, max_size=60),
    xs=st.lists(st.floats(-1e4, 1e4), min_size=60, max_size=60),
    restarts=st.lists(st.booleans(), min_size=60, max_size=60),
)
def test_low_pass_equals_the_reference_loop_on_irregular_stamps(
    tau: float, steps: list[int], xs: list[float], restarts: list[bool]
) -> None:
    stamps = list(1_700_000_000_000_000_000 + np.cumsum(steps))  # jittered, repeated, backwards
    n = len(stamps)
    lp = LowPass(tau)
    got = [lp.update(int(t), x, r) for t, x, r in zip(stamps, xs[:n], restarts[:n], strict=True)]
    want = _reference([int(t) for t in stamps], xs[:n], restarts[:n], tau)
    assert got == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_lag_of_a_ramp_is_tau_less_half_a_step() -> None:
    tau, h_ns = 0.2, 1_000_000
    lp = LowPass(tau)
    rate = 3.0  # N/s
    n = 5000  # 5 s = 25 tau: the transient has gone
    y = 0.0
    for k in range(n):
        y = lp.update(k * h_ns, rate * k * h_ns / 1e9)
    lag = (rate * (n - 1) * h_ns / 1e9 - y) / rate
    h = h_ns / 1e9
    assert lag == pytest.approx(h / math.expm1(h / tau), rel=1e-6)
    assert lag == pytest.approx(tau - h / 2, abs=1e-6)


def test_output_filter_off_gives_no_smoothed_estimate_and_measures_the_noise() -> None:
    rng = np.random.default_rng(3)
    f = OutputFilter()
    assert not f.smoothing
    assert math.isnan(f.noise)
    stamp = 0
    for k in range(3 * NOISE_WINDOW):
        stamp += int(rng.integers(800_000, 1_200_000))  # about 1 kHz, jittered
        assert f.update(stamp, 20.0 + rng.normal(0.0, 2.0), 0.5, k == 0) is None
    # d = x - low-pass(x), x white of sigma 2: sigma_d = 2 sqrt(2 (1 - a) / (2 - a)), a ~ 0.01
    assert f.noise == pytest.approx(2.0, rel=0.1)
    assert f.diagnostics() == {"thrust_noise_n": f.noise, "smoothing_time_constant_s": 0.0}
    f.update(stamp + 1_000_000, 100.0, 0.0, True)  # a restart empties the noise window
    assert math.isnan(f.noise)


def test_output_filter_smooths_thrust_and_torque_and_restarts_with_the_observer() -> None:
    f = OutputFilter(OutputParams(smoothing_time_constant=0.05))
    assert f.update(0, 10.0, 1.0, True) == (10.0, 1.0)
    t, q = f.update(10_000_000, 20.0, 2.0, False) or (math.nan, math.nan)
    a = 1.0 - math.exp(-0.2)
    assert t == pytest.approx(10.0 + 10.0 * a)
    assert q == pytest.approx(1.0 + a)
    assert f.update(20_000_000, -5.0, 0.0, True) == (-5.0, 0.0)  # restart: the input itself
    assert f.update(20_000_000, 7.0, 3.0, False) == (7.0, 3.0)  # a stamp that does not advance
    f.reset()
    assert f.update(30_000_000, 1.0, 1.0, False) == (1.0, 1.0)


def test_reconfigure_switches_smoothing_on_and_off() -> None:
    f = OutputFilter()
    assert f.update(0, 1.0, 0.0, True) is None
    f.reconfigure(OutputParams(smoothing_time_constant=1.0))
    assert f.smoothing
    assert f.update(1_000_000, 2.0, 0.0, False) == (2.0, 0.0)  # starts from the next sample
    f.reconfigure(OutputParams(smoothing_time_constant=2.0))
    t, _q = f.update(2_000_000, 3.0, 0.0, False) or (math.nan, math.nan)
    assert t == pytest.approx(2.0 - math.expm1(-0.001 / 2.0) * 1.0)
    f.reconfigure(OutputParams())
    assert f.update(3_000_000, 3.0, 0.0, False) is None


def test_robust_rms_ignores_a_minority_of_outliers() -> None:
    rng = np.random.default_rng(11)
    v = list(rng.normal(0.0, 1.5, 2000))
    v[::20] = [500.0] * len(v[::20])  # 5 % wild
    assert robust_rms(v) == pytest.approx(1.5, rel=0.1)
    assert math.isnan(robust_rms([]))


@pytest.mark.parametrize(
    ("key", "value"),
    [("smoothing_time_constant", -0.1), ("noise_time_constant", 0.0), ("smoothing_time_constant", math.nan)],
)
def test_bad_settings_are_refused_by_name(key: str, value: float) -> None:
    with pytest.raises(ParameterError) as err:
        OutputParams.from_mapping({key: value})
    assert str(err.value).startswith(f"output.{key}")


def test_low_pass_refuses_a_non_positive_tau() -> None:
    with pytest.raises(ValueError, match="tau"):
        LowPass(0.0)


@settings(max_examples=200, deadline=None)
@given(ms=st.floats(0.0, 1e6), x2=st.floats(0.0, 1e8), a=st.floats(0.0, 1.0))
def test_the_clipped_mean_square_moves_by_its_weight_towards_the_clipped_sample(
    ms: float, x2: float, a: float
) -> None:
    out = clipped_mean_square(ms, x2, a)
    if ms > 0.0:
        target = min(x2, 9.0 * ms)  # a glitch counts as a 3-sigma sample
        assert out == pytest.approx(ms + a * (target - ms), rel=1e-12, abs=1e-300)
        assert min(ms, target) - 1e-9 * ms <= out <= max(ms, target) + 1e-9 * ms
    else:  # 0: the sample enters unclipped, with its weight, so the mean cannot stay 0 for good
        assert out == a * x2


def test_the_clipped_mean_square_starts_at_the_first_sample() -> None:
    assert clipped_mean_square(math.nan, 4.0, 0.01) == 4.0
    assert clipped_mean_square(1.0, 1000.0, 0.5) == 5.0  # clipped at 9, half way
