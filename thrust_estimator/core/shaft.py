"""Shaft dynamics and friction: M11–M12 (001 eq. 1–2).

:class:`Shaft` is M11, J_m omega_dot = R_gb Q_m - Q_p - Q_f(omega); :class:`Friction` is M12, the one
home of Q_f(omega) = kf1 (2/pi) atan(omega/eps) + kf2 omega + kf3 atan(kf4 omega).  The
identification M13 fits its coefficients and J_m.  Units SI: omega [rad/s], torques [N m],
J_m [kg m^2].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.propeller import _is_scalar, _out
from thrust_estimator.core.validation import (
    GEAR_RATIO_RANGE,
    INERTIA_RANGE,
    build_section,
    check_fields,
    param,
    param_mapping,
    section,
)

__all__ = ["Friction", "Shaft"]

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | FloatArray
_F = 1.0e7
"""Upper bound of the friction coefficients kf1..kf3 (far beyond any shaft line)."""


@dataclass(frozen=True, slots=True)
class Friction:
    """Static shaft-friction model (M12, 001 eq. 2).

    Q_f(omega) = kf1 (2/pi) atan(omega/epsilon) + kf2 omega + kf3 atan(kf4 omega)  [N m]:
    a smoothed Coulomb term, linear and nonlinear viscous terms.  All > 0 (001: "all the
    coefficients are constant and positive").
    """

    kf1: float = param(doc="Coulomb friction kf1 (M12)", unit="N m", low=0.0, low_open=True, high=_F)
    kf2: float = param(
        doc="linear viscous friction kf2 (M12)", unit="N m s/rad", low=0.0, low_open=True, high=_F
    )
    kf3: float = param(
        doc="nonlinear viscous friction kf3 (M12)", unit="N m", low=0.0, low_open=True, high=_F
    )
    kf4: float = param(
        doc="nonlinear viscous friction kf4 (M12)", unit="s/rad", low=0.0, low_open=True, high=1.0e4
    )
    epsilon: float = param(
        1.0e-3, doc="Coulomb smoothing speed epsilon (M12)", unit="rad/s", low=1.0e-9, high=1.0e3
    )

    def __post_init__(self) -> None:
        check_fields(self)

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
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, float]:
        """The inverse of :meth:`from_mapping`."""
        return param_mapping(self)


@dataclass(frozen=True, slots=True)
class Shaft:
    """Rigid propeller shaft (M11, 001 eq. 1): J_m, R_gb and the friction Q_f (M12).

    The motor torque times R_gb acts on the propeller side; omega is the propeller-side speed.
    """

    inertia: float = param(
        doc="J_m: motor, gear and propeller together (M11)",
        unit="kg m^2",
        low=INERTIA_RANGE[0],
        high=INERTIA_RANGE[1],
    )
    gear_ratio: float = param(doc="R_gb (M11)", unit="-", low=GEAR_RATIO_RANGE[0], high=GEAR_RATIO_RANGE[1])
    friction: Friction = section(Friction, doc="shaft friction Q_f (M12)")

    def __post_init__(self) -> None:
        check_fields(self)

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
        if isinstance(data, Mapping) and "gear_ratio" not in data:
            data = {**data, "gear_ratio": 1.0}
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        return param_mapping(self)
