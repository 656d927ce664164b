"""Exact step matrices of a 2x2 linear system, x' = A x + v(t) with v linear over the step (M17–M18).

x(h) = E x(0) + P v(0) + K (v(h) - v(0)) with E = exp(hA), P = h phi1(hA), K = h phi2(hA),
phi1(z) = (e^z - 1)/z, phi2(z) = (e^z - 1 - z)/z^2.  Two forms of the same three matrices:

- :func:`linear_step_matrices`, the reference: scaling and squaring of the Taylor series (any
  spectrum, no cancellation; about 20 us in CPython).
- :func:`step_matrices`, the fast form the observer calls: closed form (Sylvester's formula).
  Every f(hA) of a 2x2 matrix is alpha I + beta hA; with s = tr(hA)/2, delta^2 = s^2 - det(hA)
  (real or imaginary delta; eigenvalues mu = s +- delta, the smaller real one as det/mu_large),
  beta is the divided difference f[mu1, mu2] and alpha = f(mu1) - mu1 beta at the real eigenvalue
  of the smaller modulus, or Re f(mu1) - s beta for a complex pair.  exp uses e^s cosh(delta),
  e^s sinh(delta)/delta; phi1[mu1, mu2] = exp[0, mu1, mu2] and phi2[mu1, mu2] = exp[0, 0, mu1, mu2]
  are taken over the widest pair of their points (so no difference of nearly equal numbers),
  phi1 through expm1, and phi2 by its series near 0; when the spectral radius of hA is at most
  1/4 all three come from the series of phi2 (Cayley–Hamilton: M^2 = tr(M) M - det(M) I).
  Real distinct, complex, repeated and stiff eigenvalues alike; test/core/test_step_matrices.py
  holds it against the reference for h from 1 us to 0.1 s.

Matrices are row-major 4-tuples (m00, m01, m10, m11); h [s], A [1/s].
"""

from __future__ import annotations

import math

__all__ = ["Mat2", "StepMatrixFunction", "linear_step_matrices", "step_matrices"]

Mat2 = tuple[float, float, float, float]
"""A row-major 2x2 matrix (m00, m01, m10, m11)."""

_SERIES_RADIUS = 0.25
"""Spectral radius of hA up to which :func:`step_matrices` sums the series (else closed form)."""

# 1/(k+2)! for the series of phi2: 13 terms for |z| <= 1/4 (the last below 1e-18), 10 for |z| <= 1/8
_PHI2_COEF = tuple(1.0 / math.factorial(k + 2) for k in range(13))
_PHI2_SHORT = tuple(1.0 / math.factorial(k + 2) for k in reversed(range(10)))


def _mul(x: Mat2, y: Mat2) -> Mat2:
    return (
        x[0] * y[0] + x[1] * y[2],
        x[0] * y[1] + x[1] * y[3],
        x[2] * y[0] + x[3] * y[2],
        x[2] * y[1] + x[3] * y[3],
    )


def _add(x: Mat2, y: Mat2, cx: float = 1.0, cy: float = 1.0) -> Mat2:
    return (cx * x[0] + cy * y[0], cx * x[1] + cy * y[1], cx * x[2] + cy * y[2], cx * x[3] + cy * y[3])


def linear_step_matrices(a: Mat2, h: float) -> tuple[Mat2, Mat2, Mat2]:
    """E = exp(hA), P = h phi1(hA), K = h phi2(hA) of a 2x2 matrix ``a`` (row-major), ``h`` [s].

    x(h) = E x(0) + P v(0) + K (v(h) - v(0)) solves x' = A x + v(t) exactly for
    v linear in t.  Computed by scaling and squaring, which has no
    cancellation for any spectrum (stiff, complex, repeated eigenvalues):
    M = hA / 2^s with |M| <= 1/4, Taylor series of exp, phi1, phi2 to order 12,
    then s times exp(2M) = exp(M)^2, phi1(2M) = (exp(M) + I) phi1(M) / 2,
    phi2(2M) = (phi1(M)^2 + 2 phi2(M)) / 4.  The reference of :func:`step_matrices`.
    """
    a00, a01, a10, a11 = a
    norm = max(abs(a00) + abs(a01), abs(a10) + abs(a11)) * h
    s = 0
    while norm > 0.25:
        norm *= 0.5
        s += 1
    sc = h / 2.0**s
    m: Mat2 = (a00 * sc, a01 * sc, a10 * sc, a11 * sc)
    eye: Mat2 = (1.0, 0.0, 0.0, 1.0)
    # Horner-free accumulation of sum M^n c_n for the three series
    e = eye
    p1 = eye
    p2: Mat2 = (0.5, 0.0, 0.0, 0.5)
    power = eye
    fact = 1.0
    for n in range(1, 13):
        power = _mul(power, m)
        fact *= n
        e = _add(e, power, 1.0, 1.0 / fact)
        p1 = _add(p1, power, 1.0, 1.0 / (fact * (n + 1)))
        p2 = _add(p2, power, 1.0, 1.0 / (fact * (n + 1) * (n + 2)))
    for _ in range(s):
        p2 = _add(_mul(p1, p1), p2, 0.25, 0.5)
        p1 = _mul(_add(e, eye), p1)
        p1 = (0.5 * p1[0], 0.5 * p1[1], 0.5 * p1[2], 0.5 * p1[3])
        e = _mul(e, e)
    return e, (h * p1[0], h * p1[1], h * p1[2], h * p1[3]), (h * p2[0], h * p2[1], h * p2[2], h * p2[3])


# ---------------------------------------------------------------------------
# scalar functions
# ---------------------------------------------------------------------------


def _phi1(x: float) -> float:
    """(e^x - 1)/x, 1 at 0 (real)."""
    return math.expm1(x) / x if x else 1.0


def _phi2_from(x: float, phi1: float) -> float:
    """(e^x - 1 - x)/x^2 (real) given phi1(x): the series for |x| <= 1/8, else (phi1 - 1)/x."""
    if abs(x) <= 0.125:
        acc = 0.0
        for c in _PHI2_SHORT:
            acc = acc * x + c
        return acc
    return (phi1 - 1.0) / x


def _cexpm1(z: complex) -> complex:
    """e^z - 1 without cancellation for small |z| (complex)."""
    x, y = z.real, z.imag
    s = math.sin(0.5 * y)
    return complex(math.expm1(x) * math.cos(y) - 2.0 * s * s, math.exp(x) * math.sin(y))


def _cphi1(z: complex) -> complex:
    return _cexpm1(z) / z if z else 1.0 + 0.0j


def _cphi2(z: complex) -> complex:
    if abs(z) <= 0.125:
        acc = 0.0j
        for c in _PHI2_SHORT:
            acc = acc * z + c
        return acc
    return (_cexpm1(z) / z - 1.0) / z


# ---------------------------------------------------------------------------
# the closed form
# ---------------------------------------------------------------------------


def _series(t: float, d: float) -> tuple[float, float, float, float, float, float]:
    """(alpha, beta) of exp, phi1, phi2 at M with tr M = t, det M = d, spectral radius <= 1/4.

    phi2(M) = sum M^k/(k+2)! with M^k = a_k I + b_k M (a_{k+1} = -d b_k, b_{k+1} = a_k + t b_k),
    then phi1(M) = I + M phi2(M) and exp(M) = I + M phi1(M), M (aI + bM) = -d b I + (a + t b) M.
    """
    a2 = b2 = 0.0
    ak, bk = 1.0, 0.0
    for c in _PHI2_COEF:
        a2 += c * ak
        b2 += c * bk
        ak, bk = -d * bk, ak + t * bk
    a1, b1 = 1.0 - d * b2, a2 + t * b2
    return 1.0 - d * b1, a1 + t * b1, a1, b1, a2, b2


def _real_pair(s: float, dl: float, det: float) -> tuple[float, float, float, float, float, float]:
    """(alpha, beta) of exp, phi1, phi2 for the real eigenvalues s +- dl of M (dl >= 0, det(M) = det).

    alpha = f(m) - m beta at the eigenvalue m of the smaller modulus (for a stable M both terms
    are positive); beta over the widest pair of {0, m1, m2}.
    """
    m2 = s - dl if s < 0.0 else s + dl  # the larger modulus
    m1 = det / m2 if m2 else 0.0  # the smaller, from the product (no cancellation of s + dl)
    d12 = 2.0 * dl if s < 0.0 else -2.0 * dl  # m1 - m2, exactly as the discriminant gives it
    e2 = math.exp(m2)
    e1 = math.exp(m1)
    # exp[m1, m2]: the plain difference when e1/e2 >= 2, else through expm1
    ex_o = (e1 - e2) / d12 if dl > 0.35 else e2 * _phi1(d12)
    f1a = math.expm1(m1) / m1 if m1 else 1.0
    f2a = _phi2_from(m1, f1a)
    if abs(m2) >= 2.0 * dl:  # the widest pair is (0, m2)
        p1_o = (ex_o - f1a) / m2  # exp[0, m1, m2]
        p2_o = (p1_o - f2a) / m2  # exp[0, 0, m1, m2]
    else:  # (m1, m2): opposite signs
        f1b = math.expm1(m2) / m2
        p1_o = (f1a - f1b) / d12
        p2_o = (f2a - _phi2_from(m2, f1b)) / d12
    return e1 - m1 * ex_o, ex_o, f1a - m1 * p1_o, p1_o, f2a - m1 * p2_o, p2_o


def _complex_pair(s: float, om: float) -> tuple[float, float, float, float, float, float]:
    """(alpha, beta) of exp, phi1, phi2 for the eigenvalues s +- i om of M (om > 0)."""
    es = math.exp(s)
    ex_e = es * math.cos(om)
    ex_o = es * math.sin(om) / om
    m1 = complex(s, om)
    f1 = _cphi1(m1)
    f2 = _cphi2(m1)
    r = abs(m1)
    if r >= 2.0 * om:
        m2 = m1.conjugate()
        p1c = (ex_o - f1) / m2
        p1_o = p1c.real
        p2_o = ((p1_o - f2) / m2).real
    else:
        p1_o = f1.imag / om
        p2_o = f2.imag / om
    return ex_e - s * ex_o, ex_o, f1.real - s * p1_o, p1_o, f2.real - s * p2_o, p2_o


def step_matrices(a: Mat2, h: float) -> tuple[Mat2, Mat2, Mat2]:
    """E = exp(hA), P = h phi1(hA), K = h phi2(hA) in closed form (see the module docstring).

    The same matrices as :func:`linear_step_matrices`, at a fraction of the cost.
    """
    a00, a01, a10, a11 = a
    s = 0.5 * h * (a00 + a11)
    det = h * h * (a00 * a11 - a01 * a10)
    hd = 0.5 * h * (a00 - a11)
    q = hd * hd + h * h * (a01 * a10)  # s^2 - det without its cancellation
    if q >= 0.0:
        dl = math.sqrt(q)
        radius = abs(s) + dl
        if radius <= _SERIES_RADIUS:
            ce, be, c1, b1, c2, b2 = _series(2.0 * s, det)
        else:
            ce, be, c1, b1, c2, b2 = _real_pair(s, dl, det)
    else:
        om = math.sqrt(-q)
        if math.hypot(s, om) <= _SERIES_RADIUS:
            ce, be, c1, b1, c2, b2 = _series(2.0 * s, det)
        else:
            ce, be, c1, b1, c2, b2 = _complex_pair(s, om)
    be *= h
    b1 *= h * h
    c1 *= h
    b2 *= h * h
    c2 *= h
    return (
        (ce + be * a00, be * a01, be * a10, ce + be * a11),
        (c1 + b1 * a00, b1 * a01, b1 * a10, c1 + b1 * a11),
        (c2 + b2 * a00, b2 * a01, b2 * a10, c2 + b2 * a11),
    )


class StepMatrixFunction:
    """:func:`step_matrices` of one fixed ``a``, as a function of ``h`` [s] alone.

    For a matrix with real eigenvalues of one sign, apart (as the observer's), the eigenvalues are
    found once (the smaller as det/lambda_large) and, for h where every branch of
    :func:`_real_pair` is the same (both |h lambda| beyond the series, h lambda of the smaller beyond
    1/8, the eigenvalues at least 0.35/h apart), the closed form is evaluated without the branch
    tests: the same formulas, a third fewer operations.  Any other h goes to :func:`step_matrices`.
    """

    __slots__ = ("_a", "_h_min", "_l1", "_l2")

    def __init__(self, a: Mat2) -> None:
        self._a = a
        a00, a01, a10, a11 = a
        s = 0.5 * (a00 + a11)
        hd = 0.5 * (a00 - a11)
        q = hd * hd + a01 * a10
        det = a00 * a11 - a01 * a10
        self._h_min = math.inf
        self._l1 = self._l2 = 0.0
        if q > 0.0 and det > 0.0 and s != 0.0:  # real, distinct, of one sign
            dl = math.sqrt(q)
            l2 = s - dl if s < 0.0 else s + dl
            l1 = det / l2
            self._l1, self._l2 = l1, l2
            # the h from which _real_pair takes one branch: |m1| > 1/8, m1 - m2 > 0.35 (2 dl h > 0.7),
            # the spectral radius |m2| > 1/4 (then |m2| >= 2 dl h holds for one sign)
            self._h_min = 1.000001 * max(0.125 / abs(l1), 0.35 / dl, _SERIES_RADIUS / abs(l2))

    def __call__(self, h: float) -> tuple[Mat2, Mat2, Mat2]:
        """E, P, K at the step ``h`` [s]."""
        if not h > self._h_min:
            return step_matrices(self._a, h)
        m1 = h * self._l1
        m2 = h * self._l2
        e1 = math.exp(m1)
        ex_o = (e1 - math.exp(m2)) / (m1 - m2)
        f1 = math.expm1(m1) / m1
        f2 = (f1 - 1.0) / m1
        p1 = (ex_o - f1) / m2
        p2 = (p1 - f2) / m2
        a00, a01, a10, a11 = self._a
        ce = e1 - m1 * ex_o
        be = ex_o * h
        c1 = (f1 - m1 * p1) * h
        b1 = p1 * h * h
        c2 = (f2 - m1 * p2) * h
        b2 = p2 * h * h
        return (
            (ce + be * a00, be * a01, be * a10, ce + be * a11),
            (c1 + b1 * a00, b1 * a01, b1 * a10, c1 + b1 * a11),
            (c2 + b2 * a00, b2 * a01, b2 * a10, c2 + b2 * a11),
        )
