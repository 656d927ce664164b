"""Estimator parameters from a recorded run: bag series in, identified params file out.

:func:`read_series` reads the topics of a rosbag2 bag into arrays;
:func:`friction_from_bag`, :func:`open_water_from_bag` and :func:`bollard_from_bags` run the
numerics of :mod:`thrust_estimator.core.identification` and :mod:`~thrust_estimator.core.bollard`
(M13; M1–M3) on them;
:func:`validate` checks a result as a whole estimator configuration and
:func:`params_document` / :func:`write_result` give the ROS params file (node key
``thrust_estimator``, INTERFACE.md layout) that ``replay --params`` and the
estimator node accept.  ``thrust-estimator identify`` is the command line over it.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from thrust_estimator import config
from thrust_estimator.bag.codec import parse_joint_state, parse_vector_stamped
from thrust_estimator.bag.metadata import JOINT_STATE, TWIST_STAMPED, WRENCH_STAMPED
from thrust_estimator.bag.metadata import SHAFT_JOINT as DEFAULT_JOINT
from thrust_estimator.bag.metadata import absolute_topic as _norm
from thrust_estimator.bag.reader import bag_topics, check_topic_type, open_bag_reader, reading
from thrust_estimator.config.factory import ESTIMATOR_NODE, load_node_params
from thrust_estimator.config.paths import check_output_paths, output_error
from thrust_estimator.core.bollard import (
    BollardFit,
    BollardPoint,
    fit_direction,
    identify_bollard,
    scale_tables,
)
from thrust_estimator.core.errors import InputError
from thrust_estimator.core.identification import (
    FrictionFit,
    OpenWaterResult,
    fit_friction,
    identify_open_water,
    resample_uniform,
)
from thrust_estimator.core.propeller import OpenWaterPropeller, advance_ratio
from thrust_estimator.core.series import series_tables
from thrust_estimator.core.shaft import Shaft
from thrust_estimator.core.timestamps import seconds_since

__all__ = [
    "BollardRun",
    "FrictionRun",
    "base_params",
    "bollard_from_bags",
    "check_output",
    "friction_from_bag",
    "lookup",
    "open_water_from_bag",
    "open_water_params",
    "params_document",
    "read_series",
    "validate",
    "write_result",
]

FloatArray = npt.NDArray[np.float64]


# ---------------------------------------------------------------------------
# Bag reading
# ---------------------------------------------------------------------------
def read_series(bag: Path, topics: Mapping[str, str], joint: str = DEFAULT_JOINT) -> dict[str, FloatArray]:
    """Read topics of ``bag`` into arrays.

    ``topics`` maps a role to a topic name; the role ``state`` is decoded as a
    JointState (keys ``state.t`` [s], ``state.omega``, ``state.effort``), any
    other role as a WrenchStamped/TwistStamped (keys ``<role>.t``, ``<role>.x``
    = force.x / linear.x, ``<role>.tx`` = torque.x / angular.x).  Times are
    seconds from the first stamp of the bag.  Malformed messages are skipped.
    A missing topic, a topic of another message type, a truncated or corrupt bag raise
    :class:`InputError`.
    """
    reader = open_bag_reader(bag)
    try:
        by_topic = {_norm(c.topic): c for c in reader.connections}
        wanted = {}
        for role, topic in topics.items():
            name = _norm(topic)
            if name not in by_topic:
                raise InputError(
                    f"bag {str(bag)!r}: no topic {name!r} for {role} (topics: {', '.join(sorted(by_topic))})"
                )
            check_topic_type(
                bag, by_topic[name], JOINT_STATE if role == "state" else (WRENCH_STAMPED, TWIST_STAMPED)
            )
            wanted[name] = role
        stamps: dict[str, list[int]] = {r: [] for r in topics}
        a: dict[str, list[float]] = {r: [] for r in topics}
        b: dict[str, list[float]] = {r: [] for r in topics}
        for conn, _t, raw in reading(bag, reader.messages(connections=[by_topic[n] for n in wanted])):
            role = wanted[_norm(conn.topic)]
            try:
                if role == "state":
                    stamp, x, y = parse_joint_state(raw, joint)
                else:
                    stamp, v = parse_vector_stamped(raw)
                    x, y = v[0], v[3]
            except (ValueError, struct.error):
                continue
            stamps[role].append(stamp)
            a[role].append(x)
            b[role].append(y)
    finally:
        reader.close()
    firsts = [s[0] for s in stamps.values() if s]
    t0 = min(firsts) if firsts else 0
    out: dict[str, FloatArray] = {}
    for role in topics:
        ns = np.asarray(stamps[role], dtype=np.int64)
        order = np.argsort(ns, kind="stable")
        t = seconds_since(ns, t0)[order]
        xa = np.asarray(a[role], dtype=np.float64)[order]
        xb = np.asarray(b[role], dtype=np.float64)[order]
        ok = np.isfinite(xa) & np.isfinite(xb)
        if ok.sum() < 2:
            raise InputError(f"bag {str(bag)!r}: topic {topics[role]!r} has fewer than 2 usable messages")
        suffix = ("omega", "effort") if role == "state" else ("x", "tx")
        out[f"{role}.t"] = t[ok]
        out[f"{role}.{suffix[0]}"] = xa[ok]
        out[f"{role}.{suffix[1]}"] = xb[ok]
    return out


# ---------------------------------------------------------------------------
# Identification runs
# ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class FrictionRun:
    """A friction identification (M13) of a bag: the fit and how it was made.

    ``used`` samples entered the fit, ``trimmed`` were dropped as outliers;
    ``dt`` [s] is the (resampled) step and ``window`` the derivative window in samples.
    """

    fit: FrictionFit
    gear_ratio: float
    epsilon: float
    used: int
    trimmed: int
    dt: float
    window: int

    def params(self) -> dict[str, Any]:
        """The identified ``shaft.*`` parameters (inertia, gear_ratio, friction.kf1..kf4, epsilon)."""
        f = self.fit.friction
        return {
            "shaft": {
                "inertia": self.fit.inertia,
                "gear_ratio": self.gear_ratio,
                "friction": {"kf1": f.kf1, "kf2": f.kf2, "kf3": f.kf3, "kf4": f.kf4, "epsilon": self.epsilon},
            }
        }


def friction_from_bag(
    bag: Path,
    *,
    state_topic: str,
    torque_topic: str,
    joint: str,
    window_s: float,
    gear_ratio: float,
    epsilon: float,
) -> FrictionRun:
    """M13 from a run with measured propeller torque (``torque.x`` of ``torque_topic``).

    omega [rad/s] and Q_m [N m] are the velocity and effort of ``state_topic``;
    the series is resampled to a uniform step where needed, the propeller torque
    interpolated onto it, and the derivative window is ``window_s`` [s] (odd, at
    least 7 samples).
    """
    data = read_series(bag, {"state": state_topic, "torque": torque_topic}, joint)
    t, (omega, qm), dt = resample_uniform(
        data["state.t"], data["state.omega"], data["state.effort"], name="shaft/state"
    )
    qp = np.interp(t, data["torque.t"], data["torque.tx"])
    inside = (t >= data["torque.t"][0]) & (t <= data["torque.t"][-1])
    window = max(round(window_s / dt) | 1, 7)
    fit, used, trimmed = fit_friction(
        omega, qm, qp, dt, window, gear_ratio=gear_ratio, epsilon=epsilon, valid=inside
    )
    return FrictionRun(fit, gear_ratio, epsilon, used, trimmed, dt, window)


def open_water_from_bag(
    bag: Path,
    *,
    state_topic: str,
    truth_topic: str,
    speed_topic: str,
    wake: float | None,
    joint: str,
    diameter: float,
    water_density: float,
    window_s: float,
    min_duration_s: float,
    j_resolution: float,
) -> OpenWaterResult:
    """K_T(J), K_Q(J) tables (M1–M3) from the steady windows of a run.

    T and Q are ``force.x`` and ``torque.x`` of ``truth_topic``; the advance
    speed u_a is ``linear.x`` of ``speed_topic``, or with ``wake`` W
    u_a = (1 - W) U of it (M5).  Raises :class:`InputError` when the topics
    overlap in fewer than 10 samples or no direction has 2 steady points.
    """
    data = read_series(bag, {"state": state_topic, "truth": truth_topic, "speed": speed_topic}, joint)
    t = data["state.t"]
    lo = max(data["truth.t"][0], data["speed.t"][0])
    hi = min(data["truth.t"][-1], data["speed.t"][-1])
    keep = (t >= lo) & (t <= hi)
    t = t[keep]
    if t.size < 10:
        raise InputError("bag: shaft/state, thrust and speed topics overlap in fewer than 10 samples")
    omega = data["state.omega"][keep]
    u = np.interp(t, data["speed.t"], data["speed.x"])
    u_a = (1.0 - wake) * u if wake is not None else u
    res = identify_open_water(
        t,
        omega,
        u_a,
        np.interp(t, data["truth.t"], data["truth.x"]),
        np.interp(t, data["truth.t"], data["truth.tx"]),
        diameter=diameter,
        water_density=water_density,
        window_s=window_s,
        min_duration_s=min_duration_s,
        j_resolution=j_resolution,
    )
    if res.forward is None and res.reverse is None:
        raise InputError(
            f"bag {str(bag)!r}: found {len(res.points)} steady points, need at least 2 in one direction:"
            " an open-water run holds omega and the advance speed steady at several advance speeds"
            " (scenario open_water_test); for runs at zero speed use identify bollard"
        )
    return res


def open_water_params(res: OpenWaterResult, diameter: float, water_density: float) -> dict[str, Any]:
    """The identified ``propeller.*`` parameters: D, rho and the tables of the directions identified."""
    prop: dict[str, Any] = {"diameter": diameter, "water_density": water_density}
    for key, table in (("forward", res.forward), ("reverse", res.reverse)):
        if table is not None:
            j, kt, kq = table
            prop[key] = {
                "j": [float(v) for v in j],
                "kt": [float(v) for v in kt],
                "kq": [float(v) for v in kq],
            }
    return {"propeller": prop}


@dataclass(frozen=True, slots=True)
class BollardRun:
    """Bollard-pull identification over one or more bags: the windows of each bag and the fits."""

    points: tuple[tuple[Path, tuple[BollardPoint, ...]], ...]
    forward: BollardFit | None
    reverse: BollardFit | None
    tables: OpenWaterPropeller
    moving: int
    """Steady windows dropped because the vessel moved (|J| above ``max_j`` by ``speed_topic``)."""
    unchecked: tuple[Path, ...]
    """Bags without ``speed_topic``: their windows are taken as bollard points unchecked."""

    def params(self) -> dict[str, Any]:
        """The ``propeller.*`` parameters: D, rho and both tables (the series scaled to the fits)."""
        return {"propeller": self.tables.to_mapping()}


def bollard_from_bags(
    bags: Sequence[Path],
    *,
    series: str,
    pitch_ratio: float,
    diameter: float,
    water_density: float,
    state_topic: str,
    truth_topic: str,
    torque_topic: str | None,
    shaft: Shaft | None,
    joint: str,
    window_s: float,
    min_duration_s: float,
    speed_topic: str = "/vessel/velocity",
    max_j: float = 0.05,
) -> BollardRun:
    """K_T0, K_Q0 per direction from bollard runs (:func:`~thrust_estimator.core.bollard.identify_bollard`)
    and the tables of ``series`` at ``pitch_ratio`` scaled to them.

    T is ``force.x`` of ``truth_topic``; Q is ``torque.x`` of ``torque_topic`` (a transducer) or,
    with ``torque_topic`` None, the drive's: Q_p = R_gb Q_m - Q_f(omega) of ``shaft`` (M11 at steady
    omega, Q_m the effort of ``state_topic``).  Where a bag has ``speed_topic`` (TwistStamped U), a
    window whose J = 2 pi U / (omega D) (M1) exceeds ``max_j`` in size is not a bollard point and is
    dropped (counted in :attr:`BollardRun.moving`).  Raises :class:`InputError` when no bag has a steady
    window, :class:`ParameterError` (named ``series``/``pitch_ratio``) when the series has no
    tables at that P/D.
    """
    tables = series_tables(series, pitch_ratio, diameter, water_density)
    per_bag: list[tuple[Path, tuple[BollardPoint, ...]]] = []
    moving = 0
    unchecked: list[Path] = []
    for bag in bags:
        topics = {"state": state_topic, "truth": truth_topic}
        has_speed = _norm(speed_topic) in {_norm(k) for k in bag_topics(bag)}
        if has_speed:
            topics["speed"] = speed_topic
        else:
            unchecked.append(bag)
        torque_role = (
            "truth" if torque_topic is not None and _norm(torque_topic) == _norm(truth_topic) else "torque"
        )
        if torque_topic is not None and torque_role == "torque":
            topics["torque"] = torque_topic
        data = read_series(bag, topics, joint)
        t = data["state.t"]
        keep = (t >= data["truth.t"][0]) & (t <= data["truth.t"][-1])
        t = t[keep]
        if t.size < 10:
            raise InputError(
                f"bag {str(bag)!r}: shaft/state and {truth_topic} overlap in fewer than 10 samples"
            )
        omega = data["state.omega"][keep]
        thrust = np.interp(t, data["truth.t"], data["truth.x"])
        if torque_topic is not None:
            torque = np.interp(t, data[f"{torque_role}.t"], data[f"{torque_role}.tx"])
        else:
            assert shaft is not None
            torque = shaft.gear_ratio * data["state.effort"][keep] - shaft.friction.torque(omega)
        pts = identify_bollard(
            t, omega, thrust, torque, diameter=diameter, water_density=water_density,
            window_s=window_s, min_duration_s=min_duration_s,
        )  # fmt: skip
        if has_speed:
            kept = []
            for p in pts:
                inside = (data["speed.t"] >= p.t_start) & (data["speed.t"] <= p.t_end)
                u = float(np.mean(data["speed.x"][inside])) if inside.any() else math.nan
                if math.isfinite(u) and abs(advance_ratio(u, p.omega, diameter)) <= max_j:
                    kept.append(p)
            moving += len(pts) - len(kept)
            pts = kept
        per_bag.append((bag, tuple(pts)))
    every = [p for _, pts in per_bag for p in pts]
    if not every:
        moved = f" ({moving} steady windows with the vessel moving, |J| > {max_j:g})" if moving else ""
        raise InputError(
            "no steady window at the bollard in " + ", ".join(str(b) for b in bags) + moved
            + ": a bollard run holds the shaft speed steady for at least --min-duration at zero vessel"
            " speed (for example scenario bollard_test)"
        )  # fmt: skip
    fwd = [p for p in every if p.omega >= 0.0]
    rev = [p for p in every if p.omega < 0.0]
    f_fit = fit_direction(fwd, diameter, water_density) if fwd else None
    r_fit = fit_direction(rev, diameter, water_density) if rev else None
    return BollardRun(
        tuple(per_bag), f_fit, r_fit, scale_tables(tables, f_fit, r_fit), moving, tuple(unchecked)
    )


# ---------------------------------------------------------------------------
# Parameter files
# ---------------------------------------------------------------------------
def base_params(path: Path | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """(defaults merged with the base file, the base file alone or {})."""
    return load_node_params(ESTIMATOR_NODE, path, "--base")


def lookup(nested: Mapping[str, Any], dotted: str) -> Any:
    """The value at dotted key ``dotted`` (e.g. ``shaft.gear_ratio``) of a nested mapping."""
    node: Any = nested
    for part in dotted.split("."):
        node = node[part]
    return node


def validate(full: Mapping[str, Any]) -> None:
    """Refuse a result the estimator would not accept (same rules as replay and the node)."""
    from thrust_estimator.core.estimator import EstimatorParams

    EstimatorParams.from_mapping(full)


def check_output(output: Path | None, overwrite: bool, inputs: Sequence[Path | None] = ()) -> None:
    """Refuse, before any work, an ``output`` that exists (without ``overwrite``), has no folder,
    or would replace, sit in or hold one of ``inputs`` (the bag, ``--base``; any path form)."""
    if output is not None:
        check_output_paths(inputs, output, overwrite)


def params_document(base: Mapping[str, Any], identified: Mapping[str, Any], header: str) -> str:
    """The params file text: ``header`` as comment lines, then ``identified`` merged into ``base``.

    Both hold builtins only (as :class:`FrictionRun` and :func:`open_water_params` give them).
    """
    doc = config.deep_merge(base, identified)
    text = yaml.safe_dump({ESTIMATOR_NODE: {"ros__parameters": doc}}, sort_keys=False, width=100)
    return "".join(f"# {line}\n" for line in header.splitlines()) + text


def write_result(
    output: Path, base: Mapping[str, Any], identified: Mapping[str, Any], header: str, *, overwrite: bool
) -> None:
    """Write ``identified`` merged into ``base`` to the params file ``output``, atomically.

    A failed write is one :class:`InputError` line; nothing is left at ``output``.
    """
    try:
        config.write_params_file(
            output, ESTIMATOR_NODE, config.deep_merge(base, identified), overwrite=overwrite, header=header
        )
    except OSError as err:
        raise output_error(output, err) from None
