"""The three nodes in one process: plant simulator, controller, estimator on one executor.

:func:`make_graph` starts a :class:`RosHarness` (private Context, discovery
OFF by default) and adds the nodes built from their classes with the same
arguments a process gets on its command line (``--ros-args -r __ns:=/port
-r shaft/state:=/joint_states --params-file F -p name:=value``), given to
each node as its own ``cli_args``. Without a params file a node runs on the
shipped YAML (config/<executable>.yaml), which is also its default.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rclpy.node import Node

from thrust_estimator.nodes.controller import ControllerNode
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode
from thrust_estimator.testing.harness import RosHarness

__all__ = [
    "EXECUTABLES",
    "NODE_CLASSES",
    "NodeGraph",
    "make_graph",
    "node_overrides",
    "ros_args",
    "shipped_params_file",
]

EXECUTABLES = ("plant_simulator", "estimator", "controller")
"""The executables of the package, in start order."""

NODE_CLASSES: Mapping[str, Callable[..., Node]] = {
    "plant_simulator": PlantSimulatorNode,
    "estimator": EstimatorNode,
    "controller": ControllerNode,
}

ParamValue = bool | int | float | str | Sequence[float] | Sequence[str]


def shipped_params_file(executable: str) -> Path:
    """The shipped YAML of ``executable`` (config/<executable>.yaml of the source tree or the install)."""
    from thrust_estimator import config

    directory = Path(config.config_dir())
    path = directory / f"{executable}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"no shipped parameter file {path}")
    return path


def _param_text(value: ParamValue) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, int | float):
        return repr(float(value)) if isinstance(value, float) else str(value)
    return "[" + ", ".join(_param_text(v) for v in value) + "]"


def ros_args(
    *,
    namespace: str | None = None,
    remaps: Mapping[str, str] | None = None,
    params_file: Path | str | None = None,
    parameters: Mapping[str, ParamValue] | None = None,
    use_sim_time: bool = False,
) -> list[str]:
    """The ``--ros-args ...`` list of one node: namespace, remaps, params file, ``-p`` overrides."""
    args = ["--ros-args"]
    if namespace:
        args += ["-r", f"__ns:={namespace if namespace.startswith('/') else '/' + namespace}"]
    for src, dst in (remaps or {}).items():
        args += ["-r", f"{src}:={dst}"]
    if params_file is not None:
        args += ["--params-file", str(params_file)]
    overrides: dict[str, ParamValue] = dict(parameters or {})
    if use_sim_time:
        overrides.setdefault("use_sim_time", True)
    for name, value in overrides.items():
        args += ["-p", f"{name}:={_param_text(value)}"]
    return args


@dataclass
class NodeGraph:
    """A running in-process graph: the harness and its nodes by executable name."""

    ros: RosHarness
    nodes: dict[str, Any] = field(default_factory=dict)
    namespace: str = ""

    def topic(self, name: str) -> str:
        """``name`` under the graph's namespace (``thrust/estimate`` -> ``/port/thrust/estimate``)."""
        if name.startswith("/"):
            return name
        return f"{self.namespace.rstrip('/')}/{name}" if self.namespace else f"/{name}"

    @property
    def plant(self) -> PlantSimulatorNode:
        """The plant simulator node."""
        node: PlantSimulatorNode = self.nodes["plant_simulator"]
        return node

    @property
    def estimator(self) -> EstimatorNode:
        """The estimator node."""
        node: EstimatorNode = self.nodes["estimator"]
        return node

    @property
    def controller(self) -> ControllerNode:
        """The controller node."""
        node: ControllerNode = self.nodes["controller"]
        return node


@contextmanager
def make_graph(
    *,
    executables: Sequence[str] = EXECUTABLES,
    params_files: Mapping[str, Path | str] | None = None,
    parameters: Mapping[str, Mapping[str, ParamValue]] | None = None,
    namespace: str | None = None,
    remaps: Mapping[str, str] | None = None,
    use_sim_time: bool = False,
    domain_id: int | None = None,
    discovery: str | None = "OFF",
    ros: RosHarness | None = None,
) -> Iterator[NodeGraph]:
    """Bring up ``executables`` in one process; yield the :class:`NodeGraph`; tear it down.

    ``params_files`` and ``parameters`` are keyed by executable name. With
    ``use_sim_time`` the plant publishes ``/clock`` (``publish_clock: true``), runs in
    lockstep with the controller (``lockstep: true``, when there is one) and the
    other nodes and the helper node follow it; set the pace with
    ``parameters={"plant_simulator": {"real_time_factor": 5.0}}``. With ``ros`` (another
    graph's ``.ros``) the nodes join that harness (its Context and executor; ``domain_id``,
    ``discovery`` and ``use_sim_time`` of the harness stay as they are): several graphs, for
    example one per thruster namespace, talk to each other in one process.
    """
    unknown = sorted(set(executables) - set(NODE_CLASSES))
    if unknown:
        raise ValueError(f"unknown executables {unknown}: known are {list(NODE_CLASSES)}")
    joined = ros is not None
    with ExitStack() as stack:
        if ros is None:
            ros = stack.enter_context(RosHarness(domain_id, discovery=discovery, use_sim_time=use_sim_time))
        graph = NodeGraph(ros, namespace=ros_args_namespace(namespace))
        for exe in executables:
            params = node_overrides(exe, executables, parameters, use_sim_time)
            cli = ros_args(
                namespace=namespace,
                remaps=remaps,
                params_file=(params_files or {}).get(exe, shipped_params_file(exe)),
                parameters=params,
                use_sim_time=use_sim_time and exe != "plant_simulator",
            )
            graph.nodes[exe] = ros.add(NODE_CLASSES[exe](context=ros.context, cli_args=cli))
        try:
            yield graph
        finally:
            if joined:  # the host harness lives on: take this graph's nodes out of it
                for node in graph.nodes.values():
                    ros.remove(node)


def node_overrides(
    executable: str,
    executables: Sequence[str],
    parameters: Mapping[str, Mapping[str, ParamValue]] | None,
    use_sim_time: bool,
) -> dict[str, ParamValue]:
    """The ``-p`` overrides of ``executable``: the given ones, and under sim time the plant's clock.

    Under ``use_sim_time`` the plant publishes ``/clock`` and, with a controller in the graph,
    runs in lockstep with it (``lockstep: true``: a step waits for the command of the one
    before), so a loaded machine slows the simulation instead of dropping samples.
    """
    params = dict((parameters or {}).get(executable, {}))
    if use_sim_time and executable == "plant_simulator":
        params.setdefault("publish_clock", True)
        params.setdefault("lockstep", "controller" in executables)
    return params


def ros_args_namespace(namespace: str | None) -> str:
    """``namespace`` as an absolute name (``port`` -> ``/port``; None -> empty)."""
    if not namespace:
        return ""
    return namespace if namespace.startswith("/") else "/" + namespace
