"""Tests of thrust_estimator.nodes.diagnostics."""

from __future__ import annotations

import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from thrust_estimator.nodes.diagnostics import diagnostic_level, make_diagnostic_array, make_diagnostic_status
from thrust_estimator.nodes.stamps import ns_to_stamp, stamp_to_ns

pytestmark = pytest.mark.ros


def test_diagnostic_status_values() -> None:
    st = make_diagnostic_status("est", 1, "stale", {"rate_hz": 199.9999, "n": 3})
    assert st.level == b"\x01"
    assert [(kv.key, kv.value) for kv in st.values] == [("rate_hz", "200"), ("n", "3")]


def test_diagnostic_array_takes_rclpy_level_constants() -> None:
    assert diagnostic_level(DiagnosticStatus.WARN) == 1
    assert diagnostic_level(2) == 2
    arr = make_diagnostic_array(ns_to_stamp(5), "est", DiagnosticStatus.STALE, "none yet", {"n": 0})
    assert stamp_to_ns(arr.header.stamp) == 5
    assert [(st.name, st.level, st.message) for st in arr.status] == [("est", b"\x03", "none yet")]
