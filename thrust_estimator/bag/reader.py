"""Reading rosbag2 bags (MCAP or sqlite3, as written by :class:`BagWriter` or ``ros2 bag record``).

:func:`read_messages` yields ``(topic, stamp_ns, msg)`` with ``rosbags`` message objects (attribute
access as in rclpy, array fields are numpy arrays) and ``stamp_ns`` = ``header.stamp`` where the
message has a header, else the log time; :func:`bag_topics` lists ``topic -> type``;
:func:`open_bag_reader` gives the raw ``rosbags`` reader for the fast codec of
:mod:`thrust_estimator.bag.codec`, as :func:`iter_estimates` uses it.  A path is a bag folder with
``metadata.yaml`` or a bare ``.mcap`` / ``.db3`` file.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from thrust_estimator.bag.codec import parse_vector_stamped
from thrust_estimator.bag.errors import BagError
from thrust_estimator.bag.metadata import absolute_topic, is_bag, register_bag_types, typestore
from thrust_estimator.core.timestamps import ns_of

__all__ = [
    "bag_topics",
    "check_topic_type",
    "iter_estimates",
    "one_line",
    "open_bag_reader",
    "read_messages",
    "read_topics",
    "reading",
]


def one_line(err: BaseException) -> str:
    """The first line of ``str(err)`` (the type name when empty), for one-line error reports."""
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def open_bag_reader(path: str | os.PathLike[str]) -> Any:
    """Open a bag for raw reading; returns an open ``rosbags.rosbag2.Reader`` (close it).

    The reader's ``messages(connections=...)`` reads an indexed MCAP file chunk by chunk
    (:mod:`~thrust_estimator.bag.mcap_index`); the rest is rosbags'.

    Raises :class:`BagError` with a one-line reason when ``path`` is not a readable bag.
    """
    from rosbags.rosbag2 import Reader  # local import: keeps `--help` fast

    p = Path(path)
    if not p.exists():
        raise BagError(f"bag {str(p)!r} does not exist")
    if not is_bag(p):
        raise BagError(
            f"{str(p)!r} is not a rosbag2 bag (expected a folder with metadata.yaml, or a .mcap / .db3 file)"
        )
    try:
        reader = Reader(p)
        reader.open()
    except Exception as err:  # rosbags raises several unrelated types
        raise BagError(f"cannot read bag {str(p)!r}: {one_line(err)}") from None
    return _IndexedReader(reader, p)


class _IndexedReader:
    """A ``rosbags`` Reader whose :meth:`messages` reads an indexed MCAP file chunk by chunk.

    Everything else is the wrapped Reader's.  ``messages(connections=...)`` takes the fast path
    of :mod:`~thrust_estimator.bag.mcap_index` (same messages, same order) when the bag is one
    uncompressed-file MCAP whose chunks are in time order and whose channels map one to one onto
    the Reader's connections; otherwise the Reader's own.
    """

    def __init__(self, reader: Any, path: Path) -> None:
        self._reader = reader
        self._path = path
        self._plan: tuple[Path, Any, dict[int, Any]] | bool | None = False  # False: not looked yet

    def __getattr__(self, name: str) -> Any:
        return getattr(self._reader, name)

    def __enter__(self) -> _IndexedReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self._reader.close()

    def _fast_plan(self) -> tuple[Path, Any, dict[int, Any]] | None:
        if self._plan is False:
            self._plan = None
            from thrust_estimator.bag.mcap_index import read_index

            p = self._path
            files = [p] if p.is_file() else sorted(p.glob("*.mcap"))
            if len(files) == 1 and files[0].suffix == ".mcap" and not self._reader.compression_mode:
                index = read_index(files[0])
                conns = list(self._reader.connections)
                if index is not None and index.sequential and len(index.channels) == len(conns):
                    by_name = {(c.topic, c.msgtype): c for c in conns}
                    mapping = {cid: by_name.get(key) for cid, key in index.channels.items()}
                    if len(by_name) == len(conns) and all(c is not None for c in mapping.values()):
                        self._plan = (files[0], index, mapping)
        return self._plan if isinstance(self._plan, tuple) else None

    def messages(self, connections: Iterable[Any] = (), **kwargs: Any) -> Iterator[tuple[Any, int, bytes]]:
        """(connection, log time [ns], raw CDR) of ``connections`` (all when empty), in time order."""
        conns = list(connections)
        plan = None if kwargs else self._fast_plan()
        if plan is None:
            return iter(self._reader.messages(connections=conns, **kwargs))
        from thrust_estimator.bag.mcap_index import iter_messages

        path, index, mapping = plan
        wanted_ids = {id(c) for c in conns}
        wanted = {cid for cid, c in mapping.items() if not conns or id(c) in wanted_ids}
        return ((mapping[cid], t, data) for cid, t, data in iter_messages(path, index, wanted))


def check_topic_type(path: str | os.PathLike[str], connection: Any, msgtypes: str | Sequence[str]) -> None:
    """Refuse (:class:`BagError`, one line) a ``connection`` whose type is not one of ``msgtypes``.

    ``connection`` is a ``rosbags`` connection (``.topic``, ``.msgtype``) of the bag at ``path``.
    """
    allowed = (msgtypes,) if isinstance(msgtypes, str) else tuple(msgtypes)
    if connection.msgtype not in allowed:
        raise BagError(
            f"bag {str(path)!r}: topic {absolute_topic(connection.topic)!r} holds {connection.msgtype}, "
            f"expected {' or '.join(allowed)}"
        )


def reading(path: str | os.PathLike[str], messages: Iterable[Any]) -> Iterator[Any]:
    """Iterate a ``rosbags`` reader's ``messages(...)``; a truncated or corrupt bag is a BagError.

    rosbags raises several unrelated types for a damaged file; each becomes one line naming
    ``path`` (the messages read before it stay read).
    """
    it = iter(messages)
    while True:
        try:
            item = next(it)
        except StopIteration:
            return
        except Exception as err:  # rosbags raises several unrelated types
            raise BagError(f"cannot read bag {str(path)!r}: {one_line(err)}") from None
        yield item


def bag_topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """Return ``{topic: message type}`` of a bag (MCAP or sqlite3); BagError when not a bag."""
    reader = open_bag_reader(path)
    try:
        return {conn.topic: conn.msgtype for conn in reader.connections}
    finally:
        reader.close()


def read_messages(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None
) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, stamp_ns, msg)`` from a bag, in log-time order.

    ``topics`` filters by name (``"shaft/state"`` and ``"/shaft/state"`` are
    the same); ``None`` reads every topic.  ``stamp_ns`` is ``header.stamp``
    [ns] where the message has a header, else the log time.  ``msg`` is a
    ``rosbags`` message object.  A path that is not a bag raises
    :class:`BagError` at once (not when the iterator is first advanced).
    """
    open_bag_reader(path).close()
    wanted = None if topics is None else {absolute_topic(t) for t in topics}
    return _iter_messages(path, wanted)


read_topics = read_messages
"""Alias of :func:`read_messages`."""


def _iter_messages(path: str | os.PathLike[str], wanted: set[str] | None) -> Iterator[tuple[str, int, Any]]:
    reader = open_bag_reader(path)
    try:
        conns = list(reader.connections)
        if wanted is not None:
            conns = [c for c in conns if absolute_topic(c.topic) in wanted]
            if not conns:
                return
        register_bag_types(conns)
        ts = typestore()
        for conn, log_ns, raw in reading(path, reader.messages(connections=conns)):
            try:
                msg = ts.deserialize_cdr(raw, conn.msgtype)
            except Exception as err:
                raise BagError(
                    f"bag {str(path)!r}: cannot decode a {conn.msgtype} on {conn.topic}: {err}"
                ) from None
            header = getattr(msg, "header", None)
            stamp = getattr(header, "stamp", None)
            if stamp is not None:
                yield conn.topic, ns_of(stamp.sec, stamp.nanosec), msg
            else:
                yield conn.topic, int(log_ns), msg
    finally:
        reader.close()


def iter_estimates(
    path: str | os.PathLike[str], topic: str = "/thrust/estimate"
) -> Iterator[tuple[int, int, float, float]]:
    """Read back (log time, stamp [ns], force.x, torque.x) of a WrenchStamped ``topic`` of a bag."""
    reader = open_bag_reader(path)
    try:
        want = absolute_topic(topic)
        conns = [c for c in reader.connections if absolute_topic(c.topic) == want]
        if not conns:
            return
        for _conn, t_log, raw in reading(path, reader.messages(connections=conns)):
            stamp, v = parse_vector_stamped(raw)
            yield t_log, stamp, v[0], v[3]
    finally:
        reader.close()
