"""``thrust-estimator replay``: run the estimator offline over a recorded rosbag2 bag.

``thrust-estimator replay BAG --params FILE --output OUT [--overwrite] [--no-progress]``

Every ``shaft/state`` sample of ``BAG`` (MCAP or sqlite3, as ``ros2 bag
record`` writes them) goes through the same core as the live node
(:class:`thrust_estimator.core.estimator.ThrustEstimator`, MODEL.md M17-M23),
in the bag's order, computed from ``header.stamp`` (never the record time).
``OUT`` is written as a rosbag2 MCAP bag (metadata version 9) holding

- ``thrust/estimate`` (``geometry_msgs/msg/WrenchStamped``): ``force.x`` = T_hat
  [N], ``torque.x`` = Qp_hat [N m], ``header.stamp`` = the input sample's stamp
  (also the log time), one message per *accepted* input sample;
- ``inflow/estimate`` (``geometry_msgs/msg/TwistStamped``, extension):
  ``linear.x`` = u_a_hat [m/s] (M23), one per accepted sample;
- ``thrust/estimate_ct`` (WrenchStamped, ``force.x`` = the C_T baseline thrust,
  ``torque.x`` = NaN) when the CT baseline is enabled in the parameters and the
  bag holds ``vessel/velocity``.

A sample the core drops (``nonfinite`` value, ``duplicate`` stamp,
``out_of_order`` stamp) and a malformed message (no velocity/effort, joint not
found, truncated) produce no output message; both are counted and reported by
reason in the summary.  A ``gap`` or a jump back in time (``time_backwards``)
re-initialises the observer and still gives an estimate (also reported).
Where the bag holds ``truth/thrust`` the accuracy table (:func:`accuracy_table`)
is printed.

The output is written by :class:`thrust_estimator.bagio.BagWriter` into a
temporary sibling folder and renamed on success: a failed or interrupted run
leaves nothing at ``OUT`` (and an existing ``OUT`` untouched).

Input messages are decoded by a small CDR decoder for the fixed layouts used
here (JointState, WrenchStamped, TwistStamped, either byte order), about three
times cheaper per message than the generic ``rosbags`` deserialiser.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np
import numpy.typing as npt

from thrust_estimator import config
from thrust_estimator.core.errors import InputError, ThrustEstimatorError

if TYPE_CHECKING:
    from thrust_estimator.core.estimator import EstimatorParams

__all__ = [
    "DEFAULT_JOINT",
    "AccuracyRow",
    "ReplayResult",
    "TopicNames",
    "accuracy_table",
    "check_output",
    "format_accuracy_table",
    "iter_estimates",
    "load_estimator_params",
    "open_bag_reader",
    "pack_twist_stamped",
    "pack_wrench_stamped",
    "parse_joint_state",
    "parse_vector_stamped",
    "register",
    "replay_bag",
    "run",
]

FloatArray = npt.NDArray[np.float64]

DEFAULT_JOINT = "propeller_shaft"
"""Name of the shaft joint looked up in ``JointState.name`` (index 0 when the list is empty)."""

NODE_NAME = "thrust_estimator"
ESTIMATE_TOPIC = "/thrust/estimate"
ESTIMATE_CT_TOPIC = "/thrust/estimate_ct"
INFLOW_TOPIC = "/inflow/estimate"
DROP_REASONS = ("nonfinite", "duplicate", "out_of_order")  # the core drops these: no output message
REINIT_REASONS = ("gap", "time_backwards")  # the core re-initialises the observer and still estimates
_WARMUP_S = 2.0  # accuracy is evaluated after the first 2 s (observer transient)

# ---------------------------------------------------------------------------
# Minimal CDR codec (XCDR1, both byte orders) for the message layouts we use.
# Offsets are relative to the byte after the 4-byte encapsulation header.
# ---------------------------------------------------------------------------
_CDR_BE = b"\x00\x00"
_CDR_LE = b"\x00\x01"


def _endian(raw: bytes | memoryview) -> str:
    head = bytes(raw[:2])
    if head == _CDR_LE:
        return "<"
    if head == _CDR_BE:
        return ">"
    raise ValueError(f"unknown CDR encapsulation {head!r}")


_U32 = {"<": struct.Struct("<I"), ">": struct.Struct(">I")}
_F64 = {"<": struct.Struct("<d"), ">": struct.Struct(">d")}
_HDR = {"<": struct.Struct("<iII"), ">": struct.Struct(">iII")}


def _read_header(raw: bytes | memoryview, e: str) -> tuple[int, int, int]:
    """Return (sec, nanosec, offset after frame_id) of a std_msgs/Header at the start."""
    sec, nsec, length = _HDR[e].unpack_from(raw, 4)
    end = 16 + length
    if length < 1 or end > len(raw):
        raise ValueError("bad header.frame_id")
    return sec, nsec, end - 4


def parse_joint_state(raw: bytes | memoryview, joint: str = DEFAULT_JOINT) -> tuple[int, float, float]:
    """Decode a CDR ``sensor_msgs/msg/JointState``: return (stamp [ns], omega [rad/s], Q_m [N m]).

    The joint is looked up by name when ``name`` is non-empty, else index 0 is used.
    Raises ``ValueError`` (or ``struct.error``) with a short reason for a malformed message.
    """
    e = _endian(raw)
    u32 = _U32[e].unpack_from
    sec, nsec, off = _read_header(raw, e)
    n = len(raw) - 4
    off = (off + 3) & ~3
    (count,) = u32(raw, off + 4)
    off += 4
    index = 0
    if count:
        found = -1
        want = joint.encode("utf-8")
        for i in range(count):
            off = (off + 3) & ~3
            (length,) = u32(raw, off + 4)
            off += 4
            if off + length > n or length < 1:
                raise ValueError("bad name string")
            if found < 0 and raw[off + 4 : off + 3 + length] == want:
                found = i
            off += length
        if found < 0:
            raise ValueError(f"joint {joint!r} not in name")
        index = found
    counts = [0, 0, 0]
    starts = [0, 0, 0]
    for k in range(3):  # position, velocity, effort
        off = (off + 3) & ~3
        (cnt,) = u32(raw, off + 4)
        off += 4
        if cnt:
            off = (off + 7) & ~7
        if off + 8 * cnt > n:
            raise ValueError("truncated message")
        counts[k] = cnt
        starts[k] = off
        off += 8 * cnt
    if counts[1] <= index:
        raise ValueError("no velocity for the joint")
    if counts[2] <= index:
        raise ValueError("no effort for the joint")
    f64 = _F64[e].unpack_from
    (omega,) = f64(raw, starts[1] + 4 + 8 * index)
    (torque,) = f64(raw, starts[2] + 4 + 8 * index)
    return sec * 1_000_000_000 + nsec, omega, torque


def parse_vector_stamped(
    raw: bytes | memoryview,
) -> tuple[int, tuple[float, float, float, float, float, float]]:
    """Decode a CDR WrenchStamped or TwistStamped: (stamp [ns], the six doubles in order)."""
    e = _endian(raw)
    sec, nsec, off = _read_header(raw, e)
    off = (off + 7) & ~7
    if off + 48 > len(raw) - 4:
        raise ValueError("truncated message")
    values = struct.unpack_from(e + "6d", raw, off + 4)
    return sec * 1_000_000_000 + nsec, values


_PREFIX_CACHE: dict[bytes, bytes] = {}


def _vec6_prefix(frame_id: bytes) -> bytes:
    """The frame_id string and the padding that aligns the six doubles to 8 bytes."""
    hit = _PREFIX_CACHE.get(frame_id)
    if hit is None:
        length = len(frame_id) + 1
        pad = (-(12 + length)) % 8
        hit = struct.pack("<I", length) + frame_id + b"\x00" * (1 + pad)
        _PREFIX_CACHE[frame_id] = hit
    return hit


_HEAD = struct.Struct("<2s2xiI")
_SIX = struct.Struct("<6d")


def pack_wrench_stamped(stamp_ns: int, force_x: float, torque_x: float, frame_id: bytes = b"") -> bytes:
    """Encode a little-endian CDR ``geometry_msgs/msg/WrenchStamped`` (force.x, torque.x; rest 0)."""
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return (
        _HEAD.pack(_CDR_LE, sec, nsec)
        + _vec6_prefix(frame_id)
        + _SIX.pack(force_x, 0.0, 0.0, torque_x, 0.0, 0.0)
    )


def pack_twist_stamped(stamp_ns: int, linear_x: float, frame_id: bytes = b"") -> bytes:
    """Encode a little-endian CDR ``geometry_msgs/msg/TwistStamped`` (linear.x; rest 0)."""
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return (
        _HEAD.pack(_CDR_LE, sec, nsec) + _vec6_prefix(frame_id) + _SIX.pack(linear_x, 0.0, 0.0, 0.0, 0.0, 0.0)
    )


# ---------------------------------------------------------------------------
# Bag access
# ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class TopicNames:
    """Topic names looked up in the input bag (matched with or without the leading '/')."""

    state: str = "/shaft/state"
    velocity: str = "/vessel/velocity"
    truth: str = "/truth/thrust"
    inflow: str = "/truth/inflow"


def _norm(topic: str) -> str:
    return "/" + topic.lstrip("/")


def open_bag_reader(path: Path) -> Any:
    """Open a rosbag2 bag folder (or a single .mcap/.db3 file) for raw reading.

    Raises :class:`InputError` with a one-line reason when it is not a readable bag.
    """
    from rosbags.rosbag2 import Reader  # local import: keeps `--help` fast

    if not path.exists():
        raise InputError(f"bag {str(path)!r}: no such file or folder")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as err:  # rosbags raises several unrelated types
        raise InputError(f"bag {str(path)!r}: not a readable rosbag2 bag ({_one_line(err)})") from None
    return reader


def _one_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


# ---------------------------------------------------------------------------
# Accuracy evaluation
# ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class AccuracyRow:
    """One row of the accuracy table: NRMSE [% of peak |T|] and RMS torque error [N m]."""

    label: str
    samples: int
    nrmse: float
    nrmse_ct: float
    nrmse_static: float
    rms_torque: float


def _nrmse(est: FloatArray, truth: FloatArray, peak: float) -> float:
    ok = np.isfinite(est)
    if not ok.any() or peak <= 0.0:
        return math.nan
    return float(100.0 * np.sqrt(np.mean((est[ok] - truth[ok]) ** 2)) / peak)


def accuracy_table(
    stamps_ns: npt.NDArray[np.int64],
    omega: FloatArray,
    thrust: FloatArray,
    torque: FloatArray,
    thrust_ct: FloatArray,
    thrust_static: FloatArray,
    truth_stamps_ns: npt.NDArray[np.int64],
    truth_thrust: FloatArray,
    truth_torque: FloatArray,
    inflow_stamps_ns: npt.NDArray[np.int64] | None = None,
    inflow: FloatArray | None = None,
    *,
    warmup_s: float = _WARMUP_S,
) -> list[AccuracyRow]:
    """Compare estimates with the truth; rows 'all' and one per quadrant (MODEL.md M6 quadrants).

    Truth is linearly interpolated to the estimate stamps (no extrapolation);
    samples in the first ``warmup_s`` seconds after the first estimate are
    left out.  Thrust NRMSE is the RMS error over the peak |T_true| of all
    evaluated samples, in percent (one normaliser for every row, so rows are
    comparable); the quadrant is taken from the measured omega and, when
    given, the true advance speed u_a (else the rows split by the sign of
    omega only).  NaN baselines (switched off) give NaN entries.
    """
    if stamps_ns.size == 0 or truth_stamps_ns.size == 0:
        return []
    t0 = int(stamps_ns[0])
    ts = (stamps_ns - t0) * 1e-9
    tt = (truth_stamps_ns - t0) * 1e-9
    order = np.argsort(tt, kind="stable")
    tt, tT, tQ = tt[order], truth_thrust[order], truth_torque[order]
    keep = (ts >= warmup_s) & (ts >= tt[0]) & (ts <= tt[-1])
    if not keep.any():
        return []
    t_eval = ts[keep]
    T_true = np.interp(t_eval, tt, tT)
    Q_true = np.interp(t_eval, tt, tQ)
    est, q_est, ct, st, w = thrust[keep], torque[keep], thrust_ct[keep], thrust_static[keep], omega[keep]
    peak = float(np.max(np.abs(T_true)))
    groups: list[tuple[str, npt.NDArray[np.bool_]]] = [("all", np.ones(t_eval.size, dtype=bool))]
    if inflow_stamps_ns is not None and inflow is not None and inflow_stamps_ns.size:
        ti = (inflow_stamps_ns - t0) * 1e-9
        o = np.argsort(ti, kind="stable")
        ua = np.interp(t_eval, ti[o], inflow[o])
        groups += [
            ("Q1 u_a>=0 w>=0", (ua >= 0) & (w >= 0)),
            ("Q2 u_a>=0 w<0", (ua >= 0) & (w < 0)),
            ("Q3 u_a<0 w<0", (ua < 0) & (w < 0)),
            ("Q4 u_a<0 w>=0", (ua < 0) & (w >= 0)),
        ]
    else:
        groups += [("w>=0", w >= 0), ("w<0", w < 0)]
    rows = []
    for label, m in groups:
        n = int(m.sum())
        if n == 0:
            continue
        rows.append(
            AccuracyRow(
                label=label,
                samples=n,
                nrmse=_nrmse(est[m], T_true[m], peak),
                nrmse_ct=_nrmse(ct[m], T_true[m], peak),
                nrmse_static=_nrmse(st[m], T_true[m], peak),
                rms_torque=float(np.sqrt(np.mean((q_est[m] - Q_true[m]) ** 2))),
            )
        )
    return rows


def format_accuracy_table(rows: list[AccuracyRow], peak_note: str = "") -> str:
    """Render the accuracy rows as a fixed-width text table."""

    def pct(v: float) -> str:
        return "     -" if not math.isfinite(v) else f"{v:6.2f}"

    lines = [
        "accuracy (thrust NRMSE in % of peak |T|, after the first 2 s" + peak_note + ")",
        f"{'region':<16} {'samples':>8} {'T_hat':>7} {'T_CT':>7} {'T_stat':>7} {'RMS Qp err [N m]':>17}",
    ]
    for r in rows:
        lines.append(
            f"{r.label:<16} {r.samples:>8d} {pct(r.nrmse):>7} {pct(r.nrmse_ct):>7} "
            f"{pct(r.nrmse_static):>7} {r.rms_torque:>17.4g}"
        )
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# The replay
# ---------------------------------------------------------------------------
@dataclass
class ReplayResult:
    """What a replay did: counts, the estimate series and (with truth) the accuracy rows."""

    samples: int = 0
    written: int = 0
    written_ct: int = 0
    malformed: dict[str, int] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    reinitialised: dict[str, int] = field(default_factory=dict)
    accuracy: list[AccuracyRow] = field(default_factory=list)
    seconds: float = 0.0


class _Progress:
    """A one-line progress bar on a terminal (stderr); silent otherwise."""

    def __init__(self, total: int, stream: TextIO | None) -> None:
        self.total = max(total, 1)
        self.stream = stream
        self.next_at = 0
        self.step = max(self.total // 200, 1)

    def update(self, done: int) -> None:
        if self.stream is None or done < self.next_at:
            return
        self.next_at = done + self.step
        frac = min(done / self.total, 1.0)
        bar = "#" * int(30 * frac)
        self.stream.write(f"\rreplay [{bar:<30}] {100 * frac:5.1f}% {done}/{self.total}")
        self.stream.flush()

    def close(self) -> None:
        if self.stream is not None:
            self.next_at = 0
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()


def check_output(bag: Path, output: Path, overwrite: bool) -> None:
    """Refuse an output that is the input, has no parent folder, or exists without ``overwrite``."""
    if output.resolve() == bag.resolve():
        raise InputError(f"--output {str(output)!r}: must differ from the input bag")
    if not output.parent.is_dir():
        raise InputError(f"--output {str(output)!r}: folder {str(output.parent)!r} does not exist")
    if output.exists() and not overwrite:
        raise InputError(f"--output {str(output)!r}: exists already (use --overwrite)")
    if (
        output.exists()
        and output.is_dir()
        and any(output.iterdir())
        and not (output / "metadata.yaml").is_file()
    ):
        raise InputError(f"--output {str(output)!r}: exists and is not a rosbag2 bag; refusing to replace it")


def replay_bag(
    bag: Path,
    params: EstimatorParams,
    output: Path,
    *,
    overwrite: bool = False,
    topics: TopicNames = TopicNames(),
    joint: str = DEFAULT_JOINT,
    progress: TextIO | None = None,
    on_estimate: Callable[[int, Any], None] | None = None,
) -> ReplayResult:
    """Run the estimator over ``bag`` and write ``output`` (see the module docstring).

    Raises :class:`InputError` for an unreadable bag, a bag without the state
    topic, or an unusable output path; nothing is left at ``output`` then.
    """
    from thrust_estimator.bagio import BagWriter
    from thrust_estimator.core.estimator import ThrustEstimator

    check_output(bag, output, overwrite)
    reader = open_bag_reader(bag)
    result = ReplayResult()
    started = time.perf_counter()
    try:
        by_topic = {_norm(c.topic): c for c in reader.connections}
        state_t, vel_t, truth_t, inflow_t = (
            _norm(t) for t in (topics.state, topics.velocity, topics.truth, topics.inflow)
        )
        if state_t not in by_topic:
            raise InputError(
                f"bag {str(bag)!r}: no topic {state_t!r} (topics: {', '.join(sorted(by_topic))})"
            )
        estimator = ThrustEstimator(params)
        use_velocity = bool(params.baseline.enabled) and vel_t in by_topic
        roles = (state_t, vel_t, truth_t, inflow_t) if use_velocity else (state_t, truth_t, inflow_t)
        wanted = [by_topic[t] for t in roles if t in by_topic]
        bar = _Progress(sum(int(c.msgcount) for c in wanted), progress)

        stamps: list[int] = []
        omegas: list[float] = []
        est_t: list[float] = []
        est_q: list[float] = []
        est_ct: list[float] = []
        est_st: list[float] = []
        truth: list[tuple[int, float, float]] = []
        inflow: list[tuple[int, float]] = []
        t0: int | None = None
        malformed = result.malformed

        with BagWriter(output, storage="mcap", overwrite=overwrite) as out:
            write_wrench = out.write_wrench
            write_twist = out.write_twist
            update = estimator.update
            done = 0
            for conn, _t_log, raw in reader.messages(connections=wanted):
                done += 1
                if progress is not None:
                    bar.update(done)
                topic = _norm(conn.topic)
                if topic == state_t:
                    result.samples += 1
                    try:
                        stamp, omega, qm = parse_joint_state(raw, joint)
                    except ValueError as err:
                        malformed[str(err)] = malformed.get(str(err), 0) + 1
                        continue
                    except struct.error:
                        malformed["truncated message"] = malformed.get("truncated message", 0) + 1
                        continue
                    if t0 is None:
                        t0 = stamp
                    est = update((stamp - t0) * 1e-9, omega, qm)
                    if est is None:
                        continue
                    write_wrench(ESTIMATE_TOPIC, stamp, est.thrust, est.torque)
                    write_twist(INFLOW_TOPIC, stamp, est.u_a_hat)
                    if use_velocity and math.isfinite(est.thrust_ct):
                        write_wrench(ESTIMATE_CT_TOPIC, stamp, est.thrust_ct, math.nan)
                        result.written_ct += 1
                    result.written += 1
                    stamps.append(stamp)
                    omegas.append(omega)
                    est_t.append(est.thrust)
                    est_q.append(est.torque)
                    est_ct.append(est.thrust_ct)
                    est_st.append(est.thrust_static)
                    if on_estimate is not None:
                        on_estimate(stamp, est)
                    continue
                try:
                    stamp, values = parse_vector_stamped(raw)
                except (ValueError, struct.error):
                    key = f"{topic}: malformed"
                    malformed[key] = malformed.get(key, 0) + 1
                    continue
                if topic == vel_t:
                    if t0 is None:
                        t0 = stamp
                    estimator.update_velocity((stamp - t0) * 1e-9, values[0])
                elif topic == truth_t:
                    truth.append((stamp, values[0], values[3]))
                elif topic == inflow_t:
                    inflow.append((stamp, values[0]))
            if progress is not None:
                bar.close()
        counters = estimator.counters
        result.rejected = {k: int(counters[k]) for k in DROP_REASONS if counters.get(k)}
        result.reinitialised = {k: int(counters[k]) for k in REINIT_REASONS if counters.get(k)}
        if truth and stamps:
            tr = np.array([(x[1], x[2]) for x in truth], dtype=np.float64)
            result.accuracy = accuracy_table(
                np.array(stamps, dtype=np.int64),
                np.array(omegas),
                np.array(est_t),
                np.array(est_q),
                np.array(est_ct),
                np.array(est_st),
                np.array([x[0] for x in truth], dtype=np.int64),
                tr[:, 0],
                tr[:, 1],
                np.array([x[0] for x in inflow], dtype=np.int64) if inflow else None,
                np.array([x[1] for x in inflow], dtype=np.float64) if inflow else None,
            )
    finally:
        reader.close()
    result.seconds = time.perf_counter() - started
    return result


def load_estimator_params(path: Path | None) -> EstimatorParams:
    """Defaults of config/estimator.yaml, overridden by ``path`` (node key thrust_estimator), validated."""
    from thrust_estimator.core.estimator import EstimatorParams

    nested: Mapping[str, Any] = config.load_default_params(NODE_NAME)
    if path is not None:
        if not path.is_file():
            raise InputError(f"--params {str(path)!r}: no such file")
        nested = config.deep_merge(nested, config.load_params_file(path, NODE_NAME))
    return EstimatorParams.from_mapping(nested)


def register(subparsers: Any) -> None:
    """Add the ``replay`` subcommand to the dispatcher's subparsers."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "replay",
        help="run the thrust estimator over a rosbag2 bag, write the estimates as an MCAP bag",
        description=(
            "Run the estimator over every shaft/state sample of BAG (MCAP or sqlite3) and write OUT "
            "(MCAP) with thrust/estimate (+ inflow/estimate, + thrust/estimate_ct with the CT baseline). "
            "Prints the accuracy table where BAG holds truth/thrust."
        ),
    )
    p.add_argument("bag", type=Path, metavar="BAG", help="input rosbag2 folder (or .mcap/.db3 file)")
    p.add_argument(
        "--params",
        type=Path,
        metavar="FILE",
        default=None,
        help="estimator parameters (ROS params YAML, node thrust_estimator); default config/estimator.yaml",
    )
    p.add_argument("--output", "-o", type=Path, metavar="OUT", required=True, help="output bag folder (MCAP)")
    p.add_argument("--overwrite", action="store_true", help="replace OUT if it exists")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (it only shows on a terminal)")
    names = TopicNames()
    p.add_argument("--state-topic", default=names.state, help="JointState topic (default %(default)s)")
    p.add_argument("--velocity-topic", default=names.velocity, help="TwistStamped surge speed topic")
    p.add_argument("--truth-topic", default=names.truth, help="WrenchStamped true thrust/torque topic")
    p.add_argument("--inflow-topic", default=names.inflow, help="TwistStamped true advance speed topic")
    p.add_argument(
        "--joint", default=DEFAULT_JOINT, help="joint name in JointState.name (default %(default)s)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``replay``; 0 ok, 2 bad input (ThrustEstimatorError propagates to the dispatcher)."""
    params = load_estimator_params(args.params)
    progress = sys.stderr if (not args.no_progress and sys.stderr.isatty()) else None
    topics = TopicNames(args.state_topic, args.velocity_topic, args.truth_topic, args.inflow_topic)
    try:
        result = replay_bag(
            args.bag,
            params,
            args.output,
            overwrite=args.overwrite,
            topics=topics,
            joint=args.joint,
            progress=progress,
        )
    except ThrustEstimatorError:
        raise
    except OSError as err:
        raise InputError(f"replay: {_one_line(err)}") from None
    rate = result.samples / result.seconds if result.seconds > 0 else math.inf
    print(
        f"replay: {result.samples} shaft/state samples -> {result.written} thrust/estimate"
        + (f", {result.written_ct} thrust/estimate_ct" if result.written_ct else "")
        + f" in {str(args.output)!r} ({result.seconds:.2f} s, {rate:,.0f} samples/s)"
    )
    if result.rejected:
        print("rejected by the estimator (no output message): " + _fmt_counts(result.rejected))
    if result.reinitialised:
        print("observer re-initialised (estimate still written): " + _fmt_counts(result.reinitialised))
    if result.malformed:
        print("malformed messages dropped: " + _fmt_counts(result.malformed))
    if result.accuracy:
        print(format_accuracy_table(result.accuracy))
    return 0


def _fmt_counts(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))


def iter_estimates(path: Path, topic: str = "/thrust/estimate") -> Iterator[tuple[int, int, float, float]]:
    """Read back (log time, stamp [ns], force.x, torque.x) of ``topic`` from a bag (for tests and tools)."""
    reader = open_bag_reader(path)
    try:
        conns = [c for c in reader.connections if _norm(c.topic) == _norm(topic)]
        if not conns:
            return
        for _conn, t_log, raw in reader.messages(connections=conns):
            stamp, v = parse_vector_stamped(raw)
            yield t_log, stamp, v[0], v[3]
    finally:
        reader.close()
