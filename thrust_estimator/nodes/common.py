"""Helpers shared by the three nodes: QoS, parameters, stamps, messages, diagnostics, main.

The QoS follows INTERFACE.md: publishers RELIABLE depth 10, subscribers
BEST_EFFORT depth 5, so every subscriber matches every publisher and a slow
consumer drops old samples instead of queueing them.

:class:`ParameterBinder` declares a node's parameters
(:func:`thrust_estimator.nodes.parameters.node_parameters`: default, description and range
from the ``describe()`` of its config classes) and keeps a validated, frozen configuration
built from them. A change at run time is validated as a whole (the candidate parameter set
goes through the same ``build`` function); a refused change is answered with the one-line
ParameterError text and the node keeps its last good configuration; a parameter the node
does not declare is refused as "is not a known parameter".
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, Generic, TypeVar

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from thrust_estimator.config import unflatten
from thrust_estimator.core.errors import ParameterError, ThrustEstimatorError
from thrust_estimator.core.validation import unknown_key
from thrust_estimator.nodes.parameters import NodeParameter, node_parameters
from thrust_estimator.nodes.ros_args import check_ros_args, file_of

__all__ = [
    "QOS_PUBLISHER",
    "QOS_SUBSCRIBER",
    "ParameterBinder",
    "descriptor",
    "diagnostic_level",
    "joint_state",
    "joint_velocity",
    "make_diagnostic_array",
    "make_diagnostic_status",
    "ns_to_stamp",
    "run_node",
    "stamp_to_ns",
    "twist_stamped",
    "wrench_stamped",
]

QOS_PUBLISHER = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
QOS_SUBSCRIBER = QoSProfile(
    depth=5, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST
)

T = TypeVar("T")

_NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp: Any) -> int:
    """Return a ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * _NS_PER_S + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Return integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(ns), _NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def make_diagnostic_status(
    name: str, level: int, message: str, values: Mapping[str, object]
) -> DiagnosticStatus:
    """Build a DiagnosticStatus; ``level`` is DiagnosticStatus.OK/WARN/ERROR/STALE."""
    status = DiagnosticStatus()
    status.name = name
    status.level = bytes([int(level)])
    status.message = message
    status.hardware_id = name
    status.values = [KeyValue(key=str(k), value=_text(v)) for k, v in values.items()]
    return status


def diagnostic_level(level: Any) -> int:
    """DiagnosticStatus levels are bytes constants in rclpy; return the int (an int passes)."""
    return level[0] if isinstance(level, bytes | bytearray) else int(level)


def make_diagnostic_array(
    stamp: Time, name: str, level: Any, message: str, values: Mapping[str, object]
) -> DiagnosticArray:
    """A DiagnosticArray stamped ``stamp`` holding the one status of :func:`make_diagnostic_status`."""
    array = DiagnosticArray()
    array.header.stamp = stamp
    array.status = [make_diagnostic_status(name, diagnostic_level(level), message, values)]
    return array


def joint_velocity(msg: JointState, joint: str) -> float | None:
    """``velocity`` of ``joint`` in ``msg`` (index 0 when ``name`` is empty); None if absent or not finite."""
    names = list(msg.name)
    idx = names.index(joint) if joint in names else (0 if not names else -1)
    if idx < 0 or idx >= len(msg.velocity) or not math.isfinite(msg.velocity[idx]):
        return None
    return float(msg.velocity[idx])


def joint_state(stamp: Time, name: str, velocity: float, effort: float) -> JointState:
    """A JointState of the one joint ``name``: velocity [rad/s], effort [N m]; no position."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = [name]
    msg.velocity = [float(velocity)]
    msg.effort = [float(effort)]
    return msg


def twist_stamped(stamp: Time, linear_x: float) -> TwistStamped:
    """A TwistStamped with ``twist.linear.x`` [m/s]; the rest 0."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.twist.linear.x = float(linear_x)
    return msg


def wrench_stamped(stamp: Time, force_x: float, torque_x: float) -> WrenchStamped:
    """A WrenchStamped with ``force.x`` [N] and ``torque.x`` [N m]; the rest 0."""
    msg = WrenchStamped()
    msg.header.stamp = stamp
    msg.wrench.force.x = float(force_x)
    msg.wrench.torque.x = float(torque_x)
    return msg


def _text(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _ros_value(value: Any) -> Any:
    """Parameter values as rclpy accepts them (lists of floats stay lists)."""
    if isinstance(value, tuple):
        return list(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


_INT64 = (-(2**63), 2**63 - 1)


def descriptor(p: NodeParameter) -> ParameterDescriptor:
    """The ROS descriptor of ``p``: its description, range (doubles or integers) and read-only flag.

    Dynamically typed, so a YAML ``7`` is accepted for a double; rclpy enforces the range, the
    node's ``build`` the exact rule (e.g. a strict ``> 0``).
    """
    d = ParameterDescriptor(
        name=p.name, description=p.description, read_only=p.read_only, dynamic_typing=True
    )
    if p.bounds is not None:
        low, high = p.bounds
        if p.integer:
            d.integer_range = [
                IntegerRange(
                    from_value=int(low) if math.isfinite(low) else _INT64[0],
                    to_value=int(high) if math.isfinite(high) else _INT64[1],
                    step=0,
                )
            ]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    return d


class ParameterBinder(Generic[T]):
    """Declare a node's parameters and keep the configuration built from them.

    ``parameters`` are the node's :class:`NodeParameter` (``node_parameters(NODE_NAME)``: the
    node's own name, not a remapped one).  ``build(nested) -> T`` validates the complete nested
    mapping of the parameters that are not read-only and returns the frozen configuration
    (raising ParameterError on a bad value); the read-only ones are in :attr:`fixed`.
    ``on_change(new)`` runs after a change was accepted and applied.  Create the node with
    :attr:`NODE_OPTIONS` so that setting an unknown name reaches the binder and is refused with
    "is not a known parameter" (rclpy's own refusal names no rule).
    """

    NODE_OPTIONS: ClassVar[dict[str, Any]] = {"allow_undeclared_parameters": True}
    """``rclpy.node.Node`` keyword arguments of a node that binds its parameters."""

    def __init__(
        self,
        node: Node,
        parameters: Sequence[NodeParameter],
        build: Callable[[Mapping[str, Any]], T],
        *,
        on_change: Callable[[T], None] | None = None,
    ) -> None:
        self._node = node
        self._build = build
        self._on_change = on_change
        self._names: list[str] = []
        self._pending: T | None = None
        self.fixed: dict[str, Any] = {}
        """Values of the read-only parameters (fixed at start-up)."""
        for p in parameters:
            value = node.declare_parameter(p.name, _ros_value(p.default), descriptor(p)).value
            if p.read_only:
                self.fixed[p.name] = value
            else:
                self._names.append(p.name)
        self._values: dict[str, Any] = {n: node.get_parameter(n).value for n in self._names}
        self.value: T = build(unflatten(self._values))
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)
        self._batch_set_parameters_service()

    @property
    def names(self) -> list[str]:
        """Dotted names of every declared parameter."""
        return list(self._names)

    def nested(self) -> dict[str, Any]:
        """The current parameter values as a nested mapping."""
        return unflatten(self._values)

    def _batch_set_parameters_service(self) -> None:
        """Make ``/<node>/set_parameters`` validate the parameters of one request as one candidate set.

        rclpy's service sets them one by one (``set_parameters_atomically([p])`` each), so a
        consistent change of a table (``propeller.forward.{j,kt,kq}``) is refused key by key.
        Here a request of several parameters is first tried as one atomic change; only if
        that is refused are they set one by one as rclpy does (each result its own reason).
        """
        name = f"{self._node.get_name()}/set_parameters"  # as rclpy's ParameterService names it
        for service in self._node.services:
            if service.srv_name == name:
                original = service.callback

                def batch(request: Any, response: Any, original: Any = original) -> Any:
                    params = [Parameter.from_parameter_msg(p) for p in request.parameters]
                    if len(params) > 1:
                        try:
                            result = self._node.set_parameters_atomically(params)
                        except ParameterException:
                            result = SetParametersResult(successful=False)
                        if result.successful:
                            response.results = [SetParametersResult(successful=True) for _ in params]
                            return response
                    return original(request, response)

                service.callback = batch
                return

    def _validate(self, params: Sequence[Parameter]) -> SetParametersResult:
        candidate = dict(self._values)
        for p in params:
            if p.name not in candidate:
                if p.name in self.fixed or self._node.has_parameter(p.name):
                    continue  # read-only (rclpy refuses it) or e.g. use_sim_time: not ours to judge
                return SetParametersResult(successful=False, reason=str(unknown_key(p.name, p.value)))
            if p.type_ == Parameter.Type.NOT_SET:
                return SetParametersResult(successful=False, reason=f"{p.name}: cannot be undeclared")
            candidate[p.name] = p.value
        try:
            built = self._build(unflatten(candidate))
        except (ThrustEstimatorError, ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._pending = built
        return SetParametersResult(successful=True)

    def _apply(self, params: Sequence[Parameter]) -> None:
        changed = False
        for p in params:
            if p.name in self._values:
                self._values[p.name] = p.value
                changed = True
        if not changed or self._pending is None:
            return
        self.value = self._pending
        self._pending = None
        if self._on_change is not None:
            self._on_change(self.value)


def run_node(
    factory: Callable[[], Node], args: Sequence[str] | None = None, *, node_name: str | None = None
) -> int:
    """Init rclpy, spin the node from ``factory`` until Ctrl-C or SIGTERM, shut down; return the exit status.

    With ``node_name`` (the node's own name, :func:`~thrust_estimator.nodes.parameters.node_parameters`)
    the ``--ros-args`` are checked first (:func:`~thrust_estimator.nodes.ros_args.check_ros_args`):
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
        print(f"error: {_where(exc, argv, node_name)}{exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _where(exc: Exception, argv: Sequence[str], node_name: str | None) -> str:
    """``"<file>: "`` when a params file of ``argv`` set the parameter ``exc`` is about, else ``""``."""
    if node_name is None:
        return ""
    # rclpy's ParameterException text ends with ": <parameter name>"
    name = exc.name if isinstance(exc, ParameterError) else str(exc).rpartition(": ")[2]
    path = file_of(argv, node_name, name)
    return f"{path}: " if path else ""
