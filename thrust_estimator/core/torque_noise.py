"""The noise of the motor-torque channel, learnt online from the shaft's torque balance (M11).

r_k = R_gb Q_m,k - Q_f(omega_k) - J_m (omega_s,k - omega_s,k-1) / Delta t, omega_s = omega low-passed
at :data:`SPEED_FILTER_S` (so that the encoder's noise is not differentiated), is the propeller torque
the measurements imply; its fast part d = r - r low-passed at :data:`HIGH_PASS_S` is what the propeller
torque cannot do that fast: the channel's noise.  :class:`TorqueNoise` keeps a robust running RMS of
d (:func:`~thrust_estimator.core.smoothing.clipped_mean_square`, time constant :data:`WINDOW_S`),
in N m of the propeller side.
"""

from __future__ import annotations

import math

from thrust_estimator.core.shaft import Shaft
from thrust_estimator.core.smoothing import LowPass, clipped_mean_square

__all__ = ["HIGH_PASS_S", "SPEED_FILTER_S", "WINDOW_S", "TorqueNoise"]

HIGH_PASS_S = 0.1
"""Time constant [s] of the low-pass whose residual is taken as noise."""
SPEED_FILTER_S = 0.02
"""Time constant [s] of the low-pass on omega before it is differentiated (the encoder's noise)."""
WINDOW_S = 2.0
"""Time constant [s] of the running mean square."""


def _friction_constants(shaft: Shaft) -> tuple[float, float, float, float, float]:
    f = shaft.friction
    return (f.kf1 * 2.0 / math.pi, 1.0 / f.epsilon, f.kf2, f.kf3, f.kf4)


class TorqueNoise:
    """Running robust RMS [N m] of the fast part of the implied propeller torque (module docstring)."""

    __slots__ = ("_f", "_inertia", "_low", "_ms", "_ratio", "_shaft", "_speed")

    def __init__(self, shaft: Shaft) -> None:
        self._shaft = shaft
        self._inertia = shaft.inertia
        self._ratio = shaft.gear_ratio
        self._f = _friction_constants(shaft)
        self._low = LowPass(HIGH_PASS_S)
        self._speed = LowPass(SPEED_FILTER_S)
        self._ms = math.nan

    def configure(self, shaft: Shaft) -> None:
        """Use ``shaft`` from the next sample on (what was learnt is kept)."""
        self._shaft = shaft
        self._inertia = shaft.inertia
        self._ratio = shaft.gear_ratio
        self._f = _friction_constants(shaft)

    def friction(self, omega: float) -> float:
        """Q_f(omega) [N m] (M12) in scalar form, for speed (a test holds it against Friction.torque)."""
        c1, inv_eps, kf2, kf3, kf4 = self._f
        return c1 * math.atan(omega * inv_eps) + kf2 * omega + kf3 * math.atan(kf4 * omega)

    @property
    def rms(self) -> float:
        """The learnt RMS [N m] (NaN before the third sample)."""
        return math.sqrt(self._ms) if self._ms == self._ms else math.nan

    def reset(self) -> None:
        """Forget what was learnt."""
        self._low.reset()
        self._speed.reset()
        self._ms = math.nan

    def update(self, dt: float, omega: float, motor_torque: float) -> float:
        """One accepted sample, ``dt`` [s] after the one before (<= 0: a restart); the learnt RMS [N m]."""
        w_last = self._speed.value
        if not dt > 0.0 or w_last != w_last:
            self._low.reset()
            self._speed.reset()
            self._speed.step(1.0, omega)
            return self.rms
        w_s = self._speed.step(dt, omega)  # omega low-passed: its noise is not differentiated
        r = self._ratio * motor_torque - self.friction(omega) - self._inertia * (w_s - w_last) / dt
        fresh = self._low.value != self._low.value
        d = r - self._low.step(dt, r)
        if fresh:
            return self.rms
        self._ms = clipped_mean_square(self._ms, d * d, min(dt / WINDOW_S, 1.0))
        return self.rms
