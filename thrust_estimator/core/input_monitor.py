"""What the stamps of one input stream say about its delivery: rate, losses, two sources mixed.

:class:`InputMonitor` takes every arrival's stamp [ns] (:meth:`InputMonitor.stamp`: a few
operations, no allocation) and, once per diagnostics period, the arrival rate measured on the
node's clock and the publishers on the topic (:meth:`InputMonitor.report`). It learns the
stream's period from its stamps (the median of the recent steps of one period: those at most 1.5
times the lower quartile of the positive steps; a loss makes a step longer, so the quartile stays
a one-period step while up to about three samples in four are lost), or takes the expected rate
when one is given, and reports:

- ``input_expected_hz`` and ``input_rate_ratio``: the arrival rate against the expected one;
  below ``rate_floor`` (default 80 %) the report is WARN (an overloaded reader or writer);
- ``lost``: samples missing in the stamps, a step of k periods (1.5 <= k <= :data:`MAX_LOSS_PERIODS`)
  counting k - 1; longer steps are pauses (``pauses``); WARN when more than ``loss_floor``
  (default 5 %) of the samples of the period are missing;
- ``stamp_backsteps``: stamps earlier than the one before; two stamp series interleaved (two
  drives on one topic) go back about every second sample: ERROR ``interleaved stamps``;
- ``publishers``: the publishers on the topic; more than one publishing the node's joint (no
  other joints seen) is WARN, naming them.

Levels are those of :mod:`thrust_estimator.core.health` (OK, WARN, ERROR).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from thrust_estimator.core.health import ERROR, OK, WARN

__all__ = ["MAX_LOSS_PERIODS", "InputMonitor", "InputReport"]

MAX_LOSS_PERIODS = 100
"""Longest stamp step [periods] counted as lost samples; a longer one is a pause of the source."""
_WINDOW = 256  # positive stamp steps kept to learn the period
_MIN_STEPS = 8  # steps needed before a period is learnt
_INTERLEAVED = 0.1  # share of a period's arrivals going back in time that means two series


@dataclass(frozen=True, slots=True)
class InputReport:
    """One diagnostics period of :class:`InputMonitor`: level, one line, and key/values."""

    level: int
    message: str
    values: dict[str, object] = field(default_factory=dict)


class InputMonitor:
    """Rate, losses and interleaving of one input stream, from its stamps (see the module docstring).

    ``expected_rate_hz`` > 0 fixes the expected rate (else learnt from the stamps); ``topic`` names
    the stream in the messages.
    """

    __slots__ = (
        "_backsteps_seen",
        "_count_seen",
        "_i",
        "_last",
        "_lost_seen",
        "_now_seen",
        "_period",
        "_steps",
        "backsteps",
        "count",
        "expected_rate_hz",
        "loss_floor",
        "lost",
        "pauses",
        "rate_floor",
        "repeats",
        "topic",
    )

    def __init__(
        self,
        topic: str,
        *,
        expected_rate_hz: float = 0.0,
        rate_floor: float = 0.8,
        loss_floor: float = 0.05,
    ) -> None:
        self.topic = topic
        self.expected_rate_hz = float(expected_rate_hz)
        self.rate_floor = float(rate_floor)
        self.loss_floor = float(loss_floor)
        self._steps: list[int] = []
        self._i = 0
        self._last: int | None = None
        self._period = 0  # learnt period [ns]; 0: not yet
        self.count = 0
        self.lost = 0
        self.pauses = 0
        self.backsteps = 0
        self.repeats = 0
        self._count_seen = self._lost_seen = self._backsteps_seen = 0
        self._now_seen: float | None = None

    @property
    def period_ns(self) -> int:
        """The period [ns] the losses are measured in (learnt, or of ``expected_rate_hz``); 0: unknown."""
        if self.expected_rate_hz > 0.0:
            return round(1e9 / self.expected_rate_hz)
        return self._period

    def stamp(self, t_ns: int) -> None:
        """One arrival with stamp ``t_ns`` [ns]."""
        self.count += 1
        last, self._last = self._last, t_ns
        if last is None:
            return
        d = t_ns - last
        if d > 0:
            steps = self._steps
            if len(steps) < _WINDOW:
                steps.append(d)
            else:
                steps[self._i] = d
                self._i = (self._i + 1) % _WINDOW
            p = self.period_ns
            if p and 2 * d > 3 * p:
                k = round(d / p)
                if k <= MAX_LOSS_PERIODS:
                    self.lost += k - 1
                else:
                    self.pauses += 1
        elif d < 0:
            self.backsteps += 1
        else:
            self.repeats += 1

    def _learn(self) -> None:
        if len(self._steps) >= _MIN_STEPS:
            ordered = sorted(self._steps)
            quartile = ordered[len(ordered) // 4]  # a one-period step, whatever the losses
            single = [d for d in ordered if 2 * d <= 3 * quartile]  # the steps of one period
            self._period = single[len(single) // 2]  # their median: unbiased by the jitter

    def report(self, now_s: float, publishers: Sequence[str] = (), *, shared: bool = False) -> InputReport:
        """The period since the last report, at ``now_s`` [s] on the node's clock (the arrival rate is
        measured on it; a clock gone back restarts the measurement); ``publishers`` on the topic
        (node names); ``shared``: the topic carries other joints too (several publishers are
        then normal)."""
        self._learn()
        arrivals = self.count - self._count_seen
        since, self._now_seen = self._now_seen, now_s
        rated = since is not None and now_s > since
        arrival_rate_hz = arrivals / (now_s - since) if rated and since is not None else 0.0
        lost = self.lost - self._lost_seen
        back = self.backsteps - self._backsteps_seen
        self._count_seen, self._lost_seen, self._backsteps_seen = self.count, self.lost, self.backsteps
        p = self.period_ns
        expected = 1e9 / p if p else 0.0
        ratio = arrival_rate_hz / expected if expected > 0.0 and rated else 1.0
        values: dict[str, object] = {
            "input_arrival_hz": arrival_rate_hz,
            "input_expected_hz": expected,
            "input_rate_ratio": ratio,
            "lost": self.lost,
            "pauses": self.pauses,
            "stamp_backsteps": self.backsteps,
            "stamp_repeats": self.repeats,
            "publishers": len(publishers),
            "publisher_names": ", ".join(publishers) or "-",
        }
        level, message = OK, ""
        if arrivals >= 2 and back >= 2 and back >= _INTERLEAVED * arrivals:
            who = (
                f" from {len(publishers)} publishers ({', '.join(publishers)})" if len(publishers) > 1 else ""
            )
            level = ERROR
            message = (
                f"{self.topic}: interleaved stamps{who}: {back} of {arrivals} samples went back in time"
                " (two sources mixed?)"
            )
        elif len(publishers) > 1 and not shared:
            level, message = WARN, f"{len(publishers)} publishers on {self.topic}: {', '.join(publishers)}"
        elif arrivals and lost > self.loss_floor * (arrivals + lost):
            share = 100.0 * lost / (arrivals + lost)
            level, message = WARN, f"{self.topic}: {lost} samples lost ({share:.0f} %) in the stamps"
        elif rated and expected > 0.0 and arrivals and ratio < self.rate_floor:
            level = WARN
            message = (
                f"{self.topic} at {arrival_rate_hz:.0f} Hz of {expected:.0f} Hz expected"
                f" ({100 * ratio:.0f} %)"
            )
        return InputReport(level, message, values)
