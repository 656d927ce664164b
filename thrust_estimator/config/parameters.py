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

import dataclasses
import re
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, fields
from typing import Any, TypeVar

from thrust_estimator import config
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.errors import ParameterError, ThrustEstimatorError
from thrust_estimator.core.estimator import EstimatorParams
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.plant import Plant, PlantParams, ScenarioSpec
from thrust_estimator.core.propeller import OpenWaterPropeller
from thrust_estimator.core.series import SOURCE_KEYS, SeriesChoice, merge_propeller
from thrust_estimator.core.validation import (
    PARAM_SPEC,
    ParamSpec,
    check_fields,
    deep_merge,
    describe,
    in_range,
    param,
    positive,
    unknown_key,
)

__all__ = [
    "JOINTS_KEY",
    "NODES",
    "PLANT_SIMULATOR_DEFAULTS",
    "PLANT_SIMULATOR_ONLY",
    "SIMULATOR_KEYS",
    "SIMULATOR_RATE_HZ",
    "JointSettings",
    "MultiJointSettings",
    "NodeParameter",
    "SimulatorConfig",
    "SimulatorSettings",
    "build_per_joint",
    "build_simulator_config",
    "check_joint_names",
    "check_series_edit",
    "gain_condition_text",
    "joint_overrides",
    "node_comments",
    "node_defaults",
    "node_parameters",
    "node_specs",
    "plant_part",
    "section_docs",
    "with_own_propeller",
]

T = TypeVar("T")


# -- node parameters: one source (describe() of the config classes) ------------------------------
INPUT_DEPTH = 20
"""Default depth of the nodes' input subscriptions: about 100 ms of samples at 200 Hz."""


@dataclass(frozen=True, slots=True)
class JointSettings:
    """Node-only settings of the estimator and the controller (read-only: fixed at start-up)."""

    joint_name: str = param(
        "propeller_shaft", doc="joint looked up in JointState.name (index 0 when name is empty)", kind="str"
    )
    input_depth: int = param(
        INPUT_DEPTH,
        doc="depth of the BEST_EFFORT input subscriptions (KEEP_LAST): 20 holds 100 ms at 200 Hz;"
        " at 1 kHz give 100",
        kind="int",
        low=1.0,
        high=10000.0,
    )

    def __post_init__(self) -> None:
        check_fields(self)


JOINTS_KEY = "joints"
"""Section of a multi-joint node's per-joint parameters: ``joints.<joint>.<key>`` overrides ``<key>``."""
_TOKEN = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


def check_joint_names(name: str, value: Any) -> tuple[str, ...]:
    """``value`` as a tuple of distinct joint names, each a ROS topic token (``port``, ``stbd_2``)."""
    if isinstance(value, str) or not isinstance(value, list | tuple):
        raise ParameterError(name, value, "must be a list of joint names")
    names = tuple(value)
    for joint in names:
        if not isinstance(joint, str) or not _TOKEN.fullmatch(joint):
            raise ParameterError(name, value, f"{joint!r} is not a name of letters, digits and _")
    if len(set(names)) != len(names):
        raise ParameterError(name, value, "must not repeat a joint")
    return names


@dataclass(frozen=True, slots=True)
class MultiJointSettings:
    """A node serving several joints of one JointState (read-only: fixed at start-up)."""

    joint_names: Any = param(
        (),
        doc="joints served by this node, each with its own topics <joint>/...; empty: joint_name alone"
        " (per-joint values: joints.<joint>.<key>)",
        kind="any",
        rule="a list of distinct names of letters, digits and _",
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_names", check_joint_names("joint_names", list(self.joint_names)))


def joint_overrides(
    node_name: str, joints: Sequence[str], values: Mapping[str, Any], *, exclude: Sequence[str] = ()
) -> list[NodeParameter]:
    """The per-joint parameters ``joints.<joint>.<key>`` among ``values`` (a node's overrides).

    Each takes the description and range of ``<key>``; a joint not in ``joints``, a key the node
    does not know, a read-only key or one of ``exclude`` (node-wide settings) is refused.
    """
    node = _node(node_name)
    specs = node_specs(node_name)
    fixed = {k for cls in node.read_only for k in describe(cls)} | set(exclude)
    prefix = JOINTS_KEY + "."
    out: list[NodeParameter] = []
    for name, value in values.items():
        if not name.startswith(prefix):
            continue
        joint, _, key = name[len(prefix) :].partition(".")
        if joint not in joints:
            raise ParameterError(name, value, f"joint {joint!r} is not one of joint_names {list(joints)}")
        spec = specs.get(key)
        if spec is None or key in fixed or any(key.startswith(x + ".") for x in fixed):
            raise unknown_key(name, value)
        out.append(NodeParameter.of(name, value, spec))
    return out


def with_own_propeller(parameters: Sequence[NodeParameter], own: Mapping[str, Any]) -> list[NodeParameter]:
    """``parameters`` with the defaults that ``own`` (a node's overrides, dotted) replaces declared empty.

    The rule of a parameter file over the shipped one
    (:func:`~thrust_estimator.core.series.merge_propeller`): where ``own`` names a series or gives
    tables or coefficients, the shipped propeller's characteristics are not used; here they are
    declared as ``[]`` ("not given", :func:`~thrust_estimator.core.series.drop_unset`), so that
    the node's parameters show the propeller it simulates.
    """
    defaults = config.unflatten({p.name: p.default for p in parameters})
    kept = config.flatten(merge_propeller(defaults, config.unflatten(dict(own))))
    return [
        dataclasses.replace(p, default=[]) if p.name not in kept and _characteristic(p.name) else p
        for p in parameters
    ]


def _characteristic(name: str) -> bool:
    """Is ``name`` a key of the propeller's tables or coefficients (``propeller.forward.j``...)?"""
    head, _, tail = name.partition(".")
    return head == "propeller" and tail.partition(".")[0] in SOURCE_KEYS


def check_series_edit(names: Collection[str], nested: Mapping[str, Any]) -> None:
    """Refuse a change of tables or coefficients (``names``, dotted) that a named series would ignore.

    ``nested`` is the candidate parameter set.  ``propeller.forward.j`` (or ``four_quadrant``,
    ``alpha1``...) is refused while ``propeller.series`` is set in it; ``joints.<joint>.propeller...``
    while that joint's series (its own, else the top-level one) is set; a top-level key of a
    multi-joint node only when no joint sets its own ``series: ""``.
    """
    joints = nested.get(JOINTS_KEY) or {}

    def own_series(section: Any) -> str | None:
        prop = section.get("propeller") if isinstance(section, Mapping) else None
        value = prop.get("series") if isinstance(prop, Mapping) else None
        return None if value is None else str(value)

    top = own_series(nested) or ""
    for name in names:
        scope, rest = "", name
        if name.startswith(JOINTS_KEY + "."):
            joint, _, rest = name[len(JOINTS_KEY) + 1 :].partition(".")
            scope = f"{JOINTS_KEY}.{joint}."
        if not _characteristic(rest):
            continue
        if scope:
            mine = own_series(joints.get(scope.split(".")[1]))
            series = top if mine is None else mine
        else:
            used = not top or any(own_series(j) == "" for j in joints.values())
            series = "" if used else top
        if series:
            raise ParameterError(
                name,
                config.flatten(nested).get(name),
                f"{scope}propeller.series is set ({series!r}): the node uses that series, not this value;"
                f' set {scope}propeller.series to "" in the same request to give it',
            )


def build_per_joint(
    build: Callable[[Mapping[str, Any]], T], nested: Mapping[str, Any], joints: Sequence[str]
) -> dict[str, T]:
    """``{joint: build(top-level values deep-merged with joints.<joint>)}``; errors name the joint's key."""
    top = {k: v for k, v in nested.items() if k != JOINTS_KEY}
    own = nested.get(JOINTS_KEY) or {}
    out: dict[str, T] = {}
    for joint in joints:
        mine = own.get(joint) or {}
        try:
            base = merge_propeller(top, mine)  # the joint's own propeller replaces the top-level one
        except ParameterError as err:
            raise ParameterError(f"{JOINTS_KEY}.{joint}.{err.name}", err.value, err.rule) from None
        try:
            out[joint] = build(deep_merge(base, mine))
        except ParameterError as err:
            if err.name in config.flatten(mine):
                raise ParameterError(f"{JOINTS_KEY}.{joint}.{err.name}", err.value, err.rule) from None
            raise
    return out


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


@dataclass(frozen=True, slots=True)
class _Node:
    classes: tuple[type, ...]  # dataclasses whose describe() lists the node's parameters
    read_only: tuple[type, ...]  # of these, the ones fixed at start-up
    defaults: Callable[[], dict[str, Any]]  # nested defaults of every parameter
    sections: tuple[tuple[str, type], ...] = ()  # (key, dataclass) of sections the classes do not describe


def _with_series(defaults: dict[str, Any]) -> dict[str, Any]:
    """``defaults`` with ``propeller.series`` and ``propeller.pitch_ratio`` (empty: the given tables)."""
    return deep_merge({"propeller": _dataclass_defaults(SeriesChoice)}, defaults)


def _estimator_defaults() -> dict[str, Any]:
    shipped = config.load_default_params(config.ESTIMATOR_NODE)
    # every key of config/estimator.yaml, plus the core's optional sections at their defaults
    core = _with_series(deep_merge(EstimatorParams.from_mapping(shipped).to_mapping(), shipped))
    return {**_dataclass_defaults(JointSettings), **_dataclass_defaults(MultiJointSettings), **core}


def _controller_defaults() -> dict[str, Any]:
    shipped = _with_series(config.load_default_params(config.CONTROLLER_NODE))
    return {**_dataclass_defaults(JointSettings), **shipped}


_NO_TABLES: dict[str, Any] = {"propeller": {d: {"j": [], "kt": [], "kq": []} for d in ("forward", "reverse")}}
"""The plant's open-water tables, not given: the plant takes its four-quadrant coefficients."""


def _plant_simulator_defaults() -> dict[str, Any]:
    defaults = deep_merge(
        PLANT_SIMULATOR_DEFAULTS,
        deep_merge(_with_series(config.load_default_params(config.PLANT_NODE)), _NO_TABLES),
    )
    own = {**_dataclass_defaults(SimulatorSettings), **_dataclass_defaults(MultiJointSettings)}
    for key in PLANT_SIMULATOR_ONLY:
        defaults.setdefault(key, own[key])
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
    return {k: s.describe() for k, s in node_specs(node_name).items()}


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
    out: list[NodeParameter] = []
    for name, default in config.flatten(node.defaults()).items():
        spec = specs.get(name)
        if spec is None:  # a key of the defaults no config class declares
            raise unknown_key(name, default)
        out.append(NodeParameter.of(name, default, spec, read_only=name in fixed))
    return out


# -- controller ----------------------------------------------------------------------------------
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
    joint_name: str = param("propeller_shaft", doc="joint name of shaft/state (JointState.name)", kind="str")
    lockstep: bool = param(
        False,
        doc="step k+1 waits for a motor/torque_command after step k (from the first command on)",
        kind="bool",
    )
    lockstep_timeout: float = param(
        0.5,
        doc="wall time a lockstep step waits for its command, then goes on (lockstep_timeouts)",
        unit="s",
        low=0.0,
        high=60.0,
        low_open=True,
    )

    def __post_init__(self) -> None:
        positive("real_time_factor", self.real_time_factor)  # "> 0" before the range, as the node always said
        check_fields(self)


SIMULATOR_KEYS = (*describe(SimulatorSettings), *describe(MultiJointSettings))
"""The node's own keys (:class:`SimulatorSettings`), taken out before the rest builds the PlantParams."""
PLANT_SIMULATOR_ONLY = ("publish_setpoint", "joint_name", "lockstep", "lockstep_timeout", "joint_names")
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
SIMULATOR_NODE_WIDE = ("rate_hz", "real_time_factor", "publish_clock", "lockstep", "lockstep_timeout")
"""Settings of the whole plant_simulator node: no restart on change, not per joint."""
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
    from thrust_estimator.config.scenario import load_scenario

    params = PlantParams.from_mapping({k: v for k, v in nested.items() if k not in SIMULATOR_KEYS})
    in_range("rate_hz", params.rate_hz, *SIMULATOR_RATE_HZ)
    own = describe(SimulatorSettings)
    settings = SimulatorSettings(**{k: nested[k] for k in own if k in nested})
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
    return {k: v for k, v in source.items() if k not in SIMULATOR_NODE_WIDE}


# -- the three nodes ---------------------------------------------------------------------------------
NODES: dict[str, _Node] = {
    config.ESTIMATOR_NODE: _Node(
        (JointSettings, MultiJointSettings, EstimatorParams),
        (JointSettings, MultiJointSettings),
        _estimator_defaults,
        (("propeller", SeriesChoice),),
    ),
    config.CONTROLLER_NODE: _Node(
        (JointSettings, ControllerConfig),
        (JointSettings,),
        _controller_defaults,
        (("propeller", SeriesChoice),),
    ),
    config.PLANT_NODE: _Node(
        (SimulatorSettings, MultiJointSettings, PlantParams),
        (MultiJointSettings,),
        _plant_simulator_defaults,
        (
            ("propeller", OpenWaterPropeller),
            ("propeller", FourQuadrantPropeller),
            ("propeller", SeriesChoice),
        ),
    ),
}
"""The three nodes by node name: their parameter classes and defaults."""
