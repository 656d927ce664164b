"""Tests of the thrust map M19-M23 (001 eq. 27-28): zones, inverse, blend, bounded G_QT."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.beta_arcs import beta_gains, extend_tables
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.propeller import OpenWaterCurve, OpenWaterPropeller
from thrust_estimator.core.thrust_map import (
    CurveMap,
    ThrustMap,
    ThrustMapParams,
    advance_speed_estimate,
    g_qt_error,
)

D = 0.3
RHO = 1025.0


def _bump_curve(j1: float, j2: float, scale: float, j_lo: float, j_hi: float, n: int = 60) -> OpenWaterCurve:
    """K_Q falling with J except on [j1, j2], where it rises (the shape of 001 Fig. 9-10).

    dK_Q/dJ = -k (J - j1)(J - j2); K_T a smooth falling curve that changes sign near j_hi.
    """
    j = np.linspace(j_lo, j_hi, n)
    k = 0.08

    def prim(x: np.ndarray) -> np.ndarray:
        return -k * (x**3 / 3 - (j1 + j2) * x**2 / 2 + j1 * j2 * x)

    kq = scale * (prim(j) - prim(np.array(j_hi)) + 0.0004)  # ends just above 0: G_QT singular-ish
    kt = 0.45 - 0.35 * j - 0.08 * j**2
    return OpenWaterCurve(j, kt, kq)


FWD = _bump_curve(-0.6, 0.0, 1.0, -1.5, 1.1)
REV = _bump_curve(-0.7, -0.1, 0.8, -1.4, 0.9)
PROP = OpenWaterPropeller(D, RHO, FWD, REV)
_TM = ThrustMap(PROP)


def _g_max(tm: ThrustMap) -> float:
    """Largest |G_b| of the map (table nodes of both extended curves and the beta = +-90 deg gains)."""
    g = [abs(cm.gqt_bounded(float(j))) for cm in (tm.forward, tm.reverse) for j in cm.curve.j]
    return max([*g, *map(abs, tm.beta_gains)])


def _wageningen_prop(pitch: float) -> OpenWaterPropeller:
    j = np.linspace(0.0, 1.0, 41)
    fwd = OpenWaterCurve.from_wageningen(j, pitch, 0.55, 4)
    rev = OpenWaterCurve(j[:33], 0.8 * fwd.kt[:33], 0.9 * fwd.kq[:33])
    return OpenWaterPropeller(0.25, 1000.0, fwd, rev)


def test_zone2_is_found_from_the_table() -> None:
    cm = CurveMap(FWD, D)
    assert cm.zone2 is not None
    j_lo, j_hi = cm.zone2
    assert j_lo < -0.6 < 0.0 < j_hi
    # K_Q at the borders: the local max and min of the bump
    kq = FWD.kq
    inner = (FWD.j > -0.65) & (FWD.j < 0.05)
    assert cm.kq_hi == pytest.approx(float(kq[inner].max()))
    assert cm.kq_lo == pytest.approx(float(kq[inner].min()))
    assert FWD.kq_at(j_lo) == pytest.approx(cm.kq_hi)
    assert FWD.kq_at(j_hi) == pytest.approx(cm.kq_lo)
    assert cm.j_rep == 0.0


def test_a_tiny_bump_is_widened_to_the_minimum_zone2_width() -> None:
    curve = _bump_curve(-0.3, -0.2, 1.0, -1.5, 1.1)
    cm = CurveMap(curve, D, min_zone2_width=0.05)
    assert cm.kq_hi - cm.kq_lo == pytest.approx(0.05 * (cm.kq_max - cm.kq_min))
    assert cm.zone2 is not None
    assert curve.kq_at(cm.zone2[0]) == pytest.approx(cm.kq_hi)
    for jv in (-1.2, 0.9):
        assert cm.invert(curve.kq_at(jv))[0] == pytest.approx(jv, abs=1e-9)


def _lipschitz(cm: CurveMap) -> float:
    """Largest |dJ_hat/dK_Q| of the map: 1/|K_Q'| on the branches, the smoothstep ramps."""
    j, kq = cm.curve.j, cm.curve.kq
    slopes = np.abs(np.diff(j) / np.diff(kq))
    ramp = 0.0
    if cm.zone2 is not None:
        width = cm.kq_hi - cm.kq_lo
        ramp = 1.5 * max(abs(cm.zone2[0]), abs(cm.zone2[1])) / (0.2 * width)
    return float(max(slopes.max(), ramp))


@pytest.mark.parametrize("curve", [FWD, REV])
def test_inverse_is_exact_on_zones_1_and_3(curve: OpenWaterCurve) -> None:
    cm = CurveMap(curve, D)
    assert cm.zone2 is not None
    j_lo, j_hi = cm.zone2
    band_lo, band_hi = cm.blend_band
    assert band_lo < cm.kq_lo < cm.kq_hi < band_hi
    checked = 0
    for jv in np.linspace(curve.j_min, curve.j_max, 400):
        kq = curve.kq_at(float(jv))
        if j_lo - 1e-9 < jv < j_hi + 1e-9 or band_lo <= kq <= band_hi:
            continue
        j_hat, zone = cm.invert(kq)
        assert j_hat == pytest.approx(jv, abs=1e-9)
        assert zone == (1 if jv < j_lo else 3)
        checked += 1
    assert checked > 150


def test_j_hat_is_zero_inside_zone2() -> None:
    cm = CurveMap(FWD, D, blend=0.2)
    for u in np.linspace(0.0, 1.0, 30):
        kq = cm.kq_lo + u * (cm.kq_hi - cm.kq_lo)
        assert cm.invert(kq) == (0.0, 2)


@given(st.floats(0.0, 1.0))
def test_j_hat_is_continuous_and_monotone_in_kq(x: float) -> None:
    cm = CurveMap(FWD, D)
    kq = cm.kq_min + x * (cm.kq_max - cm.kq_min)
    dk = 1e-9 * (cm.kq_max - cm.kq_min)
    j0, _ = cm.invert(kq)
    j1, _ = cm.invert(kq + dk)
    # Lipschitz on every piece: |dJ/dK_Q| <= max(1/|K_Q'| on the branches, ramp slope)
    assert abs(j1 - j0) <= _lipschitz(cm) * dk * 1.001 + 1e-12
    # J_hat never rises with K_Q (K_Q falls with J on zones 1, 3; the ramps follow)
    assert j1 <= j0 + 1e-12


@given(st.floats(-1.0, 1.0), st.sampled_from(["lo", "hi"]))
def test_continuous_across_the_zone2_borders_and_the_blend(eps: float, side: str) -> None:
    cm = CurveMap(REV, D)
    assert cm.zone2 is not None
    # at the zone-2 border: J_hat = j_rep from both sides (the ramp starts there)
    border = cm.kq_lo if side == "lo" else cm.kq_hi
    j_hat, _ = cm.invert(border + eps * 1e-10)
    assert j_hat == pytest.approx(cm.j_rep, abs=1e-5)
    # at the outer end of the ramp: the exact inverse from both sides
    outer = cm.blend_band[0] if side == "lo" else cm.blend_band[1]
    j_exact = float(np.interp(outer, REV.kq[::-1], REV.j[::-1])) if side == "lo" else None
    j_hat, _ = cm.invert(outer + eps * 1e-10)
    j_out, _ = cm.invert(outer + (-1e-6 if side == "lo" else 1e-6))
    assert j_hat == pytest.approx(j_out, abs=1e-3)
    if j_exact is not None:
        assert j_out == pytest.approx(j_exact, abs=1e-3)


@given(
    st.floats(-60.0, 60.0, allow_nan=False),
    st.floats(-8.0, 8.0, allow_nan=False),
    st.floats(-1e-6, 1e-6, allow_nan=False),
)
def test_thrust_is_continuous_in_torque_and_speed(omega: float, q: float, d: float) -> None:
    tm = _TM
    a = tm.evaluate(omega, q)
    b = tm.evaluate(omega, q + d)
    c = tm.evaluate(omega + d, q)
    assert math.isfinite(a.thrust)
    # |dT/dQ| <= max|G_b| (1/m) ~ 1e2 here, |dT/domega| bounded by the c-term's derivative
    assert abs(b.thrust - a.thrust) <= 2e3 * abs(d) + 1e-9
    assert abs(c.thrust - a.thrust) <= 2e3 * abs(d) + 1e-9


@pytest.mark.parametrize("omega", [0.0, 1e-300, -1e-300, 1e-9, -1e-9, 1e-3, -1e-3])
@pytest.mark.parametrize("q", [0.0, 1e-12, -1e-12, 0.5, -0.5, 50.0, -50.0])
@pytest.mark.parametrize("extend", [True, False])
def test_no_nan_and_no_spike_near_zero_speed(omega: float, q: float, extend: bool) -> None:
    tm = _TM if extend else ThrustMap(PROP, ThrustMapParams(extend=False))
    res = tm.evaluate(omega, q)
    for v in (res.thrust, res.j_hat, res.u_a_hat, res.kq_hat):
        assert math.isfinite(v)
    # bounded by the torque times the largest G_QT of the map (plus a vanishing c K_T term)
    assert abs(res.thrust) <= 1.01 * _g_max(tm) * abs(q) + 1e-3
    # and continuous through omega_hat = 0: the same from both sides
    other = tm.evaluate(-omega, q)
    assert other.thrust == pytest.approx(res.thrust, rel=1e-2, abs=1e-2 * (1.0 + abs(q)))
    if not extend:
        # without the extension, torque beyond the tables carries no thrust: T_hat -> 0
        c = RHO * D**4 * omega**2 / (4 * math.pi**2)
        assert abs(res.thrust) <= c * 1.0 + 1e-12


def test_thrust_equals_the_table_in_zones_1_and_3_even_where_g_qt_is_singular() -> None:
    """T_hat = c K_T(J) for the torque of that J, right up to the end where K_Q ~ 0."""
    tm = _TM
    assert FWD.kq[-1] < 1e-3  # G_QT(J_max) = K_T/(D K_Q) is huge there
    j_lo, j_hi = tm.forward.zone2  # type: ignore[misc]
    for omega in (15.0, -15.0):
        curve = FWD if omega > 0 else REV
        cm = tm.curve_map(omega)
        zone = cm.zone2
        assert zone is not None
        for jv in np.linspace(curve.j_min, curve.j_max, 300):
            if zone[0] - 1e-9 <= jv <= zone[1] + 1e-9:
                continue
            if cm.blend_band[0] <= curve.kq_at(float(jv)) <= cm.blend_band[1]:
                continue
            t_true, q = PROP.thrust_torque(jv * omega * D / (2 * math.pi), omega)
            res = tm.evaluate(omega, q)
            assert res.thrust == pytest.approx(t_true, rel=1e-7, abs=1e-9)
            # M23
            assert res.u_a_hat == pytest.approx(jv * omega * D / (2 * math.pi), abs=1e-9)
    assert j_lo < j_hi


def test_zone2_uses_g_qt_of_zero() -> None:
    """001 eq. 28 in zone 2: T_hat = Qp_hat G_QT(0)."""
    tm = _TM
    cm = tm.forward
    omega = 20.0
    c = RHO * D**5 * omega**2 / (4 * math.pi**2)
    kq = cm.kq_lo + 0.5 * (cm.kq_hi - cm.kq_lo)
    res = tm.evaluate(omega, c * kq)
    assert res.zone == 2
    assert res.j_hat == 0.0
    assert res.thrust == pytest.approx(c * kq * FWD.gqt(0.0, D), rel=1e-12)


def test_clamped_kq_gives_the_table_end_without_extension() -> None:
    tm = ThrustMap(PROP, ThrustMapParams(extend=False))
    omega = 10.0
    c = RHO * D**5 * omega**2 / (4 * math.pi**2)
    hi = tm.evaluate(omega, 10.0 * c * FWD.kq.max())
    assert hi.j_hat == FWD.j_min
    assert hi.thrust == pytest.approx(c / D * FWD.kt[0])
    lo = tm.evaluate(omega, -c)  # negative K_Q, below the table
    assert lo.j_hat == FWD.j_max
    assert lo.thrust == pytest.approx(c / D * FWD.kt[-1])


def test_explicit_zone2_is_used_and_checked() -> None:
    params = ThrustMapParams(forward_zone2=(-1.0, 0.4))
    tm = ThrustMap(PROP, params)
    assert tm.forward.zone2 == (-1.0, 0.4)
    assert tm.forward.kq_hi == pytest.approx(FWD.kq_at(-1.0))
    j_hat, zone = tm.forward.invert(FWD.kq_at(-1.2))
    assert j_hat == pytest.approx(-1.2)
    assert zone == 1
    # too narrow: the bump's K_Q values repeat outside it
    with pytest.raises(ParameterError) as err:
        ThrustMap(PROP, ThrustMapParams(forward_zone2=(-0.3, -0.1)))
    assert err.value.name == "thrust_map.forward_zone2"
    with pytest.raises(ParameterError) as err:
        ThrustMap(PROP, ThrustMapParams(reverse_zone2=(-2.0, 0.3)))
    assert err.value.name == "thrust_map.reverse_zone2"


@pytest.mark.parametrize(
    ("data", "name"),
    [
        ({"blend": 0.0}, "thrust_map.blend"),
        ({"blend": 0.6}, "thrust_map.blend"),
        ({"kq_floor": 1.0}, "thrust_map.kq_floor"),
        ({"forward_zone2": [0.3, 0.1]}, "thrust_map.forward_zone2"),
        ({"forward_zone2": [0.1]}, "thrust_map.forward_zone2"),
        ({"zone": 1}, "thrust_map.zone"),
    ],
)
def test_params_are_validated(data: dict[str, object], name: str) -> None:
    with pytest.raises(ParameterError) as err:
        ThrustMapParams.from_mapping(data)
    assert err.value.name == name


def test_params_from_mapping_defaults_and_empty_zone() -> None:
    p = ThrustMapParams.from_mapping({"forward_zone2": [], "blend": 0.3})
    assert p.forward_zone2 is None
    assert p.blend == 0.3
    assert ThrustMapParams.from_mapping(None) == ThrustMapParams()
    assert ThrustMapParams.from_mapping(p.to_mapping()) == p


def test_monotone_table_has_no_zone2_and_inverts_everywhere() -> None:
    prop = _wageningen_prop(0.8)
    tm = ThrustMap(prop)
    assert tm.forward.zone2 is None
    for jv in np.linspace(0.0, 1.0, 50):
        j_hat, _ = tm.forward.invert(prop.forward.kq_at(float(jv)))
        assert j_hat == pytest.approx(jv, abs=1e-9)
    err = g_qt_error(prop)
    assert err["forward"].max_error < 1e-9
    assert err["reverse"].max_error < 1e-9


def test_a_rising_table_is_handled_by_orientation() -> None:
    j = FWD.j
    rising = OpenWaterCurve(j, FWD.kt, FWD.kq[::-1].copy() + 0.01)
    cm = CurveMap(rising, D)
    assert cm.zone2 is not None
    for jv in (-1.4, 1.0):
        j_hat, _ = cm.invert(rising.kq_at(jv))
        assert j_hat == pytest.approx(jv, abs=1e-9)


def test_skewed_and_scaled_table() -> None:
    """Another propeller: a bump elsewhere, another scale and J range."""
    curve = _bump_curve(-0.9, -0.5, 2.5, -2.0, 1.4, n=45)
    cm = CurveMap(curve, 0.5)
    assert cm.zone2 is not None
    assert cm.zone2[0] < -0.9
    assert cm.zone2[1] > -0.5
    for jv in (-1.9, 1.3):
        assert cm.invert(curve.kq_at(jv))[0] == pytest.approx(jv, abs=1e-9)


def test_g_qt_error_per_direction() -> None:
    err = g_qt_error(PROP)
    assert set(err) == {"forward", "reverse"}
    for key, curve in (("forward", FWD), ("reverse", REV)):
        e = err[key]
        assert e.zone2 is not None
        cm = _TM.forward if key == "forward" else _TM.reverse
        # the error sits in zone 2 or its blend band (zones 1 and 3 are exact)
        band = cm.blend_band
        assert band[0] <= curve.kq_at(e.j_at) <= band[1]
        # and is at most what that can cost: the spread of G_QT over it
        js = np.linspace(curve.j_min, curve.j_max, 2000)
        js = js[(curve.kq_at(js) >= band[0]) & (curve.kq_at(js) <= band[1])]
        g = curve.gqt(js, D)
        spread = float(np.max(np.abs(g[None, :] - g[:, None]) / np.abs(g[:, None])))
        assert 0.0 < e.max_error <= spread


def test_reverse_curve_for_negative_speed() -> None:
    tm = _TM
    omega = -25.0
    jv = 0.7  # zone 3 of the reverse table
    t_true, q = PROP.thrust_torque(jv * omega * D / (2 * math.pi), omega)
    assert q < 0  # reverse running: negative torque
    res = tm.evaluate(omega, q)
    assert res.kq_hat == pytest.approx(REV.kq_at(jv))
    assert res.j_hat == pytest.approx(jv)
    assert res.thrust == pytest.approx(t_true, rel=1e-9)
    assert res.thrust < 0


def test_extension_keeps_the_tables_and_continues_the_branches() -> None:
    ext = extend_tables(PROP)
    for orig, curve in ((FWD, ext.forward), (REV, ext.reverse)):
        inside = (curve.j >= orig.j_min) & (curve.j <= orig.j_max)
        np.testing.assert_array_equal(curve.j[inside], orig.j)
        np.testing.assert_array_equal(curve.kq[inside], orig.kq)
        assert curve.j_min < -50.0 < 50.0 < curve.j_max  # out to beta ~ +-90 deg
        # K_Q keeps falling with J outside the table (the zone-1 / zone-3 branches stay invertible)
        assert np.all(np.diff(curve.kq[curve.j <= orig.j_min]) < 0)
        assert np.all(np.diff(curve.kq[curve.j >= orig.j_max]) < 0)
    # M10 at the new points: K = sign(omega) (pi/8) C (J^2 + 0.49 pi^2) with C between the arc ends
    j = float(ext.forward.j[-1])
    ct = ext.forward.kt[-1] * 8 / (math.pi * (j * j + 0.49 * math.pi**2))
    ct_end = FWD.kt[-1] * 8 / (math.pi * (FWD.j_max**2 + 0.49 * math.pi**2))
    ct_rev = -REV.kt[0] * 8 / (math.pi * (REV.j_min**2 + 0.49 * math.pi**2))
    assert min(ct_end, ct_rev) <= ct <= max(ct_end, ct_rev)


def test_extension_follows_a_shaft_reversal_without_a_jump() -> None:
    """Fixed inflow, omega swept through 0: with the table torque the thrust is continuous."""
    ext = extend_tables(PROP)
    tm = _TM
    ua = 1.0
    prev = None
    values = []
    for omega in np.linspace(-3.0, 3.0, 601):
        j = 2 * math.pi * ua / (omega * D) if omega != 0.0 else math.inf
        if abs(j) > 200.0:  # beyond the extension the test's clamped "truth" is not physical
            prev = None
            continue
        curve = ext.forward if omega > 0 else ext.reverse
        c = RHO * D**4 * omega**2 / (4 * math.pi**2) * (1 if omega > 0 else -1)
        q = c * D * float(curve.kq_at(j))
        t_true = c * float(curve.kt_at(j))
        res = tm.evaluate(float(omega), q)
        assert res.thrust == pytest.approx(t_true, rel=1e-6, abs=1e-6)
        if prev is not None:
            assert abs(res.thrust - prev) < 1.0
        prev = res.thrust
        values.append(res.thrust)
    assert max(values) - min(values) > 1.0  # a real swing, followed without jumps
    g_up, g_dn = beta_gains(PROP)
    assert math.isfinite(g_up)
    assert math.isfinite(g_dn)


def test_extend_is_validated() -> None:
    with pytest.raises(ParameterError) as err:
        ThrustMapParams.from_mapping({"extend": "yes"})
    assert err.value.name == "thrust_map.extend"


@given(
    j=st.floats(-5.0, 5.0, allow_nan=False),
    omega=st.floats(-500.0, 500.0).filter(lambda w: abs(w) > 1e-3),
    diameter=st.floats(0.01, 20.0),
)
def test_advance_speed_estimate_inverts_m1(j: float, omega: float, diameter: float) -> None:
    """M23 is M1 solved for u_a: the advance ratio of u_a_hat is J_hat again."""
    from thrust_estimator.core.propeller import advance_ratio

    u_a = advance_speed_estimate(j, omega, diameter)
    assert advance_ratio(u_a, omega, diameter) == pytest.approx(j, rel=1e-12, abs=1e-12)


_FAST_MAPS = [
    _TM.forward,
    _TM.reverse,
    ThrustMap(PROP, ThrustMapParams(extend=False)).forward,
    ThrustMap(_wageningen_prop(1.0)).forward,
    ThrustMap(_wageningen_prop(1.0)).reverse,
]


@given(
    st.sampled_from(range(len(_FAST_MAPS))),
    st.one_of(st.floats(-400.0, 400.0), st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e-9, -1e-9])),
    st.one_of(st.floats(-2e4, 2e4), st.sampled_from([0.0, -0.0, 1e-12, -1e-12])),
)
def test_evaluate_fast_is_evaluate_bit_for_bit(which: int, omega: float, q: float) -> None:
    cm = _FAST_MAPS[which]
    ref = cm.evaluate(omega, q, RHO)
    fast = cm.evaluate_fast(omega, q, RHO)
    assert [math.copysign(1.0, x) for x in fast[:3]] == [math.copysign(1.0, x) for x in ref[:3]]
    assert fast == (ref.thrust, ref.j_hat, ref.u_a_hat, ref.zone)
    assert type(fast[3]) is int


def test_evaluate_fast_covers_every_zone_and_the_blend() -> None:
    cm = _TM.forward
    lo, hi = cm.blend_band
    zones = set()
    sign = 1.0 if cm.curve.kq[0] >= cm.curve.kq[-1] else -1.0
    inside = sign * np.linspace(lo - 0.01, hi + 0.01, 2001)  # zone 2, its blend ramps and beyond
    for kq in np.concatenate([np.linspace(cm.kq_min - 0.01, cm.kq_max + 0.01, 2001), inside]):
        omega = 30.0
        q = float(kq) * RHO * omega * omega * D**5 / (4.0 * math.pi**2)
        ref = cm.evaluate(omega, q, RHO)
        assert cm.evaluate_fast(omega, q, RHO) == (ref.thrust, ref.j_hat, ref.u_a_hat, ref.zone)
        zones.add(ref.zone)
    assert zones == {1, 2, 3}
    assert lo < hi
