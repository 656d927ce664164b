"""Tests of thrust_estimator.core.identification: M13 friction fit, derivative, steady windows, open water."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import pytest
import yaml

from thrust_estimator import config
from thrust_estimator.core.errors import InputError
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.identification import (
    identify_friction,
    identify_open_water,
    savgol_derivative,
    steady_windows,
)
from thrust_estimator.core.shaft import Friction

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


def _b4_70() -> FourQuadrantPropeller:
    data = yaml.safe_load((config.config_dir() / "propellers" / "b4_70.yaml").read_text())
    return FourQuadrantPropeller.from_mapping(data)


def test_savgol_derivative_of_a_sine() -> None:
    rng = np.random.default_rng(3)
    dt = 1e-3
    t = np.arange(0.0, 2.0, dt)
    x = np.sin(2 * np.pi * t) + rng.normal(0.0, 1e-4, t.size)
    smooth, dx, valid = savgol_derivative(x, dt, 51)
    assert not valid[:25].any()
    assert not valid[-25:].any()
    assert valid[25:-25].all()
    assert np.max(np.abs(dx[valid] - 2 * np.pi * np.cos(2 * np.pi * t[valid]))) < 0.05
    assert np.max(np.abs(smooth[valid] - np.sin(2 * np.pi * t[valid]))) < 2e-3


def test_steady_windows_finds_the_plateaus() -> None:
    t = np.arange(0.0, 9.0, 0.01)
    x = np.piecewise(t, [t < 3, (t >= 3) & (t < 4), t >= 4], [1.0, lambda s: 1.0 + (s - 3.0), 2.0])
    ranges = steady_windows(t, [(x, 1e-3)], window_s=0.2, min_duration_s=1.0)
    assert len(ranges) == 2
    (a0, a1), (b0, b1) = ranges
    assert t[a0] == pytest.approx(0.1, abs=0.02)
    assert t[a1 - 1] == pytest.approx(2.9, abs=0.02)
    assert t[b0] == pytest.approx(4.1, abs=0.02)
    assert t[b1 - 1] == pytest.approx(8.9, abs=0.02)


def test_identify_open_water_recovers_kq_of_a_four_quadrant_propeller() -> None:
    """Steps of (omega, u_a) through M7-M8 with noise: K_Q within 2 % at the identified J (M10)."""
    prop = _b4_70()
    rng = np.random.default_rng(11)
    dt = 0.005
    levels = [(w, u) for w in (30.0, 45.0, -35.0) for u in (0.0, 0.3, 0.6, 0.9)]
    t_list, w_list, u_list = [], [], []
    for k, (w, u) in enumerate(levels):
        seg_t = k * 3.0 + np.arange(0.0, 3.0, dt)
        ramp = np.clip((seg_t - k * 3.0) / 0.5, 0.0, 1.0)  # 0.5 s transition from the previous level
        w0, u0 = levels[k - 1] if k else (w, u)
        t_list.append(seg_t)
        w_list.append(w0 + (w - w0) * ramp)
        u_list.append(u0 + (u - u0) * ramp)
    t, omega, u_a = np.concatenate(t_list), np.concatenate(w_list), np.concatenate(u_list)
    thrust, torque = prop.thrust_torque(u_a, omega)
    thrust = thrust + rng.normal(0.0, 0.5, t.size)
    torque = torque + rng.normal(0.0, 0.01, t.size)
    # measured speeds are noisy too (0.1 rad/s, 0.01 m/s): the steadiness test must see through it
    omega_meas = omega + rng.normal(0.0, 0.1, t.size)
    u_meas = u_a + rng.normal(0.0, 0.01, t.size)
    res = identify_open_water(
        t, omega_meas, u_meas, thrust, torque, diameter=prop.diameter, water_density=prop.water_density
    )
    assert len(res.points) == len(levels)
    assert res.forward is not None
    assert res.reverse is not None
    assert res.forward[0].size == 6
    assert res.reverse[0].size == 4
    for table, reverse in ((res.forward, False), (res.reverse, True)):
        j, kt, kq = table
        assert np.all(np.diff(j) > 0)
        kt_ref, kq_ref = prop.kt_kq(j, reverse=reverse)
        np.testing.assert_allclose(kq, kq_ref, rtol=0.02)
        np.testing.assert_allclose(kt, kt_ref, rtol=0.02, atol=0.005)


def test_identify_open_water_merges_repeated_j() -> None:
    prop = _b4_70()
    t = np.arange(0.0, 8.0, 0.01)
    omega = np.where(t < 4.0, 40.0, 20.0)
    u_a = np.where(t < 4.0, 0.8, 0.4)  # same J twice
    thrust, torque = prop.thrust_torque(u_a, omega)
    res = identify_open_water(t, omega, u_a, thrust, torque, diameter=0.25, water_density=1000.0)
    assert len(res.points) == 2
    assert res.forward is None  # one J only: no table
    assert res.reverse is None
