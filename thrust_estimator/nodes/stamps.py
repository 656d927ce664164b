"""``builtin_interfaces/Time`` stamps to and from integer nanoseconds."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time

from thrust_estimator.core.timestamps import NS_PER_S, ns_of

__all__ = ["ns_to_stamp", "stamp_to_ns"]


def stamp_to_ns(stamp: Any) -> int:
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return ns_of(stamp.sec, stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Return integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)
