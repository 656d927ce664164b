"""Named scenarios (``config/scenarios/*.yaml``) and the plant parameters file, loaded and validated.

A scenario file is one YAML mapping (no ROS node layout)::

    description: "001 Figs. 13-14: trapezoidal U and omega, all four quadrants"
    duration: 50.0                 # [s]
    surge_speed: {type: trapezoid, ...}   # towing carriage U(t) [m/s]  (or free_running: true)
    shaft_speed: {type: ...}       # omega_ref(t) [rad/s] -> drive_mode speed
    motor_torque: {type: ...}      # Q_m command(t) [N m]  -> drive_mode torque
    thrust_setpoint: {type: ...}   # T_d(t) [N], for a controller (optional)
    drive_mode: speed              # optional; inferred from the profile given
    initial_shaft_speed: 0.0       # [rad/s], torque mode (optional)
    initial_surge_speed: 0.0       # [m/s], free running (optional)
    losses: {wake_screen: {enabled: true}}   # merged over the plant's `losses`
    noise: {enabled: true}         # merged over the plant's `noise`
    plant_overrides: {...}         # anything else, merged over the plant parameters

Profiles are those of :mod:`thrust_estimator.core.profiles`.  The scenario's
name is the file stem.  Every error names the file, the dotted key, the value
and the rule (:class:`ParamsFileError`); an unknown name raises
:class:`UnknownScenarioError`, which lists the known ones.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from thrust_estimator.config.params_file import PLANT_NODE, config_dir, load_params_file, read_yaml
from thrust_estimator.core.errors import InputError, ParameterError, ThrustEstimatorError
from thrust_estimator.core.losses import LossParams, NoiseParams
from thrust_estimator.core.plant import PlantParams, ScenarioSpec
from thrust_estimator.core.profiles import profile_from_mapping
from thrust_estimator.core.series import merge_propeller
from thrust_estimator.core.validation import deep_merge, unknown_key

__all__ = [
    "PLANT_NODE",
    "ParamsFileError",
    "UnknownScenarioError",
    "default_plant_file",
    "list_scenarios",
    "load_plant_params",
    "load_scenario",
    "scenarios_dir",
]


_PROFILE_KEYS = ("surge_speed", "shaft_speed", "motor_torque", "thrust_setpoint")
_KEYS = {
    "name",
    "description",
    "duration",
    "free_running",
    "drive_mode",
    "initial_shaft_speed",
    "initial_surge_speed",
    "losses",
    "noise",
    "plant_overrides",
    *_PROFILE_KEYS,
}


class ParamsFileError(ParameterError):
    """A value in a YAML file broke a rule: ``"<file>: <key> = <value>: <rule>"``, one line."""

    def __init__(self, path: str | Path, name: str, value: object, rule: str) -> None:
        super().__init__(name, value, rule)
        self.path = str(path)
        self.args = (f"{self.path}: {self.args[0]}",)

    def __reduce__(self) -> tuple[type, tuple[str, str, object, str]]:  # type: ignore[override]
        return (type(self), (self.path, self.name, self.value, self.rule))


class UnknownScenarioError(ThrustEstimatorError, LookupError):
    """No scenario of that name; ``.known`` lists the names there are."""

    def __init__(self, name: str, known: list[str]) -> None:
        self.name = name
        self.known = list(known)
        listed = ", ".join(self.known) or "none"
        super().__init__(f"unknown scenario {name!r}; known scenarios: {listed}")

    def __reduce__(self) -> tuple[type, tuple[str, list[str]]]:
        return (type(self), (self.name, self.known))


def scenarios_dir() -> Path:
    """The folder of the shipped scenarios, ``config_dir()/scenarios``."""
    return config_dir() / "scenarios"


def default_plant_file() -> Path:
    """The shipped plant parameters, ``config_dir()/plant_simulator.yaml``."""
    return config_dir() / "plant_simulator.yaml"


def list_scenarios() -> list[str]:
    """Names (file stems) of the scenarios in ``config_dir()/scenarios``, sorted."""
    folder = scenarios_dir()
    if not folder.is_dir():
        return []
    return sorted(p.stem for p in folder.glob("*.yaml") if p.is_file())


def _resolve(name_or_path: str | Path) -> Path:
    text = str(name_or_path)
    p = Path(text)
    if isinstance(name_or_path, Path) or text.endswith((".yaml", ".yml")) or "/" in text or "\\" in text:
        if not p.is_file():
            raise InputError(f"{p}: scenario file not found")
        return p
    cand = scenarios_dir() / f"{text}.yaml"
    if not cand.is_file():
        raise UnknownScenarioError(text, list_scenarios())
    return cand


def _flat_keys(data: Mapping[str, Any], prefix: str = "") -> set[str]:
    out: set[str] = set()
    for k, v in data.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        out.add(key)
        if isinstance(v, Mapping):
            out |= _flat_keys(v, key)
    return out


def load_scenario(name_or_path: str | Path) -> ScenarioSpec:
    """Load a scenario by name (``config/scenarios/<name>.yaml``) or from a path to a .yaml file.

    Raises :class:`UnknownScenarioError` for an unknown name, :class:`InputError`
    for a missing or malformed file, :class:`ParamsFileError` for a bad value.
    """
    path = _resolve(name_or_path)
    data = read_yaml(path)

    def fail(key: str, value: object, rule: str) -> ParamsFileError:
        return ParamsFileError(path, key, value, rule)

    if not isinstance(data, Mapping):
        raise fail("<top level>", data, "must be a mapping of scenario keys")
    for key in data:
        if key not in _KEYS:
            raise fail(str(key), data[key], unknown_key(str(key), data[key]).rule)
    for key in ("description", "duration"):
        if key not in data:
            raise fail(key, None, "is required")
    try:
        profiles = {k: profile_from_mapping(data[k], k) for k in _PROFILE_KEYS if data.get(k) is not None}
        losses = data.get("losses") or {}
        noise = data.get("noise") or {}
        if not isinstance(losses, Mapping):
            raise ParameterError("losses", losses, "must be a mapping")
        if not isinstance(noise, Mapping):
            raise ParameterError("noise", noise, "must be a mapping")
        LossParams.from_mapping(losses, "losses")
        NoiseParams.from_mapping(noise, "noise")
        plant_overrides = data.get("plant_overrides") or {}
        if not isinstance(plant_overrides, Mapping):
            raise ParameterError("plant_overrides", plant_overrides, "must be a mapping")
        mode = data.get("drive_mode")
        if mode is None:
            has_ref = "shaft_speed" in profiles
            has_torque = "motor_torque" in profiles
            if has_ref and has_torque:
                raise ParameterError(
                    "drive_mode", None, "is required when both shaft_speed and motor_torque are given"
                )
            mode = "speed" if has_ref else ("torque" if has_torque else None)
        elif mode not in ("torque", "speed"):
            raise ParameterError("drive_mode", mode, "must be one of 'torque', 'speed'")
        if mode == "speed" and "shaft_speed" not in profiles:
            raise ParameterError("shaft_speed", None, "is required with drive_mode: speed")
        overrides: dict[str, Any] = deep_merge({}, plant_overrides)
        if losses:
            overrides = deep_merge(overrides, {"losses": losses})
        if noise:
            overrides = deep_merge(overrides, {"noise": noise})
        if mode is not None:
            overrides = deep_merge(overrides, {"drive": {"mode": mode}})
        name = data.get("name", path.stem)
        spec = ScenarioSpec(
            name=name,
            duration=data["duration"],
            description=data["description"],
            free_running=data.get("free_running", False),
            initial_shaft_speed=data.get("initial_shaft_speed", 0.0),
            initial_surge_speed=data.get("initial_surge_speed", 0.0),
            losses=losses,
            noise=noise,
            plant_overrides=overrides,
            **profiles,
        )
    except ParamsFileError:
        raise
    except ParameterError as err:
        raise fail(err.name, err.value, err.rule) from None
    _check_overrides(path, plant_overrides, overrides)
    return spec


def _check_overrides(path: Path, written: Mapping[str, Any], overrides: Mapping[str, Any]) -> None:
    """Validate the overrides against the shipped plant; blame the scenario file for its own keys."""
    if not overrides:
        return
    try:
        base = load_params_file(default_plant_file(), PLANT_NODE)
    except ThrustEstimatorError:
        return  # the plant file's own problem, reported when it is loaded
    try:
        PlantParams.from_mapping(deep_merge(base, overrides))
    except ParameterError as err:
        keys = _flat_keys(overrides)
        if err.name in keys or any(
            err.name.startswith(k + ".") or err.name.startswith(k + "[") for k in keys
        ):
            key = f"plant_overrides.{err.name}" if err.name in _flat_keys(written) else err.name
            raise ParamsFileError(path, key, err.value, err.rule) from None


def load_plant_params(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> PlantParams:
    """The plant parameters of node ``plant_simulator`` in ``path`` (default ``config/plant_simulator.yaml``).

    A user's file is deep-merged over the shipped defaults, so it needs to hold
    only what differs (as ``replay --params`` and the nodes treat their files).
    ``overrides`` (a scenario's ``plant_overrides``) are deep-merged over the
    file's values.  A bad value raises :class:`ParamsFileError` naming the file,
    the dotted key, the value and the rule.
    """
    default = default_plant_file()
    p = Path(path) if path is not None else default
    nested = load_params_file(p, PLANT_NODE)
    if p != default:
        try:
            base = merge_propeller(load_params_file(default, PLANT_NODE), nested)
        except ParameterError as err:
            raise ParamsFileError(p, err.name, err.value, err.rule) from None
        nested = deep_merge(base, nested)
    if overrides:
        nested = deep_merge(nested, overrides)
    try:
        return PlantParams.from_mapping(nested)
    except ParameterError as err:
        raise ParamsFileError(p, err.name, err.value, err.rule) from None
