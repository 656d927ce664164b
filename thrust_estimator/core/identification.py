"""Identification numerics: shaft friction and inertia (M13) and open-water tables (M1–M3).

From sampled series (numpy arrays, SI units): :func:`identify_friction` fits
M12's kf1..kf4 and J_m by M13 (001 eq. 3–4) given omega_dot;
:func:`fit_friction` does the same on a uniformly sampled run, taking
omega_dot as a Savitzky-Golay derivative (:func:`savgol_derivative`) and
trimming outliers; :func:`identify_open_water` forms K_T(J), K_Q(J) points
(M1–M3) over the :func:`steady_windows` of a run and merges them into a table
per shaft direction.  Reading the series from a bag is
:mod:`thrust_estimator.runs.identify`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import InputError
from thrust_estimator.core.propeller import advance_ratio
from thrust_estimator.core.shaft import Friction
from thrust_estimator.core.validation import finite_series, positive

__all__ = [
    "FrictionFit",
    "OpenWaterPoint",
    "OpenWaterResult",
    "OpenWaterTable",
    "fit_friction",
    "identify_friction",
    "identify_open_water",
    "noise_std",
    "resample_uniform",
    "savgol_derivative",
    "steady_windows",
]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
OpenWaterTable = tuple[FloatArray, FloatArray, FloatArray]
"""(J, K_T, K_Q) of one shaft direction, J strictly increasing."""

_MIN_SAMPLES = 10
"""Fewest samples :func:`identify_friction` accepts (5 unknowns, and some margin)."""


# ---------------------------------------------------------------------------
# Friction and inertia (M13)
# ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class FrictionFit:
    """Result of :func:`identify_friction` (M13).

    ``friction`` the identified Q_f, ``inertia`` J_m [kg m^2], ``residual_rms``
    the RMS of z - Q_f(omega) - J_m omega_dot [N m], ``samples`` how many were used.
    """

    friction: Friction
    inertia: float
    residual_rms: float
    samples: int


def identify_friction(
    omega: FloatArray,
    omega_dot: FloatArray,
    motor_torque: FloatArray,
    propeller_torque: FloatArray,
    *,
    gear_ratio: float = 1.0,
    epsilon: float = 1.0e-3,
) -> FrictionFit:
    """Identify kf1..kf4 and J_m by least squares (M13, 001 eq. 3–4).

    Minimises sum_i |z_i - Q_f(omega_i) - J_m omega_dot_i|^2 with
    z = R_gb Q_m - Q_p, over samples of ``omega`` [rad/s], ``omega_dot``
    [rad/s^2], ``motor_torque`` Q_m [N m] and ``propeller_torque`` Q_p [N m]
    (measured, e.g. on a rig with a torque sensor at the propeller).
    ``epsilon`` [rad/s] of M12 is fixed, not identified.

    kf4 enters nonlinearly; the others linearly.  The fit is by variable
    projection: for a given kf4 the best [kf1, kf2, kf3, J_m] is a linear
    least-squares solve, and kf4 itself is found by a bounded 1-D search over
    log kf4 (a grid with kf4 max|omega| in [1e-2, 1e3], then golden-section
    refinement).

    Raises :class:`InputError` (naming the field) for arrays of unequal length,
    fewer than 10 samples, non-finite values, data with no speed excursion, or
    a fit whose parameters are not all > 0 (data that do not excite the model).
    """
    w = finite_series("omega", omega)
    wd = finite_series("omega_dot", omega_dot)
    qm = finite_series("motor_torque", motor_torque)
    qp = finite_series("propeller_torque", propeller_torque)
    for name, arr in (("omega_dot", wd), ("motor_torque", qm), ("propeller_torque", qp)):
        if arr.shape[0] != w.shape[0]:
            raise InputError(f"{name}: {arr.shape[0]} samples, but omega has {w.shape[0]}")
    if w.shape[0] < _MIN_SAMPLES:
        raise InputError(f"omega: {w.shape[0]} samples, need at least {_MIN_SAMPLES}")
    r_gb = positive("gear_ratio", gear_ratio)
    eps = positive("epsilon", epsilon)
    w_max = float(np.max(np.abs(w)))
    if w_max == 0.0:
        raise InputError("omega: all samples are 0; the friction model needs a speed excursion")

    z = r_gb * qm - qp
    coulomb = (2.0 / math.pi) * np.arctan(w / eps)

    def design(kf4: float) -> FloatArray:
        return np.column_stack((coulomb, w, np.arctan(kf4 * w), wd))

    # Column scaling keeps the linear solve well conditioned.
    def solve(kf4: float) -> tuple[FloatArray, float]:
        a = design(kf4)
        scale = np.linalg.norm(a, axis=0)
        scale[scale == 0.0] = 1.0
        coef, *_ = np.linalg.lstsq(a / scale, z, rcond=None)
        theta = np.asarray(coef / scale, dtype=np.float64)
        resid = z - a @ theta
        return theta, float(resid @ resid)

    def cost(x: float) -> float:
        return solve(math.exp(x))[1]

    lo, hi = math.log(1.0e-2 / w_max), math.log(1.0e3 / w_max)
    grid = np.linspace(lo, hi, 161)
    costs = np.array([cost(float(x)) for x in grid])
    i = int(np.argmin(costs))
    a_x, b_x = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, grid.size - 1)])
    # golden-section search on [a_x, b_x]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c_x, d_x = b_x - g * (b_x - a_x), a_x + g * (b_x - a_x)
    fc, fd = cost(c_x), cost(d_x)
    for _ in range(200):
        if b_x - a_x < 1.0e-12:
            break
        if fc < fd:
            b_x, d_x, fd = d_x, c_x, fc
            c_x = b_x - g * (b_x - a_x)
            fc = cost(c_x)
        else:
            a_x, c_x, fc = c_x, d_x, fd
            d_x = a_x + g * (b_x - a_x)
            fd = cost(d_x)
    kf4 = math.exp(0.5 * (a_x + b_x))
    theta, sse = solve(kf4)
    kf1, kf2, kf3, j_m = (float(v) for v in theta)
    for name, value in (("kf1", kf1), ("kf2", kf2), ("kf3", kf3), ("inertia", j_m)):
        if not value > 0.0:
            raise InputError(
                f"identified {name} = {value:.6g} is not > 0: the data do not excite the friction model "
                "(cover both signs of omega over a wide speed range, with acceleration)"
            )
    friction = Friction(kf1, kf2, kf3, kf4, epsilon=eps)
    return FrictionFit(friction, j_m, math.sqrt(sse / w.shape[0]), int(w.shape[0]))


def _near(mask: BoolArray, half: int) -> BoolArray:
    """True within ``half`` samples of any True in ``mask``."""
    kernel = np.ones(2 * half + 1)
    return np.convolve(mask.astype(np.float64), kernel, mode="same") > 0.5


def fit_friction(
    omega: FloatArray,
    motor_torque: FloatArray,
    propeller_torque: FloatArray,
    dt: float,
    window: int,
    *,
    gear_ratio: float,
    epsilon: float,
    valid: BoolArray | None = None,
    trim_sigma: float = 4.0,
    order: int = 4,
) -> tuple[FrictionFit, int, int]:
    """M13 on uniformly sampled data; returns (fit, samples used, samples trimmed as outliers).

    omega_dot is the Savitzky-Golay derivative (polynomial ``order``, default 4:
    far less bias than a parabola where omega curves fast) over ``window``
    samples of step ``dt`` [s].  Left out:
    the window ends, samples within one window of a reversal of omega (the
    Coulomb term makes omega_dot jump there, which no smoothing derivative
    follows) and, after a first fit, samples whose residual is beyond
    ``trim_sigma`` robust standard deviations (other steps, e.g. in Q_m); then
    the fit is repeated once on the rest.
    """
    w_s, w_dot, use = savgol_derivative(omega, dt, window, order)
    half = window // 2 + 1
    reversal = np.zeros(omega.size, dtype=bool)
    reversal[1:] = np.signbit(omega[1:]) != np.signbit(omega[:-1])
    use &= ~_near(reversal, half)
    if valid is not None:
        use &= valid

    def fit_on(mask: BoolArray) -> FrictionFit:
        return identify_friction(
            w_s[mask],
            w_dot[mask],
            motor_torque[mask],
            propeller_torque[mask],
            gear_ratio=gear_ratio,
            epsilon=epsilon,
        )

    fit = fit_on(use)
    z = gear_ratio * motor_torque - propeller_torque
    resid = z - fit.friction.torque(w_s) - fit.inertia * w_dot
    sigma = 1.4826 * float(np.median(np.abs(resid[use] - np.median(resid[use]))))
    outlier = use & (np.abs(resid) > trim_sigma * max(sigma, 1e-12))
    trimmed = int(outlier.sum())
    if trimmed:
        use &= ~_near(outlier, 1)
        fit = fit_on(use)
    return fit, int(use.sum()), trimmed


def resample_uniform(
    t: FloatArray, *series: FloatArray, name: str = "t"
) -> tuple[FloatArray, list[FloatArray], float]:
    """(grid, series on it, step dt [s]): onto a uniform grid of the median step, by linear interpolation.

    Stamps already uniform within 1 % of the median step are kept as they are.
    Stamps that do not increase raise :class:`InputError` naming ``name``.
    """
    steps = np.diff(t)
    dt = float(np.median(steps))
    if dt <= 0.0:
        raise InputError(f"{name}: stamps are not increasing")
    if np.all(np.abs(steps - dt) <= 0.01 * dt):
        return t, list(series), dt
    grid = t[0] + dt * np.arange(math.floor((t[-1] - t[0]) / dt) + 1)
    return grid, [np.interp(grid, t, s) for s in series], dt


def savgol_derivative(
    x: FloatArray, dt: float, window: int, order: int = 2
) -> tuple[FloatArray, FloatArray, BoolArray]:
    """Savitzky-Golay smoothing and first derivative of uniformly sampled ``x``.

    A polynomial of ``order`` is least-squares fitted over ``window`` (odd)
    samples centred on each sample; returns (smoothed x, dx/dt [x/s], valid
    mask).  The first and last ``window // 2`` samples are marked invalid.
    """
    if window % 2 == 0:
        window += 1
    if window < order + 2:
        raise InputError(f"derivative window {window}: must exceed the polynomial order + 1 ({order + 1})")
    if x.size < window:
        raise InputError(f"{x.size} samples: fewer than the derivative window ({window})")
    h = window // 2
    k = np.arange(-h, h + 1, dtype=np.float64)
    vander = np.vander(k, order + 1, increasing=True)
    pinv = np.linalg.pinv(vander)  # rows: coefficients c0, c1, ... as linear maps of the window
    smooth = np.convolve(x, pinv[0][::-1], mode="same")
    deriv = np.convolve(x, pinv[1][::-1], mode="same") / dt
    valid = np.zeros(x.size, dtype=bool)
    valid[h : x.size - h] = True
    return smooth, deriv, valid


# ---------------------------------------------------------------------------
# Open-water tables (M1–M3)
# ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class OpenWaterPoint:
    """One steady window: means of omega [rad/s], u_a [m/s], T [N], Q [N m] and J, K_T, K_Q."""

    t_start: float
    t_end: float
    samples: int
    omega: float
    u_a: float
    thrust: float
    torque: float
    j: float
    kt: float
    kq: float


@dataclass(frozen=True, slots=True)
class OpenWaterResult:
    """Identified tables per direction (``forward``: omega >= 0) and the points behind them."""

    points: tuple[OpenWaterPoint, ...]
    forward: OpenWaterTable | None
    reverse: OpenWaterTable | None
    residual_kt: float  # RMS spread of K_T within merged bins [-]
    residual_kq: float


def noise_std(x: FloatArray) -> float:
    """Robust white-noise level of a sampled signal: MAD of first differences / (0.6745 sqrt 2).

    Steps and ramps barely move the median of the differences, so this measures the noise only.
    """
    if x.size < 3:
        return 0.0
    d = np.diff(x)
    return float(np.median(np.abs(d - np.median(d))) / (0.6745 * math.sqrt(2.0)))


def _moving_std(x: FloatArray, window: int) -> FloatArray:
    """Centred moving standard deviation (NaN where the window does not fit)."""
    out = np.full(x.size, np.nan)
    if x.size < window:
        return out
    c1 = np.concatenate(([0.0], np.cumsum(x - x.mean())))
    c2 = np.concatenate(([0.0], np.cumsum((x - x.mean()) ** 2)))
    s1 = c1[window:] - c1[:-window]
    s2 = c2[window:] - c2[:-window]
    var = np.maximum(s2 / window - (s1 / window) ** 2, 0.0)
    h = window // 2
    out[h : h + var.size] = np.sqrt(var)
    return out


def steady_windows(
    t: FloatArray,
    signals: list[tuple[FloatArray, float]],
    *,
    window_s: float,
    min_duration_s: float,
) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) where every signal's centred moving std is within its tolerance.

    ``signals`` holds (values, tolerance) pairs (same units as the values);
    the std is taken over ``window_s`` seconds; ranges shorter than
    ``min_duration_s`` are dropped.
    """
    dt = float(np.median(np.diff(t)))
    w = max(round(window_s / dt), 3)
    mask = np.ones(t.size, dtype=bool)
    for values, tol in signals:
        sd = _moving_std(values, w)
        mask &= np.nan_to_num(sd, nan=np.inf) <= tol
    ranges: list[tuple[int, int]] = []
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    for i0, i1 in zip(edges[::2], edges[1::2], strict=True):
        if t[i1 - 1] - t[i0] >= min_duration_s:
            ranges.append((int(i0), int(i1)))
    return ranges


def _merge_bins(
    pts: list[OpenWaterPoint], resolution: float
) -> tuple[OpenWaterTable | None, list[float], list[float]]:
    """Points sorted by J, merged (sample-weighted means) within ``resolution`` of a bin's first J.

    Returns the table (None with fewer than 2 bins) and each point's K_T and K_Q
    deviation from its bin's mean.
    """
    pts = sorted(pts, key=lambda p: p.j)
    bins: list[list[OpenWaterPoint]] = []
    for p in pts:
        if bins and p.j - bins[-1][0].j <= resolution:
            bins[-1].append(p)
        else:
            bins.append([p])
    dev_t: list[float] = []
    dev_q: list[float] = []
    j: list[float] = []
    kt: list[float] = []
    kq: list[float] = []
    for b in bins:
        wts = np.array([p.samples for p in b], dtype=np.float64)
        for arr, key in ((j, "j"), (kt, "kt"), (kq, "kq")):
            arr.append(float(np.average([getattr(p, key) for p in b], weights=wts)))
        dev_t += [p.kt - kt[-1] for p in b]
        dev_q += [p.kq - kq[-1] for p in b]
    if len(j) < 2:
        return None, dev_t, dev_q
    return (np.array(j), np.array(kt), np.array(kq)), dev_t, dev_q


def _rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values else math.nan


def identify_open_water(
    t: FloatArray,
    omega: FloatArray,
    u_a: FloatArray,
    thrust: FloatArray,
    torque: FloatArray,
    *,
    diameter: float,
    water_density: float,
    window_s: float = 0.5,
    min_duration_s: float = 1.0,
    omega_tol: float | None = None,
    speed_tol: float | None = None,
    min_speed_fraction: float = 0.1,
    j_resolution: float = 0.01,
) -> OpenWaterResult:
    """K_T(J), K_Q(J) tables per direction from the steady windows of a run (M1-M3).

    Inputs are equal-length series on one time base ``t`` [s]. Tolerances on
    the moving std default to 0.5 % of max |omega| [rad/s] and 0.5 % of max
    |u_a| (at least 2 mm/s), raised to twice the measurement noise where that is
    larger (:func:`noise_std`); windows with |omega| below ``min_speed_fraction``
    of max |omega| are dropped (J is ill-conditioned there).  J (M1), K_T (M2)
    and K_Q (M3) of a window are formed from its means.
    """
    w_max = float(np.max(np.abs(omega)))
    u_max = float(np.max(np.abs(u_a)))
    if w_max <= 0.0:
        raise InputError("shaft/state: omega is 0 throughout; no open-water point can be formed")
    tol_w = omega_tol if omega_tol is not None else max(0.005 * w_max, 2.0 * noise_std(omega))
    tol_u = speed_tol if speed_tol is not None else max(0.005 * u_max, 2e-3, 2.0 * noise_std(u_a))
    ranges = steady_windows(
        t, [(omega, tol_w), (u_a, tol_u)], window_s=window_s, min_duration_s=min_duration_s
    )
    points: list[OpenWaterPoint] = []
    d, rho = diameter, water_density
    for i0, i1 in ranges:
        w = float(np.mean(omega[i0:i1]))
        if abs(w) < min_speed_fraction * w_max:
            continue
        ua = float(np.mean(u_a[i0:i1]))
        T = float(np.mean(thrust[i0:i1]))
        Q = float(np.mean(torque[i0:i1]))
        denom = rho * abs(w) * w
        points.append(
            OpenWaterPoint(
                t_start=float(t[i0]),
                t_end=float(t[i1 - 1]),
                samples=i1 - i0,
                omega=w,
                u_a=ua,
                thrust=T,
                torque=Q,
                j=advance_ratio(ua, w, d),  # M1
                kt=4.0 * math.pi**2 * T / (denom * d**4),  # M2
                kq=4.0 * math.pi**2 * Q / (denom * d**5),  # M3
            )
        )
    fwd, dt_f, dq_f = _merge_bins([p for p in points if p.omega >= 0], j_resolution)
    rev, dt_r, dq_r = _merge_bins([p for p in points if p.omega < 0], j_resolution)
    return OpenWaterResult(
        points=tuple(points),
        forward=fwd,
        reverse=rev,
        residual_kt=_rms(dt_f + dt_r),
        residual_kq=_rms(dq_f + dq_r),
    )
