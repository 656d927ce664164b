"""OutputHealth (core/health.py): an output stopped for a known reason is WARN, then ERROR (no rclpy)."""

from __future__ import annotations

import pytest

from thrust_estimator.core.health import ERROR, OK, WARN, OutputHealth, template_literal


def test_silence_after_refusals_warns_then_errors_with_the_dominant_reason() -> None:
    h = OutputHealth("thrust/estimate", warn_after_s=1.0, error_after_s=5.0)
    assert h.status(0.0).level == OK
    for i in range(200):
        h.reject("no sample for joint 'x' in {n} messages", 10.0 + i * 0.005)
    h.reject("{n} non-finite samples", 11.0)
    assert h.status(10.5).level == OK  # under warn_after_s
    warn = h.status(11.2)
    assert warn.level == WARN
    assert warn.message == "no thrust/estimate for 1.2 s: no sample for joint 'x' in 200 messages"
    err = h.status(15.0)
    assert err.level == ERROR
    assert "5.0 s" in err.message


def test_one_output_clears_it_and_refusals_between_outputs_are_ok() -> None:
    h = OutputHealth("out")
    h.reject("{n} non-finite samples", 0.0)
    assert h.status(2.0).level == WARN
    h.output(2.0)
    assert h.status(100.0) == h.status(0.0)
    assert h.status(100.0).level == OK
    assert h.reason() == ""
    for t in range(10):  # a refusal now and then while the output flows
        h.reject("{n} non-finite samples", t + 0.5)
        h.output(t + 0.6)
    assert h.status(20.0).level == OK


def test_a_clock_going_back_restarts_the_silence() -> None:
    h = OutputHealth("out")
    h.reject("{n} non-finite samples", 100.0)
    h.reject("{n} non-finite samples", 3.0)  # sim time restarted
    assert h.status(3.5).level == OK
    assert h.status(4.5).level == WARN
    assert h.reason() == "2 non-finite samples"


def test_templates_and_bounds() -> None:
    assert template_literal("a{b}").format() == "a{b}"
    with pytest.raises(ValueError, match="warn_after_s"):
        OutputHealth("out", warn_after_s=5.0, error_after_s=1.0)
