"""Bollard-pull identification: K_T0 and K_Q0 per shaft direction from steady runs at J = 0 (M2-M3).

At the bollard (u_a = 0, J = 0, M1) M2-M3 give T = K_T0 rho D^4 |omega| omega / (4 pi^2) and
Q = K_Q0 rho D^5 |omega| omega / (4 pi^2): one coefficient each per direction.  From the steady
windows of a run (:func:`~thrust_estimator.core.identification.steady_windows`) at several shaft
speeds, :func:`identify_bollard` fits them by least squares through the origin, with the spread
of the per-window values, the residual and the speed range covered.  :func:`scale_tables` scales
a named series' tables (:mod:`~thrust_estimator.core.series`) to them, direction by direction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import InputError
from thrust_estimator.core.identification import noise_std, steady_windows
from thrust_estimator.core.propeller import OpenWaterCurve, OpenWaterPropeller
from thrust_estimator.core.validation import positive

__all__ = ["BollardFit", "BollardPoint", "fit_direction", "identify_bollard", "scale_tables"]

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class BollardPoint:
    """One steady window: means of omega [rad/s], T [N], Q [N m]; its K_T and K_Q (M2-M3 at J = 0)."""

    t_start: float
    t_end: float
    samples: int
    omega: float
    thrust: float
    torque: float
    kt: float
    kq: float


@dataclass(frozen=True, slots=True)
class BollardFit:
    """K_T0, K_Q0 [-] of one direction from ``points`` windows, with their spread and residuals.

    ``kt0_std``/``kq0_std``: the standard deviation of the per-window values (0 with one window);
    ``thrust_rms`` [N], ``torque_rms`` [N m]: RMS residual of the fitted T and Q over the windows;
    ``omega_min``/``omega_max`` [rad/s]: the |omega| range the windows cover.
    """

    points: int
    kt0: float
    kq0: float
    kt0_std: float
    kq0_std: float
    thrust_rms: float
    torque_rms: float
    omega_min: float
    omega_max: float


def _scale(omega: FloatArray, diameter: float, water_density: float, power: int) -> FloatArray:
    """rho D^power |omega| omega / (4 pi^2): T or Q per K at J = 0 (M2-M3)."""
    return np.asarray(water_density * diameter**power * np.abs(omega) * omega / (4.0 * math.pi**2))


def fit_direction(points: list[BollardPoint], diameter: float, water_density: float) -> BollardFit:
    """Least squares through the origin of T and Q against rho D^4,5 |omega| omega / 4 pi^2 (M2-M3).

    Weighted by window length; needs at least one point.
    """
    if not points:
        raise InputError("bollard: no steady window in this direction")
    w = np.array([p.omega for p in points])
    thrust = np.array([p.thrust for p in points])
    torque = np.array([p.torque for p in points])
    n = np.array([p.samples for p in points], dtype=np.float64)
    ct = _scale(w, diameter, water_density, 4)
    cq = _scale(w, diameter, water_density, 5)
    kt0 = float(np.sum(n * ct * thrust) / np.sum(n * ct * ct))
    kq0 = float(np.sum(n * cq * torque) / np.sum(n * cq * cq))
    kts = np.array([p.kt for p in points])
    kqs = np.array([p.kq for p in points])
    spread = (float(np.std(kts, ddof=1)), float(np.std(kqs, ddof=1))) if len(points) > 1 else (0.0, 0.0)
    return BollardFit(
        points=len(points),
        kt0=kt0,
        kq0=kq0,
        kt0_std=spread[0],
        kq0_std=spread[1],
        thrust_rms=float(np.sqrt(np.mean((thrust - kt0 * ct) ** 2))),
        torque_rms=float(np.sqrt(np.mean((torque - kq0 * cq) ** 2))),
        omega_min=float(np.min(np.abs(w))),
        omega_max=float(np.max(np.abs(w))),
    )


def identify_bollard(
    t: FloatArray,
    omega: FloatArray,
    thrust: FloatArray,
    torque: FloatArray,
    *,
    diameter: float,
    water_density: float,
    window_s: float = 0.5,
    min_duration_s: float = 1.0,
    min_speed_fraction: float = 0.1,
) -> list[BollardPoint]:
    """The steady windows of a bollard run (equal-length series on one time base ``t`` [s]).

    Steady: the moving std of omega within 0.5 % of max |omega| (or twice its noise,
    :func:`~thrust_estimator.core.identification.noise_std`) and of the thrust within 2 % of max |T|
    (or twice its noise); windows with |omega| below ``min_speed_fraction`` of max |omega| are
    dropped (K is ill-conditioned there).  K_T, K_Q of a window from its means (M2-M3 at J = 0).
    """
    d = positive("diameter", diameter)
    rho = positive("water_density", water_density)
    w_max = float(np.max(np.abs(omega))) if omega.size else 0.0
    if w_max <= 0.0:
        raise InputError("shaft/state: omega is 0 throughout; no bollard point can be formed")
    t_max = float(np.max(np.abs(thrust)))
    tol_w = max(0.005 * w_max, 2.0 * noise_std(omega))
    tol_t = max(0.02 * t_max, 2.0 * noise_std(thrust), 1e-9)
    ranges = steady_windows(
        t, [(omega, tol_w), (thrust, tol_t)], window_s=window_s, min_duration_s=min_duration_s
    )
    points: list[BollardPoint] = []
    for i0, i1 in ranges:
        w = float(np.mean(omega[i0:i1]))
        if abs(w) < min_speed_fraction * w_max:
            continue
        T = float(np.mean(thrust[i0:i1]))
        Q = float(np.mean(torque[i0:i1]))
        denom = rho * abs(w) * w / (4.0 * math.pi**2)
        points.append(
            BollardPoint(
                float(t[i0]), float(t[i1 - 1]), i1 - i0, w, T, Q, T / (denom * d**4), Q / (denom * d**5)
            )
        )
    return points


def _scaled(curve: OpenWaterCurve, fit: BollardFit) -> OpenWaterCurve:
    kt0, kq0 = float(curve.kt_at(0.0)), float(curve.kq_at(0.0))
    return OpenWaterCurve(curve.j, curve.kt * (fit.kt0 / kt0), curve.kq * (fit.kq0 / kq0))


def scale_tables(
    tables: OpenWaterPropeller, forward: BollardFit | None, reverse: BollardFit | None
) -> OpenWaterPropeller:
    """``tables`` with each direction's K_T and K_Q scaled so that their values at J = 0 are the fit's.

    A direction without a fit keeps its table.
    """
    return OpenWaterPropeller(
        tables.diameter,
        tables.water_density,
        _scaled(tables.forward, forward) if forward is not None else tables.forward,
        _scaled(tables.reverse, reverse) if reverse is not None else tables.reverse,
    )
