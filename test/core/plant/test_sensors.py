"""The sensor model (core/plant/sensors.py): each effect does what its key says, seeded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.plant.sensors import ChannelParams, Sensor, SensorParams, measure_series

T = np.arange(20000) * 0.005
CLEAN = 40.0 + 5.0 * np.sin(0.5 * T)


def _read(p: ChannelParams, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    s = Sensor(p, seed)
    out = [s.read(float(t), float(v)) for t, v in zip(T, CLEAN, strict=True)]
    ok = np.array([v is not None for v in out])
    return np.array([math.nan if v is None else v for v in out]), ok


def test_the_default_channel_is_clean() -> None:
    got, ok = _read(ChannelParams())
    assert ok.all()
    assert np.array_equal(got, CLEAN)
    assert ChannelParams().clean


def test_noise_bias_and_relative_noise() -> None:
    got, _ = _read(ChannelParams(noise=0.2, bias=1.5))
    err = got - CLEAN
    assert np.mean(err) == pytest.approx(1.5, abs=0.01)
    assert np.std(err) == pytest.approx(0.2, rel=0.03)
    rel, _ = _read(ChannelParams(relative_noise=0.1))
    assert np.std((rel - CLEAN) / CLEAN) == pytest.approx(0.1, rel=0.03)


def test_drift_is_slow_and_of_its_size() -> None:
    got, _ = _read(ChannelParams(relative_drift=0.3, drift_time=5.0))
    err = (got - CLEAN) / CLEAN
    assert 0.1 < np.std(err) < 0.6  # 100 s = 20 correlation times: a loose check of the size
    assert np.std(np.diff(err)) < 0.1 * np.std(err)  # slow: small changes from sample to sample


def test_quantisation_latency_dropouts_and_stuck() -> None:
    q, _ = _read(ChannelParams(quantum=0.25))
    assert np.allclose(q / 0.25, np.round(q / 0.25))
    lat, _ = _read(ChannelParams(latency=0.1))
    assert lat[100:] == pytest.approx(np.interp(T[100:] - 0.1, T, CLEAN), abs=1e-9)
    _, ok = _read(ChannelParams(dropout=0.1))
    assert np.mean(~ok) == pytest.approx(0.1, abs=0.01)
    st, _ = _read(ChannelParams(stuck_rate=0.1, stuck_time=1.0))
    repeats = np.mean(np.diff(st) == 0.0)
    assert 0.03 < repeats < 0.2  # about rate x time = 10 % of the time frozen


def test_glitches_at_their_rate_in_bursts() -> None:
    got, _ = _read(ChannelParams(glitch_rate=0.5, glitch_size=4.0, glitch_burst=3))
    bad = np.abs(got - CLEAN) > 1.0
    assert 90 < bad.sum() < 250  # 100 s x 0.5/s = 50 episodes (Poisson) of 3 samples
    assert np.all(np.abs(got[bad] / CLEAN[bad] - 1.0) >= 2.0 - 1e-9)


def test_seeded_and_batch_form() -> None:
    p = SensorParams.from_mapping(
        {
            "shaft_speed": {"noise": 0.1, "dropout": 0.01},
            "motor_torque": {"relative_noise": 0.2},
            "stamp_jitter": 1e-4,
        }
    )
    a = measure_series(p, T, CLEAN, 0.1 * CLEAN, 0.02 * CLEAN, 7)
    b = measure_series(p, T, CLEAN, 0.1 * CLEAN, 0.02 * CLEAN, 7)
    assert np.array_equal(a.omega, b.omega)
    assert np.array_equal(a.stamp, b.stamp)
    assert np.all(np.diff(a.stamp) > 0.0)
    assert np.max(np.abs(a.stamp - T)) <= 1e-4
    assert 0.005 < np.mean(~a.shaft_ok) < 0.015
    with pytest.raises(ParameterError, match=r"sensors\.shaft_speed\.noise"):
        SensorParams.from_mapping({"shaft_speed": {"noise": -1.0}})
