"""core.timestamps: the one conversion of stamps [ns] to seconds, held against exact integer arithmetic."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.timestamps import NS_PER_S, StampSeconds, ns_of, seconds, seconds_since

EPOCH_NS = 1_700_000_000 * NS_PER_S  # a Unix-epoch stamp: 1.7e18 ns


def test_ns_of_and_seconds() -> None:
    assert ns_of(12, 345) == 12 * NS_PER_S + 345
    assert seconds(2_500_000_000) == 2.5


@given(st.lists(st.integers(min_value=-(10**12), max_value=10**13), min_size=1, max_size=50))
def test_seconds_since_the_first_stamp_keep_nanosecond_resolution(offsets: list[int]) -> None:
    stamps = [EPOCH_NS + d for d in offsets]
    to_s = StampSeconds()
    got = [to_s(s) for s in stamps]
    assert to_s.t0 == stamps[0]
    for s, t in zip(stamps, got, strict=True):
        exact = Fraction(s - stamps[0], NS_PER_S)
        assert abs(Fraction(t) - exact) <= abs(exact) * Fraction(1, 2**51) + Fraction(1, 10**12)
    # the array form gives the same floats as the per-sample form
    assert seconds_since(np.array(stamps, dtype=np.int64), stamps[0]).tolist() == got
