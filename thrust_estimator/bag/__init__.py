"""rosbag2 bag input/output (no rclpy), split as ``rosbags`` splits its own.

- :mod:`~thrust_estimator.bag.metadata`: message type names, topic names, the shared typestore;
- :mod:`~thrust_estimator.bag.codec`: the CDR codec of the fixed-layout messages (encode and decode);
- :mod:`~thrust_estimator.bag.writer`: :class:`BagWriter` (atomic: temporary sibling, rename on success);
- :mod:`~thrust_estimator.bag.reader`: :func:`read_messages`, :func:`bag_topics`, :func:`open_bag_reader`;
- :mod:`~thrust_estimator.bag.errors`: :class:`BagError`, :class:`MalformedMessageError` (both InputError).
"""

from __future__ import annotations

from thrust_estimator.bag.codec import (
    DiagnosticEntry,
    pack_twist_stamped,
    pack_wrench_stamped,
    parse_joint_state,
    parse_vector_stamped,
    serialize_clock,
    serialize_diagnostics,
    serialize_float64,
    serialize_joint_state,
    serialize_vector_stamped,
)
from thrust_estimator.bag.errors import BagError, MalformedMessageError
from thrust_estimator.bag.metadata import (
    CLOCK,
    DIAGNOSTIC_ARRAY,
    DIAGNOSTIC_LEVELS,
    FLOAT64,
    JOINT_STATE,
    SHAFT_JOINT,
    TWIST_STAMPED,
    WRENCH_STAMPED,
    Storage,
    absolute_topic,
    is_bag,
    typestore,
)
from thrust_estimator.bag.reader import (
    bag_topics,
    iter_estimates,
    one_line,
    open_bag_reader,
    read_messages,
    read_topics,
)
from thrust_estimator.bag.writer import GROUP_FIELDS, BagWriter

__all__ = [
    "CLOCK",
    "DIAGNOSTIC_ARRAY",
    "DIAGNOSTIC_LEVELS",
    "FLOAT64",
    "GROUP_FIELDS",
    "JOINT_STATE",
    "SHAFT_JOINT",
    "TWIST_STAMPED",
    "WRENCH_STAMPED",
    "BagError",
    "BagWriter",
    "DiagnosticEntry",
    "MalformedMessageError",
    "Storage",
    "absolute_topic",
    "bag_topics",
    "is_bag",
    "iter_estimates",
    "one_line",
    "open_bag_reader",
    "pack_twist_stamped",
    "pack_wrench_stamped",
    "parse_joint_state",
    "parse_vector_stamped",
    "read_messages",
    "read_topics",
    "serialize_clock",
    "serialize_diagnostics",
    "serialize_float64",
    "serialize_joint_state",
    "serialize_vector_stamped",
    "typestore",
]
