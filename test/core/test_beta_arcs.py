"""Tests of the uncovered advance-angle arcs (M6, M10) and the tables extended across them.

The propeller here has straight-line tables written out in this file; the expected arc ends
are M6 and M10 evaluated by hand (tan beta = J / (0.7 pi), C = sign 8 K / (pi (J^2 + 0.49 pi^2))).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.beta_arcs import (
    arc_coefficients,
    arc_ct,
    beta_gains,
    extend_tables,
    uncovered_arcs,
)
from thrust_estimator.core.propeller import OpenWaterCurve, OpenWaterPropeller

D = 0.3
TIP = 0.7 * math.pi


def _curve(j_lo: float, j_hi: float, kt0: float, kt1: float, kq0: float, kq1: float) -> OpenWaterCurve:
    j = np.linspace(j_lo, j_hi, 16)
    return OpenWaterCurve(j, kt0 + kt1 * j, kq0 + kq1 * j)


FWD = _curve(-0.5, 1.0, 0.40, -0.40, 0.050, -0.060)  # K_Q < 0 at J_max: it keeps falling beyond
REV = _curve(-1.0, 0.6, -0.30, -0.35, -0.040, -0.045)
PROP = OpenWaterPropeller(D, 1025.0, FWD, REV)


def _c(k: float, j: float, sign: float) -> float:
    """M10 inverted, written out: C per K."""
    return sign * 8.0 * k / (math.pi * (j * j + 0.49 * math.pi**2))


def _end(curve: OpenWaterCurve, at_max: bool, sign: float) -> tuple[float, float, float]:
    """(beta, C_T, C_Q) of one table end by hand (beta of the reverse curve in [0, 2 pi))."""
    j = curve.j_max if at_max else curve.j_min
    beta = math.atan2(sign * j, sign * TIP)
    if sign < 0:
        beta %= 2.0 * math.pi
    return beta, _c(float(curve.kt_at(j)), j, sign), _c(float(curve.kq_at(j)), j, sign)


def test_the_arcs_run_from_table_end_to_table_end_across_plus_and_minus_90_degrees() -> None:
    (a_lo, a_hi), (b_lo, b_hi) = uncovered_arcs(PROP)
    assert a_lo == pytest.approx(_end(FWD, True, 1.0))
    assert a_hi == pytest.approx(_end(REV, False, -1.0))
    assert b_lo == pytest.approx(_end(REV, True, -1.0))
    f_lo = _end(FWD, False, 1.0)
    assert b_hi == pytest.approx((f_lo[0] + 2.0 * math.pi, *f_lo[1:]))  # past 2 pi: one increasing arc
    assert a_lo[0] < 0.5 * math.pi < a_hi[0] <= b_lo[0] < 1.5 * math.pi < b_hi[0]


def test_arc_coefficients_are_linear_in_beta_between_the_ends() -> None:
    arc = ((1.0, 0.2, 0.02), (2.0, -0.4, -0.06))
    assert arc_coefficients(arc, 1.0) == (0.2, 0.02)
    assert arc_coefficients(arc, 2.0) == pytest.approx((-0.4, -0.06))
    assert arc_coefficients(arc, 1.25) == pytest.approx((0.05, 0.0))
    assert arc_coefficients(arc, 3.0) == pytest.approx((-1.0, -0.14))  # extrapolates: callers clip
    point = ((1.0, 0.2, 0.02), (1.0, -0.4, -0.06))
    assert arc_coefficients(point, 1.0) == (0.2, 0.02)  # a zero-length arc: its first end


def test_arc_ct_is_zero_where_a_table_covers_beta_and_continuous_at_the_arc_ends() -> None:
    arcs = uncovered_arcs(PROP)
    assert arc_ct(arcs, 0.0) == 0.0  # J = 0 forward: inside the forward table
    assert arc_ct(arcs, math.pi) == 0.0  # J = 0 reverse
    for arc in arcs:
        for beta, ct, _cq in arc:
            assert arc_ct(arcs, beta) == pytest.approx(ct)
        mid = 0.5 * (arc[0][0] + arc[1][0])
        assert arc_ct(arcs, mid) == pytest.approx(0.5 * (arc[0][1] + arc[1][1]))


@given(st.floats(-20.0, 20.0), st.integers(-3, 3))
def test_arc_ct_takes_beta_cyclically(beta: float, turns: int) -> None:
    arcs = uncovered_arcs(PROP)
    assert arc_ct(arcs, beta + turns * 2.0 * math.pi) == pytest.approx(arc_ct(arcs, beta), abs=1e-9)


def test_beta_gains_are_ct_over_d_cq_at_plus_and_minus_90_degrees() -> None:
    gaps = uncovered_arcs(PROP)
    want = []
    for gap, beta in zip(gaps, (0.5 * math.pi, 1.5 * math.pi), strict=True):
        ct, cq = arc_coefficients(gap, beta)
        want.append(ct / (D * cq))
    assert beta_gains(PROP, kq_floor=0.0) == pytest.approx(tuple(want))
    assert beta_gains(PROP) == pytest.approx(tuple(want))  # |C_Q| far above the 2 % floor here


def test_beta_gains_floor_a_vanishing_torque_coefficient() -> None:
    # the reverse table's K_Q ends where C_Q at +90 deg interpolates to about 0
    fwd = FWD
    rev_j = np.linspace(-1.0, 0.6, 16)
    (f_hi_beta, _t, f_hi_cq), r_lo_beta = _end(fwd, True, 1.0), math.atan2(1.0, -TIP) % (2 * math.pi)
    # C_Q(r_lo) chosen so that the line through the two ends crosses 0 at exactly 90 deg
    x = (0.5 * math.pi - f_hi_beta) / (r_lo_beta - f_hi_beta)
    cq_r_lo = -f_hi_cq * (1.0 - x) / x
    kq_r_lo = cq_r_lo * math.pi * (1.0 + 0.49 * math.pi**2) / (-8.0)
    rev = OpenWaterCurve(rev_j, -0.30 - 0.35 * rev_j, kq_r_lo + (-0.045) * (rev_j + 1.0))
    prop = OpenWaterPropeller(D, 1025.0, fwd, rev)
    gap1, gap2 = uncovered_arcs(prop)
    ct, cq = arc_coefficients(gap1, 0.5 * math.pi)
    assert abs(cq) < 1e-12
    cmax = max(abs(e[2]) for g in (gap1, gap2) for e in g)
    g_up, _g_dn = beta_gains(prop, kq_floor=0.05)
    assert math.isfinite(g_up)
    assert abs(g_up) == pytest.approx(abs(ct) / (D * 0.05 * cmax))


@pytest.mark.parametrize(("points", "margin_deg"), [(64, 0.5), (16, 2.0), (4, 10.0)])
def test_extended_points_follow_m10_on_the_arc_out_to_the_margin(points: int, margin_deg: float) -> None:
    ext = extend_tables(PROP, points=points, margin_deg=margin_deg)
    arcs = uncovered_arcs(PROP)
    j_limit = TIP / math.tan(math.radians(margin_deg))  # beta = 90 deg - margin
    for orig, curve, sign in ((FWD, ext.forward, 1.0), (REV, ext.reverse, -1.0)):
        added = (curve.j < orig.j_min) | (curve.j > orig.j_max)
        assert 0 < np.count_nonzero(added) <= 2 * points
        assert -j_limit * (1 + 1e-9) <= curve.j_min < orig.j_min
        assert orig.j_max < curve.j_max <= j_limit * (1 + 1e-9)
        for j, kt, kq in zip(curve.j[added], curve.kt[added], curve.kq[added], strict=True):
            beta = math.atan2(sign * j, sign * TIP) % (2.0 * math.pi)
            arc = next(
                a for a in arcs if a[0][0] <= beta <= a[1][0] or a[0][0] <= beta + 2 * math.pi <= a[1][0]
            )
            b = beta if arc[0][0] <= beta <= arc[1][0] else beta + 2 * math.pi
            ct, cq = arc_coefficients(arc, b)
            factor = sign * (math.pi / 8.0) * (j * j + 0.49 * math.pi**2)
            assert kt == pytest.approx(factor * ct, rel=1e-9, abs=1e-12)
            assert kq == pytest.approx(factor * cq, rel=1e-9, abs=1e-12)


def test_an_end_whose_torque_would_turn_back_is_not_extended() -> None:
    """K_Q falls to a positive value at the forward J_max; M10 of the arc's C_Q beyond it rises again
    (the factor grows with J^2 faster than C_Q falls), so that end keeps its table."""
    fwd = _curve(-0.5, 1.0, 0.40, -0.40, 0.050, -0.040)
    ext = extend_tables(OpenWaterPropeller(D, 1025.0, fwd, REV))
    assert ext.forward.j_max == fwd.j_max
    assert ext.forward.kq[-1] == fwd.kq[-1]
    assert ext.forward.j_min < fwd.j_min  # the other end is extended
