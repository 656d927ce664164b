"""core.staleness.LastSeen: the time since an event, in the caller's unit."""

from __future__ import annotations

import math

from thrust_estimator.core.staleness import LastSeen


def test_never_seen_is_infinitely_old() -> None:
    s = LastSeen()
    assert not s.seen
    assert s.age(5.0) == math.inf
    assert s.older_than(5.0, 1e300)


def test_age_and_limit_in_integer_nanoseconds() -> None:
    s = LastSeen(1_000_000_000)
    assert s.seen
    assert s.age(1_250_000_000) == 250_000_000
    assert not s.older_than(1_500_000_000, 0.5e9)  # exactly the limit: not older
    assert s.older_than(1_500_000_001, 0.5e9)


def test_see_and_forget() -> None:
    s = LastSeen()
    s.see(2.0)
    assert s.age(1.5) == -0.5  # a time after now: negative, the caller decides
    s.forget()
    assert not s.seen
