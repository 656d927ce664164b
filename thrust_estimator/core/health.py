"""Is a node's output flowing? The diagnosis of an output that stops for a known reason (no rclpy).

A node calls :meth:`OutputHealth.output` for every output it publishes and
:meth:`OutputHealth.reject` for every input it refuses, with the reason as a text template
holding ``{n}`` (the count), e.g. ``"no sample for joint 'x' in {n} messages"`` or
``"{n} non-finite samples"``. Once inputs are refused and no output follows, the silence is
timed on the node's clock: WARN after ``warn_after_s``, ERROR after ``error_after_s``, the
message giving the silence and the dominant reason since the last output. One output clears
it. An output that stops because its inputs stop is not this class's concern (the node
reports its stale input).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from thrust_estimator.core.staleness import LastSeen

__all__ = ["ERROR", "OK", "WARN", "HealthStatus", "OutputHealth", "template_literal"]

OK, WARN, ERROR = 0, 1, 2
"""diagnostic_msgs/DiagnosticStatus levels."""


def template_literal(text: str) -> str:
    """``text`` as literal text inside a reason template (its braces doubled)."""
    return text.replace("{", "{{").replace("}", "}}")


@dataclass(frozen=True, slots=True)
class HealthStatus:
    """A level (:data:`OK`, :data:`WARN`, :data:`ERROR`) and its one-line reason ("" when OK)."""

    level: int
    message: str


class OutputHealth:
    """Times the silence of an output whose inputs are all refused; see the module docstring."""

    def __init__(self, output_name: str, warn_after_s: float = 1.0, error_after_s: float = 5.0) -> None:
        if not 0.0 <= warn_after_s <= error_after_s:
            raise ValueError("need 0 <= warn_after_s <= error_after_s")
        self.output_name = output_name
        self.warn_after_s = warn_after_s
        self.error_after_s = error_after_s
        self._since = LastSeen()  # first refusal after the last output
        self._reasons: Counter[str] = Counter()

    def output(self, now_s: float) -> None:
        """An output was published at ``now_s`` (node clock, seconds): the output flows."""
        if self._since.seen:
            self._since.forget()
            self._reasons.clear()

    def reject(self, reason: str, now_s: float) -> None:
        """An input was refused at ``now_s`` for ``reason`` (a template with ``{n}``)."""
        since = self._since.time
        if since is None or now_s < since:  # also a clock that went back
            self._since.see(now_s)
        self._reasons[reason] += 1

    def reason(self) -> str:
        """The dominant refusal since the last output, its count filled in ("" if none)."""
        if not self._reasons:
            return ""
        template, count = max(self._reasons.items(), key=lambda kv: (kv[1], kv[0]))
        return template.format(n=count)

    def status(self, now_s: float) -> HealthStatus:
        """OK, WARN or ERROR at ``now_s`` with the silence and the dominant reason."""
        if not self._since.seen:
            return HealthStatus(OK, "")
        silent = max(self._since.age(now_s), 0.0)
        if silent < self.warn_after_s:
            return HealthStatus(OK, "")
        level = ERROR if silent >= self.error_after_s else WARN
        return HealthStatus(level, f"no {self.output_name} for {silent:.1f} s: {self.reason()}")
