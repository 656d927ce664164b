"""Validation helpers shared by the parameter dataclasses of the core.

Each helper takes the dotted parameter name first, so that a refused value is
reported as ``ParameterError(name, value, rule)``.  Arrays are returned as
read-only float64 numpy arrays, so a frozen dataclass holding them really is
immutable.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import fields
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import ParameterError

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = [
    "as_float",
    "build_section",
    "finite",
    "float_array",
    "in_range",
    "nonnegative",
    "one_of",
    "positive",
    "prefixed",
    "require",
    "same_length",
    "strictly_increasing",
]

FloatArray = npt.NDArray[np.float64]
_D = TypeVar("_D", bound="DataclassInstance")


def as_float(name: str, value: Any) -> float:
    """Return ``value`` as a float; refuse bools, strings and non-numbers."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(name, value, "must be a number")
    return float(value)


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a finite float."""
    v = as_float(name, value)
    if not math.isfinite(v):
        raise ParameterError(name, value, "must be finite")
    return v


def positive(name: str, value: Any) -> float:
    """Return ``value`` as a finite float > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ParameterError(name, value, "must be > 0")
    return v


def nonnegative(name: str, value: Any) -> float:
    """Return ``value`` as a finite float >= 0."""
    v = finite(name, value)
    if v < 0.0:
        raise ParameterError(name, value, "must be >= 0")
    return v


def in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a finite float inside [low, high] (ends open if asked)."""
    v = finite(name, value)
    below = v <= low if low_open else v < low
    above = v >= high if high_open else v > high
    if below or above:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise ParameterError(name, value, f"must be in {lb}{low:g}, {high:g}{hb}")
    return v


def one_of(name: str, value: Any, choices: Sequence[str]) -> str:
    """Return ``value`` if it is one of ``choices`` (strings)."""
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(name, value, "must be one of " + ", ".join(repr(c) for c in choices))
    return value


def float_array(name: str, values: Any, *, min_len: int = 1) -> FloatArray:
    """Return ``values`` as a read-only, finite, 1-D float64 array of at least ``min_len``."""
    if isinstance(values, (str, bytes)) or np.ndim(values) != 1:
        raise ParameterError(name, values, "must be a 1-D sequence of numbers")
    try:
        arr = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(name, values, "must be a 1-D sequence of numbers") from None
    if arr.size < min_len:
        raise ParameterError(name, values, f"must hold at least {min_len} values")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad))
        raise ParameterError(f"{name}[{i}]", float(arr[i]), "must be finite")
    arr.setflags(write=False)
    return arr


def strictly_increasing(name: str, arr: FloatArray) -> FloatArray:
    """Refuse an array that is not strictly increasing; name the first bad index."""
    steps = np.diff(arr)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0)) + 1
        raise ParameterError(
            f"{name}[{i}]", float(arr[i]), f"must be strictly increasing (previous value {arr[i - 1]:g})"
        )
    return arr


def same_length(**arrays: FloatArray) -> None:
    """Refuse arrays of unequal length; the first name is the reference."""
    items = list(arrays.items())
    ref_name, ref = items[0]
    for name, arr in items[1:]:
        if arr.shape[0] != ref.shape[0]:
            raise ParameterError(
                name, f"<{arr.shape[0]} values>", f"must have as many values as {ref_name} ({ref.shape[0]})"
            )


@contextmanager
def prefixed(prefix: str) -> Iterator[None]:
    """Context manager: re-raise a ParameterError with ``prefix.`` in front of its name.

    Builds the dotted YAML path of a nested parameter, e.g. ``with prefixed("shaft"):``
    turns ``ParameterError("inertia", ...)`` into ``ParameterError("shaft.inertia", ...)``.
    """
    try:
        yield
    except ParameterError as err:
        raise ParameterError(f"{prefix}.{err.name}", err.value, err.rule) from None


def require(data: Mapping[str, Any], key: str, prefix: str) -> Any:
    """Return ``data[key]``.

    ``data`` not a mapping is ``ParameterError(prefix, data, "must be a mapping")``; a
    missing key is ``ParameterError("prefix.key", None, "is required")``.
    """
    if not isinstance(data, Mapping):
        raise ParameterError(prefix, data, "must be a mapping")
    if key not in data:
        raise ParameterError(f"{prefix}.{key}", None, "is required")
    return data[key]


def build_section(
    cls: type[_D],
    data: Any,
    prefix: str,
    nested: Mapping[str, Callable[[Any, str], Any]] | None = None,
) -> _D:
    """Build the frozen dataclass ``cls`` from the parameter section ``data`` named ``prefix``.

    ``None`` is an empty section (every field at its default); anything but a
    mapping, or a key that is not a field of ``cls``, is a ParameterError; the
    fields in ``nested`` are built first by ``builder(data.get(key), "prefix.key")``;
    a ParameterError of ``cls`` gets ``prefix.`` in front of its name.
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ParameterError(prefix, data, "must be a mapping")
    known = {f.name for f in fields(cls)}
    for key in data:
        if key not in known:
            raise ParameterError(f"{prefix}.{key}", data[key], "is not a known parameter")
    kwargs = dict(data)
    for key, builder in (nested or {}).items():
        kwargs[key] = builder(data.get(key), f"{prefix}.{key}")
    with prefixed(prefix):
        return cls(**kwargs)
