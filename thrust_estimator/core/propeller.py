"""Open-water propeller characteristics: M1–M5, Wageningen B-series, M16 linear fits.

Advance ratio M1, open-water tables K_T(J), K_Q(J) per shaft direction (M2–M3,
:class:`OpenWaterCurve`, :class:`OpenWaterPropeller`), efficiency M4, G_QT M21, the Wageningen
B-series polynomials, and the linear fit with the quadratic model of 000 (M16:
:func:`quadratic_model` is its one home, :class:`LinearThrustModel`).  Equation numbers are those of
docs/MODEL.md (001 = Pivano, Johansen & Smogeli; 000 = Fossen & Blanke).  Units SI; M16 in n [rev/s].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import (
    ADVANCE_RATIO_RANGE,
    COEFFICIENT_RANGE,
    DIAMETER_RANGE,
    MIN_J_STEP,
    WATER_DENSITY_RANGE,
    build_section,
    check_fields,
    finite,
    param,
    param_mapping,
    positive,
    same_length,
    section,
    strictly_increasing,
)

__all__ = [
    "WAGENINGEN_KQ_TERMS",
    "WAGENINGEN_KT_TERMS",
    "LinearFit",
    "LinearThrustModel",
    "OpenWaterCurve",
    "OpenWaterPropeller",
    "advance_ratio",
    "advance_ratio_of",
    "fit_linear",
    "quadratic_model",
    "wageningen",
]

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | FloatArray

# ---------------------------------------------------------------------------
# Wageningen B-series polynomials at Re = 2e6.
# Source: M. W. C. Oosterveld and P. van Oossanen, "Further computer-analyzed
# data of the Wageningen B-screw series", Int. Shipbuilding Progress 22 (1975),
# as tabulated by M. M. Bernitsas, D. Ray and P. Kinley, "K_T, K_Q and
# efficiency curves for the Wageningen B-series propellers", Univ. of Michigan
# report 237 (1981).  Carried over from shared/reference/wageningen_b_series.tsv.
# Each row is (C, s, t, u, v):  K = sum C * J^s * (P/D)^t * (A_E/A_0)^u * Z^v.
# ---------------------------------------------------------------------------
WAGENINGEN_KT_TERMS: tuple[tuple[float, int, int, int, int], ...] = (
    (+0.00880496, 0, 0, 0, 0),
    (-0.204554, 1, 0, 0, 0),
    (+0.166351, 0, 1, 0, 0),
    (+0.158114, 0, 2, 0, 0),
    (-0.147581, 2, 0, 1, 0),
    (-0.481497, 1, 1, 1, 0),
    (+0.415437, 0, 2, 1, 0),
    (+0.0144043, 0, 0, 0, 1),
    (-0.0530054, 2, 0, 0, 1),
    (+0.0143481, 0, 1, 0, 1),
    (+0.0606826, 1, 1, 0, 1),
    (-0.0125894, 0, 0, 1, 1),
    (+0.0109689, 1, 0, 1, 1),
    (-0.133698, 0, 3, 0, 0),
    (+0.00638407, 0, 6, 0, 0),
    (-0.00132718, 2, 6, 0, 0),
    (+0.168496, 3, 0, 1, 0),
    (-0.0507214, 0, 0, 2, 0),
    (+0.0854559, 2, 0, 2, 0),
    (-0.0504475, 3, 0, 2, 0),
    (+0.010465, 1, 6, 2, 0),
    (-0.00648272, 2, 6, 2, 0),
    (-0.00841728, 0, 3, 0, 1),
    (+0.0168424, 1, 3, 0, 1),
    (-0.00102296, 3, 3, 0, 1),
    (-0.0317791, 0, 3, 1, 1),
    (+0.018604, 1, 0, 2, 1),
    (-0.00410798, 0, 2, 2, 1),
    (-0.000606848, 0, 0, 0, 2),
    (-0.0049819, 1, 0, 0, 2),
    (+0.0025983, 2, 0, 0, 2),
    (-0.000560528, 3, 0, 0, 2),
    (-0.00163652, 1, 2, 0, 2),
    (-0.000328787, 1, 6, 0, 2),
    (+0.000116502, 2, 6, 0, 2),
    (+0.000690904, 0, 0, 1, 2),
    (+0.00421749, 0, 3, 1, 2),
    (+0.0000565229, 3, 6, 1, 2),
    (-0.00146564, 0, 3, 2, 2),
)
"""The 39 K_T terms (C, s, t, u, v) of the Wageningen B-series, Re = 2e6."""

WAGENINGEN_KQ_TERMS: tuple[tuple[float, int, int, int, int], ...] = (
    (+0.00379368, 0, 0, 0, 0),
    (+0.00886523, 2, 0, 0, 0),
    (-0.032241, 1, 1, 0, 0),
    (+0.00344778, 0, 2, 0, 0),
    (-0.0408811, 0, 1, 1, 0),
    (-0.108009, 1, 1, 1, 0),
    (-0.0885381, 2, 1, 1, 0),
    (+0.188561, 0, 2, 1, 0),
    (-0.00370871, 1, 0, 0, 1),
    (+0.00513696, 0, 1, 0, 1),
    (+0.0209449, 1, 1, 0, 1),
    (+0.00474319, 2, 1, 0, 1),
    (-0.00723408, 2, 0, 1, 1),
    (+0.00438388, 1, 1, 1, 1),
    (-0.0269403, 0, 2, 1, 1),
    (+0.0558082, 3, 0, 1, 0),
    (+0.0161886, 0, 3, 1, 0),
    (+0.00318086, 1, 3, 1, 0),
    (+0.015896, 0, 0, 2, 0),
    (+0.0471729, 1, 0, 2, 0),
    (+0.0196283, 3, 0, 2, 0),
    (-0.0502782, 0, 1, 2, 0),
    (-0.030055, 3, 1, 2, 0),
    (+0.0417122, 2, 2, 2, 0),
    (-0.0397722, 0, 3, 2, 0),
    (-0.00350024, 0, 6, 2, 0),
    (-0.0106854, 3, 0, 0, 1),
    (+0.00110903, 3, 3, 0, 1),
    (-0.000313912, 0, 6, 0, 1),
    (+0.0035985, 3, 0, 1, 1),
    (-0.00142121, 0, 6, 1, 1),
    (-0.00383637, 1, 0, 2, 1),
    (+0.0126803, 0, 2, 2, 1),
    (-0.00318278, 2, 3, 2, 1),
    (+0.00334268, 0, 6, 2, 1),
    (-0.00183491, 1, 1, 0, 2),
    (+0.000112451, 3, 2, 0, 2),
    (-0.0000297228, 3, 6, 0, 2),
    (+0.000269551, 1, 0, 1, 2),
    (+0.00083265, 2, 0, 1, 2),
    (+0.00155334, 0, 2, 1, 2),
    (+0.000302683, 0, 6, 1, 2),
    (-0.0001843, 0, 0, 2, 2),
    (-0.000425399, 0, 3, 2, 2),
    (+0.0000869243, 3, 3, 2, 2),
    (-0.0004659, 0, 6, 2, 2),
    (+0.0000554194, 1, 6, 2, 2),
)
"""The 47 K_Q terms (C, s, t, u, v) of the Wageningen B-series, Re = 2e6."""


# ---------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------


def _out(x: FloatArray, scalar: bool) -> ArrayLike:
    """Return a plain float for scalar inputs, the array otherwise."""
    return float(x) if scalar else x


def _is_scalar(*values: Any) -> bool:
    return all(np.ndim(v) == 0 for v in values)


def _arrays_equal(a: tuple[FloatArray, ...], b: tuple[FloatArray, ...]) -> bool:
    """Value equality of tuples of arrays (for the ``__eq__`` of array-holding dataclasses)."""
    return all(x.shape == y.shape and bool(np.array_equal(x, y)) for x, y in zip(a, b, strict=True))


# ---------------------------------------------------------------------------
# M1, B-series
# ---------------------------------------------------------------------------


@overload
def advance_ratio(u_a: float, omega: float, diameter: float) -> float: ...
@overload
def advance_ratio(u_a: FloatArray, omega: ArrayLike, diameter: float) -> FloatArray: ...
@overload
def advance_ratio(u_a: ArrayLike, omega: FloatArray, diameter: float) -> FloatArray: ...
def advance_ratio(u_a: ArrayLike, omega: ArrayLike, diameter: float) -> ArrayLike:
    """Advance ratio J = 2 pi u_a / (omega D)  [-]   (M1, 001 eq. 5).

    ``u_a`` [m/s], ``omega`` [rad/s], ``diameter`` [m].  Vectorised.  Where
    ``omega == 0`` the ratio is undefined: the result is 0 when ``u_a == 0``
    too, and +-inf (the sign of ``u_a``) otherwise.  Never NaN for finite input.
    """
    d = positive("diameter", diameter)
    scalar = _is_scalar(u_a, omega)
    ua = np.asarray(u_a, dtype=np.float64)
    w = np.asarray(omega, dtype=np.float64)
    ua, w = np.broadcast_arrays(ua, w)
    num = 2.0 * math.pi * ua
    den = w * d
    zero = den == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        j = np.where(zero, np.sign(num) * np.inf, num / np.where(zero, 1.0, den))
    j = np.where(zero & (num == 0.0), 0.0, j)
    return _out(np.asarray(j, dtype=np.float64), scalar)


def advance_ratio_of(u_a: float, omega: float, diameter: float) -> float:
    """:func:`advance_ratio` for floats with ``omega * diameter != 0``, without checks (the per-sample
    form; a test holds it against :func:`advance_ratio`)."""
    return 2.0 * math.pi * u_a / (omega * diameter)


def _polynomial(
    terms: tuple[tuple[float, int, int, int, int], ...], j: FloatArray, p: float, a: float, z: float
) -> FloatArray:
    # Collapse the (P/D, A_E/A_0, Z) factors into a cubic in J, then evaluate it.
    poly = [0.0, 0.0, 0.0, 0.0]
    for c, s, t, u, v in terms:
        poly[s] += c * p**t * a**u * z**v
    return np.asarray(poly[0] + j * (poly[1] + j * (poly[2] + j * poly[3])), dtype=np.float64)


@overload
def wageningen(j: float, pitch_ratio: float, area_ratio: float, blades: int) -> tuple[float, float]: ...
@overload
def wageningen(
    j: FloatArray, pitch_ratio: float, area_ratio: float, blades: int
) -> tuple[FloatArray, FloatArray]: ...
def wageningen(
    j: ArrayLike, pitch_ratio: float, area_ratio: float, blades: int
) -> tuple[ArrayLike, ArrayLike]:
    """Wageningen B-series K_T(J) and K_Q(J) at Re = 2e6 (Oosterveld & van Oossanen 1975).

    K = sum C J^s (P/D)^t (A_E/A_0)^u Z^v with the 39 K_T and 47 K_Q terms of
    :data:`WAGENINGEN_KT_TERMS` / :data:`WAGENINGEN_KQ_TERMS`; K_T and K_Q as
    defined in M2–M3.  Vectorised over ``j``.  The polynomials are published for
    J >= 0 and omega > 0 (series range P/D 0.5–1.4, A_E/A_0 0.30–1.05, Z 2–7);
    outside that they are extrapolations.

    ``pitch_ratio`` P/D > 0, ``area_ratio`` A_E/A_0 > 0, ``blades`` Z >= 1.
    """
    p = positive("pitch_ratio", pitch_ratio)
    a = positive("area_ratio", area_ratio)
    z = positive("blades", blades)
    if z < 1.0 or z != math.floor(z):
        raise ParameterError("blades", blades, "must be a whole number >= 1")
    scalar = _is_scalar(j)
    jj = np.asarray(j, dtype=np.float64)
    kt = _polynomial(WAGENINGEN_KT_TERMS, jj, p, a, z)
    kq = _polynomial(WAGENINGEN_KQ_TERMS, jj, p, a, z)
    return _out(kt, scalar), _out(kq, scalar)


# ---------------------------------------------------------------------------
# Open-water tables
# ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, eq=False)
class OpenWaterCurve:
    """K_T(J) and K_Q(J) of one shaft direction as tables over J (M2–M3, 001 eq. 6).

    ``j`` strictly increasing, ``kt`` and ``kq`` of the same length, at least 2
    points, all finite; stored as read-only float64 arrays.  Lookups interpolate
    linearly and clamp to the table ends (the value at ``j_min`` / ``j_max``
    outside the range).
    """

    j: FloatArray = param(
        doc="advance ratios J of the table",
        unit="-",
        kind="float_array",
        min_len=2,
        rule="strictly increasing, steps of at least 1e-06",
        low=ADVANCE_RATIO_RANGE[0],
        high=ADVANCE_RATIO_RANGE[1],
    )
    kt: FloatArray = param(
        doc="K_T(J) (M2)",
        unit="-",
        kind="float_array",
        min_len=2,
        rule="as many values as j, not all 0",
        low=COEFFICIENT_RANGE[0],
        high=COEFFICIENT_RANGE[1],
    )
    kq: FloatArray = param(
        doc="K_Q(J) (M3)",
        unit="-",
        kind="float_array",
        min_len=2,
        rule="as many values as j, not all 0",
        low=COEFFICIENT_RANGE[0],
        high=COEFFICIENT_RANGE[1],
    )

    def __post_init__(self) -> None:
        check_fields(self)
        strictly_increasing("j", self.j, MIN_J_STEP)
        same_length(j=self.j, kt=self.kt, kq=self.kq)
        for name, table in (("kt", self.kt), ("kq", self.kq)):
            if not table.any():  # M19-M23 divide by K_Q and invert K_T / K_Q: a table of zeros has no map
                raise ParameterError(name, f"<{table.size} zeros>", "must not be all 0")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, OpenWaterCurve):
            return NotImplemented
        return _arrays_equal((self.j, self.kt, self.kq), (other.j, other.kt, other.kq))

    def __hash__(self) -> int:
        return hash((self.j.tobytes(), self.kt.tobytes(), self.kq.tobytes()))

    @property
    def j_min(self) -> float:
        """First J of the table [-]."""
        return float(self.j[0])

    @property
    def j_max(self) -> float:
        """Last J of the table [-]."""
        return float(self.j[-1])

    def _interp(self, j: ArrayLike, table: FloatArray) -> ArrayLike:
        scalar = _is_scalar(j)
        jj = np.asarray(j, dtype=np.float64)
        return _out(np.asarray(np.interp(jj, self.j, table), dtype=np.float64), scalar)

    @overload
    def kt_at(self, j: float) -> float: ...
    @overload
    def kt_at(self, j: FloatArray) -> FloatArray: ...
    def kt_at(self, j: ArrayLike) -> ArrayLike:
        """K_T at ``j`` [-] (linear interpolation, clamped to the table ends)."""
        return self._interp(j, self.kt)

    @overload
    def kq_at(self, j: float) -> float: ...
    @overload
    def kq_at(self, j: FloatArray) -> FloatArray: ...
    def kq_at(self, j: ArrayLike) -> ArrayLike:
        """K_Q at ``j`` [-] (linear interpolation, clamped to the table ends)."""
        return self._interp(j, self.kq)

    @overload
    def efficiency(self, j: float) -> float: ...
    @overload
    def efficiency(self, j: FloatArray) -> FloatArray: ...
    def efficiency(self, j: ArrayLike) -> ArrayLike:
        """Open-water efficiency eta_0 = J K_T / (2 pi K_Q) [-]  (M4).

        Defined for J > 0 with K_Q != 0; 0 is returned elsewhere (no NaN).
        """
        scalar = _is_scalar(j)
        jj = np.asarray(j, dtype=np.float64)
        kt = np.interp(jj, self.j, self.kt)
        kq = np.interp(jj, self.j, self.kq)
        ok = (jj > 0.0) & (kq != 0.0)
        eta = np.where(ok, jj * kt / (2.0 * math.pi * np.where(ok, kq, 1.0)), 0.0)
        return _out(np.asarray(eta, dtype=np.float64), scalar)

    @overload
    def gqt(self, j: float, diameter: float) -> float: ...
    @overload
    def gqt(self, j: FloatArray, diameter: float) -> FloatArray: ...
    def gqt(self, j: ArrayLike, diameter: float) -> ArrayLike:
        """Thrust-to-torque ratio G_QT(J) = K_T(J) / (D K_Q(J))  [1/m]  (M21, 001 eq. 28).

        T = Q G_QT(J) at the same J.  Where K_Q(J) == 0 the ratio is undefined
        and 0 is returned (no NaN, no inf).
        """
        d = positive("diameter", diameter)
        scalar = _is_scalar(j)
        jj = np.asarray(j, dtype=np.float64)
        kt = np.interp(jj, self.j, self.kt)
        kq = np.interp(jj, self.j, self.kq)
        ok = kq != 0.0
        g = np.where(ok, kt / (d * np.where(ok, kq, 1.0)), 0.0)
        return _out(np.asarray(g, dtype=np.float64), scalar)

    @classmethod
    def from_wageningen(
        cls, j: FloatArray, pitch_ratio: float, area_ratio: float, blades: int
    ) -> OpenWaterCurve:
        """Tabulate the B-series polynomials (:func:`wageningen`) at the given ``j``."""
        jj = np.asarray(j, dtype=np.float64)
        kt, kq = wageningen(jj, pitch_ratio, area_ratio, blades)
        return cls(jj, kt, kq)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str) -> OpenWaterCurve:
        """Build from a mapping with keys ``j``, ``kt``, ``kq``.

        Errors name the dotted YAML path, e.g. ``propeller.forward.j[3]``.
        """
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, list[float]]:
        """The inverse of :meth:`from_mapping`: plain lists of floats."""
        # not param_mapping: the tables are held as arrays and written as lists
        return {"j": self.j.tolist(), "kt": self.kt.tolist(), "kq": self.kq.tolist()}


@dataclass(frozen=True, slots=True)
class OpenWaterPropeller:
    """A propeller described by open-water tables, one per shaft direction.

    ``diameter`` D [m] > 0, ``water_density`` rho [kg/m^3] > 0; ``forward`` is
    used for omega >= 0, ``reverse`` for omega < 0 (001 §IV-B: a propeller is
    generally not symmetric).
    """

    diameter: float = param(doc="D", unit="m", low=DIAMETER_RANGE[0], high=DIAMETER_RANGE[1])
    water_density: float = param(
        doc="rho", unit="kg/m^3", low=WATER_DENSITY_RANGE[0], high=WATER_DENSITY_RANGE[1]
    )
    forward: OpenWaterCurve = section(OpenWaterCurve, doc="K_T, K_Q tables for omega >= 0 (M2-M3)")
    reverse: OpenWaterCurve = section(OpenWaterCurve, doc="K_T, K_Q tables for omega < 0 (M2-M3)")

    def __post_init__(self) -> None:
        check_fields(self)

    def curve(self, omega: float) -> OpenWaterCurve:
        """The curve for the sign of ``omega`` [rad/s]: forward for omega >= 0."""
        return self.forward if omega >= 0.0 else self.reverse

    @overload
    def thrust_torque(self, u_a: float, omega: float) -> tuple[float, float]: ...
    @overload
    def thrust_torque(self, u_a: FloatArray, omega: ArrayLike) -> tuple[FloatArray, FloatArray]: ...
    @overload
    def thrust_torque(self, u_a: ArrayLike, omega: FloatArray) -> tuple[FloatArray, FloatArray]: ...
    def thrust_torque(self, u_a: ArrayLike, omega: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
        """Thrust T [N] and propeller torque Q [N m] at ``u_a`` [m/s], ``omega`` [rad/s].

        M1 for J, then M2–M3 solved for T and Q:
        T = rho D^4 K_T(J) |omega| omega / (4 pi^2),
        Q = rho D^5 K_Q(J) |omega| omega / (4 pi^2),
        with the forward curve for omega >= 0 and the reverse one for omega < 0
        (J clamped to the table ends).  Vectorised; at omega = 0 both are 0.
        """
        scalar = _is_scalar(u_a, omega)
        ua, w = np.broadcast_arrays(np.asarray(u_a, dtype=np.float64), np.asarray(omega, dtype=np.float64))
        d = self.diameter
        stopped = w == 0.0
        with np.errstate(over="ignore"):  # tiny |omega|: J -> +-inf, clamped to the table ends
            j = advance_ratio(ua, w, d)
        j = np.where(stopped, 0.0, j)
        fwd = w >= 0.0
        kt = np.where(fwd, self.forward.kt_at(j), self.reverse.kt_at(j))
        kq = np.where(fwd, self.forward.kq_at(j), self.reverse.kq_at(j))
        scale = self.water_density * d**4 * np.abs(w) * w / (4.0 * math.pi**2)
        t = np.asarray(scale * kt, dtype=np.float64)
        q = np.asarray(scale * d * kq, dtype=np.float64)
        return _out(t, scalar), _out(q, scalar)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "propeller") -> OpenWaterPropeller:
        """Build from keys ``diameter``, ``water_density``, ``forward{j,kt,kq}``, ``reverse{...}``.

        ``data`` is the mapping *under* ``prefix`` (e.g. ``params["propeller"]``);
        errors name the dotted path, e.g. ``propeller.reverse.kq[2]``.
        """
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        return param_mapping(self)


# ---------------------------------------------------------------------------
# M16: linear fits and the quadratic thrust/torque model of 000
# ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class LinearFit:
    """K_T = alpha1 + alpha2 J,  K_Q = beta1 + beta2 J   (000 eq. 103–104), all [-]."""

    alpha1: float
    alpha2: float
    beta1: float
    beta2: float

    def __post_init__(self) -> None:
        for name in ("alpha1", "alpha2", "beta1", "beta2"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))


def fit_linear(curve: OpenWaterCurve, j_min: float | None = None, j_max: float | None = None) -> LinearFit:
    """Least-squares straight lines through K_T(J) and K_Q(J) over [j_min, j_max] (000 eq. 103–104).

    The range defaults to the whole table.  The fit uses the table points inside
    the range plus the interpolated values at its two ends, so any range with
    ``j_min < j_max`` holds at least two points.
    """
    lo = curve.j_min if j_min is None else finite("j_min", j_min)
    hi = curve.j_max if j_max is None else finite("j_max", j_max)
    if not hi > lo:
        raise ParameterError("j_max", hi, f"must be > j_min ({lo:g})")
    inside = curve.j[(curve.j > lo) & (curve.j < hi)]
    js = np.concatenate(([lo], inside, [hi]))
    a = np.column_stack((np.ones_like(js), js))
    (a1, a2), *_ = np.linalg.lstsq(a, curve.kt_at(js), rcond=None)
    (b1, b2), *_ = np.linalg.lstsq(a, curve.kq_at(js), rcond=None)
    return LinearFit(float(a1), float(a2), float(b1), float(b2))


@overload
def quadratic_model(k_nn: float, k_nu: float, n: float, v: float) -> float: ...
@overload
def quadratic_model(k_nn: float, k_nu: float, n: FloatArray, v: ArrayLike) -> FloatArray: ...
@overload
def quadratic_model(k_nn: float, k_nu: float, n: ArrayLike, v: FloatArray) -> FloatArray: ...
def quadratic_model(k_nn: float, k_nu: float, n: ArrayLike, v: ArrayLike) -> ArrayLike:
    """M16 (000 eq. 103–104): k_nn |n| n - k_nu |n| v, ``n`` [rev/s], ``v`` [m/s].

    Thrust with (T_|n|n, T_|n|u), torque with (Q_|n|n, Q_|n|u).  Plain arithmetic: floats in,
    float out; arrays broadcast.
    """
    abs_n: Any = abs(n)
    out: ArrayLike = k_nn * abs_n * n - k_nu * abs_n * v
    return out


@dataclass(frozen=True, slots=True)
class LinearThrustModel:
    """Quadratic thrust and torque model of 000 (M16, 000 eq. 103–104), ``n`` in rev/s.

    T = T_|n|n |n| n - T_|n|u |n| u_p  [N],   Q = Q_|n|n |n| n - Q_|n|u |n| u_p  [N m],
    with ``t_nn`` [kg m], ``t_nu`` [kg], ``q_nn`` [kg m^2], ``q_nu`` [kg m].
    From a linear fit (:meth:`from_fit`): T_|n|n = rho D^4 alpha1,
    T_|n|u = -rho D^3 alpha2, Q_|n|n = rho D^5 beta1, Q_|n|u = -rho D^4 beta2.
    (Substituting J = u_p / (n D) into T = rho D^4 K_T |n| n gives exactly these
    signs for either sign of n; with the usual alpha2, beta2 < 0 all four are > 0.)
    """

    t_nn: float
    t_nu: float
    q_nn: float
    q_nu: float

    def __post_init__(self) -> None:
        for name in ("t_nn", "t_nu", "q_nn", "q_nu"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    @classmethod
    def from_fit(cls, fit: LinearFit, diameter: float, water_density: float) -> LinearThrustModel:
        """Coefficients of M16 from K_T = a1 + a2 J, K_Q = b1 + b2 J, ``diameter`` [m], ``rho``."""
        d = positive("diameter", diameter)
        rho = positive("water_density", water_density)
        return cls(
            t_nn=rho * d**4 * fit.alpha1,
            t_nu=-rho * d**3 * fit.alpha2,
            q_nn=rho * d**5 * fit.beta1,
            q_nu=-rho * d**4 * fit.beta2,
        )

    def _eval(self, kn: float, ku: float, n: ArrayLike, u_p: ArrayLike) -> ArrayLike:
        scalar = _is_scalar(n, u_p)
        nn = np.asarray(n, dtype=np.float64)
        up = np.asarray(u_p, dtype=np.float64)
        return _out(np.asarray(quadratic_model(kn, ku, nn, up), dtype=np.float64), scalar)

    @overload
    def thrust(self, n: float, u_p: float) -> float: ...
    @overload
    def thrust(self, n: FloatArray, u_p: ArrayLike) -> FloatArray: ...
    @overload
    def thrust(self, n: ArrayLike, u_p: FloatArray) -> FloatArray: ...
    def thrust(self, n: ArrayLike, u_p: ArrayLike) -> ArrayLike:
        """T [N] at shaft speed ``n`` [rev/s] and axial flow ``u_p`` [m/s] (M16)."""
        return self._eval(self.t_nn, self.t_nu, n, u_p)

    @overload
    def torque(self, n: float, u_p: float) -> float: ...
    @overload
    def torque(self, n: FloatArray, u_p: ArrayLike) -> FloatArray: ...
    @overload
    def torque(self, n: ArrayLike, u_p: FloatArray) -> FloatArray: ...
    def torque(self, n: ArrayLike, u_p: ArrayLike) -> ArrayLike:
        """Q [N m] at shaft speed ``n`` [rev/s] and axial flow ``u_p`` [m/s] (M16)."""
        return self._eval(self.q_nn, self.q_nu, n, u_p)
