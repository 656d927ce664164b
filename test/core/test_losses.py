"""Loss and disturbance models: each off by default, physically shaped, seeded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.losses import (
    FrictionDriftParams,
    LossParams,
    NoiseParams,
    OrnsteinUhlenbeck,
    VentilationParams,
    WakeScreenParams,
    WavesParams,
    spawn_streams,
    unsteady_weight,
)


def test_everything_is_off_by_default() -> None:
    losses = LossParams.from_mapping({})
    assert not any(
        getattr(losses, name).enabled
        for name in ("wake_screen", "waves", "ventilation", "unsteady_load", "friction_drift")
    )
    assert not NoiseParams.from_mapping(None).enabled
    assert losses.wake_screen.factor(1.0) == 1.0
    assert losses.ventilation.static_factor(0.0) == 1.0
    assert losses.friction_drift.scale(1e4) == 1.0
    assert losses.waves.state(3.0, 0.5) == (0.0, 0.5)


def test_wake_screen_factor_by_sign() -> None:
    ws = WakeScreenParams(enabled=True, wake_forward=0.3, wake_reverse=0.0)
    assert ws.factor(1.0) == pytest.approx(0.7)
    assert ws.factor(-1.0) == 1.0


def test_waves_orbital_velocity_decays_with_depth() -> None:
    w = WavesParams(enabled=True, amplitude=0.05, frequency=0.69)
    omega_w = 2.0 * math.pi * 0.69
    u_shallow, h = w.state(0.0, 0.2)
    u_deep, _ = w.state(0.0, 1.0)
    assert u_shallow == pytest.approx(0.05 * omega_w * math.exp(-w.wave_number * 0.2))
    assert h == pytest.approx(0.25)  # under a crest
    assert 0.0 < u_deep < u_shallow
    moving = WavesParams(enabled=True, amplitude=0.0, motion_amplitude=0.1, motion_frequency=0.25)
    assert moving.state(1.0, 0.5)[1] == pytest.approx(0.4)  # quarter period: propeller 0.1 m up


def test_ventilation_thrust_drops_more_than_torque_and_recovers_slower() -> None:
    v = VentilationParams(enabled=True, onset_ratio=1.5, full_ratio=0.5, max_loss=0.8, torque_exponent=0.8)
    assert v.static_factor(2.0) == 1.0
    assert v.static_factor(0.5) == pytest.approx(0.2)
    assert v.static_factor(1.0) < 1.0
    vent = v.static_factor(0.7)
    assert v.torque_factor(vent) > vent  # vent_Q = vent_T^m, m < 1

    def time_to_cover(start: float, ratio: float) -> float:
        b, t, dt = start, 0.0, 1e-4
        target = v.static_factor(ratio)
        while abs(b - target) > 0.1 * abs(start - target):
            b += dt * v.rate(b, ratio)[0]
            t += dt
        return t

    t_drop = time_to_cover(1.0, 0.5)  # surfacing
    t_recover = time_to_cover(0.2, 3.0)  # submerged again
    assert t_recover > 5.0 * t_drop


def test_unsteady_weight_only_in_quadrants_2_and_4() -> None:
    assert unsteady_weight(1.0, 1.0) == 0.0  # Q1
    assert unsteady_weight(-1.0, -1.0) == 0.0  # Q3
    assert unsteady_weight(1.0, -1.0) == pytest.approx(1.0)  # Q2, beta = 135 deg
    assert unsteady_weight(-1.0, 1.0) == pytest.approx(1.0)  # Q4, beta = -45 deg
    assert unsteady_weight(0.0, 0.0) == 0.0


def test_friction_drift() -> None:
    d = FrictionDriftParams(enabled=True, final_scale=0.8, time_constant=100.0)
    assert d.scale(0.0) == 1.0
    assert d.scale(100.0) == pytest.approx(1.0 - 0.2 * (1.0 - math.exp(-1.0)))
    assert d.scale(1e5) == pytest.approx(0.8)


def test_streams_reproducible_and_independent() -> None:
    a = [s() for s in spawn_streams(7, 3) for _ in range(5)]
    b = [s() for s in spawn_streams(7, 3) for _ in range(5)]
    c = [s() for s in spawn_streams(8, 3) for _ in range(5)]
    assert a == b
    assert a != c
    first, second, _ = spawn_streams(7, 3)
    assert [first() for _ in range(5)] != [second() for _ in range(5)]


def test_ornstein_uhlenbeck_statistics() -> None:
    (stream,) = spawn_streams(11, 1)
    ou = OrnsteinUhlenbeck(0.3, stream)
    x = np.array([ou.step(0.005) for _ in range(40000)])
    assert abs(x.mean()) < 0.15
    assert 0.8 < x.std() < 1.2
    lag = round(0.3 / 0.005)
    corr = np.corrcoef(x[:-lag], x[lag:])[0, 1]
    assert corr == pytest.approx(math.exp(-1.0), abs=0.1)


@pytest.mark.parametrize(
    ("data", "name"),
    [
        ({"ventilation": {"tau_drop": 1.0, "tau_recover": 0.5}}, "losses.ventilation.tau_recover"),
        ({"ventilation": {"onset_ratio": 0.2}}, "losses.ventilation.onset_ratio"),
        ({"ventilation": {"torque_exponent": 1.5}}, "losses.ventilation.torque_exponent"),
        ({"wake_screen": {"enabled": "yes"}}, "losses.wake_screen.enabled"),
        ({"waves": {"frequency": 0.0}}, "losses.waves.frequency"),
        ({"waves": {"height": 0.1}}, "losses.waves.height"),
        ({"hail": {}}, "losses.hail"),
    ],
)
def test_bad_loss_values_name_the_dotted_key(data: dict[str, object], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        LossParams.from_mapping(data)
    assert info.value.name == name


def test_bad_noise_and_seed() -> None:
    with pytest.raises(ParameterError) as info:
        NoiseParams.from_mapping({"omega_std": -0.1})
    assert info.value.name == "noise.omega_std"
    with pytest.raises(ParameterError):
        spawn_streams(-1, 1)
