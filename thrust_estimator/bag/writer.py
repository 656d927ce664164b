""":class:`BagWriter`: stream messages into a new rosbag2 bag, atomically.

A bag (metadata version 9, ROS 2 Jazzy message definitions) in MCAP (default; written by
:class:`~thrust_estimator.bag.mcap_storage.McapStorage`) or sqlite3 storage (through ``rosbags``'
public Writer)::

    with BagWriter("run1", storage="mcap") as bag:
        bag.write_joint_state("shaft/state", stamp_ns, omega, q_m)
        bag.write_wrench("truth/thrust", stamp_ns, thrust, torque)

* An existing ``path`` is refused (:class:`InputError` naming it) unless ``overwrite=True``; even
  then only a rosbag2 bag folder, a bag file or an empty folder is replaced, never another folder.
* The bag is written into a hidden temporary sibling folder (``.<name>.partial-<pid>-XXXX``) and
  renamed into place only when the ``with`` block ends without an exception; an exception
  (including ``KeyboardInterrupt``; while a bag is open, SIGTERM with no handler of its own raises
  ``SystemExit(143)``) removes the temporary folder, so a failed, interrupted or terminated run
  leaves no half-written bag.  Only a hard kill (SIGKILL) leaves the hidden folder behind, named
  as a leftover; the next writer of the same ``path`` removes the leftovers whose process
  ``<pid>`` is gone (:func:`stale_partials`).
* Topic names are stored absolute: ``"shaft/state"`` is written as ``"/shaft/state"``.
* The log time of each message equals its ``header.stamp`` (``stamp_ns``, integer nanoseconds);
  messages without a header use ``stamp_ns`` as log time.
* Messages are streamed (only the index of the open chunk of about 1 MiB is held).

The fixed-layout messages are serialised by :mod:`thrust_estimator.bag.codec` and handed to the
storage as bytes; anything given to :meth:`BagWriter.write_message` goes through ``rosbags``'
typestore.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import signal
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any, Final

from thrust_estimator import __version__
from thrust_estimator.bag.codec import (
    DiagnosticEntry,
    pack_twist_stamped,
    pack_wrench_stamped,
    serialize_clock,
    serialize_diagnostics,
    serialize_float64,
    serialize_joint_state,
)
from thrust_estimator.bag.errors import BagError
from thrust_estimator.bag.mcap_storage import McapStorage
from thrust_estimator.bag.metadata import (
    CLOCK,
    DIAGNOSTIC_ARRAY,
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
from thrust_estimator.bag.msgdefs import MSGDEFS
from thrust_estimator.core.errors import InputError

__all__ = ["GROUP_FIELDS", "BagWriter", "partial_name", "remove_stale_partials", "stale_partials"]

GROUP_FIELDS: Final = {JOINT_STATE: 2, WRENCH_STAMPED: 2, TWIST_STAMPED: 1, FLOAT64: 1, CLOCK: 0}
"""The message types :meth:`BagWriter.group` packs, with their number of variable fields."""

_STORAGES: Final = ("mcap", "sqlite3")


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    else:
        path.unlink()


def partial_name(path: Path, pid: int | None = None) -> str:
    """The name of the temporary sibling folder a writer of ``path`` writes into (process ``pid``)."""
    return f".{path.name}.partial-{os.getpid() if pid is None else pid}-{secrets.token_hex(4)}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # somebody else's process
        return True
    return True


def stale_partials(path: Path) -> list[Path]:
    """The leftover temporary folders of writers of ``path`` whose process is gone (a killed run)."""
    parent = path.absolute().parent
    prefix = f".{path.name}.partial-"
    out: list[Path] = []
    with contextlib.suppress(OSError):
        for cand in parent.iterdir():
            if not cand.name.startswith(prefix) or not cand.is_dir() or cand.is_symlink():
                continue
            pid_text, _, token = cand.name[len(prefix) :].partition("-")
            if pid_text.isdigit() and token and not _pid_alive(int(pid_text)):
                out.append(cand)
    return sorted(out)


def remove_stale_partials(path: Path) -> list[Path]:
    """Remove :func:`stale_partials` of ``path`` (leftovers of killed runs); returns what was removed."""
    found = stale_partials(path)
    for leftover in found:
        shutil.rmtree(leftover, ignore_errors=True)
    return found


_SIGTERM_EXIT: Final = 128 + signal.SIGTERM
_terminate_guard: list[Any] = []  # [previous handler, number of open writers] while installed


def _on_sigterm(signum: int, frame: Any) -> None:
    raise SystemExit(_SIGTERM_EXIT)


def _guard_sigterm(enter: bool) -> None:
    """While a writer is open, SIGTERM (if nobody handles it) unwinds like Ctrl-C: the bag is aborted."""
    if threading.current_thread() is not threading.main_thread():
        return
    if enter:
        if _terminate_guard:
            _terminate_guard[1] += 1
        elif signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
            signal.signal(signal.SIGTERM, _on_sigterm)
            _terminate_guard[:] = [signal.SIG_DFL, 1]
    elif _terminate_guard:
        _terminate_guard[1] -= 1
        if _terminate_guard[1] <= 0:
            signal.signal(signal.SIGTERM, _terminate_guard[0])
            _terminate_guard.clear()


def _bad_stamp(stamp_ns: object) -> InputError:
    return InputError(f"stamp_ns = {stamp_ns!r}: must be >= 0 ns")


def _check_stamp(stamp_ns: int) -> int:
    ts = int(stamp_ns)
    if ts < 0:
        raise _bad_stamp(stamp_ns)
    return ts


class BagWriter:
    """Context manager that streams messages into a new rosbag2 bag.

    Parameters
    ----------
    path:
        The bag folder to create (``ros2 bag record -o`` style).  Its parent
        folders are created when missing.
    storage:
        ``"mcap"`` (default) or ``"sqlite3"``.
    overwrite:
        Replace an existing bag at ``path`` (only once the new one is complete).
    frame_id:
        ``header.frame_id`` of every stamped message (default ``""``).
    compress:
        MCAP only: zstd-compressed chunks (as rosbags' storage compression,
        ``CompressionMode.STORAGE``: the metadata says no rosbag2 compression and
        every MCAP reader decompresses the chunks itself).  Ignored for sqlite3.

    Raises
    ------
    InputError
        ``path`` exists (and ``overwrite`` is false, or it is not a bag), or
        ``storage`` is unknown.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        storage: Storage = "mcap",
        overwrite: bool = False,
        frame_id: str = "",
        compress: bool = False,
    ) -> None:
        if storage not in _STORAGES:
            raise InputError(f"storage = {storage!r}: must be one of 'mcap', 'sqlite3'")
        self.path = Path(path)
        self.storage: Storage = storage
        self.overwrite = bool(overwrite)
        self.frame_id = str(frame_id)
        self.compress = bool(compress) and storage == "mcap"
        self._check_target()
        self._tmpdir: Path | None = None
        self._guarded = False  # holds the SIGTERM guard (open)
        self._writer: Any = None  # McapStorage or rosbags.rosbag2.Writer (sqlite3) while open
        self._connections: dict[str, Any] = {}  # absolute topic -> rosbags connection
        self._alias: dict[tuple[str, str], Any] = {}  # (topic as given, msgtype) -> connection

    # -- life cycle ----------------------------------------------------------

    def _check_target(self) -> None:
        p = self.path
        if not (p.exists() or p.is_symlink()):
            return
        if not self.overwrite:
            raise BagError(f"output {str(p)!r} exists already; pass overwrite (--overwrite) to replace it")
        empty_dir = p.is_dir() and not any(p.iterdir())
        if not (is_bag(p) or empty_dir):
            raise BagError(f"output {str(p)!r} exists and is not a rosbag2 bag; refusing to replace it")

    def open(self) -> BagWriter:
        """Open the bag for writing (``with`` does this); returns ``self``."""
        if self._writer is not None:
            raise BagError(f"bag {str(self.path)!r} is open already")
        self._check_target()
        parent = self.path.absolute().parent
        parent.mkdir(parents=True, exist_ok=True)
        remove_stale_partials(self.path)  # of a killed run: never a finished bag
        self._tmpdir = parent / partial_name(self.path)
        self._tmpdir.mkdir()
        _guard_sigterm(True)
        self._guarded = True
        try:
            writer: Any
            if self.storage == "mcap":
                writer = McapStorage(
                    self._tmpdir / self.path.name,
                    compress=self.compress,
                    library=f"thrust_estimator-{__version__}",
                )
            else:
                from rosbags.rosbag2 import StoragePlugin, Writer

                typestore()  # created once per process (~0.1 s), before the first message
                writer = Writer(
                    self._tmpdir / self.path.name, version=9, storage_plugin=StoragePlugin.SQLITE3
                )
                writer.open()
        except BaseException:
            self.abort()
            raise
        self._writer = writer
        return self

    def close(self) -> Path:
        """Finish the bag and move it to ``path``; returns ``path``."""
        writer, tmpdir = self._writer, self._tmpdir
        if writer is None or tmpdir is None:
            raise self._not_open()
        try:
            writer.close()
            self._writer = None
            self._check_target()
            trash: Path | None = None
            if self.path.exists() or self.path.is_symlink():
                trash = self.path.absolute().parent / f".{self.path.name}.old-{secrets.token_hex(4)}"
                os.replace(self.path, trash)
            os.replace(tmpdir / self.path.name, self.path)
            if trash is not None:
                _remove(trash)
        except BaseException:
            self.abort()
            raise
        shutil.rmtree(tmpdir, ignore_errors=True)
        self._tmpdir = None
        self._unguard()
        return self.path

    def _unguard(self) -> None:
        if self._guarded:
            self._guarded = False
            _guard_sigterm(False)

    def abort(self) -> None:
        """Drop everything written so far; ``path`` is left as it was."""
        writer, self._writer = self._writer, None
        if writer is not None:
            with contextlib.suppress(Exception):  # best effort: the folder is removed below
                writer.abort()
        if self._tmpdir is not None:
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            self._tmpdir = None
        self._unguard()

    def __enter__(self) -> BagWriter:
        return self.open()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far, by (absolute) topic name."""
        if self._writer is None:
            return {}
        counts = self._writer.counts
        return {t: int(counts[conn.id]) for t, conn in self._connections.items()}

    # -- low level -----------------------------------------------------------

    def _not_open(self) -> BagError:
        return BagError(f"bag {str(self.path)!r} is not open")

    def _connection(self, topic: str, msgtype: str) -> Any:
        """The rosbags connection of ``topic``, created on first use."""
        conn = self._alias.get((topic, msgtype))
        if conn is not None:
            return conn
        if self._writer is None:
            raise self._not_open()
        name = absolute_topic(topic)
        conn = self._connections.get(name)
        if conn is None:
            conn = self._connections[name] = self._add_connection(name, msgtype, ())
        elif conn.msgtype != msgtype:
            raise BagError(f"topic {name!r} holds {conn.msgtype}; cannot write a {msgtype} to it")
        self._alias[(topic, msgtype)] = conn
        return conn

    def declare(self, topic: str, msgtype: str, offered_qos: Sequence[Any] = ()) -> None:
        """Add ``topic`` of ``msgtype`` before its first message, with the publishers' offered QoS
        profiles (rosbags ``Qos`` values; they go into metadata.yaml as ``ros2 bag record`` writes them).
        """
        if self._writer is None:
            raise self._not_open()
        name = absolute_topic(topic)
        if name in self._connections:
            raise BagError(f"topic {name!r} is declared already")
        conn = self._add_connection(name, msgtype, offered_qos)
        self._connections[name] = conn
        self._alias[(topic, msgtype)] = conn
        self._alias[(name, msgtype)] = conn

    def _add_connection(self, name: str, msgtype: str, offered_qos: Sequence[Any]) -> Any:
        """A new connection of the open storage.

        MCAP: the Jazzy definition and RIHS01 hash of :data:`~thrust_estimator.bag.msgdefs.MSGDEFS`
        (the typestore is built only for another type, or to write QoS profiles).
        """
        if isinstance(self._writer, McapStorage):
            known = MSGDEFS.get(msgtype)
            if known is None:
                store = typestore()
                known = (store.generate_msgdef(msgtype, ros_version=2)[0], store.hash_rihs01(msgtype))
            qos: Any = []
            if offered_qos:
                from rosbags.rosbag2.metadata import dump_qos_v9

                qos = dump_qos_v9(list(offered_qos))
            return self._writer.add_connection(name, msgtype, known[0], known[1], qos)
        return self._writer.add_connection(
            name, msgtype, typestore=typestore(), offered_qos_profiles=list(offered_qos)
        )

    def _write(self, conn: Any, ts: int, data: bytes) -> None:
        writer = self._writer
        if writer is None:
            raise self._not_open()
        writer.write(conn, ts, data)

    def write_raw(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Write already serialised CDR ``data`` of type ``msgtype`` with log time ``stamp_ns`` [ns]."""
        ts = _check_stamp(stamp_ns)
        self._write(self._connection(topic, msgtype), ts, bytes(data))

    def write_message(self, topic: str, msgtype: str, stamp_ns: int, msg: object) -> None:
        """Serialise a ``rosbags`` message object ``msg`` with the typestore and write it."""
        self.write_raw(topic, msgtype, stamp_ns, bytes(typestore().serialize_cdr(msg, msgtype)))

    def group(self, specs: Sequence[tuple[str, str]]) -> Callable[..., None]:
        """A writer of several fixed-layout messages with one stamp, e.g. one plant sample.

        ``specs`` lists ``(topic, msgtype)``; the returned ``write(stamp_ns, *values)``
        takes, in that order, the variable fields of each message (:data:`GROUP_FIELDS`):

        - ``sensor_msgs/msg/JointState``: ``velocity``, ``effort`` (joint ``propeller_shaft``)
        - ``geometry_msgs/msg/WrenchStamped``: ``force.x``, ``torque.x``
        - ``geometry_msgs/msg/TwistStamped``: ``linear.x``
        - ``std_msgs/msg/Float64``: ``data``
        - ``rosgraph_msgs/msg/Clock``: (none)

        The messages are byte for byte those of the single ``write_*`` methods.
        """
        frame_id = self.frame_id
        packers: dict[str, Callable[..., bytes]] = {
            JOINT_STATE: lambda ts, v, e: serialize_joint_state(ts, v, e, frame_id=frame_id),
            WRENCH_STAMPED: lambda ts, f, q: pack_wrench_stamped(ts, f, q, frame_id=frame_id),
            TWIST_STAMPED: lambda ts, x: pack_twist_stamped(ts, x, frame_id=frame_id),
            FLOAT64: lambda _ts, x: serialize_float64(x),
            CLOCK: serialize_clock,
        }
        plan: list[tuple[Any, Callable[..., bytes], int, int]] = []
        start = 0
        for topic, msgtype in specs:
            if msgtype not in GROUP_FIELDS:
                raise InputError(f"group: {msgtype} has no fixed layout (one of {', '.join(GROUP_FIELDS)})")
            n = GROUP_FIELDS[msgtype]
            plan.append((self._connection(topic, msgtype), packers[msgtype], start, start + n))
            start += n
        total = start

        def write(stamp_ns: int, *values: float) -> None:
            if len(values) != total:
                raise TypeError(f"write() takes {total} values after the stamp ({len(values)} given)")
            ts = _check_stamp(stamp_ns)
            writer = self._writer
            if writer is None:
                raise self._not_open()
            for conn, pack, a, b in plan:
                writer.write(conn, ts, pack(ts, *values[a:b]))

        return write

    # -- the INTERFACE.md messages ---------------------------------------------

    def write_joint_state(
        self, topic: str, stamp_ns: int, velocity: float, effort: float, *, name: str = SHAFT_JOINT
    ) -> None:
        """``sensor_msgs/JointState``: ``name=[name]``, ``velocity=[omega]`` [rad/s], ``effort=[Q_m]`` [N m].

        ``position`` is empty.
        """
        ts = _check_stamp(stamp_ns)
        body = serialize_joint_state(ts, velocity, effort, frame_id=self.frame_id, name=name)
        self._write(self._connection(topic, JOINT_STATE), ts, body)

    def write_wrench(self, topic: str, stamp_ns: int, force_x: float, torque_x: float = 0.0) -> None:
        """``geometry_msgs/WrenchStamped``: ``force.x`` = T [N], ``torque.x`` = Q [N m]; the rest 0."""
        ts = _check_stamp(stamp_ns)
        body = pack_wrench_stamped(ts, force_x, torque_x, frame_id=self.frame_id)
        self._write(self._connection(topic, WRENCH_STAMPED), ts, body)

    def write_twist(self, topic: str, stamp_ns: int, linear_x: float, angular_z: float = 0.0) -> None:
        """``geometry_msgs/TwistStamped``: ``linear.x`` [m/s] (U or u_a), ``angular.z`` [rad/s]; rest 0."""
        ts = _check_stamp(stamp_ns)
        body = pack_twist_stamped(ts, linear_x, angular_z, frame_id=self.frame_id)
        self._write(self._connection(topic, TWIST_STAMPED), ts, body)

    def write_float64(self, topic: str, stamp_ns: int, value: float) -> None:
        """``std_msgs/Float64`` ``data = value``, log time ``stamp_ns`` [ns]."""
        self._write(self._connection(topic, FLOAT64), _check_stamp(stamp_ns), serialize_float64(value))

    def write_clock(self, stamp_ns: int, topic: str = "/clock") -> None:
        """``rosgraph_msgs/Clock`` holding ``stamp_ns`` [ns]."""
        ts = _check_stamp(stamp_ns)
        self._write(self._connection(topic, CLOCK), ts, serialize_clock(ts))

    def write_diagnostics(
        self, stamp_ns: int, entries: Sequence[DiagnosticEntry], topic: str = "/diagnostics"
    ) -> None:
        """``diagnostic_msgs/DiagnosticArray`` of ``entries`` (write it at a low rate, e.g. 1 Hz)."""
        ts = _check_stamp(stamp_ns)
        body = serialize_diagnostics(ts, entries, frame_id=self.frame_id)
        self._write(self._connection(topic, DIAGNOSTIC_ARRAY), ts, body)
