"""The parameters of the three nodes: pure data, no rclpy (importable without ROS).

- :class:`NodeParameter` (one declared ROS parameter: default, description, range, read-only) and
  :func:`node_parameters` (every parameter of a node, from ``describe()`` of its config classes:
  the one source of the descriptors, the YAML comments and the docs' parameter tables);
- :class:`JointSettings`, the node-only settings of the estimator and the controller;
- the controller's :func:`gain_condition_text` (its stability conditions with the configured
  values, for the diagnostics);
- the plant simulator's own settings :class:`SimulatorSettings` (pace, publishing), its
  defaults beyond ``config/plant_simulator.yaml`` (:data:`PLANT_SIMULATOR_DEFAULTS`),
  :class:`SimulatorConfig`, the whole-set
  validation :func:`build_simulator_config` and :func:`plant_part` (the parameters
  whose change restarts the scenario).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

from thrust_estimator import config
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.errors import ParameterError, ThrustEstimatorError
from thrust_estimator.core.estimator import EstimatorParams
from thrust_estimator.core.plant import Plant, PlantParams, ScenarioSpec
from thrust_estimator.core.validation import (
    PARAM_SPEC,
    ParamSpec,
    check_fields,
    deep_merge,
    describe,
    in_range,
    param,
    positive,
    section,
)

__all__ = [
    "CONTROLLER_DESCRIPTIONS",
    "ESTIMATOR_DESCRIPTIONS",
    "ESTIMATOR_RANGES",
    "NODES",
    "PLANT_SIMULATOR_DEFAULTS",
    "PLANT_SIMULATOR_ONLY",
    "SIMULATOR_KEYS",
    "SIMULATOR_RATE_HZ",
    "FourQuadrantFile",
    "JointSettings",
    "NodeParameter",
    "SimulatorConfig",
    "SimulatorSettings",
    "build_simulator_config",
    "gain_condition_text",
    "node_comments",
    "node_defaults",
    "node_parameters",
    "node_specs",
    "plant_part",
    "section_docs",
]


# -- node parameters: one source (describe() of the config classes) ------------------------------
@dataclass(frozen=True, slots=True)
class JointSettings:
    """Node-only settings of the estimator and the controller (read-only: fixed at start-up)."""

    joint_name: str = param(
        "propeller_shaft", doc="joint looked up in JointState.name (index 0 when name is empty)", kind="str"
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class NodeParameter:
    """One declared ROS parameter of a node: what ``ros2 param describe`` shows and the docs list.

    ``bounds`` is the descriptor's range (inclusive; +-inf for a missing end) for a bounded number,
    else None; ``integer`` says it is an integer range.  ``spec`` is the :class:`ParamSpec` the
    description and range come from.
    """

    name: str
    default: Any
    description: str
    bounds: tuple[float, float] | None = None
    integer: bool = False
    read_only: bool = False
    spec: ParamSpec | None = None

    @classmethod
    def of(cls, name: str, default: Any, spec: ParamSpec, *, read_only: bool = False) -> NodeParameter:
        """The parameter ``name`` described by ``spec``."""
        bounded = spec.kind in ("float", "int") and (spec.low is not None or spec.high is not None)
        return cls(
            name,
            default,
            spec.describe(),
            spec.bounds if bounded else None,
            spec.kind == "int",
            read_only,
            spec,
        )


_SAME = "as many values as a_t"


@dataclass(frozen=True, slots=True)
class _FourQuadrantCoefficients:
    a_t: Any = param(doc="C_T(beta) cosine coefficients A_k, k = 0..N (M9)", unit="-", kind="float_array")
    b_t: Any = param(doc="C_T(beta) sine coefficients B_k (M9)", unit="-", kind="float_array", rule=_SAME)
    a_q: Any = param(doc="C_Q(beta) cosine coefficients (M9)", unit="-", kind="float_array", rule=_SAME)
    b_q: Any = param(doc="C_Q(beta) sine coefficients (M9)", unit="-", kind="float_array", rule=_SAME)


@dataclass(frozen=True, slots=True)
class FourQuadrantFile:
    """The YAML layout of a four-quadrant propeller (``FourQuadrantPropeller.from_mapping``), described.

    Only its :func:`describe` is used (the core class validates); it stands in until
    ``core.four_quadrant.FourQuadrantPropeller`` declares its nested layout with param() fields.
    """

    diameter: float = param(doc="propeller diameter D (001 Table I)", unit="m", low=0.0, low_open=True)
    water_density: float = param(doc="water density rho", unit="kg/m^3", low=0.0, low_open=True)
    four_quadrant: _FourQuadrantCoefficients = section(
        _FourQuadrantCoefficients, doc="Fourier series of C_T(beta) and C_Q(beta), M9 (001 eq. 13)"
    )


@dataclass(frozen=True, slots=True)
class _Node:
    classes: tuple[type, ...]  # dataclasses whose describe() lists the node's parameters
    read_only: tuple[type, ...]  # of these, the ones fixed at start-up
    defaults: Callable[[], dict[str, Any]]  # nested defaults of every parameter
    sections: tuple[tuple[str, type], ...] = ()  # (key, dataclass) of sections the classes do not describe


def _estimator_defaults() -> dict[str, Any]:
    shipped = config.load_default_params("thrust_estimator")
    # every key of config/estimator.yaml, plus the core's optional sections at their defaults
    core = deep_merge(EstimatorParams.from_mapping(shipped).to_mapping(), shipped)
    return {**_dataclass_defaults(JointSettings), **core}


def _controller_defaults() -> dict[str, Any]:
    return {**_dataclass_defaults(JointSettings), **config.load_default_params("shaft_speed_controller")}


def _plant_simulator_defaults() -> dict[str, Any]:
    defaults = deep_merge(PLANT_SIMULATOR_DEFAULTS, config.load_default_params("plant_simulator"))
    defaults.setdefault("publish_setpoint", SimulatorSettings().publish_setpoint)
    return defaults


def _dataclass_defaults(cls: type) -> dict[str, Any]:
    """The defaults of a flat settings dataclass (its fields with a ParamSpec)."""
    instance = cls()
    return {f.name: getattr(instance, f.name) for f in fields(cls) if PARAM_SPEC in f.metadata}


def _node(node_name: str) -> _Node:
    try:
        return NODES[node_name]
    except KeyError:
        raise ThrustEstimatorError(f"no parameters for node {node_name!r}") from None


def node_specs(node_name: str) -> dict[str, ParamSpec]:
    """``{dotted key: ParamSpec}`` of every parameter ``describe()`` knows for the node."""
    node = _node(node_name)
    specs: dict[str, ParamSpec] = {}
    for cls in node.classes:
        specs.update(describe(cls))
    for key, cls in node.sections:
        specs.update(describe(cls, key))
    return specs


def node_defaults(node_name: str) -> dict[str, Any]:
    """The nested defaults of every parameter of the node (the shipped file's values win)."""
    return _node(node_name).defaults()


def node_comments(node_name: str) -> dict[str, str]:
    """``{dotted key: one-line description}``: the end-of-line comments of the node's YAML file."""
    comments = _legacy_descriptions(node_name)
    comments.update({k: s.describe() for k, s in node_specs(node_name).items()})
    return comments


def section_docs(node_name: str) -> dict[str, str]:
    """``{dotted section: doc}`` of the nested parameter sections of the node (YAML section comments)."""
    out: dict[str, str] = {}

    def walk(cls: type, prefix: str) -> None:
        for f in fields(cls):
            spec = f.metadata.get(PARAM_SPEC)
            if spec is not None and spec.kind == "section" and spec.section is not None:
                key = f"{prefix}.{f.name}" if prefix else f.name
                out[key] = spec.doc
                walk(spec.section, key)

    node = _node(node_name)
    for cls in node.classes:
        walk(cls, "")
    for key, cls in node.sections:
        walk(cls, key)
    return out


def node_parameters(node_name: str) -> list[NodeParameter]:
    """Every parameter the node declares, in the order of its defaults, each with its descriptor."""
    node = _node(node_name)
    specs = node_specs(node_name)
    fixed = {k for cls in node.read_only for k in describe(cls)}
    legacy = _legacy_descriptions(node_name)
    out: list[NodeParameter] = []
    for name, default in config.flatten(node.defaults()).items():
        spec = specs.get(name)
        if spec is not None:
            out.append(NodeParameter.of(name, default, spec, read_only=name in fixed))
        else:  # not yet described by its dataclass: the old tables (until every class has param())
            bounds = _LEGACY_RANGES.get(node_name, {}).get(name)
            out.append(NodeParameter(name, default, legacy.get(name, ""), bounds, read_only=name in fixed))
    return out


def _legacy_descriptions(node_name: str) -> dict[str, str]:
    out = config.default_descriptions(node_name)
    out.update(_LEGACY_DESCRIPTIONS.get(node_name, {}))
    return out


# -- estimator -----------------------------------------------------------------------------------
ESTIMATOR_DESCRIPTIONS: dict[str, str] = {
    "propeller.diameter": "D [m], > 0",
    "propeller.water_density": "rho [kg/m^3], > 0",
    "propeller.forward.j": "advance ratios J [-] of the omega >= 0 table, strictly increasing, >= 2 values",
    "propeller.forward.kt": "K_T(J) [-] for omega >= 0 (M2), as many values as j",
    "propeller.forward.kq": "K_Q(J) [-] for omega >= 0 (M3), as many values as j",
    "propeller.reverse.j": "advance ratios J [-] of the omega < 0 table, strictly increasing, >= 2 values",
    "propeller.reverse.kt": "K_T(J) [-] for omega < 0 (M2), as many values as j",
    "propeller.reverse.kq": "K_Q(J) [-] for omega < 0 (M3), as many values as j",
    "shaft.inertia": "J_m [kg m^2], > 0 (M11)",
    "shaft.gear_ratio": "R_gb [-], > 0 (M11)",
    "shaft.friction.kf1": "Coulomb friction kf1 [N m], > 0 (M12)",
    "shaft.friction.kf2": "linear viscous friction kf2 [N m s/rad], > 0 (M12)",
    "shaft.friction.kf3": "nonlinear viscous friction kf3 [N m], > 0 (M12)",
    "shaft.friction.kf4": "nonlinear viscous friction kf4 [s/rad], > 0 (M12)",
    "shaft.friction.epsilon": "Coulomb smoothing speed epsilon [rad/s], > 0 (M12)",
    "observer.l1": "observer gain l1 [kg m^2/s] (M17); l1 > -kf2",
    "observer.l2": "observer gain l2 [kg m^2/s^2] (M18); l2 > -(kf2 + l1)/tau1",
    "observer.tau1": "propeller-torque time constant tau1 [s], > 0 (M18)",
    "observer.max_substep": "longest observer integration sub-step [s], > 0",
    "input.max_gap": "longest stamp step [s] before the observer re-initialises, > 0",
    "input.max_backstep": "stamp step back [s] up to which a sample is out of order (dropped), > 0",
    "thrust_map.forward_zone2": "explicit zone 2 [j_lo, j_hi] of the omega >= 0 curve (M20), [] = automatic",
    "thrust_map.reverse_zone2": "explicit zone 2 [j_lo, j_hi] of the omega < 0 curve (M20), [] = automatic",
    "thrust_map.extend": "extend both tables beyond their J range by the four-quadrant interpolation (bool)",
    "thrust_map.blend": "relative width of the zone-2 blend ramps [-], in (0, 0.5]",
    "thrust_map.kq_floor": "floor of |K_Q| in G_QT (M21) as a fraction of max |K_Q| [-], in (0, 1)",
    "thrust_map.min_zone2_width": "smallest zone-2 width as a fraction of the K_Q range [-], in [0, 0.5]",
    "baseline.enabled": "publish the C_T baseline thrust/estimate_ct from vessel/velocity (bool)",
    "baseline.wake_fraction": "C_T baseline wake fraction w [-] for U >= 0, u_a = (1 - w) U (M5), [0, 1)",
    "baseline.wake_fraction_reverse": "wake fraction [-] of the C_T baseline for U < 0, in [0, 1)",
    "baseline.max_age": "oldest surge speed [s] (by stamp) the C_T baseline uses, > 0",
}
"""One-line description (unit, rule, equation) of each parameter; unknown keys get none."""

ESTIMATOR_RANGES: dict[str, tuple[float, float]] = {
    **{
        name: (0.0, math.inf)
        for name in (
            "propeller.diameter",
            "propeller.water_density",
            "shaft.inertia",
            "shaft.gear_ratio",
            "shaft.friction.kf1",
            "shaft.friction.kf2",
            "shaft.friction.kf3",
            "shaft.friction.kf4",
            "shaft.friction.epsilon",
            "observer.tau1",
            "observer.max_substep",
            "input.max_gap",
            "input.max_backstep",
            "baseline.max_age",
        )
    },
    "thrust_map.blend": (0.0, 0.5),
    "thrust_map.kq_floor": (0.0, 1.0),
    "thrust_map.min_zone2_width": (0.0, 0.5),
    "baseline.wake_fraction": (0.0, 1.0),
    "baseline.wake_fraction_reverse": (0.0, 1.0),
}
"""Inclusive ranges declared in the descriptors; the exact rules (e.g. > 0) are in the descriptions."""

# -- controller ----------------------------------------------------------------------------------
CONTROLLER_DESCRIPTIONS: dict[str, str] = {
    "mode": "nonlinear (000 Thm 2, eq. 95-96) | pi (000 eq. 102) | thrust_feedback",
    "input_timeout": "[s] > 0: no shaft/state for this long -> zero torque",
    "estimate_timeout": "[s] > 0: oldest thrust/estimate (by stamp) used in thrust_feedback",
    "diagnostics_period": "[s] > 0",
    "observer.k1": "[kg/s] surge injection; gain condition k1 - X_u > 0 (000 Thm 1)",
    "observer.k2": "[kg/rev] u_p injection times |n|; gain condition k2 > 0 (000 Thm 1)",
    "nonlinear.kp": "K_p [N m s/rev] > 0 (000 eq. 95; Theorem 2)",
    "nonlinear.kappa": "kappa [N m s^3/rev^3] > 0 (000 eq. 95; Theorem 2)",
    "nonlinear.ki": "K_i [N m/rev] >= 0 (000 eq. 95-96)",
    "pi.kp": "K_p [N m s/rev] > 0 (000 eq. 102)",
    "pi.ki": "K_i [N m/rev] >= 0 (000 eq. 102)",
    "motor.max_torque": "motor-torque limit [N m] > 0",
    "reference.rate_limit": "|dn_d/dt| limit [rev/s^2] > 0",
    "reference.max_speed": "|n_d| limit [rev/s] > 0",
    "thrust_feedback.ki": "[1/s] >= 0, integral gain on T_d - T_hat_p",
    "thrust_feedback.max_correction": "[N] >= 0, limit of the thrust correction",
}
"""Descriptions of the main parameters; the others take theirs from the comments of config/controller.yaml."""

_LEGACY_DESCRIPTIONS: dict[str, dict[str, str]] = {
    "thrust_estimator": ESTIMATOR_DESCRIPTIONS,
    "shaft_speed_controller": CONTROLLER_DESCRIPTIONS,
    "plant_simulator": {
        "publish_setpoint": "publish the scenario's T_d on thrust/setpoint (bool, extension)"
    },
}
_LEGACY_RANGES: dict[str, dict[str, tuple[float, float]]] = {"thrust_estimator": ESTIMATOR_RANGES}


def gain_condition_text(cfg: ControllerConfig) -> str:
    """The controller's stability conditions (000 Thm 1 and 2) with the values of ``cfg``, one line."""
    obs = cfg.observer_params
    return (
        f"ok (Thm 1: k1 - X_u = {obs.gains.k1 - obs.vehicle.linear_damping:g} > 0,"
        f" k2 = {obs.gains.k2:g} > 0;"
        f" Thm 2: K_p = {cfg.nonlinear.kp:g} > 0, kappa = {cfg.nonlinear.kappa:g} > 0)"
    )


# -- plant simulator -----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class SimulatorSettings:
    """The plant_simulator node's own settings (its pace and what it publishes), not the plant model's."""

    publish_clock: bool = param(False, doc="publish /clock (use_sim_time for the other nodes)", kind="bool")
    real_time_factor: float = param(
        1.0,
        doc="pace of the node: simulated seconds per wall-clock second",
        unit="-",
        low=0.0,
        high=100.0,
        low_open=True,
    )
    publish_setpoint: bool = param(
        False, doc="publish the scenario's T_d on thrust/setpoint (extension)", kind="bool"
    )

    def __post_init__(self) -> None:
        positive("real_time_factor", self.real_time_factor)  # "> 0" before the range, as the node always said
        check_fields(self)


SIMULATOR_KEYS = tuple(describe(SimulatorSettings))
"""The node's own keys (:class:`SimulatorSettings`), taken out before the rest builds the PlantParams."""
PLANT_SIMULATOR_ONLY = ("publish_setpoint",)
"""The node's keys that config/plant_simulator.yaml does not hold (not in :attr:`SimulatorConfig.source`)."""
PLANT_SIMULATOR_DEFAULTS: dict[str, Any] = {
    "scenario": "thrust_step",
    "seed": 0,
    "rate_hz": 200.0,
    "publish_clock": False,
    "real_time_factor": 1.0,
}
"""Fallbacks of the node settings a parameter file may leave out (the file's values win)."""
SIMULATOR_RATE_HZ = (1.0, 1000.0)
"""The node's range of ``rate_hz`` [Hz] (the batch simulate allows 50..1000)."""


@dataclass(frozen=True, slots=True)
class SimulatorConfig:
    """The validated configuration of the node: the plant (with ``rate_hz``, ``seed``), scenario, settings."""

    plant: PlantParams
    scenario: ScenarioSpec
    settings: SimulatorSettings
    source: Mapping[str, Any]

    @property
    def publish_setpoint(self) -> bool:
        """Publish the scenario's T_d on thrust/setpoint (:attr:`SimulatorSettings.publish_setpoint`)."""
        return self.settings.publish_setpoint


def build_simulator_config(nested: Mapping[str, Any]) -> SimulatorConfig:
    """Validate a complete nested parameter set; ParameterError names the bad one."""
    from thrust_estimator.scenario import load_scenario

    params = PlantParams.from_mapping({k: v for k, v in nested.items() if k not in SIMULATOR_KEYS})
    in_range("rate_hz", params.rate_hz, *SIMULATOR_RATE_HZ)
    settings = SimulatorSettings(**{k: nested[k] for k in SIMULATOR_KEYS if k in nested})
    try:
        scenario = load_scenario(params.scenario)
    except ParameterError:
        raise
    except (ThrustEstimatorError, LookupError) as exc:
        raise ParameterError("scenario", params.scenario, str(exc)) from None
    Plant(params, scenario, seed=params.seed)  # refuses inconsistent combinations (e.g. speed mode)
    source = {k: v for k, v in nested.items() if k not in PLANT_SIMULATOR_ONLY}
    return SimulatorConfig(params, scenario, settings, source)


def plant_part(source: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters whose change restarts the scenario (all but the pace and publishing flags)."""
    return {k: v for k, v in source.items() if k not in ("rate_hz", "real_time_factor", "publish_clock")}


# -- the three nodes ---------------------------------------------------------------------------------
NODES: dict[str, _Node] = {
    "thrust_estimator": _Node((JointSettings, EstimatorParams), (JointSettings,), _estimator_defaults),
    "shaft_speed_controller": _Node(
        (JointSettings, ControllerConfig), (JointSettings,), _controller_defaults
    ),
    "plant_simulator": _Node(
        (SimulatorSettings, PlantParams), (), _plant_simulator_defaults, (("propeller", FourQuadrantFile),)
    ),
}
"""The three nodes by node name: their parameter classes and defaults."""
