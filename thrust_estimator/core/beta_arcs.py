"""The advance-angle arcs the open-water tables leave uncovered (M6, M10), tables extended across them.

A K_T/K_Q table over [J_min, J_max] covers an arc of the advance angle beta (M6 with
u_a = J omega D / 2 pi); the forward and the reverse table leave two arcs uncovered, around
beta = +90 deg and -90 deg (omega ~ 0 against the inflow).  On each, C_T and C_Q (M10 at the
table ends) are interpolated linearly in beta (:func:`uncovered_arcs`, :func:`arc_coefficients`,
:func:`arc_ct`); :func:`extend_tables` appends table points through M10 across them and
:func:`beta_gains` gives G_QT at beta = +-90 deg.  Used by the thrust map (M19–M23) and the
estimator's C_T baseline; the derivation is in docs/MODEL.md.
"""

from __future__ import annotations

import math

import numpy as np

from thrust_estimator.core.four_quadrant import m10_beta, m10_c_per_k, m10_k_per_c
from thrust_estimator.core.propeller import OpenWaterCurve, OpenWaterPropeller

__all__ = ["Arc", "ArcEnd", "arc_coefficients", "arc_ct", "beta_gains", "extend_tables", "uncovered_arcs"]

ArcEnd = tuple[float, float, float]
"""(beta [rad], C_T [-], C_Q [-]) at one end of an uncovered arc."""

Arc = tuple[ArcEnd, ArcEnd]
"""An uncovered arc from its lower to its upper beta end."""

TWO_PI = 2.0 * math.pi


def _table_end(curve: OpenWaterCurve, j: float, sgn: float, shift: float = 0.0) -> ArcEnd:
    """(beta, C_T, C_Q) at the J of a table end (M6, M10 inverted); beta in [0, 2 pi) + ``shift``."""
    f = m10_c_per_k(j, sgn)
    beta = float(m10_beta(j, sgn))
    if sgn < 0.0:
        beta %= TWO_PI
    return (beta + shift, f * float(curve.kt_at(j)), f * float(curve.kq_at(j)))


def uncovered_arcs(propeller: OpenWaterPropeller) -> tuple[Arc, Arc]:
    """The two beta arcs the tables leave uncovered, as ((beta0, C_T0, C_Q0), (beta1, C_T1, C_Q1)).

    Gap 1 runs from the forward table's J_max end across +90 deg to the reverse
    table's J_min end, gap 2 from the reverse J_max end across 270 deg to the
    forward J_min end (+ 2 pi); beta in (-pi/2, 5 pi/2).
    """
    f, r = propeller.forward, propeller.reverse
    f_lo = _table_end(f, f.j_min, 1.0, TWO_PI)
    f_hi = _table_end(f, f.j_max, 1.0)
    r_lo = _table_end(r, r.j_min, -1.0)
    r_hi = _table_end(r, r.j_max, -1.0)
    return ((f_hi, r_lo), (r_hi, f_lo))


def arc_coefficients(arc: Arc, beta: float) -> tuple[float, float]:
    """(C_T, C_Q) [-] linear in ``beta`` [rad] across ``arc``."""
    (b0, t0, q0), (b1, t1, q1) = arc
    x = (beta - b0) / (b1 - b0) if b1 != b0 else 0.0
    return t0 + x * (t1 - t0), q0 + x * (q1 - q0)


def arc_ct(arcs: tuple[Arc, Arc], beta: float) -> float:
    """C_T [-] at ``beta`` [rad] (any angle, taken cyclically) on the arc that holds it, else 0."""
    b = beta % TWO_PI
    for arc in arcs:
        b0, b1 = arc[0][0], arc[1][0]
        bb = b + TWO_PI if b < b0 else b
        if b0 <= bb <= b1:
            return arc_coefficients(arc, bb)[0]
    return 0.0


def beta_gains(propeller: OpenWaterPropeller, kq_floor: float = 0.02) -> tuple[float, float]:
    """G_QT [1/m] at beta = +90 and -90 deg (omega = 0), gap interpolation of :func:`extend_tables`.

    C_T / (D C_Q) with |C_Q| floored at ``kq_floor`` times the largest |C_Q| of the four table ends.
    """
    g1, g2 = uncovered_arcs(propeller)
    cmax = max(abs(e[2]) for g in (g1, g2) for e in g)
    floor = kq_floor * cmax
    out = []
    for gap, beta in ((g1, 0.5 * math.pi), (g2, 1.5 * math.pi)):
        ct, cq = arc_coefficients(gap, beta)
        if abs(cq) < floor:
            cq = math.copysign(floor, cq) if cq != 0.0 else floor
        out.append(ct / (propeller.diameter * cq))
    return out[0], out[1]


def extend_tables(
    propeller: OpenWaterPropeller, points: int = 64, margin_deg: float = 0.5
) -> OpenWaterPropeller:
    """Both curves extended beyond their J range by a four-quadrant interpolation (M6, M10).

    A table over [J_min, J_max] covers an arc of the advance angle beta
    (M6 with u_a = J omega D / 2 pi: tan beta = J / (0.7 pi)); the forward and the
    reverse table leave two arcs uncovered, around beta = +90 deg (omega ~ 0,
    u_a > 0) and -90 deg.  On each, C_T and C_Q (from the table ends by M10) are
    interpolated linearly in beta, and ``points`` J values per table end (beta
    up to ``margin_deg`` from +-90 deg, i.e. |J| up to 0.7 pi / tan(margin)) are
    added through M10.  An end is extended only as long as K_Q stays strictly
    monotone (the zone-1/3 branch must stay invertible).  With it the map
    follows the propeller through a shaft reversal (|J| -> infinity) instead of
    saturating at the table ends, and T_hat is continuous through omega = 0.
    """
    f, r = propeller.forward, propeller.reverse
    tip = 0.7 * math.pi
    gap1, gap2 = uncovered_arcs(propeller)
    margin = math.radians(margin_deg)
    interp = arc_coefficients

    def samples(b_from: float, b_to: float) -> list[float]:
        if abs(b_to - b_from) <= 0.0:
            return []
        return [b_from + (b_to - b_from) * (i / points) for i in range(1, points + 1)]

    def grow(
        curve: OpenWaterCurve,
        sgn: float,
        high: bool,
        gap: Arc,
        target: float,
    ) -> list[tuple[float, float, float]]:
        end_b = gap[0][0] if high else gap[1][0]
        if (high and end_b >= target) or (not high and end_b <= target):
            return []
        out: list[tuple[float, float, float]] = []
        j_end = curve.j_max if high else curve.j_min
        k_prev = float(curve.kq[-1] if high else curve.kq[0])
        k_in = float(curve.kq[-2] if high else curve.kq[1])
        rising = k_prev > k_in  # direction of K_Q moving outwards
        j_prev = j_end
        for beta in samples(end_b, target):
            ct, cq = interp(gap, beta)
            j = tip * math.tan(beta)
            if (high and not j > j_prev) or (not high and not j < j_prev):
                break
            fac = m10_k_per_c(j, sgn)
            kt, kq = fac * ct, fac * cq
            if not math.isfinite(kq) or (kq > k_prev) != rising or kq == k_prev:
                break
            out.append((j, kt, kq))
            j_prev, k_prev = j, kq
        return out

    half = 0.5 * math.pi
    f_up = grow(f, 1.0, True, gap1, half - margin)
    r_dn = grow(r, -1.0, False, gap1, half + margin)
    r_up = grow(r, -1.0, True, gap2, 3.0 * half - margin)
    f_dn = grow(f, 1.0, False, gap2, 3.0 * half + margin)

    def build(
        curve: OpenWaterCurve, lo: list[tuple[float, float, float]], hi: list[tuple[float, float, float]]
    ) -> OpenWaterCurve:
        rows = [*reversed(lo), *zip(curve.j.tolist(), curve.kt.tolist(), curve.kq.tolist(), strict=True), *hi]
        arr = np.array(rows, dtype=np.float64)
        return OpenWaterCurve(arr[:, 0], arr[:, 1], arr[:, 2])

    return OpenWaterPropeller(
        propeller.diameter, propeller.water_density, build(f, f_dn, f_up), build(r, r_dn, r_up)
    )
