"""Stamps: integer nanoseconds to seconds, the one conversion of every stamp and clock reading.

Stamps stay integer nanoseconds (``header.stamp``, bag log times, the node clock) until a
computation needs seconds; then they are taken relative to a first stamp, so that a stamp of
the Unix epoch (about 1.7e18 ns) keeps float64 resolution: ``(stamp - t0) * 1e-9``.
"""

from __future__ import annotations

from typing import Final

import numpy as np
import numpy.typing as npt

__all__ = ["NS_PER_S", "StampSeconds", "ns_of", "seconds", "seconds_since"]

NS_PER_S: Final = 1_000_000_000
"""Nanoseconds per second."""


def ns_of(sec: int, nanosec: int) -> int:
    """A ``(sec, nanosec)`` stamp as integer nanoseconds."""
    return int(sec) * NS_PER_S + int(nanosec)


def seconds(ns: int) -> float:
    """``ns`` [ns] in seconds (an absolute reading: a clock, a duration)."""
    return ns * 1e-9


def seconds_since(stamps_ns: npt.ArrayLike, t0: int) -> npt.NDArray[np.float64]:
    """Stamps [ns] as seconds since ``t0`` [ns], float64."""
    return np.asarray((np.asarray(stamps_ns, dtype=np.int64) - t0) * 1e-9, dtype=np.float64)


class StampSeconds:
    """Stamps [ns] as seconds since the first stamp it was given (keeps float64 resolution)."""

    __slots__ = ("t0",)

    def __init__(self) -> None:
        self.t0: int | None = None
        """The first stamp [ns], None before it."""

    def __call__(self, stamp: int) -> float:
        """``stamp`` [ns] in seconds since the first stamp."""
        if self.t0 is None:
            self.t0 = stamp
        return (stamp - self.t0) * 1e-9
