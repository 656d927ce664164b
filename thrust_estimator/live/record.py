"""Record live topics into a rosbag2 bag, storing each message's CDR bytes as they arrived.

:func:`record` waits until every asked topic is on the graph (its type taken from there), subscribes
to each with a raw subscription (``raw=True``: the bytes as received, never re-serialised) whose QoS
matches every publisher (:func:`~thrust_estimator.live.qos.subscription_qos`), and writes each
message with its receive time (the node's clock, nanoseconds) as log time through
:class:`~thrust_estimator.bag.BagWriter` (``compress``: zstd MCAP chunks; a temporary sibling folder
renamed into place at the end, so a stop by ``stop``, ``duration`` or an exception leaves a valid
bag or nothing).  The publishers' offered QoS profiles go into the metadata (``offered_qos_profiles``).
A run killed hard leaves only ``.<name>.partial-XXXX``, which the next :func:`record` to the same
path removes and names in :attr:`RecordResult.cleaned`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Final

from rclpy.context import Context

from thrust_estimator.bag.metadata import Storage, absolute_topic
from thrust_estimator.bag.writer import BagWriter, remove_stale_partials
from thrust_estimator.config.paths import check_output_paths
from thrust_estimator.core.errors import InputError
from thrust_estimator.live.qos import RECORD_DEPTH, message_class, subscription_qos, to_bag_qos
from thrust_estimator.live.session import Session

__all__ = ["DEFAULT_WAIT_S", "RecordResult", "record"]

DEFAULT_WAIT_S: Final = 10.0
"""How long :func:`record` waits for the asked topics to appear on the graph [s]."""


@dataclass
class RecordResult:
    """What a recording wrote: messages by topic, their types, the wall time, why it stopped."""

    path: Path
    counts: dict[str, int] = field(default_factory=dict)
    types: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0
    stopped_by: str = ""
    cleaned: list[Path] = field(default_factory=list)


def _wait_for_topics(
    session: Session, wanted: list[str], wait_s: float, stop: threading.Event
) -> dict[str, str]:
    """``{topic: type}`` once every ``wanted`` topic has a publisher; InputError after ``wait_s``."""
    deadline = time.monotonic() + wait_s
    while True:
        graph = dict(session.node.get_topic_names_and_types())
        found = {t: graph[t] for t in wanted if t in graph and session.node.count_publishers(t) > 0}
        if len(found) == len(wanted):
            break
        if stop.is_set() or time.monotonic() >= deadline:
            missing = [t for t in wanted if t not in found]
            raise InputError(
                f"topic{'s' if len(missing) > 1 else ''} {', '.join(missing)} did not appear "
                f"within {wait_s:g} s (is the publisher running, on this ROS_DOMAIN_ID?)"
            )
        session.executor.spin_once(timeout_sec=0.05)
    types: dict[str, str] = {}
    for topic, names in found.items():
        if len(names) != 1:
            raise InputError(
                f"topic {topic}: published with several types ({', '.join(names)}); cannot record it"
            )
        types[topic] = names[0]
    return types


def record(
    output: Path,
    topics: Sequence[str],
    *,
    storage: Storage = "mcap",
    compress: bool = True,
    duration: float | None = None,
    stop: threading.Event | None = None,
    wait_s: float = DEFAULT_WAIT_S,
    context: Context | None = None,
    ros_args: list[str] | None = None,
    on_ready: Callable[[dict[str, str]], None] | None = None,
) -> RecordResult:
    """Record ``topics`` into a new bag at ``output`` until ``stop`` is set or ``duration`` [s] passed.

    ``duration`` counts seconds of the node's clock from the moment every subscription exists
    (wall-clock time; simulated time under ``ros_args=["-p", "use_sim_time:=true"]``, where the
    log times are the ``/clock`` time too); ``on_ready(types)`` is called then.
    Raises :class:`InputError` when ``output`` exists,
    a topic does not appear within ``wait_s`` or has several types; nothing is left at
    ``output`` then.
    """
    if duration is not None and not duration > 0:
        raise InputError(f"--duration = {duration!r}: must be > 0 s")
    wanted = list(dict.fromkeys(absolute_topic(t) for t in topics))
    if not wanted:
        raise InputError("--topics: give at least one topic")
    cleaned = remove_stale_partials(output)
    check_output_paths([], output, False, option="OUT", make_parents=True)
    stop = stop if stop is not None else threading.Event()
    result = RecordResult(path=output, cleaned=cleaned)
    with Session("thrust_estimator_recorder", context, ros_args=ros_args) as session:
        types = _wait_for_topics(session, wanted, wait_s, stop)
        node = session.node
        bag = BagWriter(output, storage=storage, compress=compress)
        with bag:
            clock = node.get_clock()
            for topic in wanted:
                offered = [info.qos_profile for info in node.get_publishers_info_by_topic(topic)]
                msgtype = types[topic]
                bag.declare(topic, msgtype, [to_bag_qos(q) for q in offered])

                def on_message(raw: bytes, topic: str = topic, msgtype: str = msgtype) -> None:
                    bag.write_raw(topic, msgtype, clock.now().nanoseconds, raw)

                node.create_subscription(
                    message_class(msgtype), topic, on_message, subscription_qos(offered), raw=True
                )
            result.types = types
            if on_ready is not None:
                on_ready(dict(types))
            started = time.monotonic()
            limit = None if duration is None else round(duration * 1e9)
            t_first: int | None = None  # node clock at the start (sim time: the first /clock seen)
            while not stop.is_set():
                now = clock.now().nanoseconds
                if t_first is None and now > 0:
                    t_first = now
                if limit is not None and t_first is not None and now - t_first >= limit:
                    result.stopped_by = "duration"
                    break
                session.executor.spin_once(timeout_sec=0.05)
            else:
                result.stopped_by = "stop"
            # take what has arrived already, bounded by what the queues hold (the publishers may still
            # run); each batch of ready messages ends in one call that takes nothing, so two in a row
            # mean that a fresh wait found nothing
            idle = 0
            for _ in range((RECORD_DEPTH + 1) * (len(wanted) + 1)):
                before = sum(bag.message_counts.values())
                session.executor.spin_once(timeout_sec=0.0)
                idle = idle + 1 if sum(bag.message_counts.values()) == before else 0
                if idle == 2:
                    break
            result.counts = bag.message_counts
            result.seconds = time.monotonic() - started
    return result
