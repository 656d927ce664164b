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

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.propeller import _is_scalar, _out
from thrust_estimator.core.validation import positive, prefixed, require

__all__ = ["Friction", "Shaft"]

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | FloatArray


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
