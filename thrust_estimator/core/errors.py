"""Domain errors of the thrust estimator core.

Every error raised for bad input names what was wrong in one line: the
parameter (or input field), the offending value and the rule it broke.
"""

from __future__ import annotations

__all__ = ["InputError", "ParameterError", "ThrustEstimatorError", "in_file"]


class ThrustEstimatorError(Exception):
    """Base class of every error raised on purpose by ``thrust_estimator``."""


class ParameterError(ThrustEstimatorError, ValueError):
    """A parameter broke a rule.

    ``str(err)`` is one line: ``"<name> = <value>: <rule>"``, e.g.
    ``"propeller.diameter = -0.25: must be > 0"``.
    """

    def __init__(self, name: str, value: object, rule: str) -> None:
        self.name = name
        self.value = value
        self.rule = rule
        super().__init__(f"{name} = {_short(value)}: {rule}")

    def __reduce__(self) -> tuple[type, tuple[str, object, str]]:
        return (type(self), (self.name, self.value, self.rule))


class InputError(ThrustEstimatorError, ValueError):
    """Input data (a time series, a message field, a file) is unusable."""


def in_file(path: str, text: str) -> str:
    """``text`` (an error's one line) naming the file ``path`` it is about: ``"<path>: <text>"``, once."""
    return text if path in text else f"{path}: {text}"


def _short(value: object, limit: int = 80) -> str:
    text = repr(value)
    if len(text) > limit:
        text = text[: limit - 3] + "..."
    return text
