"""Play a rosbag2 bag into the live graph: each message's stored bytes published raw on its topic.

:func:`play` publishes the messages in log-time order, paced by their recorded log times scaled
by ``rate`` (``rate=2`` plays twice as fast), optionally with ``/clock`` (``rosgraph_msgs/Clock``
holding each message's log time, for nodes under ``use_sim_time``), optionally in a loop.  Each
topic's publisher offers the QoS recorded in the bag (:func:`~thrust_estimator.live.qos.from_bag_qos`).
The bytes are published as they are stored (``Publisher.publish(bytes)``: rclpy publishes a
serialized message raw), never decoded.

A subscriber's reader matches a new publisher some time after the publisher sees the match (DDS
discovery is not symmetric), and a best-effort reader drops what it is sent before that: ``settle``
[s] waits after the publishers are created (and after ``wait_subscribers``) so that the first
messages reach the subscribers too (the command's default, 1 s, covers discovery on one host).

Refused (:class:`InputError`, one line): a topic the bag holds with two types, a topic the graph
holds with another type (checked at the start, after the settle and at the end: discovery may show
another node's publisher late), and a bag whose data does not hold the messages its metadata
counts (a pass that publishes fewer messages of a connection than the metadata says, e.g. data of
another type than the metadata's).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

from rclpy.context import Context

from thrust_estimator.bag.codec import serialize_clock
from thrust_estimator.bag.metadata import CLOCK, absolute_topic
from thrust_estimator.bag.reader import open_bag_reader, reading
from thrust_estimator.core.errors import InputError
from thrust_estimator.live.qos import from_bag_qos, message_class
from thrust_estimator.live.session import Session

__all__ = ["CLOCK_TOPIC", "PlayResult", "play", "select_connections"]

CLOCK_TOPIC: Final = "/clock"


@dataclass
class PlayResult:
    """What a play published: messages by topic, /clock messages, passes over the bag, wall time."""

    counts: dict[str, int] = field(default_factory=dict)
    clock_messages: int = 0
    loops: int = 0
    seconds: float = 0.0
    stopped: bool = False


def select_connections(bag: Path, reader: Any, topics: Sequence[str] | None) -> list[Any]:
    """The connections of ``topics`` (all when None); InputError naming a topic the bag lacks."""
    conns = list(reader.connections)
    if topics is None:
        return conns
    have = {absolute_topic(c.topic) for c in conns}
    wanted = [absolute_topic(t) for t in topics]
    missing = [t for t in wanted if t not in have]
    if missing:
        raise InputError(
            f"bag {str(bag)!r}: no topic {', '.join(missing)} (topics: {', '.join(sorted(have)) or 'none'})"
        )
    return [c for c in conns if absolute_topic(c.topic) in wanted]


def _one_type_each(bag: Path, conns: Sequence[Any]) -> dict[str, str]:
    """``{topic: message type}``; InputError for a topic the bag holds with several types."""
    types: dict[str, list[str]] = {}
    for c in conns:
        listed = types.setdefault(absolute_topic(c.topic), [])
        if c.msgtype not in listed:
            listed.append(c.msgtype)
    for topic, found in types.items():
        if len(found) > 1:
            raise InputError(
                f"bag {str(bag)!r}: topic {topic} holds {len(found)} types ({', '.join(found)}); a topic has"
                f" one type: leave it out with --topics"
            )
    return {t: found[0] for t, found in types.items()}


def _check_counts(bag: Path, conns: Sequence[Any], played: dict[int, int]) -> None:
    """InputError when a pass published fewer messages of a connection than the metadata counts."""
    for c in conns:
        expected = int(getattr(c, "msgcount", 0) or 0)
        if played.get(c.id, 0) < expected:
            raise InputError(
                f"bag {str(bag)!r}: played {played.get(c.id, 0)} of the {expected} {c.msgtype} messages of"
                f" {absolute_topic(c.topic)} its metadata lists: its data does not match its metadata"
            )


def _check_graph_types(session: Session, types: dict[str, str]) -> None:
    graph = dict(session.node.get_topic_names_and_types())
    for topic, msgtype in types.items():
        other = [t for t in graph.get(topic, []) if t != msgtype]
        if other:
            raise InputError(
                f"topic {topic}: the graph has it as {', '.join(other)}, the bag as {msgtype}; not played"
                " (a publisher of another type cannot reach its subscribers)"
            )


def play(
    bag: Path,
    *,
    rate: float = 1.0,
    clock: bool = False,
    topics: Sequence[str] | None = None,
    loop: bool = False,
    stop: threading.Event | None = None,
    wait_subscribers: float = 0.0,
    settle: float = 0.0,
    context: Context | None = None,
    on_ready: Callable[[dict[str, str]], None] | None = None,
) -> PlayResult:
    """Publish the messages of ``bag`` (see the module docstring) until the end (or ``stop``).

    ``wait_subscribers`` [s]: first wait (at most that long) until every publisher has a matched
    subscription; ``settle`` [s]: then wait that long before the first message.  Raises
    :class:`InputError` (BagError) for a missing, unreadable or corrupt bag, a topic the bag lacks
    or holds with two types, a message type not installed here, a topic the graph has with another
    type, or data that does not match the metadata (module docstring).
    """
    if not rate > 0 or rate != rate or rate == float("inf"):
        raise InputError(f"--rate = {rate!r}: must be a finite number > 0")
    for option, value in (("--wait-subscribers", wait_subscribers), ("--settle", settle)):
        if not 0 <= value < float("inf"):
            raise InputError(f"{option} = {value!r}: must be a finite number >= 0 s")
    stop = stop if stop is not None else threading.Event()
    reader = open_bag_reader(bag)
    result = PlayResult()
    try:
        conns = select_connections(bag, reader, topics)
        if not conns:
            raise InputError(f"bag {str(bag)!r} holds no messages to play")
        types = _one_type_each(bag, conns)
        classes = {t: message_class(m) for t, m in types.items()}
        with Session("thrust_estimator_player", context) as session:
            _check_graph_types(session, types)
            node = session.node
            pubs: dict[int, Any] = {}
            by_topic: dict[str, Any] = {}
            for c in conns:
                name = absolute_topic(c.topic)
                if name not in by_topic:
                    qos = from_bag_qos(list(getattr(c.ext, "offered_qos_profiles", []) or []))
                    by_topic[name] = node.create_publisher(classes[name], name, qos)
                pubs[c.id] = by_topic[name]
            clock_pub = None
            if clock:
                from rclpy.qos import QoSProfile, ReliabilityPolicy

                clock_pub = node.create_publisher(
                    message_class(CLOCK),
                    CLOCK_TOPIC,
                    QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE),  # type: ignore[no-untyped-call]
                )
            deadline = time.monotonic() + wait_subscribers
            while wait_subscribers > 0 and time.monotonic() < deadline and not stop.is_set():
                if all(p.get_subscription_count() > 0 for p in by_topic.values()):
                    break
                stop.wait(0.02)
            if settle > 0:
                stop.wait(settle)
            _check_graph_types(session, types)
            if on_ready is not None:
                on_ready(dict(types))
            names = {c.id: absolute_topic(c.topic) for c in conns}
            counts = dict.fromkeys(by_topic, 0)
            started = time.monotonic()
            while not stop.is_set():
                t_first: int | None = None
                wall0 = time.monotonic()
                last_clock = -1
                played: dict[int, int] = {}
                for conn, t_log, raw in reading(bag, reader.messages(connections=conns)):
                    if t_first is None:
                        t_first = t_log
                    wait = wall0 + (t_log - t_first) * 1e-9 / rate - time.monotonic()
                    if wait > 0 and stop.wait(wait):
                        break
                    if stop.is_set():
                        break
                    if clock_pub is not None and t_log != last_clock:
                        clock_pub.publish(serialize_clock(t_log))
                        last_clock = t_log
                        result.clock_messages += 1
                    pubs[conn.id].publish(bytes(raw))
                    counts[names[conn.id]] += 1
                    played[conn.id] = played.get(conn.id, 0) + 1
                else:
                    _check_counts(bag, conns, played)
                    result.loops += 1
                    if loop:
                        continue
                    break
            result.stopped = stop.is_set()
            _check_graph_types(session, types)
            result.counts = counts
            result.seconds = time.monotonic() - started
    finally:
        reader.close()
    return result
