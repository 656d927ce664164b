"""Four-quadrant propeller characteristics: M6–M10 (001 eq. 10–13).

The advance angle beta (M6), the relative velocity (M7), C_T and C_Q (M8) as Fourier series in
beta (M9, :class:`FourQuadrantPropeller`, :func:`fit_fourier`) and their relation to the open-water
K_T, K_Q (M10: :func:`m10_k_per_c`, :func:`m10_c_per_k`, :func:`m10_beta`, the one home of M10).
Units SI: u_a [m/s], omega [rad/s], D [m], rho [kg/m^3], thrust [N], torque [N m], beta [rad].
M10's derivation from M1–M3 and M6–M8 is in docs/MODEL.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.propeller import (
    OpenWaterCurve,
    OpenWaterPropeller,
    _arrays_equal,
    _is_scalar,
    _out,
)
from thrust_estimator.core.validation import (
    DIAMETER_RANGE,
    WATER_DENSITY_RANGE,
    check_fields,
    describe,
    finite_series,
    param,
    positive,
    prefixed,
    require,
    same_length,
)

__all__ = [
    "GRAM_COND_LIMIT",
    "FourQuadrantPropeller",
    "advance_angle",
    "fit_fourier",
    "least_squares",
    "least_squares_reference",
    "m10_beta",
    "m10_c_per_k",
    "m10_k_per_c",
]

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | FloatArray


@overload
def advance_angle(u_a: float, omega: float, diameter: float) -> float: ...
@overload
def advance_angle(u_a: FloatArray, omega: ArrayLike, diameter: float) -> FloatArray: ...
@overload
def advance_angle(u_a: ArrayLike, omega: FloatArray, diameter: float) -> FloatArray: ...
def advance_angle(u_a: ArrayLike, omega: ArrayLike, diameter: float) -> ArrayLike:
    """Advance angle beta = atan2(u_a, 0.7 R omega) [rad] in (-pi, pi]  (M6, 001 eq. 10).

    ``u_a`` [m/s], ``omega`` [rad/s], ``diameter`` D = 2R [m].  Quadrants:
    1st beta in [0, pi/2] (u_a >= 0, omega >= 0), 2nd (pi/2, pi], 3rd (-pi, -pi/2),
    4th [-pi/2, 0).  beta = 0 at u_a = omega = 0.  Vectorised.
    """
    d = positive("diameter", diameter)
    scalar = _is_scalar(u_a, omega)
    ua = np.asarray(u_a, dtype=np.float64)
    w = np.asarray(omega, dtype=np.float64)
    beta = np.arctan2(ua, 0.35 * d * w)
    beta = np.where(beta <= -math.pi, math.pi, beta)  # atan2(-0.0, x < 0) = -pi -> +pi
    return _out(np.asarray(beta, dtype=np.float64), scalar)


@overload
def m10_k_per_c(j: float, sign: float) -> float: ...
@overload
def m10_k_per_c(j: FloatArray, sign: float) -> FloatArray: ...
def m10_k_per_c(j: ArrayLike, sign: float) -> ArrayLike:
    """K per C at advance ratio ``j`` (M10): K = sign(omega) (pi/8) (J^2 + 0.49 pi^2) C. Vectorised.

    ``sign`` is sign(omega), +1 (forward curve) or -1 (reverse curve); the same factor maps
    C_T to K_T and C_Q to K_Q.
    """
    return sign * (math.pi / 8.0) * (j * j + 0.49 * math.pi**2)


def m10_c_per_k(j: float, sign: float) -> float:
    """C per K at advance ratio ``j`` (M10 inverted): C = sign(omega) 8 K / (pi (J^2 + 0.49 pi^2))."""
    return sign * 8.0 / (math.pi * (j * j + 0.49 * math.pi**2))


@overload
def m10_beta(j: float, sign: float) -> float: ...
@overload
def m10_beta(j: FloatArray, sign: float) -> FloatArray: ...
def m10_beta(j: ArrayLike, sign: float) -> ArrayLike:
    """Advance angle beta [rad] of advance ratio ``j`` on the curve of sign(omega) = ``sign`` (M6, M1).

    M6 with u_a = J omega D / (2 pi): beta = atan2(sign J, sign 0.7 pi), in (-pi, pi].
    """
    if _is_scalar(j):
        return math.atan2(sign * float(j), sign * 0.7 * math.pi)
    return np.asarray(
        np.arctan2(sign * np.asarray(j, dtype=np.float64), sign * 0.7 * math.pi), dtype=np.float64
    )


def _series(a: FloatArray, b: FloatArray, beta: FloatArray) -> FloatArray:
    k = np.arange(a.shape[0], dtype=np.float64)
    kb = np.multiply.outer(beta, k)
    return np.asarray(np.cos(kb) @ a + np.sin(kb) @ b, dtype=np.float64)


def _series_at(a: FloatArray, b: FloatArray, beta: ArrayLike) -> ArrayLike:
    """The series of M9 at ``beta`` [rad], a float for a float, an array of its shape otherwise."""
    bb = np.asarray(beta, dtype=np.float64)
    return _out(_series(a, b, bb.reshape(-1)).reshape(bb.shape), _is_scalar(beta))


_SAME = "as many values as a_t"


@dataclass(frozen=True, slots=True, eq=False)
class FourQuadrantPropeller:
    """A propeller described by the Fourier series of C_T(beta) and C_Q(beta) (M9, 001 eq. 13).

    ``diameter`` D [m] > 0, ``water_density`` rho [kg/m^3] > 0; ``a_t``, ``b_t``,
    ``a_q``, ``b_q`` the coefficients A_k, B_k for k = 0..N [-], all of the same
    length (B_0 multiplies sin 0 = 0 and has no effect).
    """

    diameter: float = param(
        doc="propeller diameter D (001 Table I)", unit="m", low=DIAMETER_RANGE[0], high=DIAMETER_RANGE[1]
    )
    water_density: float = param(
        doc="water density rho", unit="kg/m^3", low=WATER_DENSITY_RANGE[0], high=WATER_DENSITY_RANGE[1]
    )
    a_t: FloatArray = param(
        doc="C_T(beta) cosine coefficients A_k, k = 0..N (M9)",
        unit="-",
        kind="float_array",
        key="four_quadrant.a_t",
    )
    b_t: FloatArray = param(
        doc="C_T(beta) sine coefficients B_k (M9)",
        unit="-",
        kind="float_array",
        rule=_SAME,
        key="four_quadrant.b_t",
    )
    a_q: FloatArray = param(
        doc="C_Q(beta) cosine coefficients (M9)",
        unit="-",
        kind="float_array",
        rule=_SAME,
        key="four_quadrant.a_q",
    )
    b_q: FloatArray = param(
        doc="C_Q(beta) sine coefficients (M9)",
        unit="-",
        kind="float_array",
        rule=_SAME,
        key="four_quadrant.b_q",
    )

    def __post_init__(self) -> None:
        check_fields(self)
        same_length(a_t=self.a_t, b_t=self.b_t, a_q=self.a_q, b_q=self.b_q)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FourQuadrantPropeller):
            return NotImplemented
        return (
            self.diameter == other.diameter
            and self.water_density == other.water_density
            and _arrays_equal(
                (self.a_t, self.b_t, self.a_q, self.b_q), (other.a_t, other.b_t, other.a_q, other.b_q)
            )
        )

    def __hash__(self) -> int:
        arrays = (self.a_t, self.b_t, self.a_q, self.b_q)
        return hash((self.diameter, self.water_density, *(a.tobytes() for a in arrays)))

    @property
    def harmonics(self) -> int:
        """N, the highest harmonic of the series."""
        return int(self.a_t.shape[0]) - 1

    @overload
    def ct(self, beta: float) -> float: ...
    @overload
    def ct(self, beta: FloatArray) -> FloatArray: ...
    def ct(self, beta: ArrayLike) -> ArrayLike:
        """Thrust coefficient C_T(beta) [-] (M9), ``beta`` [rad]. Vectorised."""
        return _series_at(self.a_t, self.b_t, beta)

    @overload
    def cq(self, beta: float) -> float: ...
    @overload
    def cq(self, beta: FloatArray) -> FloatArray: ...
    def cq(self, beta: ArrayLike) -> ArrayLike:
        """Torque coefficient C_Q(beta) [-] (M9), ``beta`` [rad]. Vectorised."""
        return _series_at(self.a_q, self.b_q, beta)

    @overload
    def thrust_torque(self, u_a: float, omega: float) -> tuple[float, float]: ...
    @overload
    def thrust_torque(self, u_a: FloatArray, omega: ArrayLike) -> tuple[FloatArray, FloatArray]: ...
    @overload
    def thrust_torque(self, u_a: ArrayLike, omega: FloatArray) -> tuple[FloatArray, FloatArray]: ...
    def thrust_torque(self, u_a: ArrayLike, omega: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
        """Thrust T [N] and torque Q [N m] at ``u_a`` [m/s], ``omega`` [rad/s] (M6–M9).

        T = C_T(beta) 1/2 rho V_r^2 A_0,  Q = C_Q(beta) 1/2 rho V_r^2 A_0 D, in all four
        quadrants.  Continuous everywhere (C_T, C_Q are bounded and V_r^2 -> 0 at
        the origin), 0 at u_a = omega = 0, never NaN for finite input.  Vectorised.
        """
        scalar = _is_scalar(u_a, omega)
        ua, w = np.broadcast_arrays(np.asarray(u_a, dtype=np.float64), np.asarray(omega, dtype=np.float64))
        d = self.diameter
        tip = 0.35 * d * w  # 0.7 R omega
        beta = np.arctan2(ua, tip)
        vr2 = ua * ua + tip * tip
        a0 = math.pi * d * d / 4.0
        dyn = 0.5 * self.water_density * vr2 * a0
        flat = beta.reshape(-1)
        t = dyn * _series(self.a_t, self.b_t, flat).reshape(beta.shape)
        q = dyn * d * _series(self.a_q, self.b_q, flat).reshape(beta.shape)
        return _out(np.asarray(t, dtype=np.float64), scalar), _out(np.asarray(q, dtype=np.float64), scalar)

    @overload
    def kt_kq(self, j: float, reverse: bool) -> tuple[float, float]: ...
    @overload
    def kt_kq(self, j: FloatArray, reverse: bool) -> tuple[FloatArray, FloatArray]: ...
    def kt_kq(self, j: ArrayLike, reverse: bool) -> tuple[ArrayLike, ArrayLike]:
        """Open-water K_T(J), K_Q(J) [-] of one shaft direction (M10).

        ``reverse`` False for omega > 0, True for omega < 0.  With
        s = sign(omega): beta = atan2(s J, s 0.7 pi) (M6 with u_a = J omega D / 2 pi) and
        K = s (pi/8) C(beta) (J^2 + 0.49 pi^2).  Reverse-running K_T, K_Q are then as
        defined by M2–M3 (positive in normal use, e.g. at the bollard).
        """
        scalar = _is_scalar(j)
        jj = np.asarray(j, dtype=np.float64)
        s = -1.0 if reverse else 1.0
        beta = np.asarray(m10_beta(jj, s), dtype=np.float64)
        factor = m10_k_per_c(jj, s)
        flat = beta.reshape(-1)
        kt = factor * _series(self.a_t, self.b_t, flat).reshape(beta.shape)
        kq = factor * _series(self.a_q, self.b_q, flat).reshape(beta.shape)
        return _out(np.asarray(kt, dtype=np.float64), scalar), _out(np.asarray(kq, dtype=np.float64), scalar)

    def to_open_water(self, j_forward: FloatArray, j_reverse: FloatArray) -> OpenWaterPropeller:
        """Tabulate M10 at ``j_forward`` (omega >= 0) and ``j_reverse`` (omega < 0).

        Both strictly increasing, >= 2 points; the result interpolates linearly
        between them (so pick a spacing that resolves the curves, e.g. 0.05).
        """
        jf = np.asarray(j_forward, dtype=np.float64)
        jr = np.asarray(j_reverse, dtype=np.float64)
        with prefixed("forward"):
            forward = OpenWaterCurve(jf, *self.kt_kq(jf, reverse=False))
        with prefixed("reverse"):
            reverse = OpenWaterCurve(jr, *self.kt_kq(jr, reverse=True))
        return OpenWaterPropeller(self.diameter, self.water_density, forward, reverse)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "propeller") -> FourQuadrantPropeller:
        """Build from keys ``diameter``, ``water_density``, ``four_quadrant{a_t, b_t, a_q, b_q}``.

        Errors name the dotted path, e.g. ``propeller.four_quadrant.b_q[4]``.
        """
        diameter = require(data, "diameter", prefix)
        density = require(data, "water_density", prefix)
        fq_prefix = f"{prefix}.four_quadrant"
        fq = require(data, "four_quadrant", prefix)
        coeffs = [require(fq, k, fq_prefix) for k in ("a_t", "b_t", "a_q", "b_q")]
        specs = describe(cls)
        with prefixed(prefix):  # the fields' own rules, named under prefix (not prefix.four_quadrant)
            d = specs["diameter"].check("diameter", diameter)
            rho = specs["water_density"].check("water_density", density)
        with prefixed(fq_prefix):
            return cls(d, rho, *coeffs)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        # not param_mapping: the series sits in its own four_quadrant section, as lists
        return {
            "diameter": self.diameter,
            "water_density": self.water_density,
            "four_quadrant": {
                "a_t": self.a_t.tolist(),
                "b_t": self.b_t.tolist(),
                "a_q": self.a_q.tolist(),
                "b_q": self.b_q.tolist(),
            },
        }


GRAM_COND_LIMIT = 1.0e8
"""Largest condition number of A^T A that :func:`least_squares` solves directly (cond(A) <= 1e4)."""


def least_squares_reference(design: FloatArray, values: FloatArray, what: str) -> FloatArray:
    """min |design x - values| by ``np.linalg.lstsq`` (SVD); InputError ``what`` when rank-deficient."""
    coef, _, rank, _ = np.linalg.lstsq(design, values, rcond=None)
    if rank < design.shape[1]:
        raise InputError(f"{what} (rank {rank} < {design.shape[1]})")
    return np.asarray(coef, dtype=np.float64)


def least_squares(design: FloatArray, values: FloatArray, what: str) -> FloatArray:
    """:func:`least_squares_reference`, fast whatever the BLAS threads do when ``design`` is well conditioned.

    The SVD of a tall, thin matrix (586 x 61 for a series' tables) in a multi-threaded OpenBLAS
    takes about 0.7 s on a loaded 2-core machine against 2 ms on one thread: its threads wait for
    cores. Here the Gram matrix A^T A and A^T y are formed by ``np.einsum`` (numpy's own loops, no
    BLAS), and when cond(A^T A) <= :data:`GRAM_COND_LIMIT` the normal equations are solved with one
    step of refinement on the residual (the semi-normal equations; agreeing with the SVD solution to
    about cond(A) times the rounding); a worse conditioned design goes to the reference.
    """
    gram = np.einsum("ij,ik->jk", design, design)
    eigenvalues = np.linalg.eigvalsh(gram)
    if not eigenvalues[0] > eigenvalues[-1] / GRAM_COND_LIMIT:
        return least_squares_reference(design, values, what)
    coef = np.linalg.solve(gram, np.einsum("ij,i->j", design, values))
    residual = values - np.einsum("ij,j->i", design, coef)
    return np.asarray(coef + np.linalg.solve(gram, np.einsum("ij,i->j", design, residual)), dtype=np.float64)


def fit_fourier(
    beta: FloatArray, values: FloatArray, harmonics: int, weights: FloatArray | None = None
) -> tuple[FloatArray, FloatArray]:
    """Least-squares Fourier series of ``values`` over ``beta`` [rad] (the form of M9).

    Returns ``(a, b)``, each of length ``harmonics + 1``, with b[0] = 0, minimising
    sum_i w_i^2 |values_i - sum_k (a_k cos k beta_i + b_k sin k beta_i)|^2 (``weights`` w_i > 0,
    default 1).  Needs at least 2 N + 1 finite samples of equal length; refuses others with InputError.
    """
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 0:
        raise ParameterError("harmonics", harmonics, "must be a whole number >= 0")
    n = int(harmonics)
    bb = finite_series("beta", beta)
    vv = finite_series("values", values)
    if vv.shape[0] != bb.shape[0]:
        raise InputError(f"values: {vv.shape[0]} samples, but beta has {bb.shape[0]}")
    if bb.shape[0] < 2 * n + 1:
        raise InputError(f"beta: {bb.shape[0]} samples, need at least {2 * n + 1} for {n} harmonics")
    k = np.arange(n + 1, dtype=np.float64)
    kb = np.multiply.outer(bb, k)
    design = np.concatenate((np.cos(kb), np.sin(kb[:, 1:])), axis=1)
    if weights is not None:
        ww = finite_series("weights", weights)
        if ww.shape != bb.shape or not bool(np.all(ww > 0.0)):
            raise InputError(f"weights: must be {bb.shape[0]} values > 0")
        design, vv = design * ww[:, None], vv * ww
    coef = least_squares(design, vv, f"beta: the samples do not determine {n} harmonics")
    a = np.asarray(coef[: n + 1], dtype=np.float64)
    b = np.concatenate(([0.0], coef[n + 1 :])).astype(np.float64)
    return a, b
