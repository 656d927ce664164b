"""The node clock read in integer nanoseconds, a jump back (a simulation restarted) handled in one place."""

from __future__ import annotations

from collections.abc import Callable

from rclpy.node import Node

__all__ = ["NodeClock"]


class NodeClock:
    """Readings of ``node``'s clock (``/clock`` under ``use_sim_time``) [ns].

    A reading earlier than the one before (the simulation was restarted) is counted in
    :attr:`jumps_back` and handed to ``on_back(now_ns)`` before it is returned, so that the node
    restarts whatever it timed on the old clock (input rate, staleness, a controller).
    """

    def __init__(self, node: Node, on_back: Callable[[int], None]) -> None:
        self._clock = node.get_clock()
        self._on_back = on_back
        self._last: int | None = None
        self.jumps_back = 0
        """How often the clock went back."""

    def now_ns(self) -> int:
        """The clock now [ns]; a jump back is handled first."""
        now = int(self._clock.now().nanoseconds)
        if self._last is not None and now < self._last:
            self.jumps_back += 1
            self._on_back(now)
        self._last = now
        return now
