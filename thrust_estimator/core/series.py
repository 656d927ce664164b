"""Propellers by name: the Wageningen B-series as open-water tables, four-quadrant series and M16 fits.

``propeller.series`` (e.g. ``"B4-55"``: Z = 4 blades, A_E/A_0 = 0.55) with ``propeller.pitch_ratio``
P/D, ``diameter`` and ``water_density`` stands for the tables or coefficients each node needs
(:func:`expand_propeller`):

- the four-quadrant Fourier series (M9) from MARIN's tests (:mod:`~thrust_estimator.core.wageningen_4q`,
  13 screws) where the series has a set at that P/D; B4-70, tabulated at P/D 0.5, 0.6, 0.8, 1.0, 1.2,
  is interpolated linearly in P/D between them (C_T(beta) is linear in the coefficients, so this
  interpolates the curves pointwise).  Any other P/D is refused naming the sets;
- the open-water tables of both directions (M2-M3) from that set by M10 on the J grids of the
  shipped tables (:data:`FORWARD_J`, :data:`REVERSE_J`, step :data:`J_STEP`), so that the plant
  (four-quadrant) and the estimator (tables) describe the same screw;
- without a four-quadrant set, the forward table from the B-series polynomials
  (:func:`~thrust_estimator.core.propeller.wageningen`, first quadrant, any Z, A_E/A_0, P/D) from
  J = 0 to the zero-thrust J; the reverse table and the plant need a four-quadrant set;
- the controller's M16 fit (000 eq. 103-104) of the forward curve over :data:`FIT_J`.

:func:`tables_to_four_quadrant` turns open-water tables (both directions) into a four-quadrant
series (the plant's form): C_T, C_Q by M10 at the table points, linear in beta across the arcs the
tables leave uncovered (:mod:`~thrust_estimator.core.beta_arcs`), fitted by :func:`fit_fourier`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.beta_arcs import arc_coefficients, uncovered_arcs
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller, fit_fourier, m10_beta, m10_c_per_k
from thrust_estimator.core.propeller import (
    LinearFit,
    OpenWaterCurve,
    OpenWaterPropeller,
    fit_linear,
    wageningen,
)
from thrust_estimator.core.validation import check_fields, param, positive, prefixed
from thrust_estimator.core.wageningen_4q import FOUR_QUADRANT_SETS

__all__ = [
    "FIT_J",
    "FORWARD_J",
    "J_STEP",
    "REVERSE_J",
    "SERIES_KEYS",
    "SOURCE_KEYS",
    "SeriesChoice",
    "available_sets",
    "check_own_propeller",
    "drop_unset",
    "expand_propeller",
    "four_quadrant_set",
    "has_four_quadrant",
    "j_grid",
    "merge_propeller",
    "parse_series",
    "plant_propeller",
    "polynomial_curve",
    "series_fit",
    "series_tables",
    "tables_to_four_quadrant",
]

FloatArray = npt.NDArray[np.float64]

FORWARD_J = (-1.5, 1.1)
"""J range of the forward table (omega >= 0) derived from a four-quadrant series."""
REVERSE_J = (-1.5, 0.9)
"""J range of the reverse table (omega < 0) derived from a four-quadrant series."""
J_STEP = 0.05
"""J step of the derived tables."""
FIT_J = (0.3, 0.7)
"""J range of the controller's M16 straight-line fit of the forward curve (000 eq. 103-104)."""

SERIES_KEYS = ("series", "pitch_ratio")
"""The keys of ``propeller`` that name a B-series screw."""
SOURCE_KEYS = ("forward", "reverse", "four_quadrant", "alpha1", "alpha2", "beta1", "beta2")
"""The keys of ``propeller`` that give the characteristics themselves (not together with a series)."""
_TABLE_KEYS = ("forward", "reverse", "four_quadrant")
_FIT_CACHE: dict[tuple[Any, ...], FourQuadrantPropeller] = {}
_FIT_CACHE_SIZE = 8

_TABLE_WEIGHT = 10.0  # a table point against an interpolated arc sample (the arcs are a guess)
_NAME = re.compile(r"B([2-7])-(\d{2,3})")
_B4_70_PD = tuple(sorted(p for name, p in FOUR_QUADRANT_SETS if name == "B4-70"))


@dataclass(frozen=True, slots=True)
class SeriesChoice:
    """A Wageningen B-series screw by name (``propeller.series``, ``propeller.pitch_ratio``)."""

    series: str = param(
        "",
        doc="Wageningen B-series by name, e.g. B4-55 (Z 4, A_E/A_0 0.55): the tables or coefficients"
        " from the published series (docs/propellers.md); empty: those given",
        kind="str",
    )
    pitch_ratio: float = param(1.0, doc="P/D of propeller.series", unit="-", low=0.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.series:
            parse_series(self.series)


def parse_series(name: str) -> tuple[int, float]:
    """(Z, A_E/A_0) of a B-series name ``"B<Z>-<100 A_E/A_0>"`` such as ``"B4-55"`` (Z 2..7)."""
    m = _NAME.fullmatch(name.strip()) if isinstance(name, str) else None
    if m is None:
        raise ParameterError("series", name, 'must name a B-series screw "B<Z>-<100 A_E/A_0>", e.g. "B4-55"')
    return int(m.group(1)), int(m.group(2)) / 100.0


def available_sets() -> str:
    """The four-quadrant sets as one phrase: ``B3-65, ..., B7-85 at P/D 1.0; B4-70 at P/D 0.5...1.2``."""
    at_one = [name for name, p in FOUR_QUADRANT_SETS if p == 1.0]
    b4_70 = ", ".join(f"{p:g}" for p in _B4_70_PD)
    return f"{', '.join(at_one)} at P/D 1.0; B4-70 at P/D {b4_70} (interpolated between)"


def has_four_quadrant(series: str, pitch_ratio: float) -> bool:
    """Whether :func:`four_quadrant_set` gives a set for ``series`` at ``pitch_ratio``."""
    name = series.strip()
    if (name, float(pitch_ratio)) in FOUR_QUADRANT_SETS:
        return True
    return name == "B4-70" and _B4_70_PD[0] <= pitch_ratio <= _B4_70_PD[-1]


def _coefficients(name: str, pitch_ratio: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    rows = np.asarray(FOUR_QUADRANT_SETS[(name, pitch_ratio)], dtype=np.float64)
    return rows[:, 1] / 100.0, rows[:, 2] / 100.0, rows[:, 3] / -1000.0, rows[:, 4] / -1000.0


def four_quadrant_set(
    series: str, pitch_ratio: float, diameter: float, water_density: float
) -> FourQuadrantPropeller:
    """The MARIN four-quadrant series (M9) of ``series`` at ``pitch_ratio``, D [m], rho [kg/m^3].

    A tabulated (series, P/D) as published; B4-70 between its tabulated P/D linearly interpolated;
    any other refused with :class:`ParameterError` naming the sets.
    """
    parse_series(series)
    name = series.strip()
    p = positive("pitch_ratio", pitch_ratio)
    if (name, p) in FOUR_QUADRANT_SETS:
        coeffs = _coefficients(name, p)
    elif name == "B4-70" and _B4_70_PD[0] <= p <= _B4_70_PD[-1]:
        hi = next(x for x in _B4_70_PD if x >= p)
        lo = _B4_70_PD[_B4_70_PD.index(hi) - 1]
        w = (p - lo) / (hi - lo)
        c_lo, c_hi = _coefficients(name, lo), _coefficients(name, hi)
        coeffs = tuple(  # type: ignore[assignment]
            (1.0 - w) * a + w * b for a, b in zip(c_lo, c_hi, strict=True)
        )
    else:
        raise ParameterError(
            "pitch_ratio",
            pitch_ratio,
            f"no four-quadrant set of {name} at this P/D (sets: {available_sets()})",
        )
    return FourQuadrantPropeller(diameter, water_density, *coeffs)


def j_grid(low: float, high: float, step: float = J_STEP) -> FloatArray:
    """J from ``low`` to ``high`` inclusive in steps of ``step`` (rounded to 10 decimals)."""
    n = round((high - low) / step)
    return np.round(low + step * np.arange(n + 1, dtype=np.float64), 10)


def polynomial_curve(series: str, pitch_ratio: float, step: float = J_STEP) -> OpenWaterCurve:
    """The forward K_T, K_Q table of the B-series polynomials from J = 0 to the zero-thrust J."""
    z, area = parse_series(series)
    p = positive("pitch_ratio", pitch_ratio)
    fine = np.linspace(0.0, 3.0, 3001)
    kt, _ = wageningen(fine, p, area, z)
    negative = np.nonzero(kt <= 0.0)[0]
    if negative.size == 0 or negative[0] == 0:
        raise ParameterError(
            "pitch_ratio", pitch_ratio, f"the polynomials of {series} give no thrust at J = 0"
        )
    j_zero = float(fine[negative[0]])
    j = j_grid(0.0, math.floor(j_zero / step) * step, step)
    return OpenWaterCurve.from_wageningen(j, p, area, z)


def series_tables(
    series: str, pitch_ratio: float, diameter: float, water_density: float
) -> OpenWaterPropeller:
    """The open-water tables of both directions (M10 of the four-quadrant set, :data:`FORWARD_J`...)."""
    fq = four_quadrant_set(series, pitch_ratio, diameter, water_density)
    return fq.to_open_water(j_grid(*FORWARD_J), j_grid(*REVERSE_J))


def series_fit(series: str, pitch_ratio: float) -> LinearFit:
    """The M16 fit (000 eq. 103-104) of the forward curve over :data:`FIT_J`.

    The curve is the four-quadrant set's where there is one, else the polynomials'.
    """
    if has_four_quadrant(series, pitch_ratio):
        curve = series_tables(series, pitch_ratio, 1.0, 1000.0).forward  # K_T, K_Q: any D, rho
    else:
        curve = polynomial_curve(series, pitch_ratio)
    return fit_linear(curve, *FIT_J)


def tables_to_four_quadrant(propeller: OpenWaterPropeller, harmonics: int = 30) -> FourQuadrantPropeller:
    """A four-quadrant series (M9) fitted to the open-water tables of both directions (M10).

    C_T, C_Q at every table point (M10 inverted, beta of M6) and, across the two arcs the tables
    leave uncovered, linear in beta between the table ends (:func:`uncovered_arcs`), sampled every
    half degree; a least-squares Fourier series of ``harmonics`` harmonics through them.
    """
    betas: list[float] = []
    ct: list[float] = []
    cq: list[float] = []
    weights: list[float] = []
    for curve, sgn in ((propeller.forward, 1.0), (propeller.reverse, -1.0)):
        for j, kt, kq in zip(curve.j.tolist(), curve.kt.tolist(), curve.kq.tolist(), strict=True):
            f = m10_c_per_k(j, sgn)
            betas.append(float(m10_beta(j, sgn)))
            ct.append(f * kt)
            cq.append(f * kq)
            weights.append(_TABLE_WEIGHT / abs(f))  # the error in K, not in C
    for arc in uncovered_arcs(propeller):
        b0, b1 = arc[0][0], arc[1][0]
        for b in np.arange(b0, b1, math.radians(0.5))[1:]:
            t, q = arc_coefficients(arc, float(b))
            betas.append(float(b))
            ct.append(t)
            cq.append(q)
            weights.append(1.0)
    beta = np.asarray(betas, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    a_t, b_t = fit_fourier(beta, np.asarray(ct, dtype=np.float64), harmonics, w)
    a_q, b_q = fit_fourier(beta, np.asarray(cq, dtype=np.float64), harmonics, w)
    return FourQuadrantPropeller(propeller.diameter, propeller.water_density, a_t, b_t, a_q, b_q)


# -- the ``propeller`` section of a parameter file ---------------------------------------------------
Form = Literal["tables", "four_quadrant", "fit"]


def _choice(prop: Mapping[str, Any], prefix: str) -> SeriesChoice | None:
    """The validated series keys of ``prop`` (also an unused pitch_ratio); None without a series."""
    if not any(k in prop for k in SERIES_KEYS):
        return None
    series = prop.get("series")
    with prefixed(prefix):
        choice = SeriesChoice("" if series is None else series, prop.get("pitch_ratio", 1.0))
    return choice if choice.series else None


def expand_propeller(prop: Any, prefix: str, form: Form) -> Any:
    """The ``propeller`` mapping with a named series replaced by the characteristics of ``form``.

    Without ``series`` (or with ``series: ""``) the mapping less the series keys.  With it, the
    tables, coefficients or fit it stands for replace whatever the mapping held of them:
    ``form`` ``"tables"`` gives ``forward``/``reverse`` (and ``four_quadrant`` where there is a set:
    the estimator's C_T baseline), ``"four_quadrant"`` the plant's coefficients,
    ``"fit"`` the controller's alpha1..beta2.  ``diameter``, ``water_density`` (and ``inflow``) are
    kept.  Errors name the dotted key (``propeller.pitch_ratio``).
    """
    if not isinstance(prop, Mapping):
        return prop
    rest = {k: v for k, v in prop.items() if k not in SERIES_KEYS}
    choice = _choice(prop, prefix)
    if choice is None:
        return rest
    keep = {k: v for k, v in rest.items() if k not in SOURCE_KEYS}
    d, rho = rest.get("diameter"), rest.get("water_density")
    with prefixed(prefix):
        if form == "fit":
            fit = series_fit(choice.series, choice.pitch_ratio)
            return {
                **keep,
                "alpha1": fit.alpha1,
                "alpha2": fit.alpha2,
                "beta1": fit.beta1,
                "beta2": fit.beta2,
            }
        d = positive("diameter", d)
        rho = positive("water_density", rho)
        fq = four_quadrant_set(choice.series, choice.pitch_ratio, d, rho)
    coeffs = fq.to_mapping()["four_quadrant"]
    if form == "four_quadrant":
        return {**keep, "four_quadrant": coeffs}
    tables = fq.to_open_water(j_grid(*FORWARD_J), j_grid(*REVERSE_J)).to_mapping()
    return {**keep, "forward": tables["forward"], "reverse": tables["reverse"], "four_quadrant": coeffs}


def drop_unset(prop: Any) -> Any:
    """The ``propeller`` mapping less the tables or coefficients given as empty lists only.

    ``forward: {j: [], kt: [], kq: []}`` (or ``four_quadrant`` with every array empty) means
    "not given": the plant node declares the form it does not use that way.  A section that is
    empty only in part is kept (its own check names the key).
    """
    if not isinstance(prop, Mapping):
        return prop

    def unset(value: Any) -> bool:
        return (
            isinstance(value, Mapping)
            and bool(value)
            and all(isinstance(v, list | tuple) and len(v) == 0 for v in value.values())
        )

    return {k: v for k, v in prop.items() if not (k in _TABLE_KEYS and unset(v))}


def check_own_propeller(prop: Any, prefix: str = "propeller") -> None:
    """Refuse a user's ``propeller`` section that names a series and also gives characteristics,
    or gives one direction's table without the other (it would keep another propeller's).
    Tables or coefficients given as empty lists are not given (:func:`drop_unset`)."""
    if not isinstance(prop, Mapping):
        return
    prop = drop_unset(prop)
    given = [k for k in SOURCE_KEYS if k in prop]
    if prop.get("series") not in (None, "") and given:
        raise ParameterError(
            f"{prefix}.series",
            prop["series"],
            f"names a series; give either the series or {prefix}.{given[0]}, not both",
        )
    for one, other in (("forward", "reverse"), ("reverse", "forward")):
        if one in prop and other not in prop:
            raise ParameterError(
                f"{prefix}.{other}",
                None,
                f"is required with {prefix}.{one} (the tables of one propeller, both directions)",
            )


def merge_propeller(base: Mapping[str, Any], own: Mapping[str, Any]) -> dict[str, Any]:
    """``own``'s ``propeller`` section over ``base``'s: checked (:func:`check_own_propeller`); where
    ``own`` names a series (not ``""``) or gives characteristics (not as empty lists), ``base``'s
    characteristics are dropped (only its ``diameter``, ``water_density``, ``inflow`` may remain).
    The other sections are left to the caller."""
    prop = drop_unset(own.get("propeller"))
    check_own_propeller(prop)
    if not isinstance(prop, Mapping):
        return dict(base)
    if prop.get("series") in (None, "") and not any(k in prop for k in SOURCE_KEYS):
        return dict(base)  # neither a series (``series: ""`` is none) nor tables or coefficients
    kept = {k: v for k, v in (base.get("propeller") or {}).items() if k not in (*SERIES_KEYS, *SOURCE_KEYS)}
    return {**base, "propeller": kept}


def plant_propeller(prop: Any, prefix: str = "propeller") -> FourQuadrantPropeller:
    """The plant's four-quadrant propeller (M6-M9) from a ``propeller`` section.

    The section gives ``four_quadrant`` coefficients, a named ``series``, or the open-water
    tables ``forward`` and ``reverse`` (fitted by :func:`tables_to_four_quadrant`; the fit of the
    last few tables is kept, so that rebuilding a configuration does not fit again).  Tables or
    coefficients given as empty lists are not given (:func:`drop_unset`).
    """
    data = expand_propeller(drop_unset(prop), prefix, "four_quadrant")
    if isinstance(data, Mapping) and ("forward" in data or "reverse" in data):
        if "four_quadrant" in data:
            raise ParameterError(
                f"{prefix}.forward", "...", f"give either {prefix}.four_quadrant or the tables, not both"
            )
        check_own_propeller(data, prefix)
        return _fit_tables(OpenWaterPropeller.from_mapping(data, prefix))
    return FourQuadrantPropeller.from_mapping(data, prefix)


def _fit_tables(propeller: OpenWaterPropeller) -> FourQuadrantPropeller:
    """:func:`tables_to_four_quadrant` of ``propeller``, kept for the last few tables."""
    curves = (propeller.forward, propeller.reverse)
    key = (
        propeller.diameter,
        propeller.water_density,
        *(tuple(a.tolist()) for c in curves for a in (c.j, c.kt, c.kq)),
    )
    fitted = _FIT_CACHE.get(key)
    if fitted is None:
        fitted = tables_to_four_quadrant(propeller)
        if len(_FIT_CACHE) >= _FIT_CACHE_SIZE:
            _FIT_CACHE.pop(next(iter(_FIT_CACHE)))
        _FIT_CACHE[key] = fitted
    return fitted
