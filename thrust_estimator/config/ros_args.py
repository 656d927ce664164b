"""The ``--ros-args`` of a node process, checked before ``rclpy.init`` (no rclpy here).

rclpy ends a node with an ``RCLError`` traceback when a ``--params-file`` does not exist or
is not YAML, and a key no node declares is silently ignored. :func:`check_ros_args` reads
each ``--params-file`` with :func:`thrust_estimator.config.read_yaml`, takes the sections
that apply to the node's fully qualified name (rcl's rules: ``/**``, ``/*``, ``/ns/name``,
``name`` for ``/name``) and refuses a key the node does not declare, naming the file; a
``-p key:=value`` for an unknown key is refused the same way. A file with no section for the
node is a warning (its parameters keep their defaults), not an error: one file may hold the
sections of several nodes.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field

from thrust_estimator.config import flatten, read_yaml
from thrust_estimator.core.errors import InputError, ParameterError, in_file
from thrust_estimator.core.series import check_own_propeller
from thrust_estimator.core.validation import unknown_key

__all__ = [
    "ROS_OWN_PARAMETERS",
    "RosArgs",
    "check_ros_args",
    "file_of",
    "fully_qualified_name",
    "parse_ros_args",
    "section_applies",
]

ROS_OWN_PARAMETERS = ("use_sim_time", "start_type_description_service")
"""Parameters rclpy declares on every node (besides ``qos_overrides.*``)."""
_ROS_OWN_PREFIXES = ("qos_overrides.",)
_PARAMS = "ros__parameters"


@dataclass
class RosArgs:
    """What a node's ``--ros-args`` say about its name and parameters."""

    params_files: list[str] = field(default_factory=list)
    overrides: list[tuple[str, str, str]] = field(default_factory=list)
    """``(node prefix or '', name, value text)`` of each ``-p``."""
    node_name: str | None = None
    namespace: str | None = None


def parse_ros_args(argv: Sequence[str]) -> RosArgs:
    """The params files, ``-p`` overrides and ``__node``/``__ns`` remaps of every ``--ros-args``."""
    out = RosArgs()
    in_ros = False
    items = list(argv)
    i = 0
    while i < len(items):
        arg = items[i]
        i += 1
        if arg == "--ros-args":
            in_ros = True
            continue
        if not in_ros:
            continue
        if arg == "--":
            in_ros = False
            continue
        value = items[i] if i < len(items) else None
        if arg == "--params-file" and value is not None:
            out.params_files.append(value)
            i += 1
        elif arg in ("-p", "--param") and value is not None:
            rule, _, text = value.partition(":=")
            prefix, _, name = rule.rpartition(":")
            out.overrides.append((prefix, name, text))
            i += 1
        elif arg in ("-r", "--remap") and value is not None:
            rule, _, target = value.partition(":=")
            rule = rule.rpartition(":")[2] if rule.count(":") else rule
            if rule in ("__node", "__name"):
                out.node_name = target
            elif rule == "__ns":
                out.namespace = target
            i += 1
    return out


def fully_qualified_name(node_name: str, args: RosArgs) -> str:
    """``/ns/name`` of the node after the remaps of ``args``."""
    name = args.node_name or node_name
    ns = (args.namespace or "/").strip("/")
    return f"/{ns}/{name}" if ns else f"/{name}"


def _pattern(key: str) -> re.Pattern[str]:
    parts = []
    for token in ("/" + key.lstrip("/")).split("/")[1:]:
        if token == "**":
            parts.append("(/[^/]+)*")
        else:
            parts.append("/" + "[^/]+".join(re.escape(t) for t in token.split("*")))
    return re.compile("".join(parts))


def section_applies(key: str, fqn: str) -> bool:
    """Does the node-name key ``key`` of a params file apply to the node ``fqn`` (rcl's wildcards)?"""
    return _pattern(str(key)).fullmatch(fqn) is not None


def _known(name: str, declared: Collection[str]) -> bool:
    return name in declared or name in ROS_OWN_PARAMETERS or name.startswith(_ROS_OWN_PREFIXES)


def _file_sections(path: str, fqn: str) -> list[tuple[str, Mapping[str, object]]]:
    data = read_yaml(path)
    if data is None:
        return []
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: top level must be a mapping of node names")
    out: list[tuple[str, Mapping[str, object]]] = []
    for key, body in data.items():
        if not section_applies(str(key), fqn):
            continue
        params = body.get(_PARAMS) if isinstance(body, Mapping) else None
        if not isinstance(params, Mapping):
            raise InputError(f"{path}: '{key}' must hold a '{_PARAMS}' mapping")
        out.append((str(key), params))
    return out


def check_ros_args(argv: Sequence[str], node_name: str, declared: Collection[str]) -> list[str]:
    """Check ``argv``'s params files and ``-p`` overrides for the node; return the warnings.

    Raises InputError (a file that is missing, not YAML, badly laid out) or ParameterError
    ("is not a known parameter", its text prefixed with the file) for what rclpy would end
    with a traceback or silently ignore. ``declared`` are the node's dotted parameter names.
    """
    args = parse_ros_args(argv)
    fqn = fully_qualified_name(node_name, args)
    warnings: list[str] = []
    for path in args.params_files:
        sections = _file_sections(path, fqn)
        if not sections:
            data = read_yaml(path)
            keys = ", ".join(str(k) for k in data) if isinstance(data, Mapping) and data else "none"
            warnings.append(
                f"warning: {path}: no section for node '{fqn}' (node keys in the file: {keys});"
                " its parameters keep their defaults"
            )
        for _key, params in sections:
            for name, value in flatten(params).items():
                if not _known(name, declared):
                    raise _in_file(path, unknown_key(name, value))
            try:
                check_own_propeller(params.get("propeller") if isinstance(params, Mapping) else None)
            except ParameterError as exc:
                raise _in_file(path, exc) from None
    for prefix, name, text in args.overrides:
        if prefix and not section_applies(prefix, fqn):
            continue
        if not _known(name, declared):
            raise unknown_key(name, text)
    return warnings


class _FileParameterError(ParameterError):
    """A ParameterError whose text names the params file it came from."""

    def __init__(self, path: str, name: str, value: object, rule: str) -> None:
        super().__init__(name, value, rule)
        self.path = path

    def __str__(self) -> str:
        return in_file(self.path, super().__str__())

    def __reduce__(self) -> tuple[type, tuple[str, str, object, str]]:  # type: ignore[override]
        return (type(self), (self.path, self.name, self.value, self.rule))


def _in_file(path: str, exc: ParameterError) -> ParameterError:
    return _FileParameterError(path, exc.name, exc.value, exc.rule)


def file_of(argv: Sequence[str], node_name: str, name: str) -> str | None:
    """The last params file of ``argv`` that sets ``name`` (or a key under it) for the node (rclpy: the
    last one wins), if any."""
    args = parse_ros_args(argv)
    fqn = fully_qualified_name(node_name, args)
    found = None
    for path in args.params_files:
        try:
            sections = _file_sections(path, fqn)
        except InputError:
            continue
        if any(k == name or k.startswith(name + ".") for _key, params in sections for k in flatten(params)):
            found = path
    if any(n == name and (not p or section_applies(p, fqn)) for p, n, _t in args.overrides):
        return None  # a -p wins over every file
    return found
