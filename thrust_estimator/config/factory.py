"""Build an estimator or a controller from a parameter file.

A node's parameters are the shipped defaults (``config/<node>.yaml``, see
:data:`thrust_estimator.config.DEFAULT_FILES`) with a ROS params file merged
over them, so that a partial file changes only the keys it names.  Used by the
command line (simulate, replay, identify, demo), the demo and the benchmarks;
the core classes are imported on use.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from thrust_estimator import config
from thrust_estimator.config.params_file import CONTROLLER_NODE, ESTIMATOR_NODE
from thrust_estimator.core.errors import InputError, ParameterError, in_file
from thrust_estimator.core.series import merge_propeller

if TYPE_CHECKING:
    from thrust_estimator.core.controller import Controller
    from thrust_estimator.core.estimator import EstimatorParams
    from thrust_estimator.core.speed_aid import AnyEstimator

__all__ = [
    "CONTROLLER_NODE",
    "ESTIMATOR_NODE",
    "build_controller_for",
    "build_estimator_for",
    "load_estimator_params",
    "load_node_params",
]


def load_node_params(
    node_name: str, path: str | Path | None, option: str | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the shipped parameters of ``node_name`` with ``path`` merged over them, ``path``'s own or {}).

    With ``option`` (the command-line option that named the file, e.g.
    ``--params``), a missing file raises :class:`InputError` ``"<option> 'path':
    no such file"``; otherwise the file reader's error names it.  A file whose ``propeller``
    names a series or gives tables replaces the shipped propeller's characteristics
    (:func:`~thrust_estimator.core.series.merge_propeller`).
    """
    shipped = config.load_default_params(node_name)
    if path is None:
        return shipped, {}
    if option is not None and not Path(path).is_file():
        raise InputError(f"{option} {str(path)!r}: no such file")
    own = config.load_params_file(path, node_name)
    try:
        base = merge_propeller(shipped, own)
    except ParameterError as exc:
        raise InputError(f"{path}: {exc}") from None
    return config.deep_merge(base, own), own


def _where(node_name: str, path: str | Path | None) -> str:
    return f"shipped {config.DEFAULT_FILES[node_name]}" if path is None else str(path)


def build_controller_for(mode: str, params_file: str | Path | None = None) -> Controller:
    """Build the shaft-speed controller in ``mode`` from ``params_file`` (node ``shaft_speed_controller``).

    Without a file, the shipped defaults (config/controller.yaml) are used; the
    file's own ``mode`` is replaced by ``mode``.  An invalid configuration
    raises :class:`InputError` naming the mode, the file and the parameter.
    """
    from thrust_estimator.core.controller import build_controller

    nested, _ = load_node_params(CONTROLLER_NODE, params_file)
    try:
        return build_controller(config.deep_merge(nested, {"mode": mode}))
    except ParameterError as exc:
        raise InputError(f"--controller {mode} ({_where(CONTROLLER_NODE, params_file)}): {exc}") from None


def build_estimator_for(params_file: str | Path | None = None) -> AnyEstimator:
    """Build the thrust estimator from ``params_file`` (node ``thrust_estimator``) or the shipped defaults.

    Speed-aided when the file sets ``speed_aid.enabled: true``
    (:func:`thrust_estimator.core.speed_aid.build_estimator`).
    """
    from thrust_estimator.core.estimator import EstimatorParams
    from thrust_estimator.core.speed_aid import build_estimator

    nested, _ = load_node_params(ESTIMATOR_NODE, params_file)
    try:
        return build_estimator(EstimatorParams.from_mapping(nested))
    except ParameterError as exc:
        raise InputError(in_file(_where(ESTIMATOR_NODE, params_file), str(exc))) from None


def load_estimator_params(path: Path | None) -> EstimatorParams:
    """Defaults of config/estimator.yaml, overridden by ``path`` (node key thrust_estimator), validated.

    A missing file raises :class:`InputError` ``"--params 'path': no such file"``;
    an invalid parameter :class:`ParameterError` naming its dotted key.
    """
    from thrust_estimator.core.estimator import EstimatorParams

    return EstimatorParams.from_mapping(load_node_params(ESTIMATOR_NODE, path, "--params")[0])
