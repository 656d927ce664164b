"""Parameter files in the ROS 2 layout, read and written without rclpy.

A parameter file holds, per node, ``<node>: {ros__parameters: {...}}``; the
node key may be the bare node name, ``/name``, a namespaced ``/ns/name`` or
the wildcard ``/**``. The same file drives a live node (``--ros-args
--params-file``) and the offline commands (``thrust-estimator replay
--params``). Values stay nested here; nodes flatten them to dotted ROS
parameter names with :func:`flatten`.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import yaml

from thrust_estimator.core.errors import InputError
from thrust_estimator.core.validation import deep_merge

__all__ = [
    "CONTROLLER_NODE",
    "DEFAULT_FILES",
    "ESTIMATOR_NODE",
    "PLANT_NODE",
    "config_dir",
    "deep_merge",
    "flatten",
    "load_default_params",
    "load_params_file",
    "node_key",
    "read_yaml",
    "render_params_file",
    "unflatten",
    "write_params_file",
    "yaml_float",
]

ESTIMATOR_NODE = "thrust_estimator"
"""The node name of the estimator (executable ``estimator``): the key of its params-file section."""
CONTROLLER_NODE = "shaft_speed_controller"
"""The node name of the shaft-speed controller (executable ``controller``)."""
PLANT_NODE = "plant_simulator"
"""The node name of the plant simulator (executable ``plant_simulator``)."""

#: Node name -> shipped parameter file in :func:`config_dir`.
DEFAULT_FILES: dict[str, str] = {
    PLANT_NODE: "plant_simulator.yaml",
    ESTIMATOR_NODE: "estimator.yaml",
    CONTROLLER_NODE: "controller.yaml",
}

_PACKAGE = "thrust_estimator"


def config_dir() -> Path:
    """Return the folder of the shipped YAML files.

    Looked up in this order: ``$THRUST_ESTIMATOR_CONFIG_DIR``; ``config/`` beside
    the package (a source checkout or an editable install); the install prefix's
    ``share/thrust_estimator/config`` (colcon or pip install); the ament index.
    """
    env = os.environ.get("THRUST_ESTIMATOR_CONFIG_DIR")
    candidates: list[Path] = [Path(env)] if env else []
    here = Path(__file__).resolve().parent.parent  # the thrust_estimator package
    candidates.append(here.parent / "config")
    # <prefix>/lib/pythonX.Y/site-packages/thrust_estimator -> <prefix>/share/...
    for parent in here.parents:
        candidates.append(parent / "share" / _PACKAGE / "config")
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / _PACKAGE / "config")
    for cand in candidates:
        if (cand / "estimator.yaml").is_file() or (cand / "scenarios").is_dir():
            return cand
    raise InputError("cannot find the thrust_estimator config folder; set THRUST_ESTIMATOR_CONFIG_DIR")


def read_yaml(path: str | Path) -> Any:
    """Read one YAML document; a missing or malformed file raises InputError naming it."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{p}: cannot read ({exc.strerror or exc})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise InputError(f"{p}:{where} is not valid YAML ({getattr(exc, 'problem', exc)})") from None


def node_key(node_name: str) -> str:
    """The key of a shipped parameter file: ``/**/<name>``, which applies under any namespace."""
    return "/**/" + node_name.strip("/").split("/")[-1]


def _node_keys(node_name: str) -> list[str]:
    bare = node_name.strip("/").split("/")[-1]
    full = "/" + node_name.strip("/")
    return [node_name, full, full.lstrip("/"), "/" + bare, bare, node_key(bare), "/**"]


def load_params_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """Return the nested ``ros__parameters`` of ``node_name`` in a ROS params file.

    Several matching keys (e.g. ``/**`` and the node's own) are merged, the
    node's own key winning, as ``rclpy`` does.
    """
    data = read_yaml(path)
    if not isinstance(data, Mapping):
        raise InputError(f"{path}: top level must be a mapping of node names")
    merged: dict[str, Any] = {}
    found = False
    for key in reversed(list(dict.fromkeys(_node_keys(node_name)))):
        section = data.get(key)
        if section is None:
            continue
        if not isinstance(section, Mapping) or not isinstance(section.get("ros__parameters"), Mapping):
            raise InputError(f"{path}: '{key}' must hold a 'ros__parameters' mapping")
        merged = deep_merge(merged, section["ros__parameters"])
        found = True
    if not found:
        known = ", ".join(str(k) for k in data) or "none"
        raise InputError(f"{path}: no parameters for node '{node_name}' (node keys in the file: {known})")
    return merged


def load_default_params(node_name: str) -> dict[str, Any]:
    """Return the shipped defaults of ``node_name`` (see :data:`DEFAULT_FILES`)."""
    try:
        name = DEFAULT_FILES[node_name]
    except KeyError:
        raise InputError(f"no default parameter file for node '{node_name}'") from None
    return load_params_file(config_dir() / name, node_name)


def flatten(nested: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested mappings to dotted keys: ``{'a': {'b': 1}} -> {'a.b': 1}``."""
    out: dict[str, Any] = {}
    for key, value in nested.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.update(flatten(value, name))
        else:
            out[name] = value
    return out


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Inverse of :func:`flatten`."""
    out: dict[str, Any] = {}
    for name, value in flat.items():
        node = out
        parts = name.split(".")
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise InputError(f"parameter '{name}' clashes with the value of '{part}'")
            node = child
        node[parts[-1]] = value
    return out


def _plain(value: Any) -> Any:
    """Convert numpy scalars/arrays and tuples to YAML-friendly builtins."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def write_params_file(
    path: str | Path,
    node_name: str,
    nested: Mapping[str, Any],
    *,
    overwrite: bool = False,
    header: str = "",
) -> Path:
    """Write ``nested`` as the ``ros__parameters`` of ``node_name``, atomically.

    The file is written to a temporary sibling and renamed into place, so a
    failure leaves no half-written file. An existing file is refused unless
    ``overwrite``.
    """
    p = Path(path)
    if p.exists() and not overwrite:
        raise InputError(f"{p}: exists (pass --overwrite to replace it)")
    if not p.parent.is_dir():
        raise InputError(f"{p}: folder {p.parent} does not exist")
    doc = {node_name: {"ros__parameters": _plain(nested)}}
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None, width=100)
    prefix = "".join(f"# {line}\n" for line in header.splitlines())
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(prefix + text)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


# -- commented parameter files (the shipped config/*.yaml) -----------------------------------------


def yaml_float(x: float, digits: int | None = None) -> str:
    """A float as YAML text that always holds a decimal point (ROS 2 reads ``1e-3`` or ``1`` as another type).

    ``1e-05 -> 1.0e-05``, ``0 -> 0.0``, ``inf -> .inf``; ``digits`` significant digits, or (None)
    the shortest text that reads back as the same float.
    """
    x = float(x)
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    if x == 0.0:
        return "0.0"
    mant, _, exp = (repr(x) if digits is None else f"{x:.{digits}g}").partition("e")
    if "." not in mant:
        mant += ".0"
    if exp and exp[0] not in "+-":
        exp = "+" + exp
    return f"{mant}e{exp}" if exp else mant


def _scalar(value: Any, number: Callable[[float], str]) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return number(value)
    text = str(value)
    plain = text and text.strip() == text and not re.search(r"[:#\[\]{},&*!|>'\"%@`]", text)
    return text if plain and yaml.safe_load(text) == text else json.dumps(text)


def _key(key: Any) -> str:
    """A mapping key as YAML text (quoted where YAML would read another type, e.g. ``on``)."""
    text = str(key)
    return (
        text if re.fullmatch(r"[A-Za-z_/][\w/]*", text) and yaml.safe_load(text) == text else json.dumps(text)
    )


def _value_lines(value: Any, indent: int, number: Callable[[float], str], per_line: int) -> list[str]:
    """The YAML text of one value: a scalar, or a flow list wrapped ``per_line`` items a line."""
    if not isinstance(value, (list, tuple)) and not hasattr(value, "tolist"):
        return [_scalar(value, number)]
    items = [_scalar(v, number) for v in _plain(value)]
    rows = [", ".join(items[i : i + per_line]) for i in range(0, len(items), per_line)] or [""]
    text = (",\n" + " " * (indent + 1)).join(rows)
    return f"[{text}]".split("\n")


def render_params_file(
    node_name: str,
    nested: Mapping[str, Any],
    comments: Mapping[str, str],
    *,
    sections: Mapping[str, str] | None = None,
    header: str = "",
    number: Callable[[float], str] = yaml_float,
    per_line: int = 6,
    column: int = 36,
) -> str:
    """The text of a parameter file of ``node_name`` holding ``nested``, each key commented.

    ``comments`` maps dotted keys to their one-line description (an end-of-line ``# comment``;
    a comment line above a value that spans lines), ``sections`` dotted sections to theirs;
    ``header`` becomes the leading ``#`` lines.  Top-level sections are set apart by a blank
    line.  Floats are written by ``number`` (default :func:`yaml_float`), lists as flow lists.
    """
    sections = sections or {}
    out = [f"# {line}".rstrip() for line in header.splitlines()]
    out += [f"{node_name}:", "  ros__parameters:"]

    def commented(text: str, comment: str) -> str:
        return f"{text.ljust(column - 1)} # {comment}" if comment else text

    def walk(mapping: Mapping[str, Any], prefix: str, indent: int) -> None:
        pad = " " * indent
        for key, value in mapping.items():
            name = f"{prefix}.{key}" if prefix else str(key)
            key = _key(key)
            if isinstance(value, Mapping):
                if not prefix and out[-1] != "  ros__parameters:":
                    out.append("")
                out.append(commented(f"{pad}{key}:", sections.get(name, "")))
                walk(value, name, indent + 2)
                continue
            lines = _value_lines(value, indent + len(str(key)) + 2, number, per_line)
            comment = comments.get(name, "")
            if len(lines) > 1:
                if comment:
                    out.append(f"{pad}# {comment}")
                out.append(f"{pad}{key}: {lines[0]}")
                out.extend(lines[1:])
            else:
                out.append(commented(f"{pad}{key}: {lines[0]}", comment))

    walk(nested, "", 4)
    return "\n".join(out) + "\n"
