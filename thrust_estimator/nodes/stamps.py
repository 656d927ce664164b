"""``builtin_interfaces/Time`` stamps to and from integer nanoseconds."""

from __future__ import annotations

from typing import Any

from builtin_interfaces.msg import Time

__all__ = ["ns_to_stamp", "stamp_to_ns"]

_NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp: Any) -> int:
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Return integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(ns), _NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)
