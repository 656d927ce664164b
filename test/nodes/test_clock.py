"""nodes.clock.NodeClock: readings in ns, a jump back counted and handled before the reading returns."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import pytest

from thrust_estimator.nodes.clock import NodeClock

pytestmark = pytest.mark.ros


class _Clock:
    def __init__(self) -> None:
        self.ns = 0

    def now(self) -> Any:
        return SimpleNamespace(nanoseconds=self.ns)


def test_a_jump_back_is_counted_and_handled_first() -> None:
    clock = _Clock()
    seen: list[int] = []
    watch = NodeClock(SimpleNamespace(get_clock=lambda: clock), seen.append)  # type: ignore[arg-type]
    for ns in (5, 5, 9):  # forward or standing: no jump
        clock.ns = ns
        assert watch.now_ns() == ns
    assert (watch.jumps_back, seen) == (0, [])
    clock.ns = 3  # a simulation restarted
    assert watch.now_ns() == 3
    assert (watch.jumps_back, seen) == (1, [3])
    clock.ns = 4
    assert watch.now_ns() == 4
    clock.ns = 0
    watch.now_ns()
    assert (watch.jumps_back, seen) == (2, [3, 0])
