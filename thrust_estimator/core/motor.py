"""Motor drives: torque-controlled, the drive's own PI speed loop, and the unified DC motor.

:class:`DCMotor` is the unified DC-motor model of 000 Appendix A (eq. 107–120, Table II) with the
electrical time constant neglected, J_m omega_dot + K_n omega = u - Q: the shaft torque u - K_n
omega enters M11 as R_gb Q_m (friction is M12, separately); :class:`TorqueDrive` and
:class:`SpeedLoopDrive` are the plant's drives.  Units SI: omega [rad/s], torques [N m], dt [s].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import InputError
from thrust_estimator.core.propeller import _is_scalar, _out
from thrust_estimator.core.validation import build_section, check_fields, param

__all__ = [
    "MOTOR_MODES",
    "DCMotor",
    "SpeedLoopDrive",
    "SpeedLoopState",
    "TorqueDrive",
    "motor_damping",
    "motor_input_gain",
    "speed_loop_step",
]

FloatArray = npt.NDArray[np.float64]
ArrayLike = float | FloatArray

MOTOR_MODES = ("torque", "current", "voltage")
"""Control modes of :class:`DCMotor` (000 Appendix A)."""


def motor_input_gain(mode: str, torque_constant: float, armature_resistance: float) -> float:
    """u per unit command: K_m / R_a [N m/V] (voltage), K_m [N m/A] (current), 1 (torque)."""
    if mode == "voltage":
        return torque_constant / armature_resistance
    if mode == "current":
        return torque_constant
    return 1.0


def motor_damping(
    mode: str, torque_constant: float, back_emf_constant: float, armature_resistance: float
) -> float:
    """K_n [N m s/rad]: K_m K_b / R_a for voltage control (back EMF), 0 otherwise (000 Table II)."""
    if mode == "voltage":
        return torque_constant * back_emf_constant / armature_resistance
    return 0.0


@dataclass(frozen=True, slots=True)
class TorqueDrive:
    """A torque-controlled drive: Q_m = clip(command, -max_torque, +max_torque) [N m].

    ``max_torque`` [N m] > 0 (``math.inf`` for no limit).
    """

    max_torque: float = param(
        math.inf, doc="motor-torque limit (.inf: no limit)", unit="N m", low=0.0, low_open=True, high=math.inf
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def torque(self, command: float) -> float:
        """Motor torque Q_m [N m] for a torque ``command`` [N m]: the command, limited."""
        c = float(command)
        if not math.isfinite(c):
            raise InputError(f"command = {c!r}: must be finite")
        return min(max(c, -self.max_torque), self.max_torque)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "motor") -> TorqueDrive:
        """Build from key ``max_torque`` [N m] (optional: no limit)."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class SpeedLoopDrive:
    """A drive's own PI shaft-speed loop with a torque limit (the usual industrial drive).

    Q_m = clip(kp e + ki integral(e dt), +-max_torque), e = omega_ref - omega,
    with anti-windup by clamping (the integrator holds while the output is
    saturated and the error drives it further into saturation).
    ``kp`` [N m s/rad] > 0, ``ki`` [N m/rad] >= 0, ``max_torque`` [N m] > 0.
    """

    kp: float = param(
        doc="proportional gain of the drive's speed loop", unit="N m s/rad", low=0.0, low_open=True
    )
    ki: float = param(doc="integral gain of the drive's speed loop", unit="N m/rad", low=0.0)
    max_torque: float = param(doc="motor-torque limit", unit="N m", low=0.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "motor") -> SpeedLoopDrive:
        """Build from keys ``kp``, ``ki``, ``max_torque``."""
        return build_section(cls, data, prefix)


@dataclass(slots=True)
class SpeedLoopState:
    """Mutable state of :func:`speed_loop_step`: the integral of the speed error [rad]."""

    integral: float = 0.0

    def reset(self) -> None:
        """Clear the integrator."""
        self.integral = 0.0


def speed_loop_step(
    drive: SpeedLoopDrive, state: SpeedLoopState, omega_ref: float, omega: float, dt: float
) -> float:
    """One step of the drive's PI speed loop; returns Q_m [N m] and updates ``state``.

    ``omega_ref`` and ``omega`` [rad/s], ``dt`` [s] > 0.  The integral advances
    by e dt (forward Euler) unless that would push an already saturated output
    further into saturation (anti-windup by clamping).
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise InputError(f"dt = {dt!r}: must be finite and > 0")
    if not (math.isfinite(omega_ref) and math.isfinite(omega)):
        raise InputError(f"omega_ref = {omega_ref!r}, omega = {omega!r}: must be finite")
    e = float(omega_ref) - float(omega)
    candidate = state.integral + e * dt
    u = drive.kp * e + drive.ki * candidate
    if abs(u) > drive.max_torque and u * e > 0.0:
        candidate = state.integral  # hold: integrating would wind up
        u = drive.kp * e + drive.ki * candidate
    state.integral = candidate
    return min(max(u, -drive.max_torque), drive.max_torque)


@dataclass(frozen=True, slots=True)
class DCMotor:
    """Unified DC-motor model of 000 Appendix A: J_m omega_dot + K_n omega = u - Q.

    ``mode`` one of ``'torque'``, ``'current'``, ``'voltage'``;
    ``torque_constant`` K_m [N m/A] > 0, ``back_emf_constant`` K_b [V s/rad] > 0,
    ``armature_resistance`` R_a [ohm] > 0 (the three are used by the voltage and
    current modes only).  The command is V_a [V] (voltage), I_d [A] (current)
    or Q_md [N m] (torque).
    """

    mode: str = param(doc="drive control mode: torque | current | voltage", kind="str", choices=MOTOR_MODES)
    torque_constant: float = param(1.0, doc="K_m (current, voltage)", unit="N m/A", low=0.0, low_open=True)
    back_emf_constant: float = param(1.0, doc="K_b (voltage)", unit="V s/rad", low=0.0, low_open=True)
    armature_resistance: float = param(1.0, doc="R_a (voltage)", unit="ohm", low=0.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def input_gain(self) -> float:
        """u per unit command: K_m / R_a [N m/V] (voltage), K_m [N m/A] (current), 1 (torque)."""
        return motor_input_gain(self.mode, self.torque_constant, self.armature_resistance)

    @property
    def damping(self) -> float:
        """K_n [N m s/rad]: K_m K_b / R_a for voltage control (back EMF), 0 otherwise."""
        return motor_damping(
            self.mode, self.torque_constant, self.back_emf_constant, self.armature_resistance
        )

    @overload
    def shaft_torque(self, command: float, omega: float) -> float: ...
    @overload
    def shaft_torque(self, command: FloatArray, omega: ArrayLike) -> FloatArray: ...
    @overload
    def shaft_torque(self, command: ArrayLike, omega: FloatArray) -> FloatArray: ...
    def shaft_torque(self, command: ArrayLike, omega: ArrayLike) -> ArrayLike:
        """Torque on the shaft u - K_n omega [N m] for ``command`` at ``omega`` [rad/s]. Vectorised."""
        scalar = _is_scalar(command, omega)
        c = np.asarray(command, dtype=np.float64)
        w = np.asarray(omega, dtype=np.float64)
        return _out(np.asarray(self.input_gain * c - self.damping * w, dtype=np.float64), scalar)

    def command_for(self, torque: float, omega: float) -> float:
        """The command giving shaft torque ``torque`` [N m] at ``omega`` [rad/s]: (Q + K_n omega) / gain."""
        return (float(torque) + self.damping * float(omega)) / self.input_gain

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "motor") -> DCMotor:
        """Build from keys ``mode`` and (optional, default 1.0) ``torque_constant``,
        ``back_emf_constant``, ``armature_resistance``."""
        return build_section(cls, data, prefix)
