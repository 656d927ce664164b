"""Diagnostics: a DiagnosticArray of one DiagnosticStatus, its values as text."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

__all__ = ["diagnostic_level", "make_diagnostic_array", "make_diagnostic_status"]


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


def _text(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
