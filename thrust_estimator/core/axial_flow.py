"""Axial-flow observer of Fossen & Blanke (000 Theorem 1, eq. 35-41), built on M14-M16.

The models: surge M14 with the wake M5 (:class:`VehicleModel`), the disc flow M15
(:class:`AxialFlowModel`, ``linear_term`` induced or absolute), the linear thrust/torque M16
(:class:`PropellerModel`, ``inflow`` quasi_steady or axial_flow); :class:`AxialFlowObserver` copies
M14-M16 driven by the measured U and n with output injection of the surge error (gains
:class:`AxialFlowObserverGains`, gain conditions k1 - X_u > 0 and k2 > 0 of Theorem 1), the A1
projection, and a semi-implicit Euler step.  Units SI except the shaft speed n [rev/s]
(n = omega / 2 pi).  The error dynamics, the Lyapunov function and what was checked in MODEL.md's
M15/M16 are in docs/MODEL.md (M14-M16).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.propeller import LinearFit, LinearThrustModel, quadratic_model
from thrust_estimator.core.series import expand_propeller
from thrust_estimator.core.surge import wake_advance_speed
from thrust_estimator.core.validation import (
    DIAMETER_RANGE,
    WATER_DENSITY_RANGE,
    build_section,
    check_fields,
    finite,
    nonnegative,
    param,
    positive,
    prefixed,
    require,
    unknown_key,
)
from thrust_estimator.core.vessel import steady_axial_flow  # steady M15, one home (shared with the plant)

__all__ = [
    "INFLOW_MODELS",
    "LINEAR_TERMS",
    "AxialFlowEstimate",
    "AxialFlowModel",
    "AxialFlowObserver",
    "AxialFlowObserverGains",
    "AxialFlowObserverParams",
    "PropellerModel",
    "VehicleModel",
    "steady_axial_flow",
]

INFLOW_MODELS = ("quasi_steady", "axial_flow")
"""Which velocity enters M16: u_a + u_p - u_p,ss (``quasi_steady``) or u_p (``axial_flow``, 000)."""

LINEAR_TERMS = ("induced", "absolute")
"""Linear damping of M15: d_f0 (u_p - u_a) (``induced``) or d_f0 u_p (``absolute``, MODEL.md)."""

TWO_PI = 2.0 * math.pi


_POS = "> 0"
_SNAME = "<= 0 (SNAME sign convention)"


@dataclass(frozen=True, slots=True)
class VehicleModel:
    """Surge model M14 (000 eq. 25, guidelines eq. 31-32) and wake M5 (000 eq. 30).

    ``wake_fraction_reverse`` None (left out) is the same as ``wake_fraction``.
    """

    mass: float = param(doc="m", unit="kg", low=0.0, low_open=True)
    added_mass: float = param(doc="X_udot, about -0.05 m (000 eq. 31)", unit="kg", high=0.0, rule=_SNAME)
    linear_damping: float = param(doc="X_u (M14)", unit="kg/s", high=0.0, rule=_SNAME)
    quadratic_damping: float = param(
        doc="X_|u|u = -rho C_d A / 2 (M14, 000 eq. 32)", unit="kg/m", high=0.0, rule=_SNAME
    )
    thrust_deduction: float = param(0.1, doc="t (M14)", unit="-", low=0.0, high=1.0, high_open=True)
    wake_fraction: float = param(0.2, doc="w for U >= 0 (M5)", unit="-", low=0.0, high=1.0, high_open=True)
    wake_fraction_reverse: float = param(
        None, doc="w for U < 0 (M5); left out: wake_fraction", unit="-", low=0.0, high=1.0, high_open=True
    )

    def __post_init__(self) -> None:
        if self.wake_fraction_reverse is None:
            object.__setattr__(self, "wake_fraction_reverse", self.wake_fraction)
        check_fields(self)

    def advance_speed(self, surge_speed: float) -> float:
        """u_a = (1 - w) U [m/s] (M5), w by the sign of ``surge_speed`` U [m/s]."""
        return wake_advance_speed(surge_speed, self.wake_fraction, self.wake_fraction_reverse)

    @property
    def total_mass(self) -> float:
        """M = m - X_udot [kg]."""
        return self.mass - self.added_mass

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "vehicle") -> VehicleModel:
        """Build from keys mass, added_mass, linear_damping, quadratic_damping (required),
        thrust_deduction, wake_fraction, wake_fraction_reverse."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class AxialFlowModel:
    """Axial-flow dynamics in the propeller disc, M15 (000 eq. 28, guidelines eq. 33-34)."""

    mass: float = param(doc="m_f = rho A_p L gamma (M15)", unit="kg", low=0.0, low_open=True)
    linear_damping: float = param(
        doc="d_f0 = m_f / T_f (M15)", unit="kg/s", low=0.0, rule=">= 0, > 0 when quadratic_damping is 0"
    )
    quadratic_damping: float = param(doc="d_f = 2 rho A_p by momentum theory (M15)", unit="kg/m", low=0.0)
    linear_term: str = param(
        "induced",
        doc="linear damping of M15: induced d_f0 (u_p - u_a) | absolute d_f0 u_p (MODEL.md as written)",
        kind="str",
        choices=LINEAR_TERMS,
    )

    def __post_init__(self) -> None:
        check_fields(self)
        if self.linear_damping + self.quadratic_damping <= 0.0:
            raise ParameterError(
                "linear_damping", self.linear_damping, "must be > 0 when quadratic_damping is 0"
            )

    @property
    def lam(self) -> float:
        """1.0 for the 'induced' linear term, 0.0 for 'absolute'."""
        return 1.0 if self.linear_term == "induced" else 0.0

    def damping_force(self, u_p: float, u_a: float) -> float:
        """d_f0 (u_p - lam u_a) + d_f |u_p| (u_p - u_a) [N] (M15)."""
        return self.linear_damping * (u_p - self.lam * u_a) + self.quadratic_damping * abs(u_p) * (u_p - u_a)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "axial_flow") -> AxialFlowModel:
        """Build from keys mass, linear_damping, quadratic_damping, linear_term."""
        return build_section(cls, data, prefix)


_DIRECT = ("t_nn", "t_nu", "q_nn", "q_nu")
_DIRECT_DENSITY = 1000.0  # rho [kg/m^3] of the direct form (D = 1 m)


@dataclass(frozen=True, slots=True)
class PropellerModel:
    """Linear thrust/torque model M16 (000 eq. 103-104), ``n`` in rev/s, plus the inflow choice.

    T = t_nn |n| n - t_nu |n| v [N],  Q = q_nn |n| n - q_nu |n| v [N m], with the coefficients
    from the fit K_T = alpha1 + alpha2 J, K_Q = beta1 + beta2 J
    (:meth:`LinearThrustModel.from_fit`: t_nn = rho D^4 alpha1, t_nu = -rho D^3 alpha2,
    q_nn = rho D^5 beta1, q_nu = -rho D^4 beta2); t_nn, t_nu, q_nn > 0 and q_nu >= 0.
    :meth:`direct` takes t_nn..q_nu themselves (D = 1 m, rho = 1000 kg/m^3, the fit scaled to match).
    """

    diameter: float = param(doc="D", unit="m", low=DIAMETER_RANGE[0], high=DIAMETER_RANGE[1])
    water_density: float = param(
        doc="rho", unit="kg/m^3", low=WATER_DENSITY_RANGE[0], high=WATER_DENSITY_RANGE[1]
    )
    alpha1: float = param(doc="K_T = alpha1 + alpha2 J (M16 fit)", unit="-", rule="finite")
    alpha2: float = param(doc="K_T = alpha1 + alpha2 J (M16 fit)", unit="-", rule="finite")
    beta1: float = param(doc="K_Q = beta1 + beta2 J (M16 fit)", unit="-", rule="finite")
    beta2: float = param(doc="K_Q = beta1 + beta2 J (M16 fit)", unit="-", rule="finite")
    inflow: str = param(
        "quasi_steady",
        doc="velocity in M16: quasi_steady (u_a + u_p - u_p,ss) | axial_flow (u_p, 000)",
        kind="str",
        choices=INFLOW_MODELS,
    )
    t_nn: float = field(init=False)
    t_nu: float = field(init=False)
    q_nn: float = field(init=False)
    q_nu: float = field(init=False)

    def __post_init__(self) -> None:
        check_fields(self)
        fit = LinearFit(self.alpha1, self.alpha2, self.beta1, self.beta2)
        m = LinearThrustModel.from_fit(fit, self.diameter, self.water_density)
        object.__setattr__(self, "t_nn", positive("t_nn", m.t_nn))
        object.__setattr__(self, "t_nu", positive("t_nu", m.t_nu))
        object.__setattr__(self, "q_nn", positive("q_nn", m.q_nn))
        object.__setattr__(self, "q_nu", nonnegative("q_nu", m.q_nu))

    @classmethod
    def direct(
        cls, t_nn: float, t_nu: float, q_nn: float, q_nu: float, inflow: str = "quasi_steady"
    ) -> PropellerModel:
        """The model with the coefficients themselves.

        D = 1 m and rho = 1000 kg/m^3 (inside their ranges), alpha1 = t_nn / rho, alpha2 = -t_nu / rho,
        ...; t_nn..q_nu are kept exactly as given.
        """
        coefficients = (t_nn, t_nu, q_nn, q_nu)
        for name, value in zip(_DIRECT, coefficients, strict=True):
            finite(name, value)
        rho = _DIRECT_DENSITY
        model = cls(1.0, rho, t_nn / rho, -t_nu / rho, q_nn / rho, -q_nu / rho, inflow)
        for name, value in zip(_DIRECT, coefficients, strict=True):
            object.__setattr__(model, name, value)  # exact, not rho * (value / rho)
        return model

    def thrust(self, n: float, v: float) -> float:
        """T [N] at ``n`` [rev/s] and inflow ``v`` [m/s] (M16)."""
        return quadratic_model(self.t_nn, self.t_nu, n, v)

    def torque(self, n: float, v: float) -> float:
        """Q [N m] at ``n`` [rev/s] and inflow ``v`` [m/s] (M16)."""
        return quadratic_model(self.q_nn, self.q_nu, n, v)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "propeller") -> PropellerModel:
        """Build from diameter, water_density, alpha1, alpha2, beta1, beta2, or from t_nn, t_nu, q_nn, q_nu.

        ``inflow`` is optional in both forms; ``series`` and ``pitch_ratio`` name a B-series screw
        whose fit replaces alpha1..beta2 (:func:`~thrust_estimator.core.series.expand_propeller`).
        """
        data = expand_propeller(data, prefix, "fit")
        if not isinstance(data, Mapping) or not any(k in data for k in _DIRECT):
            return build_section(cls, data, prefix)
        fitted = [f.name for f in fields(cls) if f.init and f.name != "inflow"]
        for key in data:
            if key in fitted:
                raise ParameterError(
                    f"{prefix}.{key}", data[key], "give either t_nn..q_nu or the alpha/beta fit, not both"
                )
            if key not in (*_DIRECT, "inflow"):
                raise unknown_key(f"{prefix}.{key}", data[key])
        t_nn, t_nu, q_nn, q_nu = (require(data, k, prefix) for k in _DIRECT)
        with prefixed(prefix):
            return cls.direct(t_nn, t_nu, q_nn, q_nu, inflow=data.get("inflow", "quasi_steady"))


@dataclass(frozen=True, slots=True)
class AxialFlowObserverGains:
    """Injection gains of the axial-flow observer (000 eq. 40-41) and the A1 projection.

    ``surge_model`` false (a towed rig, or a vehicle whose surge is not M14): U_hat is U low-passed
    by M dU_hat/dt = k1 (U - U_hat) (k1 > 0) and u_hat_p the M15 copy driven by u_a with no
    injection (stable on its own; k2 unused).
    """

    k1: float = param(
        50.0,
        doc="surge-speed injection (000 eq. 40)",
        unit="kg/s",
        rule="k1 - X_u > 0 (000 Thm 1)",
    )
    k2: float = param(
        20.0,
        doc="u_p injection, times |n| (000 eq. 41)",
        unit="kg/rev",
        rule="> 0 (000 Thm 1; unused without surge_model)",
    )
    a1_projection: bool = param(True, doc="keep u_p_hat on the side of sign(n) (A1)", kind="bool")
    a1_min_speed: float = param(1.0, doc="... when |n| is at least this", unit="rev/s", low=0.0)
    surge_model: bool = param(
        True, doc="use M14; false: towed rig / unknown surge (U low-passed, no injection)", kind="bool"
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "observer") -> AxialFlowObserverGains:
        """Build from keys k1, k2, a1_projection, a1_min_speed, surge_model (all optional)."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class AxialFlowObserverParams:
    """Everything the observer needs; the gain condition of Theorem 1 is checked here."""

    vehicle: VehicleModel
    axial_flow: AxialFlowModel
    propeller: PropellerModel
    gains: AxialFlowObserverGains = AxialFlowObserverGains()

    def __post_init__(self) -> None:
        for name, cls in (
            ("vehicle", VehicleModel),
            ("axial_flow", AxialFlowModel),
            ("propeller", PropellerModel),
            ("observer", AxialFlowObserverGains),
        ):
            attr = "gains" if name == "observer" else name
            if not isinstance(getattr(self, attr), cls):
                raise ParameterError(name, getattr(self, attr), f"must be a {cls.__name__}")
        x_u = self.vehicle.linear_damping if self.gains.surge_model else 0.0
        if not self.gains.k1 - x_u > 0.0:
            raise ParameterError(
                "observer.k1", self.gains.k1, f"gain condition of Theorem 1: k1 - X_u > 0 (X_u = {x_u:g})"
            )
        if self.gains.surge_model and not self.gains.k2 > 0.0:
            raise ParameterError(
                "observer.k2",
                self.gains.k2,
                "gain condition of Theorem 1: k2 > 0 (p = k2 / ((1 - t) T_|n|u) > 0)",
            )

    @property
    def lyapunov_weight(self) -> float:
        """p = k2 / ((1 - t) T_|n|u) [1/rev]: the weight that cancels the cross term."""
        return self.gains.k2 / ((1.0 - self.vehicle.thrust_deduction) * self.propeller.t_nu)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "") -> AxialFlowObserverParams:
        """Build from the sections ``vehicle``, ``axial_flow``, ``propeller``, ``observer`` of ``data``.

        ``prefix`` (e.g. ``""``) is prepended to the dotted names of refused values.
        """
        if not isinstance(data, Mapping):
            raise ParameterError(prefix.rstrip(".") or "<root>", data, "must be a mapping")
        p = f"{prefix}." if prefix and not prefix.endswith(".") else prefix
        vehicle = VehicleModel.from_mapping(data.get("vehicle"), p + "vehicle")
        axial = AxialFlowModel.from_mapping(data.get("axial_flow"), p + "axial_flow")
        prop = PropellerModel.from_mapping(data.get("propeller"), p + "propeller")
        gains = AxialFlowObserverGains.from_mapping(data.get("observer"), p + "observer")
        if not p:
            return cls(vehicle, axial, prop, gains)
        with prefixed(p.rstrip(".")):
            return cls(vehicle, axial, prop, gains)


@dataclass(frozen=True, slots=True)
class AxialFlowEstimate:
    """One observer output.

    ``u_hat`` filtered surge speed U_hat [m/s]; ``u_p_hat`` axial flow in the disc
    [m/s]; ``v_hat`` the velocity entering M16 [m/s] (= u_p_hat for inflow
    'axial_flow'; computed with the filtered U_hat); ``thrust_hat`` the model thrust
    T_hat [N] at that v_hat; ``u_a`` (1 - w) U_hat [m/s].
    """

    u_hat: float
    u_p_hat: float
    v_hat: float
    thrust_hat: float
    u_a: float


class AxialFlowObserver:
    """The nonlinear axial-flow observer of 000 Theorem 1 (module docstring), stepped by :meth:`update`."""

    __slots__ = ("_params", "_thrust_hat", "_u_a", "_u_hat", "_u_p_hat", "_v_hat")

    def __init__(
        self, params: AxialFlowObserverParams, surge_speed: float = 0.0, u_p: float | None = None
    ) -> None:
        if not isinstance(params, AxialFlowObserverParams):
            raise ParameterError("params", params, "must be an AxialFlowObserverParams")
        self._params = params
        self._u_hat = 0.0
        self._u_p_hat = 0.0
        self._v_hat = 0.0
        self._thrust_hat = 0.0
        self._u_a = 0.0
        self.reset(surge_speed, u_p)

    @property
    def params(self) -> AxialFlowObserverParams:
        """The parameters (frozen)."""
        return self._params

    @property
    def u_hat(self) -> float:
        """U_hat [m/s]."""
        return self._u_hat

    @property
    def u_p_hat(self) -> float:
        """u_hat_p [m/s]."""
        return self._u_p_hat

    @property
    def v_hat(self) -> float:
        """The inflow velocity entering M16 [m/s]."""
        return self._v_hat

    def reset(self, surge_speed: float = 0.0, u_p: float | None = None) -> None:
        """Restart at U_hat = ``surge_speed`` [m/s], u_hat_p = ``u_p`` (default (1 - w) U)."""
        u = float(surge_speed)
        if not math.isfinite(u):
            raise InputError(f"surge_speed = {u!r}: must be finite")
        self._u_hat = u
        self._u_a = self._params.vehicle.advance_speed(u)
        self._u_p_hat = self._u_a if u_p is None else float(u_p)
        self._v_hat = self._u_p_hat if self._params.propeller.inflow == "axial_flow" else self._u_a
        self._thrust_hat = 0.0

    def inflow_velocity(self, n: float, u_p: float, u_a: float) -> float:
        """v [m/s] that enters M16 for ``n`` [rev/s], disc flow ``u_p`` and advance speed ``u_a`` [m/s]."""
        prop = self._params.propeller
        if prop.inflow == "axial_flow":
            return u_p
        t_ow = prop.thrust(n, u_a)
        u_ss = steady_axial_flow(self._params.axial_flow, u_a, t_ow, u_p)
        return u_a + u_p - u_ss

    def damping_margin(self, n: float, surge_speed: float) -> float:
        """c(t) of the module docstring at the current estimate [kg/s] (> 0: the error decays).

        d_f0 + T_|n|u |n| + d_f (2 |u_hat_p| - sign(n) u_a), u_a = (1 - w) U, with
        u_hat_p standing in for the unknown u_p (the A1 form).
        """
        p = self._params
        u_a = p.vehicle.advance_speed(surge_speed)
        sigma = 1.0 if n >= 0.0 else -1.0
        af = p.axial_flow
        return (
            af.linear_damping
            + p.propeller.t_nu * abs(n)
            + af.quadratic_damping * (2.0 * abs(self._u_p_hat) - sigma * u_a)
        )

    def global_damping_bound(self, n: float, surge_speed: float) -> float:
        """Lower bound of c(t) without A1: d_f0 + T_|n|u |n| - d_f |u_a| [kg/s] (> 0: GES there)."""
        p = self._params
        u_a = p.vehicle.advance_speed(surge_speed)
        return (
            p.axial_flow.linear_damping
            + p.propeller.t_nu * abs(n)
            - p.axial_flow.quadratic_damping * abs(u_a)
        )

    def update(self, dt: float, surge_speed: float, n: float) -> AxialFlowEstimate:
        """Advance by ``dt`` [s] with the measured ``surge_speed`` U [m/s] and shaft speed ``n`` [rev/s]."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise InputError(f"dt = {dt!r}: must be finite and > 0")
        if not (math.isfinite(surge_speed) and math.isfinite(n)):
            raise InputError(f"surge_speed = {surge_speed!r}, n = {n!r}: must be finite")
        p = self._params
        veh, af, prop, g = p.vehicle, p.axial_flow, p.propeller, p.gains
        u_a = veh.advance_speed(surge_speed)
        u_hat, u_p_hat = self._u_hat, self._u_p_hat
        v_hat = self.inflow_velocity(n, u_p_hat, u_a)
        thrust = prop.thrust(n, v_hat)
        e_u = surge_speed - u_hat
        abs_n = abs(n)
        big_m = veh.total_mass
        if g.surge_model:  # surge copy (M14): damping implicit
            a_u = (g.k1 - veh.linear_damping - veh.quadratic_damping * abs(u_hat)) / big_m
            rhs_u = ((1.0 - veh.thrust_deduction) * thrust + g.k1 * surge_speed) / big_m
            k2 = g.k2
        else:  # a low-pass of the measured U, no injection into u_p
            a_u = g.k1 / big_m
            rhs_u = g.k1 * surge_speed / big_m
            k2 = 0.0
        u_new = (u_hat + dt * rhs_u) / (1.0 + dt * a_u)
        # Axial-flow copy (M15 + M16): damping in u_hat_p implicit, the rest explicit.
        d_lin = af.linear_damping + af.quadratic_damping * abs(u_p_hat)
        a_p = (d_lin + prop.t_nu * abs_n) / af.mass
        forcing = (
            prop.t_nn * abs_n * n
            - prop.t_nu * abs_n * (v_hat - u_p_hat)
            + af.linear_damping * af.lam * u_a
            + af.quadratic_damping * abs(u_p_hat) * u_a
            - k2 * abs_n * e_u
        )
        u_p_new = (u_p_hat + dt * forcing / af.mass) / (1.0 + dt * a_p)
        if g.a1_projection and abs_n >= g.a1_min_speed:
            u_p_new = max(u_p_new, 0.0) if n > 0.0 else min(u_p_new, 0.0)
        self._u_hat = u_new
        self._u_p_hat = u_p_new
        # Outputs for control use the filtered U_hat in u_a (the raw U would pass its noise
        # straight into v_hat and n_d); the observer equations above use the measured U.
        u_a_hat = veh.advance_speed(u_new)
        self._u_a = u_a_hat
        self._v_hat = self.inflow_velocity(n, u_p_new, u_a_hat)
        self._thrust_hat = prop.thrust(n, self._v_hat)
        return AxialFlowEstimate(u_new, u_p_new, self._v_hat, self._thrust_hat, u_a_hat)

    def estimate(self) -> AxialFlowEstimate:
        """The current estimate without advancing."""
        return AxialFlowEstimate(self._u_hat, self._u_p_hat, self._v_hat, self._thrust_hat, self._u_a)
