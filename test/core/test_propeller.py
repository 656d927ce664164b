"""Tests of thrust_estimator.core.propeller (M1–M4, M16, M21, B-series)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.propeller import (
    WAGENINGEN_KQ_TERMS,
    WAGENINGEN_KT_TERMS,
    LinearFit,
    LinearThrustModel,
    OpenWaterCurve,
    OpenWaterPropeller,
    advance_ratio,
    advance_ratio_of,
    fit_linear,
    wageningen,
)

# published figures, with their sources in its README.md
REFERENCE = Path(__file__).resolve().parents[1] / "data" / "reference"
CHECK_VALUES = [
    (j, pd, ae, int(z), kt, kq)
    for j, pd, ae, z, kt, kq in np.genfromtxt(REFERENCE / "wageningen_check_values.tsv", names=True).tolist()
]
"""(J, P/D, A_E/A_0, Z, K_T, K_Q) of the Wageningen B-series table."""

finite_speed = st.floats(-100.0, 100.0, allow_nan=False)
finite_flow = st.floats(-5.0, 5.0, allow_nan=False)


def _b4_55() -> OpenWaterPropeller:
    j = np.linspace(0.0, 1.1, 23)
    fwd = OpenWaterCurve.from_wageningen(j, 1.0, 0.55, 4)
    # a made-up, weaker reverse curve (only its sign conventions matter here)
    rev = OpenWaterCurve(j - 1.1, 0.6 * fwd.kt[::-1], 0.7 * fwd.kq[::-1])
    return OpenWaterPropeller(0.25, 1000.0, fwd, rev)


def test_wageningen_terms_are_the_published_table() -> None:
    table = np.genfromtxt(REFERENCE / "wageningen_b_series.tsv", names=True, dtype=None, encoding="utf-8")
    for curve, terms, count in (("KT", WAGENINGEN_KT_TERMS, 39), ("KQ", WAGENINGEN_KQ_TERMS, 47)):
        rows = [(float(c), int(s), int(t), int(u), int(v)) for name, c, s, t, u, v in table if name == curve]
        assert len(rows) == count
        assert list(terms) == rows, curve


@pytest.mark.parametrize(("j", "pd", "ae", "z", "kt_ref", "kq_ref"), CHECK_VALUES)
def test_wageningen_check_values(
    j: float, pd: float, ae: float, z: int, kt_ref: float, kq_ref: float
) -> None:
    kt, kq = wageningen(j, pd, ae, z)
    assert isinstance(kt, float)
    assert kt == pytest.approx(kt_ref, abs=1e-4)
    assert kq == pytest.approx(kq_ref, abs=1e-4)


def test_wageningen_vectorised_matches_scalar() -> None:
    js = np.linspace(0.0, 1.0, 11)
    kt, kq = wageningen(js, 1.0, 0.55, 4)
    assert kt.shape == (11,)
    for i, j in enumerate(js):
        kts, kqs = wageningen(float(j), 1.0, 0.55, 4)
        assert kt[i] == pytest.approx(kts, rel=1e-12)
        assert kq[i] == pytest.approx(kqs, rel=1e-12)
    assert np.all(np.diff(kt) < 0)  # thrust falls with J


@pytest.mark.parametrize(
    ("pd", "ae", "z", "name"),
    [(0.0, 0.55, 4, "pitch_ratio"), (1.0, -1.0, 4, "area_ratio"), (1.0, 0.55, 2.5, "blades")],
)
def test_wageningen_refuses_bad_geometry(pd: float, ae: float, z: float, name: str) -> None:
    with pytest.raises(ParameterError) as err:
        wageningen(0.3, pd, ae, z)  # type: ignore[call-overload]
    assert err.value.name == name


_FINITE = st.floats(-1e6, 1e6, allow_nan=False)


@given(u_a=_FINITE, omega=_FINITE.filter(lambda w: abs(w) > 1e-6), diameter=st.floats(0.01, 20.0))
def test_advance_ratio_of_is_advance_ratio(u_a: float, omega: float, diameter: float) -> None:
    """The per-sample form of M1 (the estimator's C_T baseline, the speed aid's S1) is the home's J."""
    assert advance_ratio_of(u_a, omega, diameter) == advance_ratio(u_a, omega, diameter)


def test_advance_ratio_m1() -> None:
    assert advance_ratio(1.0, 2.0 * math.pi, 0.5) == pytest.approx(2.0)
    assert advance_ratio(1.0, -2.0 * math.pi, 0.5) == pytest.approx(-2.0)
    assert advance_ratio(0.0, 0.0, 0.25) == 0.0
    assert advance_ratio(1.0, 0.0, 0.25) == math.inf
    assert advance_ratio(-1.0, 0.0, 0.25) == -math.inf
    arr = advance_ratio(np.array([0.0, 1.0, -1.0]), np.array([0.0, 0.0, 10.0]), 0.25)
    assert arr[0] == 0.0
    assert arr[1] == math.inf
    assert arr[2] == pytest.approx(-2.0 * math.pi / 2.5)
    with pytest.raises(ParameterError, match="diameter"):
        advance_ratio(1.0, 1.0, -0.25)


def test_curve_interpolation_clamped() -> None:
    c = OpenWaterCurve(np.array([0.0, 1.0, 2.0]), np.array([0.4, 0.2, 0.0]), np.array([0.05, 0.03, 0.01]))
    assert c.kt_at(0.5) == pytest.approx(0.3)
    assert c.kq_at(1.5) == pytest.approx(0.02)
    assert c.kt_at(-5.0) == pytest.approx(0.4)
    assert c.kt_at(9.0) == pytest.approx(0.0)
    assert c.j_min == 0.0
    assert c.j_max == 2.0
    np.testing.assert_allclose(c.kt_at(np.array([0.0, 0.25, 3.0])), [0.4, 0.35, 0.0])
    assert not c.j.flags.writeable
    assert c.j.dtype == np.float64


def test_curve_efficiency_and_gqt() -> None:
    c = OpenWaterCurve.from_wageningen(np.linspace(0.0, 1.0, 101), 1.0, 0.55, 4)
    kt, kq = wageningen(0.5, 1.0, 0.55, 4)
    assert c.efficiency(0.5) == pytest.approx(0.5 * kt / (2 * math.pi * kq), rel=1e-9)
    assert c.efficiency(0.0) == 0.0
    assert c.gqt(0.5, 0.25) == pytest.approx(kt / (0.25 * kq), rel=1e-9)
    eta = c.efficiency(np.array([0.2, 0.4, 0.6]))
    assert np.all((eta > 0) & (eta < 1))


def test_curve_validation_names_field_value_rule() -> None:
    with pytest.raises(ParameterError) as err:
        OpenWaterCurve.from_mapping(
            {"j": [0.0, 0.1, 0.2, 0.2], "kt": [1, 2, 3, 4], "kq": [1, 2, 3, 4]}, "propeller.forward"
        )
    assert err.value.name == "propeller.forward.j[3]"
    assert "strictly increasing" in str(err.value)
    assert "0.2" in str(err.value)
    with pytest.raises(ParameterError) as err:
        OpenWaterCurve.from_mapping({"j": [0.0, 1.0], "kt": [1, 2, 3], "kq": [1, 2]}, "propeller.reverse")
    assert err.value.name == "propeller.reverse.kt"
    with pytest.raises(ParameterError) as err:  # steps below 1e-6: no measurement, and S5 overflows
        OpenWaterCurve.from_mapping(
            {"j": [0.0, 1e-7, 0.2], "kt": [1, 2, 3], "kq": [1, 2, 3]}, "propeller.forward"
        )
    assert err.value.name == "propeller.forward.j[1]"
    assert "at least 1e-06 above the previous value" in str(err.value)
    assert (
        OpenWaterCurve.from_mapping({"j": [0.0, 2e-6, 0.2], "kt": [1, 2, 3], "kq": [1, 2, 3]}, "p").j[1]
        == 2e-6
    )
    with pytest.raises(ParameterError) as err:
        OpenWaterCurve.from_mapping({"j": [0.0, 1.0], "kt": [1, float("nan")], "kq": [1, 2]}, "p.forward")
    assert err.value.name == "p.forward.kt[1]"
    assert "finite" in str(err.value)
    with pytest.raises(ParameterError) as err:
        OpenWaterCurve.from_mapping({"j": [0.0], "kt": [1.0], "kq": [1.0]}, "p.forward")
    assert err.value.name == "p.forward.j"
    with pytest.raises(ParameterError) as err:
        OpenWaterCurve.from_mapping({"j": [0.0, 1.0], "kt": [1.0, 2.0]}, "p.forward")
    assert err.value.name == "p.forward.kq"


def test_propeller_validation() -> None:
    good = _b4_55().to_mapping()
    bad = dict(good, diameter=-0.25)
    with pytest.raises(ParameterError) as err:
        OpenWaterPropeller.from_mapping(bad)
    assert str(err.value) == "propeller.diameter = -0.25: must be in [0.01, 20]"
    with pytest.raises(ParameterError) as err:
        OpenWaterPropeller.from_mapping(dict(good, water_density=0.0))
    assert err.value.name == "propeller.water_density"
    missing = {k: v for k, v in good.items() if k != "reverse"}
    with pytest.raises(ParameterError) as err:
        OpenWaterPropeller.from_mapping(missing)
    assert err.value.name == "propeller.reverse"
    rebuilt = OpenWaterPropeller.from_mapping(good)
    assert rebuilt.diameter == 0.25
    np.testing.assert_array_equal(rebuilt.reverse.kq, _b4_55().reverse.kq)


def test_thrust_torque_m2_m3_both_signs() -> None:
    p = _b4_55()
    omega, u_a = 60.0, 0.8
    j = 2 * math.pi * u_a / (omega * p.diameter)
    t, q = p.thrust_torque(u_a, omega)
    assert t == pytest.approx(p.forward.kt_at(j) * 1000.0 * 0.25**4 * omega**2 / (4 * math.pi**2))
    assert q == pytest.approx(p.forward.kq_at(j) * 1000.0 * 0.25**5 * omega**2 / (4 * math.pi**2))
    # reverse: negative thrust and torque at the bollard (u_a = 0) with omega < 0
    tr, qr = p.thrust_torque(0.0, -60.0)
    assert tr < 0.0
    assert qr < 0.0
    assert tr == pytest.approx(-p.reverse.kt_at(0.0) * 1000.0 * 0.25**4 * 3600 / (4 * math.pi**2))
    assert p.curve(-1.0) is p.reverse
    assert p.curve(0.0) is p.forward
    assert p.thrust_torque(1.0, 0.0) == (0.0, 0.0)


@given(finite_flow, finite_speed)
def test_thrust_torque_finite_and_vectorised(u_a: float, omega: float) -> None:
    p = _b4_55()
    t, q = p.thrust_torque(u_a, omega)
    assert math.isfinite(t)
    assert math.isfinite(q)
    ta, qa = p.thrust_torque(np.array([u_a, u_a]), np.array([omega, 0.0]))
    assert ta[0] == pytest.approx(t)
    assert qa[0] == pytest.approx(q)
    assert ta[1] == 0.0
    # M2: |T| <= rho D^4 max|K_T| omega^2 / 4 pi^2
    assert abs(t) <= 1000.0 * 0.25**4 * 0.5 * omega**2 / (4 * math.pi**2) + 1e-12


def test_fit_linear_exact_on_a_line() -> None:
    j = np.linspace(0.0, 1.0, 11)
    c = OpenWaterCurve(j, 0.45 - 0.35 * j, 0.06 - 0.04 * j)
    fit = fit_linear(c)
    assert fit.alpha1 == pytest.approx(0.45)
    assert fit.alpha2 == pytest.approx(-0.35)
    assert fit.beta1 == pytest.approx(0.06)
    assert fit.beta2 == pytest.approx(-0.04)
    sub = fit_linear(c, 0.2, 0.35)
    assert sub.alpha2 == pytest.approx(-0.35)
    with pytest.raises(ParameterError, match="j_max"):
        fit_linear(c, 0.5, 0.5)


def test_linear_thrust_model_m16_matches_open_water() -> None:
    # With an exactly linear K_T, K_Q, M16 must reproduce M2-M3 for both signs of n.
    j = np.linspace(-1.5, 1.5, 7)
    c = OpenWaterCurve(j, 0.45 - 0.35 * j, 0.06 - 0.04 * j)
    d, rho = 0.25, 1000.0
    p = OpenWaterPropeller(d, rho, c, c)
    m = LinearThrustModel.from_fit(fit_linear(c), d, rho)
    assert min(m.t_nn, m.t_nu, m.q_nn, m.q_nu) > 0
    for n, u in [(10.0, 0.5), (-10.0, 0.5), (8.0, -0.4), (-8.0, -0.4)]:
        t, q = p.thrust_torque(u, 2 * math.pi * n)
        assert m.thrust(n, u) == pytest.approx(t, rel=1e-9)
        assert m.torque(n, u) == pytest.approx(q, rel=1e-9)
    # inflow reduces thrust at positive n (the axial-flow effect of 000)
    assert m.thrust(10.0, 1.0) < m.thrust(10.0, 0.0)
    np.testing.assert_allclose(m.thrust(np.array([1.0, -1.0]), 0.0), [m.t_nn, -m.t_nn])


def test_linear_fit_refuses_nan() -> None:
    with pytest.raises(ParameterError) as err:
        LinearFit(0.1, float("nan"), 0.1, 0.1)
    assert err.value.name == "alpha2"


def test_curves_compare_by_value_and_hash() -> None:
    a = _b4_55()
    b = OpenWaterPropeller.from_mapping(a.to_mapping())
    assert a == b
    assert hash(a.forward) == hash(b.forward)
    assert a.forward != a.reverse
    assert len({a.forward, b.forward}) == 1
