"""Tests of thrust_estimator.core.four_quadrant (M6–M10)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.four_quadrant import (
    GRAM_COND_LIMIT,
    FourQuadrantPropeller,
    advance_angle,
    fit_fourier,
    least_squares,
    least_squares_reference,
)
from thrust_estimator.core.propeller import advance_ratio

B4_70_FILE = Path(__file__).resolve().parents[2] / "config" / "propellers" / "b4_70.yaml"
# published figures, with their sources in its README.md
REFERENCE = Path(__file__).resolve().parents[1] / "data" / "reference"


@pytest.fixture(scope="module")
def b4_70() -> FourQuadrantPropeller:
    with B4_70_FILE.open(encoding="utf-8") as fh:
        return FourQuadrantPropeller.from_mapping(yaml.safe_load(fh))


def _load() -> FourQuadrantPropeller:
    with B4_70_FILE.open(encoding="utf-8") as fh:
        return FourQuadrantPropeller.from_mapping(yaml.safe_load(fh))


def test_advance_angle_quadrants() -> None:
    d = 0.25
    assert advance_angle(0.0, 10.0, d) == 0.0
    assert advance_angle(1.0, 0.0, d) == pytest.approx(math.pi / 2)
    assert advance_angle(0.0, -10.0, d) == pytest.approx(math.pi)
    assert advance_angle(-0.0, -10.0, d) == pytest.approx(math.pi)  # (-pi, pi]
    assert advance_angle(-1.0, 0.0, d) == pytest.approx(-math.pi / 2)
    assert advance_angle(0.0, 0.0, d) == 0.0
    assert advance_angle(0.35 * d * 10.0, 10.0, d) == pytest.approx(math.pi / 4)
    b = advance_angle(np.array([1.0, 1.0, -1.0, -1.0]), np.array([10.0, -10.0, -10.0, 10.0]), d)
    assert 0 < b[0] < math.pi / 2
    assert math.pi / 2 < b[1] <= math.pi
    assert -math.pi < b[2] < -math.pi / 2
    assert -math.pi / 2 < b[3] < 0


def test_published_check_values(b4_70: FourQuadrantPropeller) -> None:
    checks = np.genfromtxt(
        REFERENCE / "four_quadrant_b4_70_check_values.tsv", names=True, dtype=None, encoding="utf-8"
    )
    assert len(checks) == 8
    for quantity, argument, reverse, value, tol in checks:
        kt, kq = b4_70.kt_kq(float(argument), reverse=bool(reverse))
        got = {"C_T": b4_70.ct(float(argument)), "K_T": kt, "K_Q": kq}[str(quantity)]
        assert got == pytest.approx(value, abs=tol), (quantity, argument, reverse)
    assert b4_70.harmonics == 20


@pytest.mark.parametrize(
    ("u_a", "omega"), [(0.5, 60.0), (-0.3, 40.0), (0.4, -50.0), (-0.6, -30.0), (0.0, -70.0)]
)
def test_m10_consistent_with_thrust_torque(b4_70: FourQuadrantPropeller, u_a: float, omega: float) -> None:
    d, rho = b4_70.diameter, b4_70.water_density
    t, q = b4_70.thrust_torque(u_a, omega)
    j = advance_ratio(u_a, omega, d)
    kt_from_t = t * 4 * math.pi**2 / (rho * abs(omega) * omega * d**4)  # M2
    kq_from_q = q * 4 * math.pi**2 / (rho * abs(omega) * omega * d**5)  # M3
    kt, kq = b4_70.kt_kq(j, reverse=omega < 0)
    assert kt_from_t == pytest.approx(kt, rel=1e-10)
    assert kq_from_q == pytest.approx(kq, rel=1e-10)


def test_sign_properties(b4_70: FourQuadrantPropeller) -> None:
    # bollard pull, forward: positive thrust and load torque
    t, q = b4_70.thrust_torque(0.0, 60.0)
    assert t > 0.0
    assert q > 0.0
    # bollard, reverse: negative thrust, negative torque (load opposes the shaft)
    t, q = b4_70.thrust_torque(0.0, -60.0)
    assert t < 0.0
    assert q < 0.0
    # locked shaft in forward flow: drag (negative thrust)
    t, _ = b4_70.thrust_torque(1.0, 0.0)
    assert t < 0.0
    # at forward J = 0.5 thrust is still positive, but smaller than at the bollard
    omega = 60.0
    u = 0.5 * omega * b4_70.diameter / (2 * math.pi)
    assert 0.0 < b4_70.thrust_torque(u, omega)[0] < b4_70.thrust_torque(0.0, omega)[0]


def test_origin_is_zero_and_vectorised(b4_70: FourQuadrantPropeller) -> None:
    assert b4_70.thrust_torque(0.0, 0.0) == (0.0, 0.0)
    ua = np.array([[0.0, 1.0], [-1.0, 0.5]])
    w = np.array([[0.0, 20.0], [-20.0, -5.0]])
    t, q = b4_70.thrust_torque(ua, w)
    assert t.shape == (2, 2)
    for i in range(2):
        for k in range(2):
            ts, qs = b4_70.thrust_torque(float(ua[i, k]), float(w[i, k]))
            assert t[i, k] == pytest.approx(ts)
            assert q[i, k] == pytest.approx(qs)


@given(st.floats(-3.0, 3.0, allow_nan=False), st.floats(-100.0, 100.0, allow_nan=False))
def test_finite_everywhere(u_a: float, omega: float) -> None:
    p = _load()
    t, q = p.thrust_torque(u_a, omega)
    assert math.isfinite(t)
    assert math.isfinite(q)
    # |C_T| of this propeller is below 2: bound the thrust by M8
    vr2 = u_a**2 + (0.35 * p.diameter * omega) ** 2
    assert abs(t) <= 2.0 * 0.5 * p.water_density * vr2 * math.pi * p.diameter**2 / 4 + 1e-12


@given(
    st.floats(-2.0, 2.0, allow_nan=False),
    st.floats(-50.0, 50.0, allow_nan=False),
    st.floats(-1e-6, 1e-6, allow_nan=False),
    st.floats(-1e-6, 1e-6, allow_nan=False),
)
def test_continuous_through_zero_speed_and_zero_flow(u_a: float, omega: float, du: float, dw: float) -> None:
    """A tiny step in (u_a, omega) gives a tiny change in T and Q, also across omega = 0 and u_a = 0."""
    p = _load()
    # points on the axes and their perturbations
    for ua0, w0 in ((u_a, 0.0), (0.0, omega), (0.0, 0.0)):
        t0, q0 = p.thrust_torque(ua0, w0)
        t1, q1 = p.thrust_torque(ua0 + du, w0 + dw)
        scale = 1.0 + abs(ua0) + abs(w0)
        assert abs(t1 - t0) <= 1e-3 * scale
        assert abs(q1 - q0) <= 1e-3 * scale


def test_fit_fourier_round_trip() -> None:
    rng = np.random.default_rng(7)
    a_true = rng.normal(0.0, 0.1, 6)
    b_true = np.concatenate(([0.0], rng.normal(0.0, 0.1, 5)))
    beta = np.linspace(-math.pi, math.pi, 200, endpoint=False)
    k = np.arange(6)
    values = np.cos(np.outer(beta, k)) @ a_true + np.sin(np.outer(beta, k)) @ b_true
    a, b = fit_fourier(beta, values, 5)
    np.testing.assert_allclose(a, a_true, atol=1e-12)
    np.testing.assert_allclose(b, b_true, atol=1e-12)
    assert b[0] == 0.0


def test_fit_fourier_recovers_b4_70(b4_70: FourQuadrantPropeller) -> None:
    beta = np.random.default_rng(11).uniform(-math.pi, math.pi, 300)
    a, b = fit_fourier(beta, b4_70.ct(beta), 20)
    np.testing.assert_allclose(a, b4_70.a_t, atol=1e-10)
    np.testing.assert_allclose(b[1:], b4_70.b_t[1:], atol=1e-10)


def test_fit_fourier_refuses_bad_input() -> None:
    beta = np.linspace(0.0, 3.0, 10)
    with pytest.raises(InputError, match="values"):
        fit_fourier(beta, beta[:-1], 2)
    with pytest.raises(InputError, match="need at least 11"):
        fit_fourier(beta, beta, 5)
    bad = beta.copy()
    bad[3] = np.inf
    with pytest.raises(InputError, match=r"values\[3\] = inf"):
        fit_fourier(beta, bad, 2)
    with pytest.raises(ParameterError, match="harmonics"):
        fit_fourier(beta, beta, -1)


def test_to_open_water_matches_kt_kq(b4_70: FourQuadrantPropeller) -> None:
    jf = np.linspace(-1.5, 1.1, 27)
    jr = np.linspace(-1.5, 0.9, 25)
    ow = b4_70.to_open_water(jf, jr)
    np.testing.assert_allclose(ow.forward.kt, b4_70.kt_kq(jf, reverse=False)[0])
    np.testing.assert_allclose(ow.reverse.kq, b4_70.kt_kq(jr, reverse=True)[1])
    # at a table node, the open-water model gives the same thrust as the four-quadrant one
    omega = -40.0
    u = float(jr[5]) * omega * b4_70.diameter / (2 * math.pi)
    assert ow.thrust_torque(u, omega)[0] == pytest.approx(b4_70.thrust_torque(u, omega)[0], rel=1e-9)
    with pytest.raises(ParameterError) as err:
        b4_70.to_open_water(jf[::-1], jr)
    assert err.value.name == "forward.j[1]"


def test_from_mapping_errors(b4_70: FourQuadrantPropeller) -> None:
    good = b4_70.to_mapping()
    with pytest.raises(ParameterError) as err:
        FourQuadrantPropeller.from_mapping(dict(good, diameter=-0.25))
    assert str(err.value) == "propeller.diameter = -0.25: must be in [0.01, 20]"
    fq = dict(good["four_quadrant"])
    fq["b_q"] = fq["b_q"][:-1]
    with pytest.raises(ParameterError) as err:
        FourQuadrantPropeller.from_mapping(dict(good, four_quadrant=fq))
    assert err.value.name == "propeller.four_quadrant.b_q"
    fq = dict(good["four_quadrant"])
    fq["a_t"] = [*fq["a_t"][:4], float("nan"), *fq["a_t"][5:]]
    with pytest.raises(ParameterError) as err:
        FourQuadrantPropeller.from_mapping(dict(good, four_quadrant=fq))
    assert err.value.name == "propeller.four_quadrant.a_t[4]"
    with pytest.raises(ParameterError) as err:
        FourQuadrantPropeller.from_mapping({"diameter": 0.25, "water_density": 1000.0})
    assert err.value.name == "propeller.four_quadrant"
    assert FourQuadrantPropeller.from_mapping(good) == b4_70


# -- the least-squares solve: the semi-normal equations against the SVD ---------------------------------
def _design(beta: np.ndarray, n: int) -> np.ndarray:
    kb = np.multiply.outer(beta, np.arange(n + 1, dtype=np.float64))
    return np.concatenate((np.cos(kb), np.sin(kb[:, 1:])), axis=1)


@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(0, 15),
    width=st.floats(0.5, 2.0 * math.pi),
    extra=st.integers(1, 300),
)
def test_least_squares_agrees_with_the_svd_solution(seed: int, n: int, width: float, extra: int) -> None:
    rng = np.random.default_rng(seed)
    beta = rng.uniform(-width / 2.0, width / 2.0, 2 * n + 1 + extra)
    design = _design(beta, n) * rng.uniform(0.1, 10.0, beta.shape)[:, None]  # weighted rows
    values = rng.normal(0.0, 1.0, beta.shape)
    singular = np.linalg.svd(design, compute_uv=False)
    try:
        reference = least_squares_reference(design, values, "rank")
    except InputError:
        with pytest.raises(InputError, match="rank"):
            least_squares(design, values, "rank")
        return
    got = least_squares(design, values, "rank")
    cond = float(singular[0] / singular[-1])
    # the SVD solution itself is good to about cond(A) eps; the two agree to that
    tol = max(1e-12, 1e-14 * cond) * float(np.max(np.abs(reference)))
    assert float(np.max(np.abs(got - reference))) <= tol, cond


def test_series_tables_fit_as_with_the_svd_to_1e_12() -> None:
    import thrust_estimator.core.four_quadrant as fq
    from thrust_estimator.core.series import FOUR_QUADRANT_SETS, series_tables, tables_to_four_quadrant

    for name, pd in FOUR_QUADRANT_SETS:
        tables = series_tables(name, pd, 0.25, 1000.0)
        fast = tables_to_four_quadrant(tables)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(fq, "least_squares", fq.least_squares_reference)
            reference = tables_to_four_quadrant(tables)
        for key in ("a_t", "b_t", "a_q", "b_q"):
            got, want = getattr(fast, key), getattr(reference, key)
            assert float(np.max(np.abs(got - want))) <= 1e-12 * float(np.max(np.abs(want))), (name, pd, key)


def test_a_badly_conditioned_design_is_solved_by_the_reference() -> None:
    beta = np.linspace(-0.5, 0.5, 200)  # a narrow arc: the harmonics hardly differ there
    design = _design(beta, 3)
    values = np.cos(beta)
    singular = np.linalg.svd(design, compute_uv=False)
    assert (singular[0] / singular[-1]) ** 2 > GRAM_COND_LIMIT  # full rank, but too badly conditioned
    np.testing.assert_array_equal(
        least_squares(design, values, "rank"), least_squares_reference(design, values, "rank")
    )
