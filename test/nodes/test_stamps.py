"""Tests of thrust_estimator.nodes.stamps."""

from __future__ import annotations

import pytest

from thrust_estimator.nodes.stamps import ns_to_stamp, stamp_to_ns

pytestmark = pytest.mark.ros


def test_stamp_round_trip() -> None:
    ns = 12 * 1_000_000_000 + 345
    stamp = ns_to_stamp(ns)
    assert (stamp.sec, stamp.nanosec) == (12, 345)
    assert stamp_to_ns(stamp) == ns
