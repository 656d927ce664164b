"""Offline replay: run the estimator over a recorded rosbag2 bag and write its estimates as a bag.

Every ``shaft/state`` sample of the input (MCAP or sqlite3, as ``ros2 bag record`` writes them)
goes through the same core as the live node
(:func:`thrust_estimator.core.speed_aid.build_estimator`: the 001 ThrustEstimator, MODEL.md M17-M23,
speed-aided with ``speed_aid.enabled``, S1-S14), in the bag's order, computed from ``header.stamp`` (never
the record time).  The output is an MCAP bag (metadata version 9) holding

- ``thrust/estimate`` (WrenchStamped): ``force.x`` = T_hat [N], ``torque.x`` = Qp_hat [N m],
  ``header.stamp`` = the input sample's stamp (also the log time), one per *accepted* sample;
- ``inflow/estimate`` (TwistStamped, extension): ``linear.x`` = u_a_hat [m/s] (M23), one per
  accepted sample;
- ``thrust/estimate_ct`` (WrenchStamped, ``force.x`` = the C_T baseline thrust, ``torque.x`` =
  NaN) when the CT baseline is enabled and the bag holds ``vessel/velocity``;
- ``thrust/estimate_smoothed`` (WrenchStamped, extension): T_hat and Qp_hat through the low-pass of
  ``output.smoothing_time_constant`` when that is > 0, one per accepted sample (the
  :class:`~thrust_estimator.core.smoothing.OutputFilter` of the per-sample pipeline the live node
  shares, so both give the same).

A sample the core drops (``nonfinite``, ``duplicate``, ``out_of_order``, ``spike_omega``,
``spike_torque``), a sample with a negative header stamp (``negative_stamp``) and a malformed message
produce no output message; each is counted by reason.  Every input topic must carry its message
type (JointState, TwistStamped, WrenchStamped; else one-line refusal), and no output path may
replace, sit in or hold an input (:func:`thrust_estimator.config.paths.check_output_paths`).  A ``gap``
or ``time_backwards`` re-initialises the observer and still gives an estimate.  Where the bag
holds ``truth/thrust`` the accuracy table (:func:`accuracy_table`) is computed; with the speed aid on,
the result counts the estimates it was in use for and the mean weight of the measured ratio.  The output is
written atomically by :class:`thrust_estimator.bag.BagWriter`: a failed run leaves nothing at the
output path.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final, TextIO

import numpy as np
import numpy.typing as npt

from thrust_estimator.bag.codec import parse_joint_state, parse_vector_stamped
from thrust_estimator.bag.errors import MalformedMessageError
from thrust_estimator.bag.metadata import (
    JOINT_STATE,
    SHAFT_JOINT,
    TWIST_STAMPED,
    WRENCH_STAMPED,
    absolute_topic,
)
from thrust_estimator.bag.reader import check_topic_type, one_connection_each, open_bag_reader, reading
from thrust_estimator.bag.writer import BagWriter
from thrust_estimator.config.paths import check_output_paths, output_error
from thrust_estimator.core.errors import InputError
from thrust_estimator.core.pipeline import DIAGNOSED_KEYS, REINIT_KEYS, SAMPLE_DROP_KEYS, SamplePipeline
from thrust_estimator.core.smoothing import OutputFilter
from thrust_estimator.core.speed_aid import SpeedAidedEstimator, build_estimator
from thrust_estimator.core.timestamps import seconds_since

if TYPE_CHECKING:
    from thrust_estimator.core.estimator import Estimate, EstimatorParams
    from thrust_estimator.core.speed_aid import AnyEstimator

__all__ = [
    "DIAGNOSED",
    "DROP_REASONS",
    "ESTIMATE_CT_TOPIC",
    "ESTIMATE_SMOOTHED_TOPIC",
    "ESTIMATE_TOPIC",
    "INFLOW_TOPIC",
    "REINIT_REASONS",
    "AccuracyRow",
    "Progress",
    "ReplayResult",
    "TopicNames",
    "accuracy_table",
    "check_output",
    "format_accuracy_table",
    "format_counts",
    "replay_bag",
]

FloatArray = npt.NDArray[np.float64]

ESTIMATE_TOPIC: Final = "/thrust/estimate"
ESTIMATE_CT_TOPIC: Final = "/thrust/estimate_ct"
ESTIMATE_SMOOTHED_TOPIC: Final = "/thrust/estimate_smoothed"
INFLOW_TOPIC: Final = "/inflow/estimate"
DROP_REASONS: Final = SAMPLE_DROP_KEYS  # no output
DIAGNOSED: Final = DIAGNOSED_KEYS  # estimate written, the condition counted
REINIT_REASONS: Final = REINIT_KEYS  # observer restarted, estimate written
_WARMUP_S: Final = 2.0  # accuracy is evaluated after the first 2 s (observer transient)


@dataclass(frozen=True, slots=True)
class TopicNames:
    """Topic names looked up in the input bag (matched with or without the leading '/')."""

    state: str = "/shaft/state"
    velocity: str = "/vessel/velocity"
    truth: str = "/truth/thrust"
    inflow: str = "/truth/inflow"


def check_output(bag: Path, output: Path, overwrite: bool, inputs: Sequence[Path] = ()) -> None:
    """Refuse an output that collides with ``bag`` or ``inputs`` (any path form), has no parent
    folder, exists without ``overwrite``, or exists and is not a folder holding only a bag."""
    check_output_paths([bag, *inputs], output, overwrite, kind="bag")


def format_counts(counts: Mapping[str, int]) -> str:
    """``"a: 1, b: 2"``, sorted by key."""
    return ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))


# --------------------------------------------------------------------------- accuracy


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
    ts = seconds_since(stamps_ns, t0)
    tt = seconds_since(truth_stamps_ns, t0)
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
        ti = seconds_since(inflow_stamps_ns, t0)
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


# --------------------------------------------------------------------------- the replay


@dataclass
class ReplayResult:
    """What a replay did: message counts by outcome, the run time and (with truth) the accuracy rows."""

    samples: int = 0
    written: int = 0
    written_ct: int = 0
    written_smoothed: int = 0
    thrust_noise: float = math.nan  # robust RMS [N] of T_hat - its low-pass over the last samples
    malformed: dict[str, int] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    diagnosed: dict[str, int] = field(default_factory=dict)
    reinitialised: dict[str, int] = field(default_factory=dict)
    accuracy: list[AccuracyRow] = field(default_factory=list)
    seconds: float = 0.0
    aid_in_use: int = -1  # estimates with the speed aid in use (weight > 0); -1: speed aid off
    aid_weight_mean: float = math.nan  # mean weight of the measured ratio (S9) over the estimates


class Progress:
    """A one-line progress bar on ``stream`` (a terminal's stderr); silent when ``stream`` is None."""

    def __init__(self, total: int, stream: TextIO | None, label: str = "replay") -> None:
        self.total = max(total, 1)
        self.stream = stream
        self.label = label
        self.next_at = 0
        self.step = max(self.total // 200, 1)

    def update(self, done: int) -> None:
        """Redraw the bar for ``done`` of ``total`` items (at most about 200 times in all)."""
        if self.stream is None or done < self.next_at:
            return
        self.next_at = done + self.step
        frac = min(done / self.total, 1.0)
        bar = "#" * int(30 * frac)
        self.stream.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}% {done}/{self.total}")
        self.stream.flush()

    def close(self) -> None:
        """Draw the full bar and end its line."""
        if self.stream is not None:
            self.next_at = 0
            self.update(self.total)
            self.stream.write("\n")
            self.stream.flush()


@dataclass(frozen=True, slots=True)
class _Plan:
    """The input connections of a replay by role (absolute topic names)."""

    state: str
    velocity: str | None  # None: the CT baseline is off or the bag has no surge speed
    truth: str
    inflow: str
    connections: list[Any]


def _plan(
    bag: Path, reader: Any, topics: TopicNames, params: EstimatorParams, chosen: Mapping[str, int]
) -> _Plan:
    """The connections to read; InputError when the bag has no state topic (or no sample on it),
    or a topic read holds several connections and ``chosen`` names none of them."""
    state, vel, truth, inflow = (
        absolute_topic(t) for t in (topics.state, topics.velocity, topics.truth, topics.inflow)
    )
    by_topic = one_connection_each(bag, reader.connections, (state, vel, truth, inflow), chosen)
    if state not in by_topic:
        every = sorted({absolute_topic(c.topic) for c in reader.connections})
        raise InputError(f"bag {str(bag)!r}: no topic {state!r} (topics: {', '.join(every) or 'none'})")
    if int(by_topic[state].msgcount) == 0:
        raise InputError(f"bag {str(bag)!r}: topic {state!r} holds no message; nothing to replay")
    wants_speed = bool(params.baseline.enabled) or bool(params.speed_aid.enabled)
    velocity = vel if wants_speed and vel in by_topic else None
    roles = (state, velocity, truth, inflow)
    for topic, msgtype in zip(
        roles, (JOINT_STATE, TWIST_STAMPED, WRENCH_STAMPED, TWIST_STAMPED), strict=True
    ):
        if topic is not None and topic in by_topic:
            check_topic_type(bag, by_topic[topic], msgtype)
    return _Plan(
        state, velocity, truth, inflow, [by_topic[t] for t in roles if t is not None and t in by_topic]
    )


class _Replay:
    """The per-message step of a replay: decode, estimate, write, and collect the series."""

    def __init__(
        self,
        estimator: AnyEstimator,
        out: BagWriter,
        plan: _Plan,
        joint: str,
        result: ReplayResult,
        on_estimate: Callable[[int, Any], None] | None,
        output: OutputFilter,
    ) -> None:
        self.estimator = estimator
        self.aided = (
            estimator if isinstance(estimator, SpeedAidedEstimator) and estimator.params.enabled else None
        )
        self.aid_weights = 0.0
        self.aid_in_use = 0
        self.out = out
        self.plan = plan
        self.joint = joint
        self.result = result
        self.on_estimate = on_estimate
        self.pipeline = SamplePipeline(estimator, output=output)  # the node's per-sample path
        self.output = self.pipeline.output  # thrust/estimate_smoothed and the noise of T_hat
        self.series: list[tuple[int, float, float, float, float, float]] = []  # stamp, w, T, Q, T_CT, T_st
        self.truth: list[tuple[int, float, float]] = []
        self.inflow: list[tuple[int, float]] = []

    def _malformed(self, key: str) -> None:
        m = self.result.malformed
        m[key] = m.get(key, 0) + 1

    def message(self, topic: str, raw: bytes) -> None:
        """Handle one raw input message of ``topic`` (absolute)."""
        if topic == self.plan.state:
            self.state(raw)
            return
        try:
            stamp, values = parse_vector_stamped(raw)
        except MalformedMessageError:
            self._malformed(f"{topic}: malformed")
            return
        if topic == self.plan.velocity:
            self.pipeline.velocity(stamp, values[0])
        elif topic == self.plan.truth:
            self.truth.append((stamp, values[0], values[3]))
        elif topic == self.plan.inflow:
            self.inflow.append((stamp, values[0]))

    def state(self, raw: bytes) -> None:
        """One shaft/state sample: estimate and write the estimate messages."""
        self.result.samples += 1
        try:
            stamp, omega, qm = parse_joint_state(raw, self.joint)
        except MalformedMessageError as err:
            self._malformed(str(err))
            return
        est = self.pipeline.state(stamp, omega, qm)
        if est is not None:
            self._write(stamp, omega, est)

    def _write(self, stamp: int, omega: float, est: Estimate) -> None:
        out, result = self.out, self.result
        out.write_wrench(ESTIMATE_TOPIC, stamp, est.thrust, est.torque)
        out.write_twist(INFLOW_TOPIC, stamp, est.u_a_hat)
        if self.plan.velocity is not None and math.isfinite(est.thrust_ct):
            out.write_wrench(ESTIMATE_CT_TOPIC, stamp, est.thrust_ct, math.nan)
            result.written_ct += 1
        result.written += 1
        smoothed = self.output
        if smoothed.smoothing:
            out.write_wrench(ESTIMATE_SMOOTHED_TOPIC, stamp, smoothed.thrust, smoothed.torque)
            result.written_smoothed += 1
        self.series.append((stamp, omega, est.thrust, est.torque, est.thrust_ct, est.thrust_static))
        if self.aided is not None:
            w = self.aided.aid.weight
            self.aid_weights += w
            self.aid_in_use += w > 0.0
        if self.on_estimate is not None:
            self.on_estimate(stamp, est)

    def finish(self) -> None:
        """Fill the result's counters and, with truth in the bag, its accuracy rows."""
        counters = self.pipeline.counters
        result = self.result
        result.rejected = {k: int(counters[k]) for k in DROP_REASONS if counters.get(k)}
        result.diagnosed = {k: int(counters[k]) for k in DIAGNOSED if counters.get(k)}
        result.reinitialised = {k: int(counters[k]) for k in REINIT_REASONS if counters.get(k)}
        result.thrust_noise = self.output.noise
        if self.aided is not None:
            result.aid_in_use = self.aid_in_use
            result.aid_weight_mean = self.aid_weights / result.written if result.written else math.nan
        if not (self.truth and self.series):
            return
        stamps = np.array([s[0] for s in self.series], dtype=np.int64)
        est = np.array([s[1:] for s in self.series], dtype=np.float64)
        truth = np.array([(x[1], x[2]) for x in self.truth], dtype=np.float64)
        inflow = self.inflow
        result.accuracy = accuracy_table(
            stamps,
            est[:, 0],
            est[:, 1],
            est[:, 2],
            est[:, 3],
            est[:, 4],
            np.array([x[0] for x in self.truth], dtype=np.int64),
            truth[:, 0],
            truth[:, 1],
            np.array([x[0] for x in inflow], dtype=np.int64) if inflow else None,
            np.array([x[1] for x in inflow], dtype=np.float64) if inflow else None,
        )


def _nothing_written(bag: Path, state: str, result: ReplayResult) -> str:
    """The one line of a replay that would write no estimate."""
    why = {**result.malformed, **result.rejected}
    counts = f": {format_counts(why)}" if why else ""
    return (
        f"bag {str(bag)!r}: no estimate from {result.samples} {state} samples{counts};"
        " nothing written (check --joint and --state-topic)"
    )


def replay_bag(
    bag: Path,
    params: EstimatorParams,
    output: Path,
    *,
    overwrite: bool = False,
    topics: TopicNames = TopicNames(),
    joint: str = SHAFT_JOINT,
    progress: TextIO | None = None,
    on_estimate: Callable[[int, Any], None] | None = None,
    inputs: Sequence[Path] = (),
    connections: Mapping[str, int] | None = None,
) -> ReplayResult:
    """Run the estimator over ``bag`` and write ``output`` (see the module docstring).

    ``inputs``: the other files the run reads (the params file), which ``output`` may not touch.
    ``connections``: ``{topic: N}``, the connection to read of a topic recorded from several
    (:func:`thrust_estimator.bag.reader.one_connection_each`; such a topic is refused otherwise).
    A run that writes no estimate (no sample, every sample malformed or refused, the joint not in
    any sample) is refused: :class:`InputError` naming the counts, nothing written.
    Raises :class:`InputError` for an unreadable, truncated or corrupt bag, a bag without the
    state topic or with a topic of the wrong type, or an unusable output path; nothing is left
    at ``output`` then.
    """
    check_output(bag, output, overwrite, inputs)
    reader = open_bag_reader(bag)
    result = ReplayResult()
    started = time.perf_counter()
    try:
        plan = _plan(bag, reader, topics, params, connections or {})
        bar = Progress(sum(int(c.msgcount) for c in plan.connections), progress)
        try:
            with BagWriter(output, storage="mcap", overwrite=overwrite) as out:
                step = _Replay(
                    build_estimator(params),
                    out,
                    plan,
                    joint,
                    result,
                    on_estimate,
                    OutputFilter(params.output),
                )
                names = {c.id: absolute_topic(c.topic) for c in plan.connections}
                messages = reading(bag, reader.messages(connections=plan.connections))
                for done, (conn, _t_log, raw) in enumerate(messages, 1):
                    if progress is not None:
                        bar.update(done)
                    step.message(names[conn.id], raw)
                if progress is not None:
                    bar.close()
                step.finish()
                if result.written == 0:
                    raise InputError(_nothing_written(bag, plan.state, result))
        except OSError as err:  # reading errors are BagError (reading): this is the output
            raise output_error(output, err) from None
    finally:
        reader.close()
    result.seconds = time.perf_counter() - started
    return result
