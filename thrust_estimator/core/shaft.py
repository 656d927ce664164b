"""Shaft dynamics and friction: M11–M13 (001 eq. 1–4).

Units are SI: shaft speed ``omega`` [rad/s], acceleration ``omega_dot``
[rad/s^2], torques [N m], inertia ``J_m`` [kg m^2].

- M11 J_m omega_dot = R_gb Q_m - Q_p - Q_f(omega)                             (001 eq. 1)
- M12 Q_f(omega) = kf1 (2/pi) atan(omega/eps) + kf2 omega + kf3 atan(kf4 omega)  (001 eq. 2)
- M13 theta = [kf1 kf2 kf3 kf4 J_m] = argmin sum |z_i - Q_f(omega_i) - J_m omega_dot_i|^2,
      z = R_gb Q_m - Q_p                                                      (001 eq. 3–4)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.propeller import _is_scalar, _out
from thrust_estimator.core.validation import positive, prefixed, require

__all__ = ["Friction", "FrictionFit", "Shaft", "identify_friction"]

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | FloatArray

_MIN_SAMPLES = 10
"""Fewest samples :func:`identify_friction` accepts (5 unknowns, and some margin)."""


@dataclass(frozen=True, slots=True)
class Friction:
    """Static shaft-friction model (M12, 001 eq. 2).

    Q_f(omega) = kf1 (2/pi) atan(omega/epsilon) + kf2 omega + kf3 atan(kf4 omega)  [N m]:
    a smoothed Coulomb term ``kf1`` [N m], linear viscous ``kf2`` [N m s/rad],
    nonlinear viscous ``kf3`` [N m] with ``kf4`` [s/rad], and the smoothing
    speed ``epsilon`` [rad/s].  All > 0 (001: "all the coefficients are constant
    and positive").
    """

    kf1: float
    kf2: float
    kf3: float
    kf4: float
    epsilon: float = 1.0e-3

    def __post_init__(self) -> None:
        for name in ("kf1", "kf2", "kf3", "kf4", "epsilon"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))

    @overload
    def torque(self, omega: float) -> float: ...
    @overload
    def torque(self, omega: FloatArray) -> FloatArray: ...
    def torque(self, omega: ArrayLike) -> ArrayLike:
        """Friction torque Q_f(omega) [N m] at ``omega`` [rad/s] (M12). Vectorised, odd in omega."""
        scalar = _is_scalar(omega)
        w = np.asarray(omega, dtype=np.float64)
        q = (
            self.kf1 * (2.0 / math.pi) * np.arctan(w / self.epsilon)
            + self.kf2 * w
            + self.kf3 * np.arctan(self.kf4 * w)
        )
        return _out(np.asarray(q, dtype=np.float64), scalar)

    def sector_bound(self) -> float:
        """alpha [N m s/rad]: the largest slope of the nonlinear part Q_f(omega) - kf2 omega.

        d/domega [kf1 (2/pi) atan(omega/eps) + kf3 atan(kf4 omega)] is largest at
        omega = 0: alpha = 2 kf1 / (pi eps) + kf3 kf4.  The friction difference
        psi of the observer error dynamics lies in the sector [0, alpha]
        (001 Proposition 1, assumptions A4–A5).
        """
        return 2.0 * self.kf1 / (math.pi * self.epsilon) + self.kf3 * self.kf4

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "shaft.friction") -> Friction:
        """Build from keys ``kf1``..``kf4`` and ``epsilon`` (optional, default 1e-3)."""
        kf1, kf2, kf3, kf4 = (require(data, k, prefix) for k in ("kf1", "kf2", "kf3", "kf4"))
        eps = data.get("epsilon", 1.0e-3)
        with prefixed(prefix):
            return cls(kf1, kf2, kf3, kf4, epsilon=eps)

    def to_mapping(self) -> dict[str, float]:
        """The inverse of :meth:`from_mapping`."""
        return {"kf1": self.kf1, "kf2": self.kf2, "kf3": self.kf3, "kf4": self.kf4, "epsilon": self.epsilon}


@dataclass(frozen=True, slots=True)
class Shaft:
    """Rigid propeller shaft (M11, 001 eq. 1).

    ``inertia`` J_m [kg m^2] > 0: motor, gear and propeller together;
    ``gear_ratio`` R_gb [-] > 0 (motor torque times R_gb acts on the propeller
    side; omega is the propeller-side speed); ``friction`` Q_f (M12).
    """

    inertia: float
    gear_ratio: float
    friction: Friction

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertia", positive("inertia", self.inertia))
        object.__setattr__(self, "gear_ratio", positive("gear_ratio", self.gear_ratio))
        if not isinstance(self.friction, Friction):
            raise ParameterError("friction", self.friction, "must be a Friction")

    @overload
    def acceleration(self, omega: float, motor_torque: float, propeller_torque: float) -> float: ...
    @overload
    def acceleration(
        self, omega: FloatArray, motor_torque: ArrayLike, propeller_torque: ArrayLike
    ) -> FloatArray: ...
    def acceleration(
        self, omega: ArrayLike, motor_torque: ArrayLike, propeller_torque: ArrayLike
    ) -> ArrayLike:
        """omega_dot [rad/s^2] = (R_gb Q_m - Q_p - Q_f(omega)) / J_m   (M11, 001 eq. 1).

        ``omega`` [rad/s], ``motor_torque`` Q_m [N m], ``propeller_torque`` Q_p [N m].
        """
        scalar = _is_scalar(omega, motor_torque, propeller_torque)
        w = np.asarray(omega, dtype=np.float64)
        qm = np.asarray(motor_torque, dtype=np.float64)
        qp = np.asarray(propeller_torque, dtype=np.float64)
        acc = (self.gear_ratio * qm - qp - self.friction.torque(w)) / self.inertia
        return _out(np.asarray(acc, dtype=np.float64), scalar)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "shaft") -> Shaft:
        """Build from keys ``inertia``, ``gear_ratio`` (default 1.0), ``friction{kf1..kf4, epsilon}``."""
        inertia = require(data, "inertia", prefix)
        gear = data.get("gear_ratio", 1.0)
        friction = Friction.from_mapping(require(data, "friction", prefix), f"{prefix}.friction")
        with prefixed(prefix):
            return cls(inertia, gear, friction)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        return {
            "inertia": self.inertia,
            "gear_ratio": self.gear_ratio,
            "friction": self.friction.to_mapping(),
        }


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


def _column(name: str, values: Any) -> FloatArray:
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name}: must be a 1-D sequence of numbers") from None
    if arr.ndim != 1:
        raise InputError(f"{name}: must be 1-D, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{name}[{i}] = {float(arr[i])!r}: must be finite")
    return arr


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
    w = _column("omega", omega)
    wd = _column("omega_dot", omega_dot)
    qm = _column("motor_torque", motor_torque)
    qp = _column("propeller_torque", propeller_torque)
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
