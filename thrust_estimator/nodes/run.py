"""The ``main`` of a node process: the ``--ros-args`` checked, rclpy initialised, spun, shut down."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

from rclpy.exceptions import ParameterException
from rclpy.node import Node

from thrust_estimator.config.parameters import node_parameters
from thrust_estimator.config.ros_args import check_ros_args, file_of
from thrust_estimator.core.errors import ParameterError, ThrustEstimatorError, in_file

__all__ = ["run_node"]


def run_node(
    factory: Callable[[], Node], args: Sequence[str] | None = None, *, node_name: str | None = None
) -> int:
    """Init rclpy, spin the node from ``factory`` until Ctrl-C or SIGTERM, shut down; return the exit status.

    With ``node_name`` (the node's own name, :func:`~thrust_estimator.config.parameters.node_parameters`)
    the ``--ros-args`` are checked first (:func:`~thrust_estimator.config.ros_args.check_ros_args`):
    a params file that is missing, not YAML or holds a key the node does not declare, and a
    ``-p`` of an unknown key, end the node with one ``error:`` line naming the file and key;
    a params file with no section for the node is one ``warning:`` line. A configuration
    error at start-up (a ParameterError, or rclpy refusing a value outside a declared range)
    is printed as one line (naming the params file that set the key) and gives exit status 2.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.impl.implementation_singleton import rclpy_implementation

    argv = list(args) if args is not None else list(sys.argv)
    if node_name is not None:
        try:
            declared = [p.name for p in node_parameters(node_name)]
            for warning in check_ros_args(argv, node_name, declared):
                print(warning, file=sys.stderr)
        except ThrustEstimatorError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    try:
        rclpy.init(args=argv)
    except rclpy_implementation.RCLError as exc:
        print(f"error: invalid --ros-args: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    node: Node | None = None
    try:
        node = factory()
        rclpy.spin(node)
    except (ThrustEstimatorError, ParameterException) as exc:
        path = _params_file_of(exc, argv, node_name)
        print(f"error: {in_file(path, str(exc)) if path else exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except rclpy_implementation.RCLError:
        # SIGINT/SIGTERM shut the context down between two waits of the executor: a clean stop
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _params_file_of(exc: Exception, argv: Sequence[str], node_name: str | None) -> str | None:
    """The params file of ``argv`` that set the parameter ``exc`` is about, if one did."""
    if node_name is None:
        return None
    # rclpy's ParameterException text ends with ": <parameter name>"
    name = exc.name if isinstance(exc, ParameterError) else str(exc).rpartition(": ")[2]
    return file_of(argv, node_name, name)
