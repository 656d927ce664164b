"""The plant's parameters (node ``plant_simulator``, ``config/plant_simulator.yaml``) and one scenario.

:class:`PlantParams` is the validated tree (propeller, shaft, drive, vessel, inflow, losses,
noise, and the run settings rate_hz, scenario, seed, max_substep); each field carries its
description and range (:func:`~thrust_estimator.core.validation.param`), so that
``describe(PlantParams)`` lists every plant key of the YAML file.  The node's own settings
(``publish_clock``, ``real_time_factor``, ``publish_setpoint``) are not the model's: they live in
:mod:`thrust_estimator.config.parameters`; :data:`NODE_KEYS` are the keys a plant file may hold
that the model ignores.  :class:`ScenarioSpec` is one simulated experiment.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.losses import LossParams, NoiseParams
from thrust_estimator.core.motor import SpeedLoopDrive, TorqueDrive
from thrust_estimator.core.plant.sensors import SensorParams
from thrust_estimator.core.profiles import Profile
from thrust_estimator.core.series import plant_propeller
from thrust_estimator.core.shaft import Shaft
from thrust_estimator.core.validation import (
    build_section,
    check_fields,
    deep_merge,
    finite,
    param,
    param_mapping,
    plain_mapping,
    positive,
    section,
    unknown_key,
)
from thrust_estimator.core.vessel import InflowParams, VesselParams

__all__ = [
    "DEFAULT_SHAFT",
    "DRIVE_MODES",
    "NODE_KEYS",
    "DriveParams",
    "PlantParams",
    "ScenarioSpec",
    "SpeedLoopParams",
    "param_mapping",
]

DRIVE_MODES = ("torque", "speed")

DEFAULT_SHAFT: Mapping[str, Any] = MappingProxyType(
    {
        "inertia": 6.07e-3,
        "gear_ratio": 1.0,
        "friction": MappingProxyType(
            {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1.0e-3}
        ),
    }
)
"""The shaft of the 001 rig, Table II: J_m [kg m^2], kf1 [N m], kf2 [N m s/rad], kf3 [N m], kf4 [s/rad]."""

NODE_KEYS = frozenset({"use_sim_time", "publish_clock", "real_time_factor"})
"""Keys of a plant parameter file that are not the model's (ROS's use_sim_time and the node's pacing,
``config.parameters.SimulatorSettings``): :meth:`PlantParams.from_mapping` ignores them."""


@dataclass(frozen=True, slots=True)
class SpeedLoopParams:
    """The drive's own PI speed controller (section ``drive.speed_loop``, speed mode)."""

    kp: float = param(0.5, doc="proportional gain of the drive's speed loop", unit="N m s/rad", low=0.0)
    ki: float = param(5.0, doc="integral gain of the drive's speed loop", unit="N m/rad", low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "drive.speed_loop") -> SpeedLoopParams:
        """Build from the ``drive.speed_loop`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class DriveParams:
    """The motor drive (section ``drive``).

    ``mode: torque``: Q_m = clip(command, +-max_torque), optionally through a first-order lag
    ``torque_time_constant``; ``mode: speed``: the drive's PI speed loop (001 §III: "built-in
    shaft speed controller"), Q_m = clip(kp (omega_ref - omega) + ki int(omega_ref - omega)),
    with anti-windup.
    """

    mode: str = param(
        "torque",
        doc="'torque': Q_m follows the command; 'speed': the drive's PI follows omega_ref",
        kind="str",
        choices=DRIVE_MODES,
    )
    max_torque: float = param(
        20.0, doc="torque limit of the drive, both modes", unit="N m", low=0.0, low_open=True
    )
    torque_time_constant: float = param(
        0.0, doc="first-order lag of the delivered torque; 0 = none", unit="s", low=0.0
    )
    speed_loop: SpeedLoopParams = section(
        SpeedLoopParams,
        doc="the drive's own PI speed controller (speed mode)",
        default_factory=SpeedLoopParams,
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def torque_drive(self) -> TorqueDrive:
        """The drive as a :class:`~thrust_estimator.core.motor.TorqueDrive` (torque mode)."""
        return TorqueDrive(max_torque=self.max_torque)

    @property
    def speed_loop_drive(self) -> SpeedLoopDrive:
        """The speed loop as a :class:`~thrust_estimator.core.motor.SpeedLoopDrive` (speed mode)."""
        return SpeedLoopDrive(kp=self.speed_loop.kp, ki=self.speed_loop.ki, max_torque=self.max_torque)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "drive") -> DriveParams:
        """Build from the ``drive`` section; missing keys take their defaults."""
        return build_section(cls, data, prefix, {"speed_loop": SpeedLoopParams.from_mapping})


@dataclass(frozen=True, slots=True)
class PlantParams:
    """Every parameter of the plant (node ``plant_simulator``), validated.

    ``source`` is the nested mapping it was built from (for :meth:`with_overrides`).
    """

    propeller: FourQuadrantPropeller = section(
        FourQuadrantPropeller, doc="four-quadrant propeller, M6-M9 (001 eq. 10-13)"
    )
    shaft: Shaft = section(Shaft, doc="shaft and friction, M11-M12 (001 Table II by default)")
    drive: DriveParams = section(DriveParams, doc="the motor drive", default_factory=DriveParams)
    vessel: VesselParams = section(
        VesselParams, doc="surge model, M14 (000 eq. 25)", default_factory=VesselParams
    )
    inflow: InflowParams = section(
        InflowParams, doc="inflow to the propeller, M5, M15", default_factory=InflowParams
    )
    losses: LossParams = section(
        LossParams, doc="thrust losses, every effect off by default", default_factory=LossParams
    )
    noise: NoiseParams = section(
        NoiseParams, doc="Gaussian measurement noise, seeded", default_factory=NoiseParams
    )
    sensors: SensorParams = section(
        SensorParams,
        doc="the sensors: noise, bias, drift, quantisation, latency, dropouts, stuck values, glitches",
        default_factory=SensorParams,
    )
    rate_hz: float = param(
        200.0,
        doc="output rate (shaft/state, truth/*): node 1..1000, simulate 50..1000",
        unit="Hz",
        low=0.0,
        low_open=True,
    )
    scenario: str = param(
        "thrust_step",
        doc="file stem in config/scenarios/ or a path; thrust_step closes the loop with controller.yaml",
        kind="str",
        rule="a non-empty string",
    )
    seed: int = param(0, doc="seed of every random part (noise, unsteady loads)", kind="int", low=0.0)
    max_substep: float = param(
        5.0e-3,
        doc="longest integration substep (L-stable Rosenbrock method)",
        unit="s",
        low=0.0,
        low_open=True,
        high=0.1,
    )
    source: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        check_fields(self)
        if not self.scenario:
            raise ParameterError("scenario", self.scenario, "must be a non-empty string")
        object.__setattr__(self, "source", MappingProxyType(plain_mapping(self.source)))

    @classmethod
    def from_mapping(
        cls, data: Mapping[str, Any], *, strict: bool = True, ignore: Collection[str] = NODE_KEYS
    ) -> PlantParams:
        """Build from the nested ``ros__parameters`` of node ``plant_simulator``.

        Errors name the dotted parameter (``shaft.friction.kf1``, ``drive.mode``...),
        the value and the rule.  ``strict`` refuses unknown top-level keys; the keys in
        ``ignore`` (:data:`NODE_KEYS`: the node's own settings) are always accepted and ignored.
        """
        if not isinstance(data, Mapping):
            raise ParameterError("ros__parameters", data, "must be a mapping")
        data = {k: v for k, v in data.items() if k not in ignore}
        known = {f.name for f in fields(cls)} - {"source"}
        if strict:
            for key in data:
                if key not in known:
                    raise unknown_key(str(key), data[key])
        prop = data.get("propeller")
        if prop is None:
            raise ParameterError(
                "propeller", None, "is required (diameter, water_density, four_quadrant, tables or series)"
            )
        kwargs: dict[str, Any] = {k: v for k, v in data.items() if k in known}
        for key in ("propeller", "shaft", "drive", "vessel", "inflow", "losses", "noise", "sensors"):
            value = data.get(key)
            if value is not None and not isinstance(value, Mapping):
                raise ParameterError(key, value, "must be a mapping")
        kwargs["propeller"] = plant_propeller(prop)
        kwargs["shaft"] = Shaft.from_mapping(deep_merge(DEFAULT_SHAFT, data.get("shaft") or {}), "shaft")
        kwargs["drive"] = DriveParams.from_mapping(data.get("drive"))
        kwargs["vessel"] = VesselParams.from_mapping(data.get("vessel"))
        kwargs["inflow"] = InflowParams.from_mapping(data.get("inflow"))
        kwargs["losses"] = LossParams.from_mapping(data.get("losses"))
        kwargs["noise"] = NoiseParams.from_mapping(data.get("noise"))
        kwargs["sensors"] = SensorParams.from_mapping(data.get("sensors"))
        return cls(source=dict(data), **kwargs)

    def with_overrides(self, overrides: Mapping[str, Any]) -> PlantParams:
        """A new PlantParams with ``overrides`` (nested) deep-merged over :attr:`source`
        (or over :meth:`to_mapping` for a PlantParams built directly, without a source)."""
        if not overrides:
            return self
        base = self.source if self.source else self.to_mapping()
        return PlantParams.from_mapping(deep_merge(base, overrides))

    def to_mapping(self) -> dict[str, Any]:
        """The nested parameters (the layout of :meth:`from_mapping`) of this PlantParams."""
        return param_mapping(self)


@dataclass(frozen=True, slots=True)
class ScenarioSpec:
    """One simulated experiment (core; :mod:`thrust_estimator.config.scenario` loads them from YAML).

    ``name``; ``duration`` [s] > 0; ``description``; profiles of time t [s]:
    ``surge_speed`` U [m/s] (the towing carriage; None with ``free_running``
    True: M14 moves the vessel, starting at ``initial_surge_speed``),
    ``shaft_speed`` omega_ref [rad/s] (speed mode), ``motor_torque`` Q_m
    command [N m] (torque mode; may be None when the commands come from
    ``Plant.step(torque_command=...)``, e.g. a controller), ``thrust_setpoint``
    T_d [N] (optional, for a controller); ``initial_shaft_speed`` [rad/s]
    (torque mode; in speed mode omega starts at omega_ref(0)); ``losses`` and
    ``noise``: the scenario's loss/disturbance settings as written (already
    folded into ``plant_overrides``); ``plant_overrides``: a nested mapping
    deep-merged over the plant parameters (e.g. ``{drive: {mode: speed}}``).
    """

    name: str
    duration: float
    description: str = ""
    surge_speed: Profile | None = None
    free_running: bool = False
    shaft_speed: Profile | None = None
    motor_torque: Profile | None = None
    thrust_setpoint: Profile | None = None
    initial_shaft_speed: float = 0.0
    initial_surge_speed: float = 0.0
    losses: Mapping[str, Any] = field(default_factory=dict)
    noise: Mapping[str, Any] = field(default_factory=dict)
    plant_overrides: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError("name", self.name, "must be a non-empty string")
        object.__setattr__(self, "duration", positive("duration", self.duration))
        if not isinstance(self.description, str):
            raise ParameterError("description", self.description, "must be a string")
        if not isinstance(self.free_running, bool):
            raise ParameterError("free_running", self.free_running, "must be true or false")
        for key in ("surge_speed", "shaft_speed", "motor_torque", "thrust_setpoint"):
            value = getattr(self, key)
            if value is not None and not callable(value):
                raise ParameterError(key, value, "must be a profile")
        if self.free_running and self.surge_speed is not None:
            raise ParameterError("surge_speed", "<profile>", "must be absent when free_running is true")
        for key in ("initial_shaft_speed", "initial_surge_speed"):
            object.__setattr__(self, key, finite(key, getattr(self, key)))
        for key in ("losses", "noise", "plant_overrides"):
            value = getattr(self, key)
            if not isinstance(value, Mapping):
                raise ParameterError(key, value, "must be a mapping")
            object.__setattr__(self, key, MappingProxyType(plain_mapping(value)))
