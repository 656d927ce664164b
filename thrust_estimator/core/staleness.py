"""How long ago an event was last seen: the one clock of staleness and silence (no rclpy).

The controller's input (:class:`~thrust_estimator.core.input_policy.ControllerInput`, integer
nanoseconds), an output's silence (:class:`~thrust_estimator.core.health.OutputHealth`) and the
estimator node's input staleness (seconds) each hold a :class:`LastSeen`.
"""

from __future__ import annotations

import math

__all__ = ["LastSeen"]


class LastSeen:
    """The time an event was last seen (None: not yet) in the caller's unit, and its age."""

    __slots__ = ("time",)

    def __init__(self, time: float | None = None) -> None:
        self.time = time

    @property
    def seen(self) -> bool:
        """True once :meth:`see` was called (and not :meth:`forget` since)."""
        return self.time is not None

    def see(self, now: float) -> None:
        """The event happened at ``now``."""
        self.time = now

    def forget(self) -> None:
        """Not seen (again)."""
        self.time = None

    def age(self, now: float) -> float:
        """``now`` minus the time seen (inf when not seen; negative for a time after ``now``)."""
        return math.inf if self.time is None else now - self.time

    def older_than(self, now: float, limit: float) -> bool:
        """True when the event is more than ``limit`` before ``now`` (or was never seen)."""
        return self.age(now) > limit
