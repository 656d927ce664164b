"""core/bollard.py: K_T0, K_Q0 from steady windows at J = 0, their spread, and series tables scaled."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thrust_estimator.core.bollard import BollardPoint, fit_direction, identify_bollard, scale_tables
from thrust_estimator.core.errors import InputError
from thrust_estimator.core.series import series_tables

D, RHO, KT0, KQ0 = 0.3, 1025.0, 0.38, 0.061


def _run(speeds: list[float], seed: int, noise: float) -> tuple[np.ndarray, ...]:
    """Steps of omega held 3 s each at 100 Hz, 0.3 s ramps; T, Q of M2-M3 at J = 0 plus seeded noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 3.0 * len(speeds), 0.01)
    knots_t = [0.0]
    knots_w = [speeds[0]]
    for i, w in enumerate(speeds):
        if i:
            knots_t.append(3.0 * i + 0.3)
            knots_w.append(w)
        knots_t.append(3.0 * (i + 1))
        knots_w.append(w)
    omega = np.interp(t, knots_t, knots_w)
    c = RHO * np.abs(omega) * omega / (4.0 * math.pi**2)
    thrust = KT0 * c * D**4 * (1.0 + noise * rng.standard_normal(t.size))
    torque = KQ0 * c * D**5 * (1.0 + noise * rng.standard_normal(t.size))
    return t, omega + 0.05 * rng.standard_normal(t.size), thrust, torque


def test_the_fit_recovers_k_t0_and_k_q0_with_their_spread() -> None:
    t, w, thrust, torque = _run([12.0, 24.0, 36.0, 48.0], seed=11, noise=0.01)
    points = identify_bollard(t, w, thrust, torque, diameter=D, water_density=RHO)
    assert len(points) == 4
    fit = fit_direction(points, D, RHO)
    assert fit.kt0 == pytest.approx(KT0, rel=2e-3)
    assert fit.kq0 == pytest.approx(KQ0, rel=2e-3)
    assert 0.0 < fit.kt0_std < 0.01 * KT0
    assert fit.omega_min == pytest.approx(12.0, abs=0.1)
    assert fit.omega_max == pytest.approx(48.0, abs=0.1)
    assert fit.thrust_rms > 0.0


def test_the_fit_is_least_squares_through_the_origin() -> None:
    """Against numpy's lstsq on the same points (windows of equal length)."""
    pts = [
        BollardPoint(0.0, 1.0, 100, w, 2.0 * w * abs(w) + 0.3, 0.1 * w * abs(w), 0.0, 0.0)
        for w in (5.0, 9.0, -7.0)
    ]
    fit = fit_direction(pts, 1.0, 4.0 * math.pi**2)
    x = np.array([[p.omega * abs(p.omega)] for p in pts])
    (k,), *_ = np.linalg.lstsq(x, np.array([p.thrust for p in pts]), rcond=None)
    assert fit.kt0 == pytest.approx(float(k), rel=1e-12)


def test_low_speeds_and_an_empty_direction() -> None:
    t, w, thrust, torque = _run([2.0, 30.0], seed=2, noise=0.0)
    points = identify_bollard(t, w, thrust, torque, diameter=D, water_density=RHO)
    assert [round(p.omega) for p in points] == [30]  # 2 rad/s is below 10 % of the largest speed
    with pytest.raises(InputError, match="no steady window"):
        fit_direction([], D, RHO)


def test_scale_tables_moves_the_level_and_keeps_the_shape() -> None:
    tables = series_tables("B4-70", 1.0, D, RHO)
    t, w, thrust, torque = _run([15.0, 30.0, 45.0], seed=4, noise=0.0)
    fit = fit_direction(identify_bollard(t, w, thrust, torque, diameter=D, water_density=RHO), D, RHO)
    scaled = scale_tables(tables, fit, None)
    assert scaled.forward.kt_at(0.0) == pytest.approx(fit.kt0, rel=1e-12)
    assert scaled.forward.kq_at(0.0) == pytest.approx(fit.kq0, rel=1e-12)
    ratio = scaled.forward.kt / tables.forward.kt
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)
    assert scaled.reverse == tables.reverse
