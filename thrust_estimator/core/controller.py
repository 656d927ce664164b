"""Shaft-speed control with axial-flow compensation (000 eq. 74-75, 87-102) and thrust feedback.

Units: SI at the interface (omega [rad/s], torques [N m], thrust [N], U [m/s],
dt [s]); the Fossen-Blanke formulas are written in n [rev/s] (n = omega / 2 pi,
converted in :meth:`Controller.update`), so gains are per rev/s:
``kp`` [N m s/rev], ``kappa`` [N m s^3/rev^3], ``ki`` [N m/rev].

Modes (``mode``):

- ``nonlinear`` (000 Theorem 2 with integral action, eq. 95-96): thrust demand T_d
  -> n_d by inverting M16 with the observer's inflow estimate (eq. 74-75, see
  :func:`thrust_to_speed`), then, with n~ = n - n_d and J_n = 2 pi J_m,

      u = J_n dn_d/dt + Q(n, v_hat) + Q_f(omega) - (K_p + kappa n^2) n~ - K_i int n~ dt

  Q(n, v) = Q_|n|n |n| n - Q_|n|u |n| v is the axial-flow cross term (M16),
  Q_f the optional friction feed-forward (M12, ``shaft.friction``), u the
  propeller-side torque; the motor input of the unified model J_m omega_dot +
  K_n omega = u_m - Q (000 App. A, Table II) is then u_m = u / R_gb + K_n omega
  (the "K_n n" feed-forward), mapped to the drive command: torque Q_md = u_m,
  current I_d = u_m / K_m, voltage V_a = u_m R_a / K_m.
  Why these terms (000 eq. 84-92, derived): in n the unified model reads
  J_n dn/dt = u - Q(n, u_p) - Q_f (the motor's 2 pi K_n n already cancelled by the
  mapping to u_m, the friction by its feed-forward), so the law above (K_i = 0) leaves
  J_n dn~/dt = -(K_p + kappa n^2) n~ + Q_|n|u |n| u~_p  (u~_p = u_p - u_hat_p).  With
  W = 1/2 J_n n~^2 + lam V (V the observer's Lyapunov function, axial_flow) and
  Young's inequality Q_|n|u |n| |n~| |u~_p| <= kappa n^2 n~^2 + Q_|n|u^2 u~_p^2 / (4 kappa):
  dW/dt <= -K_p n~^2 - (lam c(t) - Q_|n|u^2 / (4 kappa)) u~_p^2 - lam p (k1 - X_u) e_U^2,
  negative definite for lam > Q_|n|u^2 / (4 kappa c_0): GES of observer and
  controller together needs **K_p > 0 and kappa > 0** (refused otherwise).  The
  kappa n^2 term is what dominates the observer-error cross term, which grows
  with |n|; K_p alone would give it only for bounded n.  The integral term
  (eq. 93-101) removes a constant bias (friction or load-model error): UGAS/ULES.
- ``pi`` (000 eq. 102): u = -K_p n~ - K_i int n~ dt with the conventional
  n_d = sign(T_d) sqrt(|T_d| / T_|n|n) (no model, no feed-forward).
- ``thrust_feedback`` (beyond the papers): the nonlinear loop fed with the demand
  T_d + dT, dT = k_T int (T_d - T_hat_p) dt from the thrust estimate of the 001
  estimator, limited to +-``max_correction`` and frozen while the shaft loop is
  saturated, the reference is rate- or speed-limited, or no estimate comes in,
  so that thrust is tracked even where the inflow model is wrong.

Reference (all modes): |n_d| <= ``reference.max_speed``, |dn_d/dt| <=
``reference.rate_limit``; dn_d/dt for the feed-forward is the derivative of the
limited reference through a first-order filter (``derivative_time_constant``).

Torque limit and anti-windup: the motor torque is clipped to
+-``motor.max_torque``; the integral of n~ is either frozen while integrating
would drive further into saturation (``conditional``) or pulled back with
(u_sat - u) ``tracking_gain`` / K_i (``back_calculation``), and in both cases
|K_i int n~| <= R_gb max_torque.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from thrust_estimator.core.axial_flow import (
    AxialFlowObserver,
    AxialFlowObserverParams,
    PropellerModel,
)
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.motor import MOTOR_MODES, motor_damping, motor_input_gain
from thrust_estimator.core.shaft import Friction
from thrust_estimator.core.validation import as_float, build_section, nonnegative, one_of, positive

__all__ = [
    "ANTI_WINDUP_METHODS",
    "CONTROL_MODES",
    "FEEDFORWARD_SPEEDS",
    "MOTOR_MODES",
    "AntiWindupParams",
    "ControlOutput",
    "Controller",
    "ControllerConfig",
    "MotorMap",
    "NonlinearGains",
    "PIGains",
    "ReferenceParams",
    "ShaftModel",
    "ThrustFeedbackParams",
    "build_controller",
    "conventional_speed",
    "thrust_to_speed",
]

CONTROL_MODES = ("nonlinear", "pi", "thrust_feedback")
ANTI_WINDUP_METHODS = ("conditional", "back_calculation")
FEEDFORWARD_SPEEDS = ("measured", "reference")
TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------
# Reference: 000 eq. 74-75
# ---------------------------------------------------------------------------


def _exact_speed(thrust: float, v: float, t_nn: float, t_nu: float) -> tuple[float, float]:
    """(n, dn/dT) on the branch sign(n) = sign(T) of T = t_nn |n| n - t_nu |n| v."""
    b = t_nu * v
    root = math.sqrt(b * b + 4.0 * t_nn * abs(thrust))
    if thrust == 0.0:
        return 0.0, (1.0 / root if root > 0.0 else math.inf)
    n = (b + math.copysign(root, thrust)) / (2.0 * t_nn)
    return n, 1.0 / root


def thrust_to_speed(thrust: float, v: float, t_nn: float, t_nu: float, band: float = 0.0) -> float:
    """n_d [rev/s] with T_nn |n_d| n_d - T_nu |n_d| v = ``thrust`` [N] (000 eq. 74-75, M16).

    ``v`` [m/s] is the inflow estimate (v = 0 gives the conventional mapping).
    Outside the band |T| < ``band`` [N] this is the exact root on the branch
    sign(n_d) = sign(T) (the one continuous with v = 0, every sign of T and v):

        n_d = (T_nu v + sign(T) sqrt((T_nu v)^2 + 4 T_nn |T|)) / (2 T_nn),
        dn_d/dT = 1 / sqrt((T_nu v)^2 + 4 T_nn |T|).

    At T = 0 the exact map jumps between the two zero-thrust speeds n = 0 and
    n = T_nu v / T_nn (the thrust of M16 is not monotonic in n when v != 0, so
    no continuous exact inverse exists), and for v = 0 its slope is infinite.
    Inside the band a cubic Hermite bridge joins the values and slopes at
    +-band (slopes clipped to 3x the secant, Fritsch-Carlson, so it is
    monotonic): n_d is C^1, increasing in T, with slope at most
    max(1.5 secant, endpoint slopes); the thrust error there is bounded by
    band + T_nu |v| |n_d|.  ``band`` = 0 gives the exact map with n_d(0) = 0.
    """
    if band <= 0.0 or abs(thrust) >= band:
        return _exact_speed(thrust, v, t_nn, t_nu)[0]
    y0, s0 = _exact_speed(-band, v, t_nn, t_nu)
    y1, s1 = _exact_speed(band, v, t_nn, t_nu)
    h = 2.0 * band
    delta = y1 - y0
    m0 = min(s0 * h, 3.0 * delta)
    m1 = min(s1 * h, 3.0 * delta)
    t = (thrust + band) / h
    t2 = t * t
    t3 = t2 * t
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1
    )


def conventional_speed(thrust: float, t_nn: float, band: float = 0.0) -> float:
    """n_d = sign(T) sqrt(|T| / T_nn) [rev/s] (000, conventional), bridged in |T| < ``band`` [N]."""
    return thrust_to_speed(thrust, 0.0, t_nn, 1.0, band)


# ---------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------


def _check_keys(data: Any, prefix: str, known: tuple[str, ...]) -> Mapping[str, Any]:
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ParameterError(prefix, data, "must be a mapping")
    for key in data:
        if key not in known:
            raise ParameterError(f"{prefix}.{key}", data[key], "is not a known parameter")
    return data


def _bool(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(name, value, "must be true or false")
    return value


def _positive_or_inf(name: str, value: Any) -> float:
    v = as_float(name, value)
    if v == math.inf:
        return v
    return positive(name, v)


@dataclass(frozen=True, slots=True)
class ShaftModel:
    """Shaft as the controller models it (M11-M12).

    ``inertia`` J_m [kg m^2] > 0; ``gear_ratio`` R_gb [-] > 0; ``friction``: the M12
    friction for the feed-forward, or None (``shaft.friction.enabled: false``).
    """

    inertia: float
    gear_ratio: float = 1.0
    friction: Friction | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "inertia", positive("inertia", self.inertia))
        object.__setattr__(self, "gear_ratio", positive("gear_ratio", self.gear_ratio))
        if self.friction is not None and not isinstance(self.friction, Friction):
            raise ParameterError("friction", self.friction, "must be a Friction or None")

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "shaft") -> ShaftModel:
        """Keys inertia, gear_ratio, friction{enabled, kf1, kf2, kf3, kf4, epsilon}."""
        mapping = _check_keys(data, prefix, ("inertia", "gear_ratio", "friction"))
        fr_data = _check_keys(
            mapping.get("friction"), f"{prefix}.friction", ("enabled", "kf1", "kf2", "kf3", "kf4", "epsilon")
        )
        friction: Friction | None = None
        enabled = _bool(f"{prefix}.friction.enabled", fr_data.get("enabled", False))
        if enabled:
            coeffs = {k: v for k, v in fr_data.items() if k != "enabled"}
            for key in ("kf1", "kf2", "kf3", "kf4"):
                if key not in coeffs:
                    raise ParameterError(f"{prefix}.friction.{key}", None, "is required when enabled")
            try:
                friction = Friction(**coeffs)
            except ParameterError as err:
                raise ParameterError(f"{prefix}.friction.{err.name}", err.value, err.rule) from None
        if "inertia" not in mapping:
            raise ParameterError(f"{prefix}.inertia", None, "is required")
        try:
            return cls(mapping["inertia"], mapping.get("gear_ratio", 1.0), friction)
        except ParameterError as err:
            raise ParameterError(f"{prefix}.{err.name}", err.value, err.rule) from None


@dataclass(frozen=True, slots=True)
class MotorMap:
    """Unified DC-motor model of 000 App. A (Table II) used to map u to the drive command.

    ``mode`` torque|current|voltage; ``torque_constant`` K_m [N m/A] > 0,
    ``back_emf_constant`` K_b [V s/rad] > 0, ``armature_resistance`` R_a [ohm] > 0
    (current and voltage modes); ``max_torque`` [N m] > 0 (or .inf): limit on the
    motor torque.
    """

    mode: str = "torque"
    torque_constant: float = 1.0
    back_emf_constant: float = 1.0
    armature_resistance: float = 1.0
    max_torque: float = math.inf

    def __post_init__(self) -> None:
        one_of("mode", self.mode, MOTOR_MODES)
        for name in ("torque_constant", "back_emf_constant", "armature_resistance"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        object.__setattr__(self, "max_torque", _positive_or_inf("max_torque", self.max_torque))

    @property
    def input_gain(self) -> float:
        """Motor torque per unit command: 1 (torque), K_m (current), K_m / R_a (voltage)."""
        return motor_input_gain(self.mode, self.torque_constant, self.armature_resistance)

    @property
    def damping(self) -> float:
        """K_n [N m s/rad]: K_m K_b / R_a (voltage), 0 otherwise (000 Table II)."""
        return motor_damping(
            self.mode, self.torque_constant, self.back_emf_constant, self.armature_resistance
        )

    def command(self, motor_torque: float, omega: float) -> float:
        """Drive command [N m, A or V] giving ``motor_torque`` [N m] at ``omega`` [rad/s]."""
        return (motor_torque + self.damping * omega) / self.input_gain


@dataclass(frozen=True, slots=True)
class ReferenceParams:
    """Shaft-speed reference shaping.

    ``max_speed`` |n_d| limit [rev/s] > 0; ``rate_limit`` |dn_d/dt| limit [rev/s^2] > 0
    (or .inf); ``derivative_time_constant`` [s] >= 0 of the dn_d/dt filter;
    ``smoothing_band`` [N] >= 0: half-width of the bridge through T_d = 0.
    """

    max_speed: float = 25.0
    rate_limit: float = 10.0
    derivative_time_constant: float = 0.05
    smoothing_band: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "max_speed", positive("max_speed", self.max_speed))
        object.__setattr__(self, "rate_limit", _positive_or_inf("rate_limit", self.rate_limit))
        tau = nonnegative("derivative_time_constant", self.derivative_time_constant)
        object.__setattr__(self, "derivative_time_constant", tau)
        object.__setattr__(self, "smoothing_band", nonnegative("smoothing_band", self.smoothing_band))


@dataclass(frozen=True, slots=True)
class NonlinearGains:
    """Gains of 000 eq. 95-96 (n in rev/s).

    ``kp`` K_p [N m s/rev] > 0; ``kappa`` [N m s^3/rev^3] > 0 (the gain condition of
    Theorem 2, see the module docstring); ``ki`` K_i [N m/rev]
    >= 0; ``friction_feedforward`` (true): add Q_f(omega) when shaft.friction is
    enabled; ``feedforward_speed`` 'measured' (000: Q(n, v_hat), exact
    cancellation) or 'reference' (Q(n_d, v_hat), Q_f(omega_d): less measurement noise).
    """

    kp: float = 1.0
    kappa: float = 0.0
    ki: float = 2.0
    friction_feedforward: bool = True
    feedforward_speed: str = "measured"

    def __post_init__(self) -> None:
        for name in ("kp", "kappa", "ki"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))
        _bool("friction_feedforward", self.friction_feedforward)
        one_of("feedforward_speed", self.feedforward_speed, FEEDFORWARD_SPEEDS)
        if not self.kp > 0.0:
            raise ParameterError("kp", self.kp, "gain condition of Theorem 2: K_p > 0 (damping at n = 0)")
        if not self.kappa > 0.0:
            raise ParameterError(
                "kappa", self.kappa, "gain condition of Theorem 2: kappa > 0 (dominates Q_|n|u |n| u~_p n~)"
            )


@dataclass(frozen=True, slots=True)
class PIGains:
    """Conventional PI of 000 eq. 102: ``kp`` [N m s/rev] > 0, ``ki`` [N m/rev] >= 0."""

    kp: float = 5.0
    ki: float = 20.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "kp", positive("kp", self.kp))
        object.__setattr__(self, "ki", nonnegative("ki", self.ki))


@dataclass(frozen=True, slots=True)
class ThrustFeedbackParams:
    """Outer thrust loop.

    ``ki`` k_T [1/s] >= 0; ``max_correction`` |dT| limit [N] >= 0;
    ``freeze_speed_error`` [rev/s] > 0: dT is held (not grown) while the limited
    reference is further than this from the unlimited one (a ramp in progress).
    """

    ki: float = 2.0
    max_correction: float = 20.0
    freeze_speed_error: float = 0.2

    def __post_init__(self) -> None:
        object.__setattr__(self, "ki", nonnegative("ki", self.ki))
        object.__setattr__(self, "max_correction", nonnegative("max_correction", self.max_correction))
        object.__setattr__(
            self, "freeze_speed_error", positive("freeze_speed_error", self.freeze_speed_error)
        )


@dataclass(frozen=True, slots=True)
class AntiWindupParams:
    """``method`` conditional|back_calculation; ``tracking_gain`` [1/s] > 0 (back-calculation)."""

    method: str = "conditional"
    tracking_gain: float = 5.0

    def __post_init__(self) -> None:
        one_of("method", self.method, ANTI_WINDUP_METHODS)
        object.__setattr__(self, "tracking_gain", positive("tracking_gain", self.tracking_gain))


_TOP_KEYS = (
    "mode",
    "propeller",
    "vehicle",
    "axial_flow",
    "observer",
    "shaft",
    "motor",
    "reference",
    "nonlinear",
    "pi",
    "thrust_feedback",
    "anti_windup",
    "input_timeout",
    "estimate_timeout",
    "diagnostics_period",
    "use_sim_time",
)


@dataclass(frozen=True, slots=True)
class ControllerConfig:
    """The whole controller configuration (config/controller.yaml, ros__parameters).

    ``input_timeout`` [s] > 0: shaft/state older than this -> zero torque (node);
    ``estimate_timeout`` [s] > 0: thrust/estimate older than this is not used;
    ``diagnostics_period`` [s] > 0.
    """

    mode: str
    observer: AxialFlowObserverParams
    shaft: ShaftModel
    motor: MotorMap = field(default_factory=MotorMap)
    reference: ReferenceParams = field(default_factory=ReferenceParams)
    nonlinear: NonlinearGains = field(default_factory=NonlinearGains)
    pi: PIGains = field(default_factory=PIGains)
    thrust_feedback: ThrustFeedbackParams = field(default_factory=ThrustFeedbackParams)
    anti_windup: AntiWindupParams = field(default_factory=AntiWindupParams)
    input_timeout: float = 0.2
    estimate_timeout: float = 0.5
    diagnostics_period: float = 1.0

    def __post_init__(self) -> None:
        one_of("mode", self.mode, CONTROL_MODES)
        for name in ("input_timeout", "estimate_timeout", "diagnostics_period"):
            object.__setattr__(self, name, positive(name, getattr(self, name)))

    @property
    def propeller(self) -> PropellerModel:
        """The M16 model (shared with the observer)."""
        return self.observer.propeller

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> ControllerConfig:
        """Build from the nested ``ros__parameters`` of config/controller.yaml (dotted names in errors)."""
        mapping = _check_keys(data, "<root>", _TOP_KEYS)
        if "mode" not in mapping:
            raise ParameterError("mode", None, "is required")
        observer = AxialFlowObserverParams.from_mapping(mapping)
        shaft = ShaftModel.from_mapping(mapping.get("shaft"), "shaft")
        try:
            return cls(
                mode=one_of("mode", mapping["mode"], CONTROL_MODES),
                observer=observer,
                shaft=shaft,
                motor=build_section(MotorMap, mapping.get("motor"), "motor"),
                reference=build_section(ReferenceParams, mapping.get("reference"), "reference"),
                nonlinear=build_section(NonlinearGains, mapping.get("nonlinear"), "nonlinear"),
                pi=build_section(PIGains, mapping.get("pi"), "pi"),
                thrust_feedback=build_section(
                    ThrustFeedbackParams, mapping.get("thrust_feedback"), "thrust_feedback"
                ),
                anti_windup=build_section(AntiWindupParams, mapping.get("anti_windup"), "anti_windup"),
                input_timeout=mapping.get("input_timeout", 0.2),
                estimate_timeout=mapping.get("estimate_timeout", 0.5),
                diagnostics_period=mapping.get("diagnostics_period", 1.0),
            )
        except ParameterError:
            raise
        except TypeError as err:  # pragma: no cover - defensive
            raise ParameterError("<root>", data, str(err)) from None


# ---------------------------------------------------------------------------
# The controller
# ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """One controller step.

    ``torque_command`` motor torque to command [N m] (after the limit);
    ``drive_command`` the same as the drive's input (N m, A or V by motor.mode);
    ``n_ref`` n_d [rev/s]; ``n_ref_dot`` filtered dn_d/dt [rev/s^2]; ``n`` measured
    [rev/s]; ``u_p_hat``, ``U_hat``, ``v_hat`` [m/s]; ``thrust_demand`` T_d (+ dT) [N]
    fed to the reference; ``thrust_correction`` dT [N]; ``thrust_model`` M16 thrust
    at the measured n [N]; ``saturated`` torque limit hit; ``anti_windup_active``
    integration held or pulled back; ``rate_limited`` n_d rate or speed limit hit.
    """

    torque_command: float
    drive_command: float
    n_ref: float
    n_ref_dot: float
    n: float
    u_p_hat: float
    U_hat: float
    v_hat: float
    thrust_demand: float
    thrust_correction: float
    thrust_model: float
    saturated: bool
    anti_windup_active: bool
    rate_limited: bool
    mode: str


class Controller:
    """Shaft-speed controller (module docstring); call :meth:`update` at a fixed or varying rate."""

    __slots__ = (
        "_bumpless",
        "_cfg",
        "_integral",
        "_last_u",
        "_n_ref",
        "_n_ref_dot",
        "_observer",
        "_started",
        "_thrust_corr",
    )

    def __init__(self, config: ControllerConfig) -> None:
        if not isinstance(config, ControllerConfig):
            raise ParameterError("config", config, "must be a ControllerConfig")
        self._cfg = config
        self._observer = AxialFlowObserver(config.observer)
        self._integral = 0.0
        self._thrust_corr = 0.0
        self._n_ref = 0.0
        self._n_ref_dot = 0.0
        self._last_u = 0.0
        self._started = False
        self._bumpless = False

    @property
    def config(self) -> ControllerConfig:
        """The configuration in use."""
        return self._cfg

    @property
    def mode(self) -> str:
        """'nonlinear', 'pi' or 'thrust_feedback'."""
        return self._cfg.mode

    @property
    def integral(self) -> float:
        """int n~ dt [rev]."""
        return self._integral

    @property
    def thrust_correction(self) -> float:
        """dT [N] of the thrust-feedback loop."""
        return self._thrust_corr

    @property
    def observer(self) -> AxialFlowObserver:
        """The axial-flow observer."""
        return self._observer

    def reset(self) -> None:
        """Forget all state; the next :meth:`update` starts from its measurements."""
        self._observer = AxialFlowObserver(self._cfg.observer)
        self._integral = 0.0
        self._thrust_corr = 0.0
        self._n_ref = 0.0
        self._n_ref_dot = 0.0
        self._last_u = 0.0
        self._started = False
        self._bumpless = False

    def reconfigure(self, config: ControllerConfig | Mapping[str, Any]) -> None:
        """Switch to ``config``, keeping the reference, observer states and (bumpless) the torque."""
        cfg = config if isinstance(config, ControllerConfig) else ControllerConfig.from_mapping(config)
        old = self._cfg
        obs = self._observer
        self._cfg = cfg
        self._observer = AxialFlowObserver(cfg.observer, obs.u_hat, obs.u_p_hat)
        if cfg.mode != old.mode or self._gains(cfg) != self._gains(old):
            self._bumpless = self._started
        if cfg.mode != "thrust_feedback":
            self._thrust_corr = 0.0

    @staticmethod
    def _gains(cfg: ControllerConfig) -> tuple[float, float]:
        return (cfg.pi.kp, cfg.pi.ki) if cfg.mode == "pi" else (cfg.nonlinear.kp, cfg.nonlinear.ki)

    def update(
        self,
        dt: float,
        thrust_setpoint: float,
        omega: float,
        surge_speed: float,
        thrust_estimate: float | None = None,
    ) -> ControlOutput:
        """One step: ``dt`` [s] > 0, T_d [N], measured ``omega`` [rad/s] and ``surge_speed`` U [m/s].

        ``thrust_estimate`` T_hat_p [N] is used in mode thrust_feedback (None: hold dT).
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise InputError(f"dt = {dt!r}: must be finite and > 0")
        for name, value in (
            ("thrust_setpoint", thrust_setpoint),
            ("omega", omega),
            ("surge_speed", surge_speed),
        ):
            if not math.isfinite(value):
                raise InputError(f"{name} = {value!r}: must be finite")
        if thrust_estimate is not None and not math.isfinite(thrust_estimate):
            thrust_estimate = None
        cfg = self._cfg
        prop = cfg.propeller
        ref = cfg.reference
        n = omega / TWO_PI
        if not self._started:
            self._observer.reset(surge_speed)
            self._n_ref = n
            self._n_ref_dot = 0.0
            self._started = True
        est = self._observer.update(dt, surge_speed, n)

        # Thrust demand and reference (000 eq. 74-75).
        demand = thrust_setpoint + (self._thrust_corr if cfg.mode == "thrust_feedback" else 0.0)
        if cfg.mode == "pi":
            n_raw = conventional_speed(demand, prop.t_nn, ref.smoothing_band)
        else:
            n_raw = thrust_to_speed(demand, est.v_hat, prop.t_nn, prop.t_nu, ref.smoothing_band)
        n_unlimited = n_raw
        at_max = abs(n_raw) > ref.max_speed
        limited = at_max
        n_raw = max(-ref.max_speed, min(ref.max_speed, n_raw))
        step = n_raw - self._n_ref
        max_step = ref.rate_limit * dt
        if abs(step) > max_step:
            step = math.copysign(max_step, step)
            limited = True
        n_ref = self._n_ref + step
        raw_dot = step / dt
        tau = ref.derivative_time_constant
        self._n_ref_dot += (raw_dot - self._n_ref_dot) * (dt / (tau + dt))
        self._n_ref = n_ref
        n_err = n - n_ref

        # Control law: propeller-side torque u [N m].
        r_gb = cfg.shaft.gear_ratio
        if cfg.mode == "pi":
            kp_eff, ki = cfg.pi.kp, cfg.pi.ki
            u_rest = -kp_eff * n_err
        else:
            g = cfg.nonlinear
            n_ff = n if g.feedforward_speed == "measured" else n_ref
            ki = g.ki
            u_rest = TWO_PI * cfg.shaft.inertia * self._n_ref_dot + prop.torque(n_ff, est.v_hat)
            if g.friction_feedforward and cfg.shaft.friction is not None:
                u_rest += cfg.shaft.friction.torque(TWO_PI * n_ff)
            u_rest -= (g.kp + g.kappa * n * n) * n_err
        u_lim = r_gb * cfg.motor.max_torque
        if self._bumpless and ki > 0.0:
            self._integral = (u_rest - self._last_u) / ki
        self._bumpless = False
        if ki > 0.0 and math.isfinite(u_lim):
            self._integral = max(-u_lim / ki, min(u_lim / ki, self._integral))
        u = u_rest - ki * self._integral
        u_sat = max(-u_lim, min(u_lim, u))
        saturated = u_sat != u

        # Integral with anti-windup.
        aw = False
        if ki > 0.0:
            if cfg.anti_windup.method == "conditional":
                pushes_out = (u > u_lim and n_err < 0.0) or (u < -u_lim and n_err > 0.0)
                if pushes_out:
                    aw = True
                else:
                    self._integral += n_err * dt
            else:
                excess = u - u_sat
                self._integral += (n_err + cfg.anti_windup.tracking_gain * excess / ki) * dt
                aw = saturated
            if math.isfinite(u_lim):
                bound = u_lim / ki
                if abs(self._integral) > bound:
                    self._integral = math.copysign(bound, self._integral)
                    aw = True
        self._last_u = u_sat

        # Outer thrust loop (thrust_feedback mode).
        if cfg.mode == "thrust_feedback" and thrust_estimate is not None:
            tf = cfg.thrust_feedback
            err_t = thrust_setpoint - thrust_estimate
            # frozen while the shaft cannot follow: torque limit, speed limit, or a reference
            # still ramping (further than freeze_speed_error from the unlimited one)
            frozen = saturated or at_max or abs(n_unlimited - n_ref) > tf.freeze_speed_error
            new = self._thrust_corr + tf.ki * err_t * dt
            if abs(new) > tf.max_correction:
                new = math.copysign(tf.max_correction, new)
                aw = True
            if frozen and abs(new) > abs(self._thrust_corr):
                aw = True
            else:
                self._thrust_corr = new

        motor_torque = u_sat / r_gb
        return ControlOutput(
            torque_command=motor_torque,
            drive_command=cfg.motor.command(motor_torque, omega),
            n_ref=n_ref,
            n_ref_dot=self._n_ref_dot,
            n=n,
            u_p_hat=est.u_p_hat,
            U_hat=est.u_hat,
            v_hat=est.v_hat,
            thrust_demand=demand,
            thrust_correction=self._thrust_corr,
            thrust_model=est.thrust_hat,
            saturated=saturated,
            anti_windup_active=aw,
            rate_limited=limited,
            mode=cfg.mode,
        )


def build_controller(config: Mapping[str, Any] | ControllerConfig) -> Controller:
    """A :class:`Controller` from a :class:`ControllerConfig` or the nested ros__parameters mapping."""
    cfg = config if isinstance(config, ControllerConfig) else ControllerConfig.from_mapping(config)
    return Controller(cfg)
