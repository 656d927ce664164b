"""Message types, topic names and the shared ``rosbags`` typestore of the bags (ROS 2 Jazzy).

The typestore is created on first use (``rosbags`` is imported only then), so the CDR codec and
the nodes that use it import no ``rosbags``.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any, Final, Literal

from thrust_estimator.core.errors import InputError

__all__ = [
    "CLOCK",
    "DIAGNOSTIC_ARRAY",
    "DIAGNOSTIC_LEVELS",
    "FLOAT64",
    "JOINT_STATE",
    "SHAFT_JOINT",
    "TWIST_STAMPED",
    "WRENCH_STAMPED",
    "Storage",
    "absolute_topic",
    "is_bag",
    "register_bag_types",
    "typestore",
]

JOINT_STATE: Final = "sensor_msgs/msg/JointState"
WRENCH_STAMPED: Final = "geometry_msgs/msg/WrenchStamped"
TWIST_STAMPED: Final = "geometry_msgs/msg/TwistStamped"
FLOAT64: Final = "std_msgs/msg/Float64"
DIAGNOSTIC_ARRAY: Final = "diagnostic_msgs/msg/DiagnosticArray"
CLOCK: Final = "rosgraph_msgs/msg/Clock"

SHAFT_JOINT: Final = "propeller_shaft"
"""The joint name of ``shaft/state`` (INTERFACE.md); index 0 is used when ``name`` is empty."""

DIAGNOSTIC_LEVELS: Final = {"OK": 0, "WARN": 1, "ERROR": 2, "STALE": 3}
"""``diagnostic_msgs/DiagnosticStatus`` levels by name."""

Storage = Literal["mcap", "sqlite3"]
"""The rosbag2 storage plugins a bag is written with."""

_TYPESTORE: Any = None


def typestore() -> Any:
    """Return the shared ``rosbags`` typestore of ROS 2 Jazzy (created on first use, ~0.1 s)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_typestore

        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def register_bag_types(connections: Iterable[Any]) -> None:
    """Register message types defined in a bag but unknown to the Jazzy typestore."""
    from rosbags.typesys import get_types_from_msg

    ts = typestore()
    for conn in connections:
        if conn.msgtype in ts.types:
            continue
        msgdef = getattr(conn, "msgdef", None)
        data = getattr(msgdef, "data", "")
        if not data:
            continue
        try:
            ts.register(get_types_from_msg(data, conn.msgtype))
        except Exception:  # an unreadable type is reported when a message is decoded
            continue


def absolute_topic(topic: str) -> str:
    """``topic`` with one leading ``/`` (``"shaft/state"`` and ``"/shaft/state"`` are the same topic).

    Raises :class:`InputError` for an empty name.
    """
    if not isinstance(topic, str) or not topic.strip("/"):
        raise InputError(f"topic = {topic!r}: must be a non-empty ROS topic name")
    return "/" + topic.lstrip("/")


def is_bag(path: Path) -> bool:
    """True for a rosbag2 folder (with metadata.yaml) or a bare .mcap / .db3 file."""
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.is_file() and path.suffix in (".mcap", ".db3")
