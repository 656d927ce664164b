"""Vessel surge and propeller inflow of the simulated plant (MODEL.md M5, M14, M15; 000 eq. 25-36).

Two vessel modes (section ``vessel``, :class:`VesselParams`):

- ``towed``: the towing carriage of 001 §III; the surge speed U(t) [m/s] is a
  profile of the scenario and the thrust does not move the rig.
- ``free_running``: the single-propeller vehicle of 000 §VII, surge after M14
  (000 eq. 25):  (m - X_udot) dU/dt - X_u U - X_|u|u |U| U = (1 - t) T.

Inflow (section ``inflow``, :class:`InflowParams`):

- quasi-steady (M5, 001 eq. 8 / 000 eq. 30): u_a = (1 - w) U with a wake fraction
  w = ``wake_forward`` for U >= 0 and ``wake_reverse`` for U < 0, plus an optional time
  profile ``wake_variation`` (w(t) = w + dw(t), clamped to [0, :data:`WAKE_MAX`]);
- optionally the inflow dynamics a real propeller disc sees (docs/plant.md "Inflow dynamics"):
  a first-order lag ``disc_lag`` of the disc inflow behind the quasi-steady u_a
  (:func:`disc_inflow_rate`) and seeded Ornstein-Uhlenbeck ``turbulence`` on top
  (:class:`TurbulenceParams`);
- optionally the axial-flow dynamics of the water in the propeller disc
  (M15, 000 eq. 28), **corrected** here (see :class:`AxialFlowParams`):
  m_f du_p/dt + d_f0 (u_p - u_a) + d_f |u_p| (u_p - u_a) = T.

``propeller_depth`` [m] is the shaft depth h below the still-water level; the
submergence ratio is h/R (001 ran the open-water tests at h/R = 4).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.profiles import ConstantProfile, Profile, profile_from_mapping
from thrust_estimator.core.validation import build_section, check_fields, param, section

__all__ = [
    "VESSEL_MODES",
    "WAKE_MAX",
    "AxialFlowParams",
    "InflowParams",
    "M15Damping",
    "TurbulenceParams",
    "VesselParams",
    "advance_speed",
    "axial_flow_rate",
    "axial_flow_steady",
    "disc_inflow_rate",
    "steady_axial_flow",
    "surge_acceleration",
    "wake_fraction",
]

VESSEL_MODES = ("towed", "free_running")

WAKE_MAX = 0.95
"""Upper clamp of a time-varying wake fraction w(t) = w + dw(t) (``inflow.wake_variation``)."""

_SNAME: dict[str, Any] = {"high": 0.0, "rule": "<= 0 (SNAME sign convention)"}


@dataclass(frozen=True, slots=True)
class VesselParams:
    """Surge model of the vehicle (M14, 000 eq. 25, guidelines 000 eq. 31-32), SNAME signs."""

    mode: str = param(
        "towed",
        doc="'towed' (U from the scenario's profile) or 'free_running' (M14)",
        kind="str",
        choices=VESSEL_MODES,
    )
    mass: float = param(200.0, doc="vessel mass m", unit="kg", low=0.0, low_open=True)
    added_mass: float = param(-10.0, doc="added mass X_udot (about -0.05 m)", unit="kg", **_SNAME)
    linear_damping: float = param(-20.0, doc="linear surge damping X_u", unit="kg/s", **_SNAME)
    quadratic_damping: float = param(
        -30.0, doc="quadratic surge damping X_|u|u (-rho C_d A / 2)", unit="kg/m", **_SNAME
    )
    thrust_deduction: float = param(
        0.1, doc="thrust deduction t", unit="-", low=0.0, high=1.0, high_open=True
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def total_mass(self) -> float:
        """m - X_udot [kg]."""
        return self.mass - self.added_mass

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "vessel") -> VesselParams:
        """Build from the ``vessel`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class AxialFlowParams:
    """Axial-flow dynamics in the propeller disc, M15 (000 eq. 28) as corrected (docs/MODEL.md).

    m_f du_p/dt + d_f0 (u_p - u_a) + d_f |u_p| (u_p - u_a) = T: both damping terms act on the
    induced velocity u_p - u_a (with no thrust the water settles at u_a), i.e. ``lam`` = 1 of
    :func:`steady_axial_flow`; d_f = 2 rho A_p is actuator-disc momentum theory.  Cross-field
    rule: d_f0 + d_f > 0.
    """

    enabled: bool = param(False, doc="axial-flow dynamics M15 as corrected (000 eq. 28)", kind="bool")
    mass: float = param(6.0, doc="m_f = rho A_p L gamma (000 eq. 33)", unit="kg", low=0.0, low_open=True)
    linear_damping: float = param(
        12.0,
        doc="d_f0 = m_f / (0.5 s) (000 eq. 34)",
        unit="kg/s",
        low=0.0,
        rule=">= 0, > 0 when quadratic_damping is 0",
    )
    quadratic_damping: float = param(98.2, doc="d_f = 2 rho A_p (momentum theory)", unit="kg/m", low=0.0)

    lam = 1.0
    """The linear term damps the induced velocity, d_f0 (u_p - lam u_a) with lam = 1 (a class constant)."""

    def __post_init__(self) -> None:
        check_fields(self)
        if self.linear_damping + self.quadratic_damping <= 0.0:
            raise ParameterError(
                "linear_damping", self.linear_damping, "must be > 0 when quadratic_damping is 0"
            )

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "inflow.axial_flow") -> AxialFlowParams:
        """Build from the ``inflow.axial_flow`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class TurbulenceParams:
    """Turbulence of the disc inflow (section ``inflow.turbulence``): u_a += std x(t).

    x(t) is unit-variance Ornstein-Uhlenbeck noise of ``correlation_time``
    (:class:`~thrust_estimator.core.losses.OrnsteinUhlenbeck`, its own seeded stream), drawn once
    per plant step and held over it.
    """

    enabled: bool = param(False, doc="Ornstein-Uhlenbeck turbulence on the disc inflow, seeded", kind="bool")
    std: float = param(0.04, doc="standard deviation of the turbulent inflow", unit="m/s", low=0.0)
    correlation_time: float = param(
        0.5, doc="correlation time of the turbulence", unit="s", low=0.0, low_open=True
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "inflow.turbulence") -> TurbulenceParams:
        """Build from the ``inflow.turbulence`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix)


def _wake_profile(value: Any) -> Profile:
    """The profile dw(t) of ``inflow.wake_variation`` (a number or a profile mapping)."""
    return profile_from_mapping(value, "wake_variation")


@dataclass(frozen=True, slots=True)
class InflowParams:
    """Inflow to the propeller (section ``inflow``): M5 and, optionally, the corrected M15.

    With ``axial_flow`` on, the plant evaluates the propeller map at u_map = u_a + (u_p -
    u_p,ss), u_p,ss the steady M15 solution for the open-water thrust T(u_a, omega): u_map = u_a
    in steady state (the open-water curves already hold the steady induced velocity) and the lag
    of the water in the disc shows in transients (docs/MODEL.md).
    """

    wake_forward: float = param(
        0.0,
        doc="wake fraction w for U >= 0 (M5; the 001 rig: 0)",
        unit="-",
        low=0.0,
        high=1.0,
        high_open=True,
    )
    wake_reverse: float = param(
        0.0, doc="wake fraction w for U < 0 (M5)", unit="-", low=0.0, high=1.0, high_open=True
    )
    propeller_depth: float = param(
        0.5,
        doc="shaft depth h below still water (h/R = 4: 001 open-water tests)",
        unit="m",
        low=0.0,
        low_open=True,
    )
    axial_flow: AxialFlowParams = section(
        AxialFlowParams, doc="M15 as corrected (damping on u_p - u_a)", default_factory=AxialFlowParams
    )
    wake_variation: Any = param(
        0.0,
        doc="dw(t) added to the wake fraction, w(t) = w + dw(t) clamped to [0, 0.95]; a scenario profile",
        unit="-",
        kind="any",
        rule="a number or a profile mapping (config/scenarios)",
    )
    disc_lag: float = param(
        0.0,
        doc="first-order lag of the disc inflow u_a behind (1 - w)(1 - w_s) U; 0 = none",
        unit="s",
        low=0.0,
    )
    turbulence: TurbulenceParams = section(
        TurbulenceParams,
        doc="Ornstein-Uhlenbeck turbulence on the disc inflow",
        default_factory=TurbulenceParams,
    )
    wake_profile: Profile = field(init=False, repr=False, compare=False)
    """dw(t) built from ``wake_variation`` (not a parameter)."""

    def __post_init__(self) -> None:
        check_fields(self)
        value = self.wake_variation
        if isinstance(value, Mapping):
            value = dict(value)
            object.__setattr__(self, "wake_variation", value)
        elif isinstance(value, bool) or not isinstance(value, (int, float, Mapping)):
            raise ParameterError("wake_variation", value, "must be a number or a profile mapping")
        object.__setattr__(self, "wake_profile", _wake_profile(value))

    @property
    def wake_varies(self) -> bool:
        """True unless ``wake_variation`` is the constant 0 (then w is exactly the constant M5 wake)."""
        prof = self.wake_profile
        return not (isinstance(prof, ConstantProfile) and prof.value == 0.0)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "inflow") -> InflowParams:
        """Build from the ``inflow`` section; missing keys take their defaults."""
        return build_section(
            cls,
            data,
            prefix,
            {"axial_flow": AxialFlowParams.from_mapping, "turbulence": TurbulenceParams.from_mapping},
        )


def wake_fraction(inflow: InflowParams, surge_speed: float, t: float = 0.0) -> float:
    """w [-] at time ``t`` [s]: ``wake_forward`` (U >= 0) or ``wake_reverse`` (U < 0) of M5,
    plus ``wake_variation`` dw(t) clamped to [0, :data:`WAKE_MAX`] when one is given."""
    w = inflow.wake_forward if surge_speed >= 0.0 else inflow.wake_reverse
    if not inflow.wake_varies:
        return w
    w += inflow.wake_profile(t)
    return 0.0 if w < 0.0 else (WAKE_MAX if w > WAKE_MAX else w)


def advance_speed(inflow: InflowParams, surge_speed: float, t: float = 0.0) -> float:
    """u_a = (1 - w(t)) U [m/s] (M5, 001 eq. 8), w by the sign of ``surge_speed`` U [m/s]
    (:func:`wake_fraction`); the quasi-steady inflow, before the disc lag and turbulence."""
    return (1.0 - wake_fraction(inflow, surge_speed, t)) * surge_speed


def disc_inflow_rate(inflow: InflowParams, u_disc: float, u_target: float) -> tuple[float, float]:
    """(du_d/dt [m/s^2], its derivative with respect to u_d [1/s]) of the disc-inflow lag.

    tau_d du_d/dt = u_target - u_d, ``u_target`` the quasi-steady (1 - w)(1 - w_s) U [m/s],
    ``u_disc`` u_d [m/s], tau_d = ``disc_lag`` > 0.
    """
    inv = 1.0 / inflow.disc_lag
    return (u_target - u_disc) * inv, -inv


def surge_acceleration(vessel: VesselParams, surge_speed: float, thrust: float) -> tuple[float, float]:
    """(dU/dt [m/s^2], its derivative with respect to U [1/s]) after M14 (000 eq. 25).

    (m - X_udot) dU/dt = X_u U + X_|u|u |U| U + (1 - t) T, ``thrust`` T [N].
    """
    m = vessel.mass - vessel.added_mass
    u = surge_speed
    acc = (
        vessel.linear_damping * u
        + vessel.quadratic_damping * abs(u) * u
        + (1.0 - vessel.thrust_deduction) * thrust
    ) / m
    jac = (vessel.linear_damping + 2.0 * vessel.quadratic_damping * abs(u)) / m
    return acc, jac


def axial_flow_rate(af: AxialFlowParams, u_p: float, u_a: float, thrust: float) -> tuple[float, float]:
    """(du_p/dt [m/s^2], its derivative with respect to u_p [1/s]) after the corrected M15.

    m_f du_p/dt = T - (d_f0 + d_f |u_p|)(u_p - u_a); ``u_p``, ``u_a`` [m/s], ``thrust`` T [N].
    """
    d = af.linear_damping + af.quadratic_damping * abs(u_p)
    rel = u_p - u_a
    rate = (thrust - d * rel) / af.mass
    sgn = 1.0 if u_p >= 0.0 else -1.0
    jac = -(d + af.quadratic_damping * sgn * rel) / af.mass
    return rate, jac


class M15Damping(Protocol):
    """The damping of M15 :func:`steady_axial_flow` needs (the plant's and the observer's models)."""

    @property
    def linear_damping(self) -> float: ...  # d_f0 [kg/s]
    @property
    def quadratic_damping(self) -> float: ...  # d_f [kg/m]
    @property
    def lam(self) -> float: ...  # 1: d_f0 damps u_p - u_a (corrected); 0: d_f0 u_p (as MODEL.md writes M15)


def steady_axial_flow(model: M15Damping, u_a: float, thrust: float, guess: float) -> float:
    """u_p,ss [m/s]: steady solution of M15, d_f0 (u - lam u_a) + d_f |u| (u - u_a) = T.

    Closed form per sign of u.  The left side is not monotonic in u when u_a and T have
    opposite signs (the vortex-ring state: two or three solutions); the one nearest to
    ``guess`` (the current u_p) is returned, so u_p,ss moves continuously.
    """
    d0 = model.linear_damping
    d = model.quadratic_damping
    lam = model.lam
    if d == 0.0:
        return lam * u_a + thrust / d0
    roots: list[float] = []
    # u >= 0:  d u^2 + (d0 - d u_a) u - (d0 lam u_a + T) = 0
    b = d0 - d * u_a
    c = -(d0 * lam * u_a + thrust)
    disc = b * b - 4.0 * d * c
    if disc >= 0.0:
        sq = math.sqrt(disc)
        roots.extend(r for r in ((-b + sq) / (2.0 * d), (-b - sq) / (2.0 * d)) if r >= 0.0)
    # u < 0:  -d u^2 + (d0 + d u_a) u - (d0 lam u_a + T) = 0
    b = -(d0 + d * u_a)
    c = d0 * lam * u_a + thrust
    disc = b * b - 4.0 * d * c
    if disc >= 0.0:
        sq = math.sqrt(disc)
        roots.extend(r for r in ((-b + sq) / (2.0 * d), (-b - sq) / (2.0 * d)) if r < 0.0)
    if not roots:  # cannot happen (the left side runs from -inf to +inf); keep the guess
        return guess
    return min(roots, key=lambda r: abs(r - guess))


def axial_flow_steady(af: AxialFlowParams, u_a: float, thrust: float, guess: float) -> float:
    """u_p,ss [m/s] of the plant's corrected M15: :func:`steady_axial_flow` with lam = 1."""
    return steady_axial_flow(af, u_a, thrust, guess)
