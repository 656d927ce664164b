"""Report figures of a bag (no rclpy): the 001 open-water figures or the 000 closed-loop figures.

:func:`load_report` reads a bag (MCAP or sqlite3) and runs the estimator over it with
:func:`thrust_estimator.runs.replay.replay_bag` (for omega_hat, and for T_hat / Qp_hat / T_CT when the bag
holds no ``thrust/estimate`` of its own); :func:`draw_report` draws, with matplotlib's Agg backend,

- open loop, in the style of 001 Figs. 13-18: omega with omega_hat (M17), Qp with Qp_hat (M18),
  Tp with T_hat (M22) and the C_T baseline, the thrust errors, and the advance angle beta (M6)
  with the four quadrants marked;
- closed loop (the bag holds ``motor/torque_command``), in the style of 000 Figs. 5-9: thrust
  against the demand T_d, omega, the speeds U, u_a and the controller's u_p_hat (M15, from its
  diagnostics), and the torque command.

:func:`make_report` does both and writes the PNG atomically (a temporary sibling, renamed).
Times are seconds from the first ``shaft/state`` stamp; stamped messages are placed by
``header.stamp``, the others (Float64) by log time from the log time of the first ``shaft/state``.
"""

from __future__ import annotations

import math
import os
import secrets
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np
import numpy.typing as npt

from thrust_estimator.bag.codec import joint_values
from thrust_estimator.bag.errors import BagError
from thrust_estimator.bag.metadata import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    JOINT_STATE,
    SHAFT_JOINT,
    TWIST_STAMPED,
    WRENCH_STAMPED,
    absolute_topic,
    typestore,
)
from thrust_estimator.bag.reader import open_bag_reader
from thrust_estimator.config.paths import check_output_paths
from thrust_estimator.core.errors import InputError
from thrust_estimator.core.timestamps import ns_of
from thrust_estimator.runs.replay import AccuracyRow, replay_bag

__all__ = ["EXPECTED_TYPES", "Report", "draw_report", "load_report", "make_report", "quadrant_of"]

FloatArray = npt.NDArray[np.float64]

EXPECTED_TYPES: Final = {
    "/shaft/state": JOINT_STATE,
    "/vessel/velocity": TWIST_STAMPED,
    "/truth/thrust": WRENCH_STAMPED,
    "/truth/inflow": TWIST_STAMPED,
    "/thrust/estimate": WRENCH_STAMPED,
    "/thrust/estimate_ct": WRENCH_STAMPED,
    "/inflow/estimate": TWIST_STAMPED,
    "/thrust/setpoint": FLOAT64,
    "/motor/torque_command": FLOAT64,
    "/diagnostics": DIAGNOSTIC_ARRAY,
}
"""The topics a report reads and their types (INTERFACE.md); a bag with another type is refused."""


@dataclass
class Report:
    """The series of one bag, each as ``(t [s], values)`` (empty arrays when the bag lacks it)."""

    bag: Path
    series: dict[str, tuple[FloatArray, FloatArray]] = field(default_factory=dict)
    closed_loop: bool = False
    estimates_from_bag: bool = False
    accuracy: list[AccuracyRow] = field(default_factory=list)
    aid_weight_mean: float = math.nan  # the replay's mean speed-aid weight (S9); NaN: speed aid off

    def get(self, key: str) -> tuple[FloatArray, FloatArray]:
        """The series ``key`` (empty when absent)."""
        empty = np.zeros(0)
        return self.series.get(key, (empty, empty))

    @property
    def duration(self) -> float:
        """Seconds covered by ``shaft/state``."""
        t, _ = self.get("omega")
        return float(t[-1] - t[0]) if t.size > 1 else 0.0

    def row(self, label: str = "all") -> AccuracyRow | None:
        """The accuracy row ``label`` (thrust NRMSE in % of peak |T|, MODEL.md), None without truth."""
        for r in self.accuracy:
            if r.label == label:
                return r
        return None


def quadrant_of(beta_deg: FloatArray) -> npt.NDArray[np.int64]:
    """The quadrant (1-4, MODEL.md M6) of advance angles beta [deg] in (-180, 180]."""
    b = np.asarray(beta_deg, dtype=np.float64)
    return np.where(b >= 90.0, 2, np.where(b >= 0.0, 1, np.where(b >= -90.0, 4, 3))).astype(np.int64)


def _collect(bag: Path) -> tuple[dict[str, list[tuple[float, ...]]], bool]:
    """Raw series by key (stamp-or-log ns first), and whether the bag holds a torque command."""
    reader = open_bag_reader(bag)
    try:
        by_topic = {absolute_topic(c.topic): c for c in reader.connections}
        if "/shaft/state" not in by_topic:
            raise InputError(
                f"bag {str(bag)!r}: no topic '/shaft/state' (topics: {', '.join(sorted(by_topic))})"
            )
        for topic, conn in by_topic.items():
            want = EXPECTED_TYPES.get(topic)
            if want is not None and conn.msgtype != want:
                raise InputError(f"bag {str(bag)!r}: topic {topic} holds {conn.msgtype}, expected {want}")
        conns = [c for c in reader.connections if absolute_topic(c.topic) in EXPECTED_TYPES]
        ts = typestore()
        out: dict[str, list[tuple[float, ...]]] = {}
        first_log: int | None = None
        first_stamp: int | None = None
        for conn, t_log, raw in reader.messages(connections=conns):
            topic = absolute_topic(conn.topic)
            try:
                msg = ts.deserialize_cdr(raw, conn.msgtype)
            except Exception:
                raise BagError(f"bag {str(bag)!r}: cannot decode a {conn.msgtype} on {topic}") from None
            header = getattr(msg, "header", None)
            stamp = ns_of(header.stamp.sec, header.stamp.nanosec) if header is not None else None
            if topic == "/shaft/state":
                joint = joint_values(list(msg.name), msg.velocity, msg.effort, SHAFT_JOINT)
                if not isinstance(joint, tuple):
                    continue
                if first_log is None:
                    first_log, first_stamp = int(t_log), stamp
                out.setdefault("state", []).append((stamp or 0, *joint))
            elif conn.msgtype == WRENCH_STAMPED:
                w = msg.wrench
                out.setdefault(topic, []).append((stamp or 0, float(w.force.x), float(w.torque.x)))
            elif conn.msgtype == TWIST_STAMPED:
                out.setdefault(topic, []).append((stamp or 0, float(msg.twist.linear.x)))
            elif conn.msgtype == FLOAT64:
                out.setdefault(topic, []).append((int(t_log), float(msg.data)))
            elif conn.msgtype == DIAGNOSTIC_ARRAY:
                for status in msg.status:
                    values = {kv.key: kv.value for kv in status.values}
                    if "u_p_hat" in values:
                        try:
                            out.setdefault("u_p_hat", []).append((int(t_log), float(values["u_p_hat"])))
                        except ValueError:
                            continue
        # unstamped series: log time -> the stamp scale of shaft/state
        shift = (first_stamp or 0) - (first_log or 0)
        for key in ("/thrust/setpoint", "/motor/torque_command", "u_p_hat"):
            if key in out:
                out[key] = [(t + shift, *v) for t, *v in out[key]]
        return out, "/motor/torque_command" in by_topic
    finally:
        reader.close()


def load_report(bag: Path, params: Any, *, estimates: Path | None = None) -> Report:
    """Read ``bag`` and replay it (see the module docstring); ``estimates`` keeps the replay's bag.

    Raises :class:`InputError` for a missing, unreadable or corrupt bag, a bag without
    ``shaft/state``, a topic of another type, or an ``estimates`` path that exists or collides
    with the bag.
    """
    if estimates is not None:
        check_output_paths([bag], estimates, False, option="--estimates", make_parents=True)
    raw, closed = _collect(bag)
    hat: list[tuple[int, float, float, float, float, float]] = []

    def keep(stamp: int, est: Any) -> None:
        hat.append((stamp, est.omega_hat, est.thrust, est.torque, est.thrust_ct, est.thrust_static))

    with tempfile.TemporaryDirectory() as tmp:
        out = estimates if estimates is not None else Path(tmp) / "estimates"
        result = replay_bag(bag, params, out, on_estimate=keep)
    t0 = raw["state"][0][0]

    rep = Report(bag=bag, closed_loop=closed)

    def put(key: str, rows: Sequence[tuple[float, ...]], col: int) -> None:
        if rows:
            a = np.asarray(rows, dtype=np.float64)
            rep.series[key] = ((a[:, 0] - t0) * 1e-9, a[:, col])

    put("omega", raw["state"], 1)
    put("q_m", raw["state"], 2)
    put("omega_hat", hat, 1)
    put("thrust_true", raw.get("/truth/thrust", []), 1)
    put("torque_true", raw.get("/truth/thrust", []), 2)
    put("u_a", raw.get("/truth/inflow", []), 1)
    put("U", raw.get("/vessel/velocity", []), 1)
    put("setpoint", raw.get("/thrust/setpoint", []), 1)
    put("torque_command", raw.get("/motor/torque_command", []), 1)
    put("u_p_hat", raw.get("u_p_hat", []), 1)
    if raw.get("/thrust/estimate"):
        rep.estimates_from_bag = True
        put("thrust_hat", raw["/thrust/estimate"], 1)
        put("torque_hat", raw["/thrust/estimate"], 2)
        put("thrust_ct", raw.get("/thrust/estimate_ct", []), 1)
    else:
        put("thrust_hat", hat, 2)
        put("torque_hat", hat, 3)
        put("thrust_ct", [h for h in hat if math.isfinite(h[4])], 4)
    rep.aid_weight_mean = result.aid_weight_mean
    rep.accuracy = list(result.accuracy)  # the replay's numbers (bags/README.md's table is made of them)
    return rep


def _beta_deg(rep: Report, radius: float) -> tuple[FloatArray, FloatArray]:
    """(t, beta [deg]) from the true u_a and the measured omega (M6)."""
    t_ua, ua = rep.get("u_a")
    t_w, w = rep.get("omega")
    if t_ua.size == 0 or t_w.size == 0:
        return np.zeros(0), np.zeros(0)
    return t_w, np.degrees(np.arctan2(np.interp(t_w, t_ua, ua), 0.7 * radius * w))


_QUADRANT_COLOURS: Final = {1: "#dce9f8", 2: "#fadede", 3: "#e0f0da", 4: "#f8ecd4"}


_OUTSIDE: dict[str, Any] = {"loc": "upper left", "fontsize": 9, "frameon": False, "borderaxespad": 0.0}
"""Legends right of the axes, never over the curves."""


def draw_report(rep: Report, png: Path, *, title: str = "", radius: float = 0.125, dpi: int = 100) -> None:
    """Draw the report figure of ``rep`` into ``png`` (see the module docstring)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = title or rep.bag.name
    row = rep.row()
    numbers = ""
    if row is not None:
        numbers = f"replay: T̂ NRMSE {row.nrmse:.2f} %"
        if math.isfinite(row.nrmse_ct):
            numbers += f", C_T baseline {row.nrmse_ct:.2f} %"
        numbers += f" of peak |T_p|, RMS Q̂_p error {row.rms_torque:.3f} N·m (after 2 s)"
    src = "live estimator node" if rep.estimates_from_bag else "replay"
    if not rep.estimates_from_bag and math.isfinite(rep.aid_weight_mean):
        src += f", speed-aided: mean weight {rep.aid_weight_mean:.2f}"
    plt.rcParams.update({"font.size": 10})
    if rep.closed_loop:
        fig, axes = plt.subplots(4, 1, figsize=(13.0, 10.0), sharex=True)
        ax = axes[0]
        t_e, e = rep.get("thrust_hat")
        ax.plot(t_e, e, color="tab:blue", lw=0.5, alpha=0.45, label=f"estimate T̂_p ({src})")
        ax.plot(*rep.get("thrust_true"), color="tab:red", lw=1.0, label="true thrust T_p")
        ax.plot(*rep.get("setpoint"), color="k", lw=1.2, ls="--", label="demand T_d")
        ax.set_ylabel("thrust [N]")
        ax.set_title("thrust against demand (000 Fig. 6a)")
        ax = axes[1]
        ax.plot(*rep.get("omega"), color="tab:purple", lw=0.6, label="measured ω")
        ax.plot(*rep.get("omega_hat"), color="k", lw=0.9, label="observer ω̂")
        ax.set_ylabel("shaft speed [rad/s]")
        ax.set_title("shaft speed (000 Fig. 8a)")
        ax = axes[2]
        ax.plot(*rep.get("U"), color="tab:gray", lw=0.5, label="measured U")
        ax.plot(*rep.get("u_a"), color="tab:green", lw=1.0, label="true u_a")
        t_up, up = rep.get("u_p_hat")
        ax.plot(t_up, up, "o-", color="tab:orange", ms=2.5, lw=0.8, label="controller û_p (1 Hz diagnostics)")
        ax.set_ylabel("speed [m/s]")
        ax.set_title("vehicle speed and axial flow (000 Fig. 5b)")
        ax = axes[3]
        ax.plot(*rep.get("torque_command"), color="tab:brown", lw=0.7, label="command Q_m")
        ax.set_ylabel("motor torque [N·m]")
        ax.set_title("torque command (000 Fig. 8c)")
    else:
        fig, axes = plt.subplots(5, 1, figsize=(13.0, 12.0), sharex=True)
        ax = axes[0]
        ax.plot(*rep.get("omega"), color="tab:purple", lw=1.4, alpha=0.6, label="measured ω")
        ax.plot(*rep.get("omega_hat"), color="k", lw=0.7, label="observer ω̂")
        ax.set_ylabel("shaft speed [rad/s]")
        ax = axes[1]
        ax.plot(*rep.get("torque_true"), color="tab:red", lw=1.2, label="true Q_p")
        ax.plot(*rep.get("torque_hat"), color="tab:blue", lw=0.7, label=f"estimate Q̂_p ({src})")
        ax.set_ylabel("propeller torque [N·m]")
        ax = axes[2]
        ax.plot(*rep.get("thrust_true"), color="tab:red", lw=1.2, label="true T_p")
        ax.plot(*rep.get("thrust_ct"), color="tab:orange", lw=0.7, ls="--", label="C_T baseline (U and wake)")
        ax.plot(*rep.get("thrust_hat"), color="tab:blue", lw=0.7, label=f"estimate T̂_p ({src})")
        ax.set_ylabel("thrust [N]")
        ax = axes[3]
        t_T, T = rep.get("thrust_true")
        for key, colour, label in (
            ("thrust_ct", "tab:orange", "T_CT − T_p"),
            ("thrust_hat", "tab:blue", "T̂_p − T_p"),
        ):
            t_e, e = rep.get(key)
            if t_e.size and t_T.size:
                ax.plot(t_e, e - np.interp(t_e, t_T, T), color=colour, lw=0.7, label=label)
        ax.set_ylabel("thrust error [N]")
        ax = axes[4]
        t_b, beta = _beta_deg(rep, radius)
        if t_b.size:
            q = quadrant_of(beta)
            edges = np.flatnonzero(np.diff(q)) + 1
            starts = np.concatenate(([0], edges))
            ends = np.concatenate((edges, [q.size - 1]))
            for a, b in zip(starts, ends, strict=True):
                ax.axvspan(t_b[a], t_b[b], color=_QUADRANT_COLOURS[int(q[a])], lw=0)
            from matplotlib.patches import Patch

            wrapped = np.flatnonzero(np.abs(np.diff(beta)) > 180.0) + 1  # no line across the +-180 deg wrap
            ax.plot(
                np.insert(t_b, wrapped, np.nan),
                np.insert(beta, wrapped, np.nan),
                color="k",
                lw=0.8,
                label="β",
            )
            ax.legend(
                handles=[Patch(color=c, label=f"quadrant {k}") for k, c in _QUADRANT_COLOURS.items()],
                **_OUTSIDE,
                bbox_to_anchor=(1.035, 1.0),
            )
            for y in (-90, 0, 90):
                ax.axhline(y, color="0.5", lw=0.5)
            for y, k in ((45, 1), (135, 2), (-135, 3), (-45, 4)):
                ax.text(1.005, (y + 180) / 360, f"Q{k}", transform=ax.transAxes, va="center", fontsize=9)
            ax.set_ylim(-180, 180)
            ax.set_yticks([-180, -90, 0, 90, 180])
        ax.set_ylabel("β [deg]")
        axes[0].set_title("shaft speed (001 Figs. 13a, 15a)")
        axes[1].set_title("propeller torque (001 Figs. 13b, 15b)")
        axes[2].set_title("thrust (001 Figs. 14, 16, 17, 18)")
        axes[3].set_title("thrust error")
        axes[4].set_title("advance angle, quadrants shaded (001 Figs. 13c, 15c)")
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend() is None and ax.get_legend_handles_labels()[0]:
            ax.legend(**_OUTSIDE, bbox_to_anchor=(1.01, 1.0))
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{name}" + (f"\n{numbers}" if numbers else ""), fontsize=11)
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.985))
    tmp = png.absolute().parent / f".{png.name}.partial-{secrets.token_hex(4)}.png"
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, png)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()


def make_report(
    bag: Path,
    png: Path,
    params: Any,
    *,
    estimates: Path | None = None,
    overwrite: bool = False,
    title: str = "",
) -> Report:
    """Load ``bag`` (:func:`load_report`) and draw ``png`` (:func:`draw_report`); returns the report.

    ``png`` must be new (or ``overwrite``) and must not collide with the bag; its folder must exist.
    Nothing is left at ``png`` or ``estimates`` when it fails.
    """
    replace = overwrite and png.exists() and png.is_file() and not png.is_symlink()
    check_output_paths([bag], png, replace, option="--png", make_parents=True)
    if estimates is not None and png.absolute() == estimates.absolute():
        raise InputError(f"--png {str(png)!r}: the same path as --estimates")
    if not png.absolute().parent.is_dir():
        raise InputError(f"--png {str(png)!r}: folder {str(png.absolute().parent)!r} does not exist")
    rep = load_report(bag, params, estimates=estimates)
    try:
        draw_report(rep, png, title=title, radius=0.5 * float(params.propeller.diameter))
    except BaseException:
        if estimates is not None and estimates.exists():
            import shutil

            shutil.rmtree(estimates, ignore_errors=True)
        raise
    return rep
