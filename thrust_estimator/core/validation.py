"""Validation helpers shared by the parameter dataclasses of the core.

Each helper takes the dotted parameter name first, so that a refused value is
reported as ``ParameterError(name, value, rule)``.  Arrays are returned as
read-only float64 numpy arrays, so a frozen dataclass holding them really is
immutable.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from typing import TYPE_CHECKING, Any, Final, TypeVar

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.errors import InputError, ParameterError

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

__all__ = [
    "ADVANCE_RATIO_RANGE",
    "COEFFICIENT_RANGE",
    "DIAMETER_RANGE",
    "GEAR_RATIO_RANGE",
    "INERTIA_RANGE",
    "PARAM_SPEC",
    "WATER_DENSITY_RANGE",
    "ParamSpec",
    "as_float",
    "build_section",
    "check_fields",
    "deep_merge",
    "describe",
    "finite",
    "finite_series",
    "float_array",
    "in_range",
    "nonnegative",
    "one_of",
    "param",
    "param_mapping",
    "plain_mapping",
    "positive",
    "prefixed",
    "require",
    "same_length",
    "section",
    "strictly_increasing",
    "unknown_key",
]

FloatArray = npt.NDArray[np.float64]
_D = TypeVar("_D", bound="DataclassInstance")

# -- the physical ranges of the quantities several parameter sets share (one home each) ----------
WATER_DENSITY_RANGE: Final = (600.0, 1500.0)
"""rho [kg/m^3]: light oils (~700) through fresh (998) and sea water (1025) to brines and glycerine (1260)."""
DIAMETER_RANGE: Final = (0.01, 20.0)
"""D [m]: a model-basin propeller of 1 cm to the largest ship propellers."""
INERTIA_RANGE: Final = (1.0e-7, 1.0e7)
"""J_m [kg m^2]: a small thruster's rotor to a large ship's shaft line."""
GEAR_RATIO_RANGE: Final = (1.0e-3, 1.0e3)
"""R_gb [-]: any gearbox, either way round."""
ADVANCE_RATIO_RANGE: Final = (-1.0e3, 1.0e3)
"""Each J of an open-water table [-] (the tables extended across the beta arcs reach |J| ~ 250)."""
MIN_J_STEP: Final = 1.0e-6
"""The least step between neighbouring J of an open-water table [-]: a finer table is no measurement, and
the slopes of its segments overflow the speed aid's fused cost (S5)."""
COEFFICIENT_RANGE: Final = (-1.0e7, 1.0e7)
"""Each K_T, K_Q of an open-water table [-] (K ~ C_T J^2 on the extended tables: ~1e5 at |J| = 250)."""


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


def finite_series(name: str, values: Any) -> FloatArray:
    """Measured data ``values`` as a finite 1-D float64 array; InputError (not ParameterError) naming
    ``name`` and the first bad index otherwise."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{name}: must be a 1-D sequence of numbers") from None
    if arr.ndim != 1:
        raise InputError(f"{name}: must be 1-D, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(f"{name}[{i}] = {float(arr[i])!r}: must be finite")
    return arr


def strictly_increasing(name: str, arr: FloatArray, min_step: float = 0.0) -> FloatArray:
    """Refuse an array that is not strictly increasing by more than ``min_step`` between neighbours;
    name the first bad index."""
    steps = np.diff(arr)
    if (steps <= 0).any():
        i = int(np.argmax(steps <= 0)) + 1
        raise ParameterError(
            f"{name}[{i}]", float(arr[i]), f"must be strictly increasing (previous value {arr[i - 1]:g})"
        )
    if min_step > 0.0 and (steps < min_step).any():
        i = int(np.argmax(steps < min_step)) + 1
        raise ParameterError(
            f"{name}[{i}]",
            float(arr[i]),
            f"must be at least {min_step:g} above the previous value ({arr[i - 1]:g})",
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


def param_mapping(obj: Any) -> dict[str, Any]:
    """The inverse of :func:`build_section`: the parameter fields of ``obj`` as a nested mapping.

    Fields in declaration order, values as held; a section by its own ``to_mapping`` if it has
    one, else walked the same way.
    """
    out: dict[str, Any] = {}
    for f in fields(obj):
        spec = f.metadata.get(PARAM_SPEC)
        if spec is None:
            continue
        value = getattr(obj, f.name)
        if spec.kind == "section":
            out[f.name] = value.to_mapping() if hasattr(value, "to_mapping") else param_mapping(value)
        else:
            out[f.name] = value
    return out


def build_section(
    cls: type[_D],
    data: Any,
    prefix: str,
    nested: Mapping[str, Callable[[Any, str], Any]] | None = None,
) -> _D:
    """Build the frozen dataclass ``cls`` from the parameter section ``data`` named ``prefix``.

    ``None`` is an empty section (every field at its default); anything but a
    mapping, or a key that is not a field of ``cls``, is a ParameterError; a field
    without a default that ``data`` lacks is ``ParameterError("prefix.key", None,
    "is required")``; the fields in ``nested`` are built first by
    ``builder(data.get(key), "prefix.key")``, and a field declared with
    :func:`section` (not in ``nested``) by ``build_section`` of its dataclass when
    ``data`` has it (a ``None`` value of an optional section stays ``None``); a
    ParameterError of ``cls`` gets ``prefix.`` in front of its name (``prefix`` ``""``: the
    root section, whose keys are named as they are).
    """
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ParameterError(prefix or "<root>", data, "must be a mapping")
    init_fields = [f for f in fields(cls) if f.init]
    known = {f.name for f in init_fields}
    for key in data:
        if key not in known:
            raise unknown_key(_dotted(prefix, key), data[key])
    kwargs = dict(data)
    builders = dict(nested or {})
    for f in init_fields:
        spec = f.metadata.get(PARAM_SPEC)
        if f.name in builders or spec is None or spec.kind != "section" or spec.section is None:
            continue
        if f.name not in data or (data[f.name] is None and f.default is None):
            continue  # left out: its default (an optional section: None), or "is required" below
        builders[f.name] = functools.partial(build_section, spec.section)
    for key, builder in builders.items():
        kwargs[key] = builder(data.get(key), _dotted(prefix, key))
    for f in init_fields:
        if f.name not in kwargs and f.default is MISSING and f.default_factory is MISSING:
            raise ParameterError(_dotted(prefix, f.name), None, "is required")
    if not prefix:  # the root section: names are the top-level keys
        return cls(**kwargs)
    with prefixed(prefix):
        return cls(**kwargs)


def _dotted(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def deep_merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``base`` with ``override`` merged in, recursively (mappings merge, the rest replaces).

    Neither input is modified: nested mappings of the result are fresh dicts.
    """
    out: dict[str, Any] = {k: (plain_mapping(v) if isinstance(v, Mapping) else v) for k, v in base.items()}
    for key, value in override.items():
        old = out.get(key)
        if isinstance(old, Mapping) and isinstance(value, Mapping):
            out[key] = deep_merge(old, value)
        else:
            out[key] = plain_mapping(value) if isinstance(value, Mapping) else value
    return out


def plain_mapping(m: Mapping[str, Any]) -> dict[str, Any]:
    """A nested mapping as fresh nested dicts (the inner mappings copied, the leaves shared)."""
    return {k: (plain_mapping(v) if isinstance(v, Mapping) else v) for k, v in m.items()}


def unknown_key(name: str, value: Any) -> ParameterError:
    """The one wording of a key that is not a parameter: ``name = value: is not a known parameter``."""
    return ParameterError(name, value, "is not a known parameter")


# -- one source for each parameter's description and range ----------------------------------------

PARAM_SPEC: Final = "thrust_estimator.param"
"""Key of a dataclass field's ``metadata`` that holds its :class:`ParamSpec`."""

_KINDS = ("float", "int", "bool", "str", "float_array", "float_list", "section", "any")


@dataclass(frozen=True, slots=True)
class ParamSpec:
    """What one parameter means and which values it takes: the one source of its docs and checks.

    ``doc`` is one line (meaning, with the MODEL.md equation where there is one), ``unit`` the SI unit
    (``"-"`` for a ratio, ``""`` for none).  For numbers, ``low``/``high`` bound the value (``None`` =
    unbounded; ``low_open``/``high_open`` exclude the end); ``choices`` lists the strings a ``str``
    takes; ``min_len`` the shortest ``float_array``.  ``kind="section"`` marks a nested parameter
    section whose dataclass is ``section``.  A float is finite unless its bound on that side is
    explicitly infinite (``high=math.inf`` admits +inf, e.g. "no rate limit").  ``rule_text``
    replaces the generated rule where the rule is a condition on other parameters (checked by the
    dataclass's own ``__post_init__``).  ``key`` is the field's dotted YAML key where the file
    nests what the dataclass holds flat (e.g. ``four_quadrant.a_t``); default: the field name.
    """

    doc: str
    unit: str = ""
    kind: str = "float"
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    min_len: int = 1
    section: type | None = None
    rule_text: str = ""
    key: str = ""

    def __post_init__(self) -> None:
        if self.kind not in _KINDS:
            raise ValueError(f"ParamSpec kind {self.kind!r} is not one of {_KINDS}")

    @property
    def rule(self) -> str:
        """The admissible values in words, e.g. ``> 0``, ``in [0, 1)``, ``one of 'a', 'b'``."""
        if self.kind == "float_array" and (self.low is not None or self.high is not None):
            each = "each " + self._range_rule()
            return f"{each}, {self.rule_text}" if self.rule_text else each
        if self.rule_text:
            return self.rule_text
        if self.kind == "bool":
            return "true or false"
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        return self._range_rule()

    def _range_rule(self) -> str:
        lo = None if self.low == -math.inf else self.low
        hi = None if self.high == math.inf else self.high
        if lo is not None and hi is not None:
            return f"in {'(' if self.low_open else '['}{lo:g}, {hi:g}{')' if self.high_open else ']'}"
        if lo is not None:
            return f"{'>' if self.low_open else '>='} {lo:g}"
        if hi is not None:
            return f"{'<' if self.high_open else '<='} {hi:g}"
        return ""

    @property
    def bounds(self) -> tuple[float, float]:
        """(low, high) with -inf/inf for a missing end (for ROS parameter descriptor ranges)."""
        return (-math.inf if self.low is None else self.low, math.inf if self.high is None else self.high)

    def describe(self) -> str:
        """One line for a descriptor, a YAML comment or a docs table: ``doc [unit], rule``."""
        text = self.doc
        if self.unit:
            text += f" [{self.unit}]"
        if self.rule:
            text += f", {self.rule}"
        return text

    def check(self, name: str, value: Any) -> Any:
        """Return ``value`` validated (and converted: floats, read-only arrays) or raise ParameterError."""
        if self.kind in ("section", "any"):
            return value
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ParameterError(name, value, "must be true or false")
            return value
        if self.kind == "str":
            if self.choices:
                return one_of(name, value, self.choices)
            if not isinstance(value, str):
                raise ParameterError(name, value, "must be a string")
            return value
        if self.kind == "float_array":
            arr = float_array(name, value, min_len=self.min_len)
            if self.low is not None or self.high is not None:
                for i, v in enumerate(arr.tolist()):
                    self._bounded(f"{name}[{i}]", v, v, f"must be {self._range_rule()}")
            return arr
        if self.kind == "float_list":
            return tuple(float(v) for v in float_array(name, value, min_len=0))
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ParameterError(name, value, "must be an integer")
            self._bounded(name, value, float(value))
            return int(value)
        v = as_float(name, value)
        if (
            math.isnan(v)
            or (v == math.inf and self.high != math.inf)
            or (v == -math.inf and self.low != -math.inf)
        ):
            raise ParameterError(name, value, "must be finite")
        self._bounded(name, value, v)
        return v

    def _bounded(self, name: str, raw: Any, v: float, rule: str = "") -> None:
        lo, hi = self.low, self.high
        if (lo is not None and (v <= lo if self.low_open else v < lo)) or (
            hi is not None and (v >= hi if self.high_open else v > hi)
        ):
            raise ParameterError(name, raw, rule or f"must be {self.rule}")


def param(
    default: Any = MISSING,
    *,
    doc: str,
    unit: str = "",
    kind: str = "float",
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    choices: Sequence[str] = (),
    min_len: int = 1,
    rule: str = "",
    key: str = "",
    default_factory: Any = MISSING,
) -> Any:
    """A dataclass field carrying its :class:`ParamSpec` (the one source of its description and range).

    ``positive`` is ``low=0.0, low_open=True``; ``[0, 1)`` is ``low=0.0, high=1.0, high_open=True``.
    The dataclass calls :func:`check_fields` in ``__post_init__`` to validate every such field.
    """
    spec = ParamSpec(
        doc=doc,
        unit=unit,
        kind=kind,
        low=low,
        high=high,
        low_open=low_open,
        high_open=high_open,
        choices=tuple(choices),
        min_len=min_len,
        rule_text=rule,
        key=key,
    )
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata={PARAM_SPEC: spec})
    return field(default=default, metadata={PARAM_SPEC: spec})


def section(cls: type, *, doc: str, default_factory: Any = MISSING, optional: bool = False) -> Any:
    """A dataclass field holding the nested parameter section ``cls`` (walked by :func:`describe`)."""
    spec = ParamSpec(doc=doc, kind="section", section=cls)
    if optional:
        return field(default=None, metadata={PARAM_SPEC: spec})
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata={PARAM_SPEC: spec})
    return field(metadata={PARAM_SPEC: spec})


def check_fields(obj: Any) -> None:
    """Validate (and convert in place) every field of the frozen dataclass ``obj`` that has a ParamSpec.

    A refused value raises ``ParameterError(field_name, value, rule)``; callers add the section
    prefix (:func:`prefixed`, :func:`build_section`).  A nested section must be an instance of its
    dataclass (or ``None`` where optional).
    """
    for f in fields(obj):
        spec = f.metadata.get(PARAM_SPEC)
        if spec is None:
            continue
        value = getattr(obj, f.name)
        if spec.kind == "section":
            if value is not None and spec.section is not None and not isinstance(value, spec.section):
                raise ParameterError(f.name, value, f"must be a {spec.section.__name__}")
            continue
        object.__setattr__(obj, f.name, spec.check(f.name, value))


def describe(cls: type, prefix: str = "") -> dict[str, ParamSpec]:
    """Every parameter of the dataclass ``cls`` (nested sections walked) as ``{dotted key: ParamSpec}``.

    The node descriptors, the YAML comments of the shipped files and the docs' parameter tables are
    all made from this.  Fields without a ParamSpec are not parameters and are left out.
    """
    out: dict[str, ParamSpec] = {}
    if not is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    for f in fields(cls):
        spec = f.metadata.get(PARAM_SPEC)
        if spec is None:
            continue
        name = spec.key or f.name
        key = f"{prefix}.{name}" if prefix else name
        if spec.kind == "section" and spec.section is not None:
            out.update(describe(spec.section, key))
        else:
            out[key] = spec
    return out
