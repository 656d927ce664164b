"""Helpers shared by the three nodes: QoS, parameters, stamps, messages, diagnostics, main.

The QoS follows INTERFACE.md: publishers RELIABLE depth 10, subscribers
BEST_EFFORT depth 5, so every subscriber matches every publisher and a slow
consumer drops old samples instead of queueing them.

:class:`ParameterBinder` turns a nested mapping of defaults (a node's
``ros__parameters`` from the shipped YAML) into declared ROS parameters and
keeps a validated, frozen configuration built from them. A change at run time
is validated as a whole (the candidate parameter set goes through the same
``build`` function); a refused change is answered with the one-line
ParameterError text and the node keeps its last good configuration.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import Any, Generic, TypeVar

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from thrust_estimator.config import flatten, unflatten
from thrust_estimator.core.errors import ThrustEstimatorError

__all__ = [
    "QOS_PUBLISHER",
    "QOS_SUBSCRIBER",
    "ParameterBinder",
    "declare_joint_name",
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


def declare_joint_name(node: Node) -> str:
    """Declare the read-only ``joint_name`` parameter (default ``propeller_shaft``); return its value."""
    descriptor = ParameterDescriptor(description="joint looked up in JointState.name", read_only=True)
    return str(node.declare_parameter("joint_name", "propeller_shaft", descriptor).value)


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


class ParameterBinder(Generic[T]):
    """Declare a node's parameters from nested defaults and keep a built config.

    ``build(nested) -> T`` validates a complete nested parameter mapping and
    returns the frozen configuration (raising ParameterError on a bad value).
    ``descriptions`` maps dotted names to one-line descriptions (units, rule);
    ``ranges`` maps dotted names to an inclusive ``(low, high)`` declared as the
    descriptor's floating-point range (shown by ``ros2 param describe`` and
    enforced by rclpy for doubles; ``build`` still applies the exact rule, e.g.
    a strict ``> 0``). ``on_change(new)`` runs after a change was accepted and applied.
    """

    def __init__(
        self,
        node: Node,
        defaults: Mapping[str, Any],
        build: Callable[[Mapping[str, Any]], T],
        *,
        descriptions: Mapping[str, str] | None = None,
        ranges: Mapping[str, tuple[float, float]] | None = None,
        on_change: Callable[[T], None] | None = None,
    ) -> None:
        self._node = node
        self._build = build
        self._on_change = on_change
        self._names: list[str] = []
        self._pending: T | None = None
        descriptions = descriptions or {}
        ranges = ranges or {}
        for name, value in flatten(defaults).items():
            descriptor = ParameterDescriptor(
                name=name, description=descriptions.get(name, ""), dynamic_typing=True
            )
            if name in ranges:
                low, high = ranges[name]
                descriptor.floating_point_range = [
                    FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)
                ]
            node.declare_parameter(name, _ros_value(value), descriptor)
            self._names.append(name)
        self._values: dict[str, Any] = {n: node.get_parameter(n).value for n in self._names}
        self.value: T = build(unflatten(self._values))
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)

    @property
    def names(self) -> list[str]:
        """Dotted names of every declared parameter."""
        return list(self._names)

    def nested(self) -> dict[str, Any]:
        """The current parameter values as a nested mapping."""
        return unflatten(self._values)

    def _validate(self, params: Sequence[Parameter]) -> SetParametersResult:
        candidate = dict(self._values)
        for p in params:
            if p.name not in candidate:
                continue  # e.g. use_sim_time: not ours to judge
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


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None) -> int:
    """Init rclpy, spin the node from ``factory`` until Ctrl-C, shut down; return the exit status.

    A configuration error at start-up (a ParameterError from the parameter
    file, or rclpy refusing a value outside a declared range) is printed as
    one line and gives exit status 2.
    """
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=list(args) if args is not None else None)
    node: Node | None = None
    try:
        node = factory()
        rclpy.spin(node)
    except (ThrustEstimatorError, ParameterException) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
