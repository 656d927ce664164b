"""Time profiles: pure functions of time t [s] that drive a plant scenario.

A profile is a frozen dataclass with ``__call__(t: float) -> float``; it is
evaluated with :mod:`math` on Python floats so that the plant can call it at
every integration substep.  The unit of the value is that of the signal it
drives (surge speed U [m/s], shaft speed omega [rad/s], motor torque Q_m
[N m], thrust T [N]).

Kinds (the ``type`` key of :func:`profile_from_mapping`):

- ``constant``          ``value``
- ``trapezoid``         periodic trapezoidal wave: ``low``, ``high``, ``rise``,
                        ``hold``, ``fall``, ``period``, ``delay`` (starts at ``low``)
- ``sinusoid``          ``offset + amplitude sin(2 pi frequency (t - delay) + phase)``
- ``steps``             zero-order hold: ``values[i]`` from ``times[i]`` on
                        (``values[0]`` before ``times[0]``)
- ``piecewise_linear``  linear between the ``(times[i], values[i])`` points,
                        constant outside them
- ``sum``               the sum of the profiles in ``terms``

A bare number is a constant profile.  No MODEL.md equation: these stand in
for the towing-carriage and drive set-points of the 001 experiments (§VI).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import finite, nonnegative, positive

__all__ = [
    "PROFILE_KINDS",
    "ConstantProfile",
    "PiecewiseLinearProfile",
    "Profile",
    "SinusoidProfile",
    "StepsProfile",
    "SumProfile",
    "TrapezoidProfile",
    "profile_from_mapping",
]

PROFILE_KINDS = ("constant", "trapezoid", "sinusoid", "steps", "piecewise_linear", "sum")
"""The values accepted for the ``type`` key of a profile mapping."""


@runtime_checkable
class Profile(Protocol):
    """A signal of time: ``profile(t)`` returns the value at ``t`` [s]."""

    def __call__(self, t: float) -> float: ...


@dataclass(frozen=True, slots=True)
class ConstantProfile:
    """The same ``value`` at every time."""

    value: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", finite("value", self.value))

    def __call__(self, t: float) -> float:
        """Return ``value``."""
        return self.value


@dataclass(frozen=True, slots=True)
class TrapezoidProfile:
    """Periodic trapezoid: ``low`` until ``delay``, ramp up in ``rise`` [s], ``hold`` [s] at ``high``,
    ramp down in ``fall`` [s], then ``low`` until the ``period`` [s] ends; repeats.

    ``period`` must hold ``rise + hold + fall`` (the remainder is spent at ``low``).
    """

    low: float
    high: float
    rise: float
    hold: float
    fall: float
    period: float
    delay: float = 0.0

    def __post_init__(self) -> None:
        for name in ("low", "high"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        for name in ("rise", "hold", "fall", "delay"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))
        object.__setattr__(self, "period", positive("period", self.period))
        busy = self.rise + self.hold + self.fall
        if busy > self.period:
            raise ParameterError("period", self.period, f"must be >= rise + hold + fall ({busy:g} s)")

    def __call__(self, t: float) -> float:
        """Value at ``t`` [s]."""
        if t < self.delay:
            return self.low
        tau = math.fmod(t - self.delay, self.period)
        span = self.high - self.low
        if tau < self.rise:
            return self.low + span * tau / self.rise
        tau -= self.rise
        if tau < self.hold:
            return self.high
        tau -= self.hold
        if tau < self.fall:
            return self.high - span * tau / self.fall
        return self.low


@dataclass(frozen=True, slots=True)
class SinusoidProfile:
    """``offset + amplitude * sin(2 pi frequency (t - delay) + phase)``; ``offset`` before ``delay``.

    ``frequency`` [Hz] > 0, ``phase`` [rad], ``delay`` [s] >= 0.
    """

    amplitude: float
    frequency: float
    offset: float = 0.0
    phase: float = 0.0
    delay: float = 0.0

    def __post_init__(self) -> None:
        for name in ("amplitude", "offset", "phase"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))
        object.__setattr__(self, "frequency", positive("frequency", self.frequency))
        object.__setattr__(self, "delay", nonnegative("delay", self.delay))

    def __call__(self, t: float) -> float:
        """Value at ``t`` [s]."""
        if t < self.delay:
            return self.offset + self.amplitude * math.sin(self.phase)
        return self.offset + self.amplitude * math.sin(
            2.0 * math.pi * self.frequency * (t - self.delay) + self.phase
        )


def _points(times: Any, values: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    if isinstance(times, (str, bytes)) or not isinstance(times, Sequence):
        raise ParameterError("times", times, "must be a list of numbers")
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
        raise ParameterError("values", values, "must be a list of numbers")
    if len(times) < 1:
        raise ParameterError("times", list(times), "must hold at least 1 value")
    if len(values) != len(times):
        raise ParameterError(
            "values", f"<{len(values)} values>", f"must have as many values as times ({len(times)})"
        )
    ts = tuple(finite(f"times[{i}]", v) for i, v in enumerate(times))
    vs = tuple(finite(f"values[{i}]", v) for i, v in enumerate(values))
    for i in range(1, len(ts)):
        if ts[i] <= ts[i - 1]:
            raise ParameterError(
                f"times[{i}]", ts[i], f"must be strictly increasing (previous value {ts[i - 1]:g})"
            )
    return ts, vs


@dataclass(frozen=True, slots=True)
class _PointsProfile:
    """Validated ``(times[i], values[i])`` points (times [s] strictly increasing) of the profiles below."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        ts, vs = _points(self.times, self.values)
        object.__setattr__(self, "times", ts)
        object.__setattr__(self, "values", vs)


@dataclass(frozen=True, slots=True)
class StepsProfile(_PointsProfile):
    """Zero-order hold: ``values[i]`` for ``times[i] <= t < times[i+1]``, ``values[0]`` before."""

    def __call__(self, t: float) -> float:
        """Value at ``t`` [s]."""
        i = bisect.bisect_right(self.times, t) - 1
        return self.values[i if i > 0 else 0]


@dataclass(frozen=True, slots=True)
class PiecewiseLinearProfile(_PointsProfile):
    """Linear interpolation between ``(times[i], values[i])``; held constant outside the points."""

    def __call__(self, t: float) -> float:
        """Value at ``t`` [s]."""
        ts = self.times
        if t <= ts[0]:
            return self.values[0]
        if t >= ts[-1]:
            return self.values[-1]
        i = bisect.bisect_right(ts, t)
        t0, t1 = ts[i - 1], ts[i]
        v0, v1 = self.values[i - 1], self.values[i]
        return v0 + (v1 - v0) * (t - t0) / (t1 - t0)


@dataclass(frozen=True, slots=True)
class SumProfile:
    """The sum of the ``terms`` (at least one)."""

    terms: tuple[Profile, ...]

    def __post_init__(self) -> None:
        terms = tuple(self.terms)
        if not terms:
            raise ParameterError("terms", [], "must hold at least 1 profile")
        for i, term in enumerate(terms):
            if not isinstance(term, Profile):
                raise ParameterError(f"terms[{i}]", term, "must be a profile")
        object.__setattr__(self, "terms", terms)

    def __call__(self, t: float) -> float:
        """Value at ``t`` [s]."""
        total = 0.0
        for term in self.terms:
            total += term(t)
        return total


_KEYS: dict[str, tuple[set[str], set[str]]] = {
    # kind: (required keys, optional keys)
    "constant": ({"value"}, set()),
    "trapezoid": ({"low", "high", "rise", "hold", "fall", "period"}, {"delay"}),
    "sinusoid": ({"amplitude", "frequency"}, {"offset", "phase", "delay"}),
    "steps": ({"times", "values"}, set()),
    "piecewise_linear": ({"times", "values"}, set()),
    "sum": ({"terms"}, set()),
}


def profile_from_mapping(data: Any, name: str) -> Profile:
    """Build a profile from a mapping (``{type: ..., ...}``) or a bare number.

    ``name`` is the dotted key of the mapping (e.g. ``scenario.surge_speed``);
    every :class:`ParameterError` names ``<name>.<key>`` (and ``[i]`` for list
    items), the value and the rule.  Unknown keys are refused.
    """
    if isinstance(data, (int, float)) and not isinstance(data, bool):
        return ConstantProfile(finite(name, data))
    if not isinstance(data, Mapping):
        raise ParameterError(name, data, "must be a number or a mapping with a 'type' key")
    kind = data.get("type")
    if kind not in _KEYS:
        raise ParameterError(
            f"{name}.type", kind, "must be one of " + ", ".join(repr(k) for k in PROFILE_KINDS)
        )
    required, optional = _KEYS[kind]
    keys = set(data) - {"type"}
    for key in sorted(required - keys):
        raise ParameterError(f"{name}.{key}", None, f"is required for a {kind} profile")
    for key in sorted(keys - required - optional):
        raise ParameterError(f"{name}.{key}", data[key], f"is not a key of a {kind} profile")
    if kind == "sum":
        terms = data["terms"]
        if isinstance(terms, (str, bytes)) or not isinstance(terms, Sequence) or not terms:
            raise ParameterError(f"{name}.terms", terms, "must be a non-empty list of profiles")
        return SumProfile(
            tuple(profile_from_mapping(term, f"{name}.terms[{i}]") for i, term in enumerate(terms))
        )
    kwargs = {key: data[key] for key in keys}
    cls: Any = {
        "constant": ConstantProfile,
        "trapezoid": TrapezoidProfile,
        "sinusoid": SinusoidProfile,
        "steps": StepsProfile,
        "piecewise_linear": PiecewiseLinearProfile,
    }[kind]
    try:
        profile: Profile = cls(**kwargs)
    except ParameterError as err:
        raise ParameterError(f"{name}.{err.name}", err.value, err.rule) from None
    return profile
