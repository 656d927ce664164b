"""Parameters of the shaft-speed controller (config/controller.yaml, ``ros__parameters``).

:class:`ControllerConfig` follows the YAML layout: the axial-flow observer's model and gains
(``propeller`` M16, ``vehicle`` M14/M5, ``axial_flow`` M15, ``observer``, 000 Theorem 1), the
shaft (M11–M12) and the unified DC motor (000 App. A, :class:`~thrust_estimator.core.motor.DCMotor`
with the drive's torque limit), the reference shaping, the gains of the three modes (000 eq. 95–96,
eq. 102, thrust feedback) and the anti-windup.  Every parameter is declared once with
:func:`~thrust_estimator.core.validation.param` (description, unit, range); the gain conditions of
Theorems 1 and 2 are checked here.  Units SI; the Fossen-Blanke gains are per rev/s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from thrust_estimator.core.axial_flow import (
    AxialFlowModel,
    AxialFlowObserverGains,
    AxialFlowObserverParams,
    PropellerModel,
    VehicleModel,
)
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.input_policy import SpeedBounds
from thrust_estimator.core.motor import MOTOR_MODES, DCMotor
from thrust_estimator.core.shaft import Friction
from thrust_estimator.core.validation import (
    GEAR_RATIO_RANGE,
    INERTIA_RANGE,
    build_section,
    check_fields,
    param,
    section,
    unknown_key,
)

__all__ = [
    "ANTI_WINDUP_METHODS",
    "CONTROL_MODES",
    "FEEDFORWARD_SPEEDS",
    "NODE_ONLY_KEYS",
    "AntiWindupParams",
    "ControllerConfig",
    "ControllerInputLimits",
    "FrictionFeedforward",
    "MotorMap",
    "NonlinearGains",
    "PIGains",
    "ReferenceParams",
    "ShaftModel",
    "ThrustFeedbackParams",
]

CONTROL_MODES = ("nonlinear", "pi", "thrust_feedback")
ANTI_WINDUP_METHODS = ("conditional", "back_calculation")
FEEDFORWARD_SPEEDS = ("measured", "reference")
NODE_ONLY_KEYS = ("use_sim_time",)
"""Top-level keys a controller parameter file may hold that are ROS settings, not the controller's."""


@dataclass(frozen=True, slots=True)
class FrictionFeedforward(Friction):
    """The M12 friction (:class:`~thrust_estimator.core.shaft.Friction`) with its feed-forward switch."""

    enabled: bool = param(False, doc="add the friction feed-forward Q_f(omega) (M12)", kind="bool")


def _feedforward_friction(data: Any, name: str) -> FrictionFeedforward | None:
    """``shaft.friction``: None when left out or ``enabled`` is false (the coefficients then unused)."""
    if data is None:
        return None
    if not isinstance(data, Mapping):
        raise ParameterError(name, data, "must be a mapping")
    known = {f.name for f in fields(FrictionFeedforward)}
    for key in data:
        if key not in known:
            raise unknown_key(f"{name}.{key}", data[key])
    enabled = data.get("enabled", False)
    if not isinstance(enabled, bool):
        raise ParameterError(f"{name}.enabled", enabled, "must be true or false")
    return build_section(FrictionFeedforward, data, name) if enabled else None


@dataclass(frozen=True, slots=True)
class ShaftModel:
    """Shaft as the controller models it (M11–M12): J_m, R_gb and the optional friction feed-forward."""

    inertia: float = param(doc="J_m (M11)", unit="kg m^2", low=INERTIA_RANGE[0], high=INERTIA_RANGE[1])
    gear_ratio: float = param(
        1.0, doc="R_gb (M11)", unit="-", low=GEAR_RATIO_RANGE[0], high=GEAR_RATIO_RANGE[1]
    )
    friction: FrictionFeedforward | None = section(
        FrictionFeedforward, doc="friction feed-forward Q_f(omega) (M12); None when disabled", optional=True
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "shaft") -> ShaftModel:
        """Keys inertia, gear_ratio, friction{enabled, kf1, kf2, kf3, kf4, epsilon}."""
        return build_section(cls, data, prefix, {"friction": _feedforward_friction})


@dataclass(frozen=True, slots=True)
class MotorMap(DCMotor):
    """The unified DC motor (000 App. A, Table II) that maps u to the drive command, with its torque limit."""

    mode: str = param(
        "torque", doc="drive control mode: torque | current | voltage", kind="str", choices=MOTOR_MODES
    )
    max_torque: float = param(
        math.inf, doc="motor-torque limit (.inf: no limit)", unit="N m", low=0.0, low_open=True, high=math.inf
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class ReferenceParams:
    """Shaft-speed reference shaping (000 eq. 74-75)."""

    max_speed: float = param(25.0, doc="|n_d| limit", unit="rev/s", low=0.0, low_open=True)
    rate_limit: float = param(
        10.0, doc="|dn_d/dt| limit (.inf: none)", unit="rev/s^2", low=0.0, low_open=True, high=math.inf
    )
    derivative_time_constant: float = param(0.05, doc="filter of dn_d/dt", unit="s", low=0.0)
    smoothing_band: float = param(
        1.0, doc="half-width of the C1 bridge of the T_d -> n_d map through T_d = 0", unit="N", low=0.0
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class NonlinearGains:
    """Gains of 000 eq. 95-96 (n in rev/s) and the feed-forward choices."""

    kp: float = param(
        1.0, doc="K_p (000 eq. 95; Theorem 2)", unit="N m s/rev", low=0.0, rule="> 0 (Theorem 2)"
    )
    kappa: float = param(
        0.0, doc="kappa (000 eq. 95; Theorem 2)", unit="N m s^3/rev^3", low=0.0, rule="> 0 (Theorem 2)"
    )
    ki: float = param(2.0, doc="K_i (000 eq. 95-96)", unit="N m/rev", low=0.0)
    friction_feedforward: bool = param(True, doc="add Q_f(omega) when shaft.friction is enabled", kind="bool")
    feedforward_speed: str = param(
        "measured",
        doc="speed of the feed-forward: measured (000, Q(n, v_hat)) | reference (Q(n_d, v_hat), less noise)",
        kind="str",
        choices=FEEDFORWARD_SPEEDS,
    )

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.kp > 0.0:
            raise ParameterError("kp", self.kp, "gain condition of Theorem 2: K_p > 0 (damping at n = 0)")
        if not self.kappa > 0.0:
            raise ParameterError(
                "kappa", self.kappa, "gain condition of Theorem 2: kappa > 0 (dominates Q_|n|u |n| u~_p n~)"
            )


@dataclass(frozen=True, slots=True)
class PIGains:
    """Conventional PI of 000 eq. 102."""

    kp: float = param(5.0, doc="K_p (000 eq. 102)", unit="N m s/rev", low=0.0, low_open=True)
    ki: float = param(20.0, doc="K_i (000 eq. 102)", unit="N m/rev", low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class ThrustFeedbackParams:
    """Outer thrust loop: the integral of T_d - T_hat_p added to the thrust demand."""

    ki: float = param(2.0, doc="integral gain on T_d - T_hat_p", unit="1/s", low=0.0)
    max_correction: float = param(20.0, doc="limit of the thrust correction", unit="N", low=0.0)
    freeze_speed_error: float = param(
        0.2,
        doc="hold the correction while n_d still ramps this far behind",
        unit="rev/s",
        low=0.0,
        low_open=True,
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class AntiWindupParams:
    """Anti-windup of the integral of n~."""

    method: str = param(
        "conditional", doc="conditional | back_calculation", kind="str", choices=ANTI_WINDUP_METHODS
    )
    tracking_gain: float = param(5.0, doc="back-calculation gain", unit="1/s", low=0.0, low_open=True)

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class ControllerInputLimits(SpeedBounds):
    """Bounds of the controller's inputs (YAML ``input.*``; docs/estimator.md "Input faults").

    A thrust set-point beyond ``max_thrust`` is refused
    (:meth:`~thrust_estimator.core.input_policy.ControllerInput.setpoint`); a measured speed that is
    physically impossible (:class:`~thrust_estimator.core.input_policy.SpikeFilter`) is replaced by
    the last plausible one (:attr:`~thrust_estimator.core.controller.Controller.counters`).
    """

    max_thrust: float = param(
        math.inf,
        doc="largest |T_d| accepted; beyond: refused (setpoint_out_of_range)",
        unit="N",
        low=0.0,
        low_open=True,
        high=math.inf,
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class ControllerConfig:
    """The whole controller configuration (config/controller.yaml, ros__parameters), in its layout.

    :attr:`observer_params` is the axial-flow observer's configuration made of ``vehicle``,
    ``axial_flow``, ``propeller`` and ``observer`` (Theorem 1's gain condition checked there).
    """

    mode: str = param(
        doc="nonlinear (000 Thm 2, eq. 95-96) | pi (000 eq. 102) | thrust_feedback",
        kind="str",
        choices=CONTROL_MODES,
    )
    propeller: PropellerModel = section(PropellerModel, doc="M16 from the linear K_T, K_Q fit")
    vehicle: VehicleModel = section(VehicleModel, doc="surge model M14 and wake M5")
    axial_flow: AxialFlowModel = section(AxialFlowModel, doc="axial-flow model M15")
    shaft: ShaftModel = section(ShaftModel, doc="shaft M11-M12")
    observer: AxialFlowObserverGains = section(
        AxialFlowObserverGains,
        doc="axial-flow observer (000 Theorem 1)",
        default_factory=AxialFlowObserverGains,
    )
    motor: MotorMap = section(MotorMap, doc="unified DC motor (000 App. A)", default_factory=MotorMap)
    reference: ReferenceParams = section(ReferenceParams, doc="reference", default_factory=ReferenceParams)
    nonlinear: NonlinearGains = section(NonlinearGains, doc="000 eq. 95-96", default_factory=NonlinearGains)
    pi: PIGains = section(PIGains, doc="000 eq. 102", default_factory=PIGains)
    thrust_feedback: ThrustFeedbackParams = section(
        ThrustFeedbackParams, doc="outer thrust loop", default_factory=ThrustFeedbackParams
    )
    anti_windup: AntiWindupParams = section(
        AntiWindupParams, doc="anti-windup", default_factory=AntiWindupParams
    )
    input_timeout: float = param(
        0.2,
        doc="no shaft/state for this long (or input_timeout_periods periods when longer) -> zero torque",
        unit="s",
        low=0.0,
        low_open=True,
    )
    input_timeout_periods: float = param(
        10.0,
        doc="silence timeout in periods of shaft/state (learnt from its stamps) when longer than "
        "input_timeout: a slow stream is not stale after fewer lost samples in a row",
        unit="-",
        low=1.0,
        high=1.0e6,
    )
    estimate_timeout: float = param(
        0.5, doc="oldest thrust/estimate (by stamp) used in thrust_feedback", unit="s", low=0.0, low_open=True
    )
    diagnostics_period: float = param(1.0, doc="period of /diagnostics", unit="s", low=0.0, low_open=True)
    input: ControllerInputLimits = section(
        ControllerInputLimits, doc="input-fault bounds", default_factory=ControllerInputLimits
    )
    observer_params: AxialFlowObserverParams = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_fields(self)
        obs = AxialFlowObserverParams(self.vehicle, self.axial_flow, self.propeller, self.observer)
        object.__setattr__(self, "observer_params", obs)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> ControllerConfig:
        """Build from the nested ``ros__parameters`` of config/controller.yaml (dotted names in errors).

        The ROS settings of :data:`NODE_ONLY_KEYS` are ignored; any other unknown key is refused.
        """
        if isinstance(data, Mapping):
            data = {k: v for k, v in data.items() if k not in NODE_ONLY_KEYS}
        sections = {
            "propeller": PropellerModel.from_mapping,
            "vehicle": VehicleModel.from_mapping,
            "axial_flow": AxialFlowModel.from_mapping,
            "shaft": ShaftModel.from_mapping,
        }
        return build_section(cls, data, "", sections)
