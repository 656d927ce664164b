"""The closed-form step matrices against the scaling-and-squaring reference and exact values.

Both closed forms: :func:`step_matrices` and :class:`StepMatrixFunction` (its branch-free path for
a fixed matrix with real eigenvalues of one sign, and its fall-back).

Stated tolerance (normwise, largest entry): |fast - ref| <= 1e-14 max(1, h |A|_1) max(1, |A|_1/rho(A))^2 s
with s = |E| for E and s = max(|P|, h |E|) for P (and K).  The factor h |A|_1 is the reference's own
rounding through its squarings (it squares up to log2(4 h |A|_1) times); |A|_1/rho(A), the
departure from normality, is what the two-term closed form alpha I + beta hA loses (squared near
repeated eigenvalues, through s^2 - det) when |hA| is far above its spectral radius (the observer's
matrix: 1.05, held at 1e-14 below; the strategies go to about 40); P and K are
accurate to their natural scale h |E| (where h omega is near 2 pi k, K is far smaller than that and
neither form has its relative digits).  h runs from 1 us to 0.1 s.
"""

from __future__ import annotations

import math
from decimal import Decimal, getcontext

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrust_estimator.core.step_matrices import Mat2, StepMatrixFunction, linear_step_matrices, step_matrices

H = st.floats(min_value=math.log(1e-6), max_value=math.log(0.1)).map(math.exp)


def _log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=math.log(lo), max_value=math.log(hi)).map(math.exp)


def _similar(d: np.ndarray, angle: float, stretch: float) -> Mat2:
    """S d S^-1 with S a rotation times diag(1, stretch) (condition number stretch)."""
    c, s = math.cos(angle), math.sin(angle)
    sm = np.array([[c, -s], [s, c]]) @ np.diag([1.0, stretch])
    m = sm @ d @ np.linalg.inv(sm)
    return (float(m[0, 0]), float(m[0, 1]), float(m[1, 0]), float(m[1, 1]))


ANGLE = st.floats(min_value=0.0, max_value=math.pi)
STRETCH = st.floats(min_value=0.1, max_value=10.0)
RATE = _log_uniform(1e-2, 1e5)  # |eigenvalue| [1/s]


@st.composite
def real_distinct(draw: st.DrawFn) -> Mat2:
    l1 = -draw(RATE)
    l2 = draw(st.one_of(RATE.map(lambda x: -x), st.floats(min_value=0.0, max_value=50.0)))
    return _similar(np.diag([l1, l2]), draw(ANGLE), draw(STRETCH))


@st.composite
def complex_pair(draw: st.DrawFn) -> Mat2:
    sigma = -draw(RATE) if draw(st.booleans()) else draw(st.floats(min_value=-1.0, max_value=20.0))
    om = draw(RATE)
    return _similar(np.array([[sigma, -om], [om, sigma]]), draw(ANGLE), draw(STRETCH))


@st.composite
def repeated(draw: st.DrawFn) -> Mat2:
    lam = -draw(RATE)
    b = draw(st.sampled_from([0.0, 1.0, -37.0])) * max(1.0, abs(lam))
    return _similar(np.array([[lam, b], [0.0, lam]]), draw(ANGLE), draw(STRETCH))


@st.composite
def stiff(draw: st.DrawFn) -> Mat2:
    fast = -draw(_log_uniform(1e4, 1e5))
    slow = -draw(_log_uniform(1e-2, 10.0))
    return _similar(np.diag([fast, slow]), draw(ANGLE), draw(STRETCH))


def _assert_close(a: Mat2, h: float) -> None:
    norm = max(abs(a[0]) + abs(a[1]), abs(a[2]) + abs(a[3])) * h
    radius = h * max(abs(z) for z in np.linalg.eigvals(np.array(a).reshape(2, 2)))
    departure = norm / radius if radius > 0.25 else 1.0  # at most 1/4: the series, no such loss
    tol = 1e-14 * max(1.0, norm) * max(1.0, departure) ** 2
    want_all = linear_step_matrices(a, h)
    e_norm = max(abs(x) for x in want_all[0])
    for form in (step_matrices(a, h), StepMatrixFunction(a)(h)):
        for k, (got, want) in enumerate(zip(form, want_all, strict=True)):
            scale = max(max(abs(x) for x in want), h * e_norm if k else 0.0, 1e-300)
            err = max(abs(x - y) for x, y in zip(got, want, strict=True))
            assert err <= tol * scale, (a, h, got, want)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(a=st.one_of(real_distinct(), complex_pair(), repeated(), stiff()), h=H)
def test_closed_form_matches_the_reference(a: Mat2, h: float) -> None:
    _assert_close(a, h)


@pytest.mark.parametrize(
    "a",
    [
        (-495.76276771004945, -164.74464579901152, 80.0, -0.1),  # the shipped observer
        (-2.0, 1.0, -1.0, 0.0),  # double eigenvalue -1, not diagonalisable
        (-1.0, -20.0, 20.0, -1.0),  # complex pair
        (-3.0, 0.0, 0.0, -3.0),  # a multiple of I
        (-4.2e4, -164.7, 80.0, -0.1),  # stiff
        (0.0, 1.0, 0.0, 0.0),  # nilpotent
        (0.0, 0.0, 0.0, 0.0),
    ],
)
@pytest.mark.parametrize("h", [1e-6, 1e-4, 1e-3, 5e-3, 5.0e-3 + 1e-9, 2e-2, 0.1])
def test_closed_form_on_named_spectra(a: Mat2, h: float) -> None:
    _assert_close(a, h)


def _exact_triangular(l1: float, l2: float, b: float, h: float) -> tuple[Mat2, Mat2, Mat2]:
    """E, P, K of [[l1, b], [0, l2]] (l1 != l2) from the divided differences of exp, 50 digits.

    f(hA) = [[f(m1), b h f[m1, m2]], [0, f(m2)]] for f = exp, phi1, phi2 (m = h l).
    """
    getcontext().prec = 50
    m1, m2, hd = Decimal(l1) * Decimal(h), Decimal(l2) * Decimal(h), Decimal(h)

    def phi(k: int, m: Decimal) -> Decimal:
        val = m.exp()
        fact = Decimal(1)
        for j in range(k):  # phi_{j+1}(m) = (phi_j(m) - 1/j!) / m
            val = (val - 1 / fact) / m
            fact *= j + 1
        return val

    out = []
    for k in range(3):
        f1, f2 = phi(k, m1), phi(k, m2)
        dd = (f1 - f2) / (m1 - m2)
        scale = hd if k else Decimal(1)
        out.append((float(scale * f1), float(scale * Decimal(b) * hd * dd), 0.0, float(scale * f2)))
    return out[0], out[1], out[2]


@pytest.mark.parametrize(
    ("l1", "l2", "b"),
    [(-28.3, -467.6, 5.0), (-1e-2, -8e4, 1.0), (-3.0, -3.0001, 100.0), (2.0, -7.0, -1.0)],
)
@pytest.mark.parametrize("h", [1e-6, 1e-3, 5e-3, 0.1])
def test_both_forms_match_exact_values(l1: float, l2: float, b: float, h: float) -> None:
    """Triangular matrices, whose step matrices are known exactly.

    The closed form within 1e-14 (normwise), the reference within 1e-14 max(1, h |A|_1).
    """
    a: Mat2 = (l1, b, 0.0, l2)
    want = _exact_triangular(l1, l2, b, h)
    norm = max(abs(l1) + abs(b), abs(l2)) * h
    for form, tol in ((step_matrices, 1e-14), (linear_step_matrices, 1e-14 * max(1.0, norm))):
        for got, w in zip(form(a, h), want, strict=True):
            scale = max(abs(x) for x in w)
            assert max(abs(x - y) for x, y in zip(got, w, strict=True)) <= tol * scale, (form, got, w)


def test_the_fixed_matrix_form_takes_its_own_path_for_the_observer() -> None:
    """The observer's matrix at 5 ms +- jitter: StepMatrixFunction's path, as step_matrices within 1e-15."""
    a: Mat2 = (-495.76276771004945, -164.74464579901152, 80.0, -0.1)
    fn = StepMatrixFunction(a)
    assert fn._h_min < 4.9e-3
    for h in (4.95e-3, 5e-3, 5.05e-3, 2e-2):
        for got, want in zip(fn(h), step_matrices(a, h), strict=True):
            scale = max(abs(x) for x in want)
            assert max(abs(x - y) for x, y in zip(got, want, strict=True)) <= 1e-15 * scale
