"""The measured surge speed as the estimator, the speed aid and the controller use it (no rclpy).

:func:`wake_advance_speed` is the wake selection of M5 with a constant wake fraction per sign of U
(the plant's time-varying wake is :func:`~thrust_estimator.core.vessel.advance_speed`);
:class:`SurgeSpeed` holds the last surge speed and its time and says whether it is fresh.
"""

from __future__ import annotations

import math

__all__ = ["SurgeSpeed", "wake_advance_speed"]


def wake_advance_speed(surge_speed: float, wake_forward: float, wake_reverse: float) -> float:
    """u_a = (1 - w) U [m/s] (M5): w = ``wake_forward`` for U >= 0, ``wake_reverse`` for U < 0."""
    w = wake_reverse if surge_speed < 0.0 else wake_forward
    return (1.0 - w) * surge_speed


class SurgeSpeed:
    """The last surge speed U [m/s] and its time (a stamp or an arrival, in the caller's unit).

    It is fresh at ``now`` while U is finite and ``|now - time| <= max_age``; before the first
    :meth:`set`, after :meth:`reset` and after :meth:`forget_time` it is not.
    """

    __slots__ = ("speed", "time")

    def __init__(self) -> None:
        self.speed = math.nan
        self.time = math.nan

    def set(self, time: float, speed: float) -> None:
        """U = ``speed`` at ``time``."""
        self.speed = speed
        self.time = time

    def reset(self) -> None:
        """Forget U and its time."""
        self.speed = self.time = math.nan

    def forget_time(self) -> None:
        """Forget the time only (a clock that went back): U stays, but it is no longer fresh."""
        self.time = math.nan

    def fresh(self, now: float, max_age: float) -> bool:
        """True when U is finite and its time at most ``max_age`` from ``now``."""
        return math.isfinite(self.speed) and abs(now - self.time) <= max_age
