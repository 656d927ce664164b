"""Tests of thrust_estimator.core.shaft (M11–M13)."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.shaft import Friction, Shaft, identify_friction

# 001 Table II
TRUE = Friction(0.397, 9.28e-3, 6.61e-3, 8.94e-2, 1.0e-3)
J_M = 6.07e-3

Arr = npt.NDArray[np.float64]


def _simulated(seed: int, samples: int = 2000) -> tuple[Arr, Arr, Arr, Arr]:
    """Seeded multisine excitation over omega in [-80, 80] rad/s with exact omega_dot."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 60.0, samples)
    freqs = rng.uniform(0.05, 0.6, 4)
    phases = rng.uniform(0.0, 2 * math.pi, 4)
    amps = rng.uniform(0.5, 1.0, 4)
    raw = sum(a * np.sin(2 * math.pi * f * t + p) for a, f, p in zip(amps, freqs, phases, strict=True))
    draw = sum(
        a * 2 * math.pi * f * np.cos(2 * math.pi * f * t + p)
        for a, f, p in zip(amps, freqs, phases, strict=True)
    )
    k = 80.0 / np.max(np.abs(raw))
    omega, omega_dot = k * raw, k * draw
    q_p = 2.0e-4 * np.abs(omega) * omega  # a quadratic propeller load
    q_m = q_p + TRUE.torque(omega) + J_M * omega_dot
    return omega, omega_dot, q_m, q_p


def test_friction_m12_values() -> None:
    w = 10.0
    expected = 0.397 * (2 / math.pi) * math.atan(w / 1e-3) + 9.28e-3 * w + 6.61e-3 * math.atan(8.94e-2 * w)
    assert TRUE.torque(w) == pytest.approx(expected)
    assert TRUE.torque(0.0) == 0.0
    np.testing.assert_allclose(TRUE.torque(np.array([-w, w])), [-expected, expected])


def test_sector_bound_is_max_slope() -> None:
    f = Friction(0.2, 0.01, 0.05, 0.3, epsilon=0.5)
    w = np.linspace(-20, 20, 40001)
    nonlinear = f.torque(w) - f.kf2 * w
    slope = np.diff(nonlinear) / np.diff(w)
    assert f.sector_bound() == pytest.approx(2 * 0.2 / (math.pi * 0.5) + 0.05 * 0.3)
    assert slope.max() <= f.sector_bound() + 1e-9
    assert slope.max() == pytest.approx(f.sector_bound(), rel=1e-4)
    assert slope.min() >= 0.0


@given(st.floats(-200.0, 200.0, allow_nan=False))
def test_friction_odd_and_dissipative(w: float) -> None:
    q = TRUE.torque(w)
    assert q == pytest.approx(-TRUE.torque(-w))
    assert q * w >= 0.0


@pytest.mark.parametrize("name", ["kf1", "kf2", "kf3", "kf4", "epsilon"])
def test_friction_refuses_nonpositive(name: str) -> None:
    data = {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1e-3, name: -1.0}
    with pytest.raises(ParameterError) as err:
        Friction.from_mapping(data)
    assert str(err.value) == f"shaft.friction.{name} = -1.0: must be > 0"


def test_shaft_acceleration_m11() -> None:
    s = Shaft(J_M, 2.0, TRUE)
    acc = s.acceleration(20.0, 1.0, 0.5)
    assert acc == pytest.approx((2.0 * 1.0 - 0.5 - TRUE.torque(20.0)) / J_M)
    arr = s.acceleration(np.array([20.0, -20.0]), np.array([1.0, -1.0]), np.array([0.5, -0.5]))
    np.testing.assert_allclose(arr, [acc, -acc])


def test_shaft_from_mapping_and_errors() -> None:
    data = {
        "inertia": 6.07e-3,
        "gear_ratio": 1.0,
        "friction": {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1.0e-3},
    }
    s = Shaft.from_mapping(data)
    assert s == Shaft(J_M, 1.0, TRUE)
    assert Shaft.from_mapping(s.to_mapping()) == s
    with pytest.raises(ParameterError) as err:
        Shaft.from_mapping(dict(data, inertia=0.0))
    assert err.value.name == "shaft.inertia"
    with pytest.raises(ParameterError) as err:
        Shaft.from_mapping(dict(data, friction={"kf1": 1.0}))
    assert err.value.name == "shaft.friction.kf2"
    assert "required" in str(err.value)
    with pytest.raises(ParameterError) as err:
        Shaft.from_mapping(dict(data, gear_ratio="one"))
    assert err.value.name == "shaft.gear_ratio"


def test_identify_friction_recovers_parameters_exactly() -> None:
    fit = identify_friction(*_simulated(seed=1))
    f = fit.friction
    for name in ("kf1", "kf2", "kf3", "kf4"):
        assert getattr(f, name) == pytest.approx(getattr(TRUE, name), rel=0.01), name
    assert fit.inertia == pytest.approx(J_M, rel=0.01)
    assert fit.residual_rms < 1e-6
    assert fit.samples == 2000


def test_identify_friction_with_noise_stays_close() -> None:
    omega, omega_dot, q_m, q_p = _simulated(seed=2)
    rng = np.random.default_rng(3)
    q_m = q_m + rng.normal(0.0, 2e-3, q_m.shape)
    omega_dot = omega_dot + rng.normal(0.0, 0.05, omega_dot.shape)
    fit = identify_friction(omega, omega_dot, q_m, q_p)
    f = fit.friction
    assert f.kf1 == pytest.approx(TRUE.kf1, rel=0.02)
    assert fit.inertia == pytest.approx(J_M, rel=0.05)
    # the friction curve itself is what matters: within 1 % of its range
    w = np.linspace(-80, 80, 161)
    assert np.max(np.abs(f.torque(w) - TRUE.torque(w))) < 0.01 * float(TRUE.torque(80.0))
    assert 1e-3 < fit.residual_rms < 5e-3


def test_identify_friction_refuses_bad_input() -> None:
    omega, omega_dot, q_m, q_p = _simulated(seed=4, samples=100)
    with pytest.raises(InputError, match="omega_dot"):
        identify_friction(omega, omega_dot[:-1], q_m, q_p)
    with pytest.raises(InputError, match="samples"):
        identify_friction(omega[:5], omega_dot[:5], q_m[:5], q_p[:5])
    bad = q_p.copy()
    bad[7] = np.nan
    with pytest.raises(InputError, match=r"propeller_torque\[7\] = nan: must be finite"):
        identify_friction(omega, omega_dot, q_m, bad)
    with pytest.raises(InputError, match="omega"):
        identify_friction(np.zeros(20), np.zeros(20), np.zeros(20), np.zeros(20))
