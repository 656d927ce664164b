"""The messages the nodes build and read: JointState, TwistStamped, WrenchStamped."""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped, WrenchStamped
from sensor_msgs.msg import JointState

from thrust_estimator.bag.codec import joint_index

__all__ = ["joint_state", "joint_velocity", "twist_stamped", "wrench_stamped"]


def joint_velocity(msg: JointState, joint: str) -> float | None:
    """``velocity`` of ``joint`` in ``msg`` (:func:`~thrust_estimator.bag.codec.joint_index`), as it is
    (a non-finite value too); None when ``name`` holds other joints only or ``velocity`` is too short."""
    idx = joint_index(list(msg.name), joint)
    if idx is None or idx >= len(msg.velocity):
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
