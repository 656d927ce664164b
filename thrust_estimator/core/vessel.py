"""Vessel surge and propeller inflow of the simulated plant (MODEL.md M5, M14, M15; 000 eq. 25-36).

Two vessel modes (section ``vessel``, :class:`VesselParams`):

- ``towed``: the towing carriage of 001 §III; the surge speed U(t) [m/s] is a
  profile of the scenario and the thrust does not move the rig.
- ``free_running``: the single-propeller vehicle of 000 §VII, surge after M14
  (000 eq. 25):  (m - X_udot) dU/dt - X_u U - X_|u|u |U| U = (1 - t) T.

Inflow (section ``inflow``, :class:`InflowParams`):

- quasi-steady (M5, 001 eq. 8 / 000 eq. 30): u_a = (1 - w) U with a wake fraction
  w = ``wake_forward`` for U >= 0 and ``wake_reverse`` for U < 0;
- optionally the axial-flow dynamics of the water in the propeller disc
  (M15, 000 eq. 28), **corrected** here (see :class:`AxialFlowParams`):
  m_f du_p/dt + d_f0 (u_p - u_a) + d_f |u_p| (u_p - u_a) = T.

``propeller_depth`` [m] is the shaft depth h below the still-water level; the
submergence ratio is h/R (001 ran the open-water tests at h/R = 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import build_section, finite, in_range, nonnegative, one_of, positive

__all__ = [
    "VESSEL_MODES",
    "AxialFlowParams",
    "InflowParams",
    "VesselParams",
    "advance_speed",
    "axial_flow_rate",
    "axial_flow_steady",
    "surge_acceleration",
]

VESSEL_MODES = ("towed", "free_running")


@dataclass(frozen=True, slots=True)
class VesselParams:
    """Surge model of the vehicle (M14, 000 eq. 25, guidelines 000 eq. 31-32).

    ``mode`` 'towed' (default) or 'free_running'; ``mass`` m [kg] > 0 (200);
    ``added_mass`` X_udot [kg] <= 0 (-10, about -0.05 m for a slender body);
    ``linear_damping`` X_u [kg/s] <= 0 (-20); ``quadratic_damping`` X_|u|u
    [kg/m] <= 0 (-30, = -rho C_d A / 2); ``thrust_deduction`` t [-] in [0, 1) (0.1).
    """

    mode: str = "towed"
    mass: float = 200.0
    added_mass: float = -10.0
    linear_damping: float = -20.0
    quadratic_damping: float = -30.0
    thrust_deduction: float = 0.1

    def __post_init__(self) -> None:
        one_of("mode", self.mode, VESSEL_MODES)
        object.__setattr__(self, "mass", positive("mass", self.mass))
        for name in ("added_mass", "linear_damping", "quadratic_damping"):
            v = finite(name, getattr(self, name))
            if v > 0.0:
                raise ParameterError(name, getattr(self, name), "must be <= 0 (SNAME sign convention)")
            object.__setattr__(self, name, v)
        object.__setattr__(
            self,
            "thrust_deduction",
            in_range("thrust_deduction", self.thrust_deduction, 0.0, 1.0, high_open=True),
        )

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
    """Axial-flow dynamics in the propeller disc, M15 (000 eq. 28) as corrected here.

    m_f du_p/dt + d_f0 (u_p - u_a) + d_f |u_p| (u_p - u_a) = T.

    MODEL.md (and, as reconstructed, 000) writes the linear term as d_f0 u_p.
    That is not right physically: with no thrust the water in the disc must
    settle at the ambient inflow, u_p = u_a, but d_f0 u_p + d_f |u_p|(u_p - u_a) = 0
    gives u_p != u_a for any d_f0 > 0 (e.g. u_p -> u_a d_f|u_p|/(d_f0 + d_f|u_p|)),
    i.e. a drag on the water that holds it back with no propeller at all.  Both
    damping terms therefore act on the induced velocity u_p - u_a.  With
    d_f = 2 rho A_p the quadratic term is actuator-disc momentum theory
    (T = 2 rho A_p |u_p| (u_p - u_a)).

    ``enabled`` (false); ``mass`` m_f [kg] > 0 (6.0 = rho A_p L gamma with A_p =
    0.049 m^2, L = 0.25 m, gamma = 0.5; 000 eq. 33); ``linear_damping`` d_f0
    [kg/s] >= 0 (12.0 = m_f / 0.5 s; 000 eq. 34); ``quadratic_damping`` d_f
    [kg/m] >= 0 (98.2 = 2 rho A_p); d_f0 + d_f > 0.
    """

    enabled: bool = False
    mass: float = 6.0
    linear_damping: float = 12.0
    quadratic_damping: float = 98.2

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ParameterError("enabled", self.enabled, "must be true or false")
        object.__setattr__(self, "mass", positive("mass", self.mass))
        object.__setattr__(self, "linear_damping", nonnegative("linear_damping", self.linear_damping))
        object.__setattr__(
            self, "quadratic_damping", nonnegative("quadratic_damping", self.quadratic_damping)
        )
        if self.linear_damping + self.quadratic_damping <= 0.0:
            raise ParameterError(
                "linear_damping", self.linear_damping, "must be > 0 when quadratic_damping is 0"
            )

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "inflow.axial_flow") -> AxialFlowParams:
        """Build from the ``inflow.axial_flow`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class InflowParams:
    """Inflow to the propeller (section ``inflow``).

    ``wake_forward`` w [-] in [0, 1) for U >= 0 (0.0: the 001 rig's housing made
    no significant wake), ``wake_reverse`` w for U < 0 (0.0) (M5);
    ``propeller_depth`` h [m] > 0 (0.5: h/R = 4 for D = 0.25 m);
    ``axial_flow`` (:class:`AxialFlowParams`, off by default).

    Which speed enters the propeller map when ``axial_flow`` is on: the
    open-water (and four-quadrant) curves are measured against the advance
    speed u_a in steady state, and already hold the steady induced velocity.
    Evaluating them at u_p would count the induced velocity twice (at bollard
    pull, omega = 60 rad/s, it would cut the thrust by ~40 %).  The plant
    therefore evaluates the map at u_map = u_a + (u_p - u_p,ss), where u_p,ss
    solves M15 in steady state for the open-water thrust T(u_a, omega): u_map =
    u_a in steady state (so the open-water curves hold) and the lag of the
    water in the disc shows in transients (a thrust overshoot when the load rises).
    """

    wake_forward: float = 0.0
    wake_reverse: float = 0.0
    propeller_depth: float = 0.5
    axial_flow: AxialFlowParams = field(default_factory=AxialFlowParams)

    def __post_init__(self) -> None:
        for name in ("wake_forward", "wake_reverse"):
            object.__setattr__(self, name, in_range(name, getattr(self, name), 0.0, 1.0, high_open=True))
        object.__setattr__(self, "propeller_depth", positive("propeller_depth", self.propeller_depth))
        if not isinstance(self.axial_flow, AxialFlowParams):
            raise ParameterError("axial_flow", self.axial_flow, "must be an AxialFlowParams")

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "inflow") -> InflowParams:
        """Build from the ``inflow`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix, {"axial_flow": AxialFlowParams.from_mapping})


def advance_speed(inflow: InflowParams, surge_speed: float) -> float:
    """u_a = (1 - w) U [m/s] (M5, 001 eq. 8), w by the sign of ``surge_speed`` U [m/s]."""
    w = inflow.wake_forward if surge_speed >= 0.0 else inflow.wake_reverse
    return (1.0 - w) * surge_speed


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


def axial_flow_steady(af: AxialFlowParams, u_a: float, thrust: float, guess: float) -> float:
    """u_p,ss [m/s]: the steady solution of the corrected M15, (d_f0 + d_f |u|)(u - u_a) = T.

    The left side is not monotonic in u when u_a and T have opposite signs
    (the vortex-ring state: two or three solutions); the one nearest to
    ``guess`` (the current u_p) is returned, so u_p,ss moves continuously.
    """
    d0 = af.linear_damping
    d = af.quadratic_damping
    if d == 0.0:
        return u_a + thrust / d0
    roots: list[float] = []
    # u >= 0:  d u^2 + (d0 - d u_a) u - (d0 u_a + T) = 0
    b = d0 - d * u_a
    c = -(d0 * u_a + thrust)
    disc = b * b - 4.0 * d * c
    if disc >= 0.0:
        sq = math.sqrt(disc)
        roots.extend(r for r in ((-b + sq) / (2.0 * d), (-b - sq) / (2.0 * d)) if r >= 0.0)
    # u < 0:  d u^2 - (d0 + d u_a) u + (d0 u_a + T) = 0
    b = -(d0 + d * u_a)
    c = d0 * u_a + thrust
    disc = b * b - 4.0 * d * c
    if disc >= 0.0:
        sq = math.sqrt(disc)
        roots.extend(r for r in ((-b + sq) / (2.0 * d), (-b - sq) / (2.0 * d)) if r < 0.0)
    if not roots:  # cannot happen (the left side runs from -inf to +inf); keep the guess
        return guess
    return min(roots, key=lambda r: abs(r - guess))
