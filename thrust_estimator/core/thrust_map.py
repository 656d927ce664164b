"""Thrust from the observer estimates: M19–M23 (001 eq. 27–28, §V-B).

K_Q_hat from the observer's omega_hat and Qp_hat (M19), J_hat by inverting K_Q on the invertible
zones 1 and 3 of each curve (M20), and T_hat = Qp_hat G_QT(J_hat) (M21–M22, computed as
c K_T(J_hat) so that G_QT's pole cancels), with the zone-2 blend of 001 §V-B, a bounded G_QT
(``thrust_map.kq_floor``) and, with ``thrust_map.extend``, the tables extended across the
uncovered advance-angle arcs (:mod:`~thrust_estimator.core.beta_arcs`, M6, M10); u_a_hat by M23.
Units SI (omega_hat [rad/s], Qp_hat [N m], thrust [N]).  The zones, the blend and the extension
are derived in docs/MODEL.md (M19–M23).
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.beta_arcs import beta_gains, extend_tables
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.propeller import OpenWaterCurve, OpenWaterPropeller
from thrust_estimator.core.validation import build_section, check_fields, param

__all__ = [
    "CurveMap",
    "GqtError",
    "MapResult",
    "ThrustMap",
    "ThrustMapParams",
    "advance_speed_estimate",
    "g_qt_error",
    "interp_clamped",
]

FloatArray = npt.NDArray[np.float64]


_ZONES = ("forward_zone2", "reverse_zone2")


def advance_speed_estimate(j_hat: float, omega_hat: float, diameter: float) -> float:
    """u_a_hat = J_hat omega_hat D / 2 pi [m/s] (M23): the advance speed of an advance ratio."""
    return j_hat * omega_hat * diameter / (2.0 * math.pi)


@dataclass(frozen=True, slots=True)
class ThrustMapParams:
    """Settings of the map (YAML ``thrust_map.*``), all optional.

    An explicit zone 2 ``[j_lo, j_hi]`` overrides the one found from the table (``[]`` or None:
    automatic; ROS cannot declare None); ``extend`` extends both tables across the uncovered
    beta arcs (:func:`~thrust_estimator.core.beta_arcs.extend_tables`).
    """

    forward_zone2: tuple[float, float] | None = param(
        None,
        doc="explicit zone 2 [j_lo, j_hi] of the omega >= 0 curve (M20), [] = automatic",
        unit="-",
        kind="float_list",
        rule="[] or [j_lo, j_hi] with j_lo < j_hi",
    )
    reverse_zone2: tuple[float, float] | None = param(
        None,
        doc="explicit zone 2 [j_lo, j_hi] of the omega < 0 curve (M20), [] = automatic",
        unit="-",
        kind="float_list",
        rule="[] or [j_lo, j_hi] with j_lo < j_hi",
    )
    blend: float = param(
        0.2, doc="relative width of the zone-2 blend ramps", unit="-", low=0.0, high=0.5, low_open=True
    )
    kq_floor: float = param(
        0.02,
        doc="floor of |K_Q| in G_QT (M21) as a fraction of max |K_Q|",
        unit="-",
        low=0.0,
        high=1.0,
        low_open=True,
        high_open=True,
    )
    min_zone2_width: float = param(
        0.01, doc="smallest zone-2 width as a fraction of the K_Q range", unit="-", low=0.0, high=0.5
    )
    extend: bool = param(True, doc="extend the tables across the uncovered beta arcs (M6, M10)", kind="bool")

    def __post_init__(self) -> None:
        for name in _ZONES:
            if getattr(self, name) is None:
                object.__setattr__(self, name, ())
        check_fields(self)
        for name in _ZONES:
            value = getattr(self, name)
            if not value:
                object.__setattr__(self, name, None)
            elif len(value) != 2:
                raise ParameterError(name, list(value), "must be [j_lo, j_hi]")
            elif not value[0] < value[1]:
                raise ParameterError(name, list(value), "must be [j_lo, j_hi] with j_lo < j_hi")

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "thrust_map") -> ThrustMapParams:
        """Build from the optional mapping ``thrust_map``; unknown keys are refused."""
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping` (automatic zones as empty lists)."""
        # not param_mapping: ROS cannot hold None, so an automatic zone is written as []
        return {
            "forward_zone2": list(self.forward_zone2) if self.forward_zone2 else [],
            "reverse_zone2": list(self.reverse_zone2) if self.reverse_zone2 else [],
            "blend": self.blend,
            "kq_floor": self.kq_floor,
            "min_zone2_width": self.min_zone2_width,
            "extend": self.extend,
        }


class MapResult(NamedTuple):
    """Output of :meth:`ThrustMap.evaluate`: thrust [N], J_hat [-], u_a_hat [m/s], zone, K_Q_hat [-].

    A NamedTuple: built once per sample, it costs a fraction of a frozen dataclass.
    """

    thrust: float
    j_hat: float
    u_a_hat: float
    zone: int
    kq_hat: float


def interp_clamped(x: float, xs: Sequence[float], ys: Sequence[float]) -> float:
    """Linear interpolation in increasing ``xs``, clamped to the ends (scalar: the per-sample path)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, x) - 1
    x0, x1 = xs[i], xs[i + 1]
    t = (x - x0) / (x1 - x0)
    return ys[i] + t * (ys[i + 1] - ys[i])


def _smoothstep(x: float) -> float:
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


class CurveMap:
    """M19–M22 for one curve (one shaft direction): zones, inverse, bounded G_QT.

    ``CurveMap(curve, diameter, zone2=None, blend=0.2, kq_floor=0.02,
    min_zone2_width=0.01, name="thrust_map.forward_zone2")``: see the module
    docstring.  Attributes: ``zone2`` ((j_lo, j_hi) or None), ``kq_lo``,
    ``kq_hi`` (the zone-2 interval of K_Q, NaN without zone 2), ``kq_min``,
    ``kq_max`` (clamp of M19), ``j_rep`` (J_hat in zone 2).
    """

    __slots__ = (
        "_b1j",
        "_b1k",
        "_b3j",
        "_b3k",
        "_blend",
        "_bw1",
        "_bw3",
        "_d4",
        "_d5",
        "_diameter",
        "_excess",
        "_floor",
        "_gqt_rep",
        "_j",
        "_kq",
        "_kt",
        "_sign",
        "curve",
        "j_rep",
        "kq_hi",
        "kq_lo",
        "kq_max",
        "kq_min",
        "table",
        "zone2",
    )

    def __init__(
        self,
        curve: OpenWaterCurve,
        diameter: float,
        zone2: tuple[float, float] | None = None,
        *,
        blend: float = 0.2,
        kq_floor: float = 0.02,
        min_zone2_width: float = 0.01,
        name: str = "thrust_map.zone2",
        table: OpenWaterCurve | None = None,
        excess: tuple[float, float] | None = None,
    ) -> None:
        self.curve = curve
        self.table = curve if table is None else table
        self._excess = excess
        self._bw1 = 0.0
        self._bw3 = 0.0
        self.zone2: tuple[float, float] | None = None
        self._diameter = float(diameter)
        self._d4 = self._diameter**4 / (4.0 * math.pi**2)  # D^4/(4 pi^2): c = rho D^4 |w| w/(4 pi^2) (M23)
        self._d5 = self._diameter**5 / (
            4.0 * math.pi**2
        )  # D^5/(4 pi^2): K_Q_hat = Q/(rho D^5 |w| w/(4 pi^2)) (M19)
        self._blend = float(blend)
        j = [float(x) for x in curve.j]
        kq = [float(x) for x in curve.kq]
        self._j = j
        self._kq = kq
        self._kt = [float(x) for x in curve.kt]
        self.kq_min = min(kq)
        self.kq_max = max(kq)
        ref_kq = [float(x) for x in self.table.kq]
        self._floor = kq_floor * max(abs(x) for x in ref_kq)
        sign = 1.0 if kq[0] >= kq[-1] else -1.0
        self._sign = sign
        k = [sign * x for x in kq]  # falls overall
        n = len(j)
        if zone2 is None:
            a = 0
            while a + 1 < n and k[a + 1] < k[a]:
                a += 1
            if a == n - 1:  # strictly monotone: no zone 2
                self._no_zone2(j, k)
                return
            b = n - 1
            while b > 0 and k[b - 1] > k[b]:
                b -= 1
            khi = max(k[a:])
            klo = min(k[: b + 1])
            width_min = min_zone2_width * (max(ref_kq) - min(ref_kq))
            if khi - klo < width_min:
                pad = 0.5 * (width_min - (khi - klo))
                khi = min(khi + pad, k[0])
                klo = max(klo - pad, k[-1])
            j_lo = self._invert_nodes(khi, j[: a + 1], k[: a + 1])
            j_hi = self._invert_nodes(klo, j[b:], k[b:])
        else:
            j_lo, j_hi = float(zone2[0]), float(zone2[1])
            t_lo, t_hi = self.table.j_min, self.table.j_max
            if not (t_lo <= j_lo < j_hi <= t_hi):
                raise ParameterError(
                    name,
                    [j_lo, j_hi],
                    f"must satisfy {t_lo:g} <= j_lo < j_hi <= {t_hi:g} (the J range of the table)",
                )
            khi = interp_clamped(j_lo, j, k)
            klo = interp_clamped(j_hi, j, k)
            left = [*k[: bisect.bisect_left(j, j_lo)], khi]
            right = [klo, *k[bisect.bisect_right(j, j_hi) :]]
            inner = [x for jj, x in zip(j, k, strict=True) if j_lo <= jj <= j_hi] + [khi, klo]
            mono = all(x > y for x, y in itertools.pairwise(left)) and all(
                x > y for x, y in itertools.pairwise(right)
            )
            unique = khi >= max(inner) and klo <= min(inner)
            if not mono or not unique:
                raise ParameterError(
                    name,
                    [j_lo, j_hi],
                    "K_Q must be strictly monotone outside zone 2 and not repeat there a value of zone 2",
                )
        self.zone2 = (j_lo, j_hi)
        self.kq_hi = khi
        self.kq_lo = klo
        self.j_rep = min(max(0.0, j_lo), j_hi)
        # branches for the inverse (in oriented k, falling), as increasing-in-k lists
        b1j = [jj for jj in j if jj < j_lo] + [j_lo]
        b1k = [x for jj, x in zip(j, k, strict=True) if jj < j_lo] + [khi]
        b3j = [j_hi] + [jj for jj in j if jj > j_hi]
        b3k = [klo] + [x for jj, x in zip(j, k, strict=True) if jj > j_hi]
        self._b1j, self._b1k = b1j[::-1], b1k[::-1]
        self._b3j, self._b3k = b3j[::-1], b3k[::-1]
        # blend ramps just outside zone 2 (capped by the room zones 1 and 3 have)
        bw = blend * (khi - klo)
        self._bw1 = max(0.0, min(bw, max(k) - khi))
        self._bw3 = max(0.0, min(bw, klo - min(k)))
        self._gqt_rep = self.gqt_bounded(self.j_rep)  # G_b(j_rep) of zone 2 (M21), a constant

    def _no_zone2(self, j: list[float], k: list[float]) -> None:
        self.zone2 = None
        self.kq_hi = math.nan
        self.kq_lo = math.nan
        self.j_rep = min(max(0.0, j[0]), j[-1])
        self._b1j, self._b1k = j[::-1], k[::-1]
        self._b3j, self._b3k = self._b1j, self._b1k
        self._gqt_rep = self.gqt_bounded(self.j_rep)

    @staticmethod
    def _invert_nodes(kv: float, js: list[float], ks: list[float]) -> float:
        """J on a strictly falling run (js, ks) where k = kv (clamped to the run)."""
        return interp_clamped(kv, ks[::-1], js[::-1])

    @property
    def diameter(self) -> float:
        """D [m]."""
        return self._diameter

    @property
    def blend_band(self) -> tuple[float, float]:
        """(low, high) K_Q of the blend ramps around zone 2 (in the table's falling orientation).

        Outside this band the exact inverse holds (zones 1 and 3); inside zone 2 J_hat = j_rep.
        (nan, nan) without zone 2.
        """
        return (self.kq_lo - self._bw3, self.kq_hi + self._bw1)

    def kq_hat(self, omega_hat: float, torque_hat: float, density: float) -> float:
        """K_Q_hat of M19 (001 eq. 27), clamped to [kq_min, kq_max]; no NaN at omega_hat = 0.

        At omega_hat = 0 the ratio is +-inf (the clamp's limit) or, with Qp_hat = 0
        too, undefined: then the K_Q of J = j_rep is returned.
        """
        num = torque_hat
        den = density * abs(omega_hat) * omega_hat * self._d5
        if den == 0.0:  # omega_hat = 0, or |omega_hat| omega_hat underflowed (its sign still counts)
            if num == 0.0:
                return self.kq_at(self.j_rep)
            return self.kq_max if (num > 0.0) == (omega_hat >= 0.0) else self.kq_min
        k = num / den  # may be +-inf for a tiny den: clamped below
        if k >= self.kq_max:
            return self.kq_max
        if k <= self.kq_min:
            return self.kq_min
        return k

    def kq_at(self, j: float) -> float:
        """K_Q(J) of the table [-] (linear, clamped)."""
        return interp_clamped(j, self._j, self._kq)

    def kt_at(self, j: float) -> float:
        """K_T(J) of the table [-] (linear, clamped)."""
        return interp_clamped(j, self._j, self._kt)

    def invert(self, kq: float) -> tuple[float, int]:
        """(J_hat, zone) for a K_Q value (M20 with the blend; K_Q clamped to the table range)."""
        j_hat, zone, _, _ = self._locate(kq)
        return j_hat, zone

    def _locate(self, kq: float) -> tuple[float, int, float, float]:
        """(J_hat, zone, J of the inverse branch, weight s of the branch vs j_rep in [0, 1])."""
        k = self._sign * kq
        if self.zone2 is None:
            jv = interp_clamped(k, self._b1k, self._b1j)
            return jv, (1 if jv < self.j_rep else 3), jv, 1.0
        jr = self.j_rep
        if k > self.kq_hi:
            jv = interp_clamped(k, self._b1k, self._b1j)
            bw = self._bw1
            if k < self.kq_hi + bw:
                w = _smoothstep((k - self.kq_hi) / bw)
                return jr + w * (jv - jr), 1, jv, w
            return jv, 1, jv, 1.0
        if k < self.kq_lo:
            jv = interp_clamped(k, self._b3k, self._b3j)
            bw = self._bw3
            if k > self.kq_lo - bw:
                w = _smoothstep((self.kq_lo - k) / bw)
                return jr + w * (jv - jr), 3, jv, w
            return jv, 3, jv, 1.0
        return jr, 2, jr, 0.0

    def gqt_bounded(self, j: float) -> float:
        """G_b(J) = K_T / (D K_Qb) [1/m] (M21 with |K_Q| floored, see the module docstring)."""
        kq = self.kq_at(j)
        floor = self._floor
        if abs(kq) < floor:
            kq = floor if (kq > 0.0 or (kq == 0.0 and self._sign > 0.0)) else -floor
        return self.kt_at(j) / (self._diameter * kq)

    def evaluate(self, omega_hat: float, torque_hat: float, density: float) -> MapResult:
        """M19–M23 on this curve at (omega_hat [rad/s], Qp_hat [N m]); see the module docstring."""
        kq = self.kq_hat(omega_hat, torque_hat, density)
        j_hat, zone, j_b, w = self._locate(kq)
        d = self._diameter
        c = density * self._d4 * abs(omega_hat) * omega_hat
        # zones 1 and 3: j_b is the exact inverse, K_Q(j_b) = K_Q_hat, so Qp_hat G_QT(j_b) = c K_T(j_b)
        if w == 1.0:
            thrust = c * self.kt_at(j_b)
        else:
            # zone 2: 001 eq. 28, Qp_hat G_QT(0); joined smoothly to the zone-1/3 thrust just outside
            inner = c * d * kq * self.gqt_bounded(self.j_rep)
            thrust = inner if w == 0.0 else (1.0 - w) * inner + w * c * self.kt_at(j_b)
        ex = self._excess
        if ex is not None:
            # torque beyond the clamp of M19 (omega_hat ~ 0 against the inflow): G_QT at beta = +-90 deg
            rest = torque_hat - c * d * kq
            if rest != 0.0:
                thrust += rest * (ex[0] if j_b <= self._j[0] else ex[1])
        u_a = advance_speed_estimate(j_hat, omega_hat, d)
        return MapResult(thrust=thrust, j_hat=j_hat, u_a_hat=u_a, zone=zone, kq_hat=kq)

    def evaluate_fast(
        self, omega_hat: float, torque_hat: float, density: float
    ) -> tuple[float, float, float, int]:
        """(thrust, J_hat, u_a_hat, zone) of :meth:`evaluate`, bit for bit, with its steps inlined.

        The per-sample form (one call, no result object); :meth:`evaluate` is the plain reference
        and test/core/test_thrust_map.py holds the two equal on random inputs.
        """
        den = density * abs(omega_hat) * omega_hat * self._d5
        if den == 0.0:  # omega_hat = 0 (or underflow): the reference's special case
            res = self.evaluate(omega_hat, torque_hat, density)
            return res.thrust, res.j_hat, res.u_a_hat, res.zone
        kq = torque_hat / den  # M19, clamped
        if kq >= self.kq_max:
            kq = self.kq_max
        elif kq <= self.kq_min:
            kq = self.kq_min
        k = self._sign * kq
        jr = self.j_rep
        w = 1.0
        zone = 0
        if self.zone2 is None or k > self.kq_hi:
            xs, ys, zone = self._b1k, self._b1j, 1
        elif k < self.kq_lo:
            xs, ys, zone = self._b3k, self._b3j, 3
        else:
            xs = ys = self._b1k
        if zone:  # J of the inverse branch (interp_clamped inlined)
            if k <= xs[0]:
                jv = ys[0]
            elif k >= xs[-1]:
                jv = ys[-1]
            else:
                i = bisect.bisect_right(xs, k) - 1
                x0 = xs[i]
                jv = ys[i] + (k - x0) / (xs[i + 1] - x0) * (ys[i + 1] - ys[i])
            j_hat = jv
            if self.zone2 is None:
                zone = 1 if jv < jr else 3
            elif zone == 1:
                bw = self._bw1
                if k < self.kq_hi + bw:
                    x = (k - self.kq_hi) / bw
                    w = 0.0 if x <= 0.0 else 1.0 if x >= 1.0 else x * x * (3.0 - 2.0 * x)
                    j_hat = jr + w * (jv - jr)
            else:
                bw = self._bw3
                if k > self.kq_lo - bw:
                    x = (self.kq_lo - k) / bw
                    w = 0.0 if x <= 0.0 else 1.0 if x >= 1.0 else x * x * (3.0 - 2.0 * x)
                    j_hat = jr + w * (jv - jr)
        else:
            j_hat = jv = jr
            zone = 2
            w = 0.0
        d = self._diameter
        c = density * self._d4 * abs(omega_hat) * omega_hat
        if w == 1.0:
            jt, kt = self._j, self._kt
            if jv <= jt[0]:
                kt_b = kt[0]
            elif jv >= jt[-1]:
                kt_b = kt[-1]
            else:
                i = bisect.bisect_right(jt, jv) - 1
                x0 = jt[i]
                kt_b = kt[i] + (jv - x0) / (jt[i + 1] - x0) * (kt[i + 1] - kt[i])
            thrust = c * kt_b
        else:
            inner = c * d * kq * self._gqt_rep
            thrust = inner if w == 0.0 else (1.0 - w) * inner + w * c * self.kt_at(jv)
        ex = self._excess
        if ex is not None:
            rest = torque_hat - c * d * kq
            if rest != 0.0:
                thrust += rest * (ex[0] if jv <= self._j[0] else ex[1])
        return thrust, j_hat, j_hat * omega_hat * d / (2.0 * math.pi), zone


class ThrustMap:
    """M19–M23 for a propeller: one :class:`CurveMap` per shaft direction.

    ``ThrustMap(propeller, params=ThrustMapParams())``; :meth:`evaluate` takes
    omega_hat [rad/s] and Qp_hat [N m] and returns a :class:`MapResult`.  The
    forward curve is used for omega_hat >= 0, the reverse one otherwise.
    """

    __slots__ = ("_density", "_diameter", "beta_gains", "forward", "params", "propeller", "reverse")

    def __init__(self, propeller: OpenWaterPropeller, params: ThrustMapParams | None = None) -> None:
        if not isinstance(propeller, OpenWaterPropeller):
            raise ParameterError("propeller", propeller, "must be an OpenWaterPropeller")
        p = ThrustMapParams() if params is None else params
        self.params = p
        self.propeller = propeller
        ext = extend_tables(propeller) if p.extend else propeller
        g_up, g_dn = beta_gains(propeller, p.kq_floor) if p.extend else (0.0, 0.0)
        self.beta_gains = (g_up, g_dn)
        excess_f = (g_dn, g_up) if p.extend else None  # J -> -inf: beta -> -90 deg; +inf: +90 deg
        excess_r = (g_up, g_dn) if p.extend else None  # J -> -inf: beta -> +90 deg; +inf: 270 deg
        self.forward = self._curve_map(ext.forward, propeller.forward, p.forward_zone2, "forward", excess_f)
        self.reverse = self._curve_map(ext.reverse, propeller.reverse, p.reverse_zone2, "reverse", excess_r)
        self._density = propeller.water_density
        self._diameter = propeller.diameter

    def _curve_map(
        self,
        curve: OpenWaterCurve,
        table: OpenWaterCurve,
        zone2: tuple[float, float] | None,
        direction: str,
        excess: tuple[float, float] | None,
    ) -> CurveMap:
        p = self.params
        return CurveMap(
            curve,
            self.propeller.diameter,
            zone2,
            blend=p.blend,
            kq_floor=p.kq_floor,
            min_zone2_width=p.min_zone2_width,
            name=f"thrust_map.{direction}_zone2",
            table=table,
            excess=excess,
        )

    def curve_map(self, omega_hat: float) -> CurveMap:
        """The map of the curve for the sign of ``omega_hat`` (forward for >= 0)."""
        return self.forward if omega_hat >= 0.0 else self.reverse

    def evaluate(self, omega_hat: float, torque_hat: float) -> MapResult:
        """M19–M23 at (omega_hat [rad/s], Qp_hat [N m]); finite for every finite input."""
        cm = self.forward if omega_hat >= 0.0 else self.reverse
        return cm.evaluate(omega_hat, torque_hat, self._density)


@dataclass(frozen=True, slots=True)
class GqtError:
    """Largest relative error |G(J_hat(K_Q(J))) - G_QT(J)| / |G_QT(J)| over one table [-].

    ``max_error`` and where (``j_at``); over the J where |K_Q| is above the
    floor (G_QT itself is singular elsewhere); ``zone2`` of the curve.
    """

    max_error: float
    j_at: float
    zone2: tuple[float, float] | None


def g_qt_error(
    propeller: OpenWaterPropeller, params: ThrustMapParams | None = None, points: int = 2001
) -> dict[str, GqtError]:
    """Per direction ("forward", "reverse") the G_QT approximation error of the map (001 §V-B).

    For each J of a fine grid over the table the torque of that J is fed to the
    map (omega_hat = 1 rad/s forward, -1 reverse) and the effective gain
    T_hat / Qp_hat is compared with G_QT(J).  001 reports about 8 % (omega >= 0)
    and 13 % (omega < 0) for its propeller.
    """
    tmap = ThrustMap(propeller, params)
    out: dict[str, GqtError] = {}
    rho, d = propeller.water_density, propeller.diameter
    for key, cm, om in (("forward", tmap.forward, 1.0), ("reverse", tmap.reverse, -1.0)):
        js: FloatArray = np.linspace(cm.table.j_min, cm.table.j_max, points)
        worst, at = 0.0, float(js[0])
        c = rho * d**4 * abs(om) * om / (4.0 * math.pi**2)
        for jv in js:
            kq = cm.kq_at(float(jv))
            if abs(kq) < cm._floor:
                continue
            q = c * d * kq
            t_true = c * cm.kt_at(float(jv))
            res = tmap.evaluate(om, q)
            g_true = t_true / q
            err = abs(res.thrust / q - g_true) / abs(g_true) if g_true != 0.0 else abs(res.thrust / q)
            if err > worst:
                worst, at = err, float(jv)
        out[key] = GqtError(max_error=worst, j_at=at, zone2=cm.zone2)
    return out
