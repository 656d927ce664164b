"""``thrust-estimator identify``: estimator parameters from a recorded test run.

``thrust-estimator identify friction BAG [--output FILE] [--base FILE] [--torque-topic T]``
    Shaft friction and inertia by MODEL.md M13 (001 eq. 3-4) from a run where
    the propeller torque is measured: omega [rad/s] from ``shaft/state``
    velocity, Q_m [N m] from its effort, Q_p [N m] from ``torque.x`` of
    ``--torque-topic`` (default ``truth/thrust``, what the simulator records; on
    a real rig the propeller-torque transducer's WrenchStamped topic).  The
    acceleration is a Savitzky-Golay derivative (local polynomial fit over a
    ``--window`` of samples); then :func:`thrust_estimator.core.shaft.identify_friction`.
    Writes ``shaft.*`` (inertia, gear_ratio, friction.kf1..kf4, epsilon).

``thrust-estimator identify open-water BAG [--output FILE] [--base FILE] [--wake W]``
    K_T(J), K_Q(J) tables per shaft direction (M1-M3) from the steady points of
    a run: windows where omega and the advance speed are nearly constant; per
    window J = 2 pi u_a / (omega D), K_T = 4 pi^2 T / (rho |omega| omega D^4),
    K_Q likewise with D^5, from the means of ``truth/thrust`` (force.x = T,
    torque.x = Q), ``truth/inflow`` (u_a) or, with ``--wake W``,
    ``vessel/velocity`` (u_a = (1 - W) U, M5), and omega.  Points of each
    direction are sorted by J and merged within ``--j-resolution`` into a
    strictly increasing table.  Writes ``propeller.*`` (diameter,
    water_density, and forward/reverse tables that were identified).

Both print a short table of what was identified and the fit residual, and
write a ROS params file (node key ``thrust_estimator``, INTERFACE.md layout)
that ``replay --params`` and ``ros2 run thrust_estimator estimator --ros-args
--params-file`` accept; with ``--base FILE`` the result is merged into a copy of
that file.  Without ``--output`` the YAML goes to stdout.  The result is
validated as a whole estimator configuration before anything is written.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from thrust_estimator import config
from thrust_estimator.cli.replay import (
    DEFAULT_JOINT,
    NODE_NAME,
    _norm,
    open_bag_reader,
    parse_joint_state,
    parse_vector_stamped,
)
from thrust_estimator.core.errors import InputError
from thrust_estimator.core.shaft import FrictionFit, identify_friction

__all__ = [
    "OpenWaterPoint",
    "OpenWaterResult",
    "fit_friction",
    "identify_open_water",
    "noise_std",
    "read_series",
    "register",
    "run",
    "savgol_derivative",
    "steady_windows",
]

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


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
    A missing topic raises :class:`InputError`.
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
            wanted[name] = role
        stamps: dict[str, list[int]] = {r: [] for r in topics}
        a: dict[str, list[float]] = {r: [] for r in topics}
        b: dict[str, list[float]] = {r: [] for r in topics}
        for conn, _t, raw in reader.messages(connections=[by_topic[n] for n in wanted]):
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
        t = np.asarray((ns - t0) * 1e-9, dtype=np.float64)[order]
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


def _near(mask: npt.NDArray[np.bool_], half: int) -> npt.NDArray[np.bool_]:
    """True within ``half`` samples of any True in ``mask``."""
    kernel = np.ones(2 * half + 1)
    return np.convolve(mask.astype(np.float64), kernel, mode="same") > 0.5


def fit_friction(
    t: FloatArray,
    omega: FloatArray,
    motor_torque: FloatArray,
    propeller_torque: FloatArray,
    dt: float,
    window: int,
    *,
    gear_ratio: float,
    epsilon: float,
    valid: npt.NDArray[np.bool_] | None = None,
    trim_sigma: float = 4.0,
    order: int = 4,
) -> tuple[FrictionFit, int, int]:
    """M13 on uniformly sampled data; returns (fit, samples used, samples trimmed as outliers).

    omega_dot is the Savitzky-Golay derivative (polynomial ``order``, default 4:
    far less bias than a parabola where omega curves fast) over ``window``
    samples.  Left out:
    the window ends, samples within one window of a reversal of omega (the
    Coulomb term makes omega_dot jump there, which no smoothing derivative
    follows) and, after a first fit, samples whose residual is beyond
    ``trim_sigma`` robust standard deviations (other steps, e.g. in Q_m); then
    the fit is repeated once on the rest.
    """
    w_s, w_dot, use = savgol_derivative(omega, dt, window, order)
    half = window // 2 + 1
    reversal = np.zeros(omega.size, dtype=bool)
    reversal[1:] = np.signbit(omega[1:]) != np.signbit(omega[:-1])
    use &= ~_near(reversal, half)
    if valid is not None:
        use &= valid
    z = gear_ratio * motor_torque - propeller_torque
    fit = identify_friction(
        w_s[use], w_dot[use], motor_torque[use], propeller_torque[use], gear_ratio=gear_ratio, epsilon=epsilon
    )
    resid = z - fit.friction.torque(w_s) - fit.inertia * w_dot
    sigma = 1.4826 * float(np.median(np.abs(resid[use] - np.median(resid[use]))))
    outlier = use & (np.abs(resid) > trim_sigma * max(sigma, 1e-12))
    trimmed = int(outlier.sum())
    if trimmed:
        use &= ~_near(outlier, 1)
        fit = identify_friction(
            w_s[use],
            w_dot[use],
            motor_torque[use],
            propeller_torque[use],
            gear_ratio=gear_ratio,
            epsilon=epsilon,
        )
    return fit, int(use.sum()), trimmed


def _uniform(t: FloatArray, *series: FloatArray) -> tuple[FloatArray, list[FloatArray], float]:
    """Resample onto a uniform grid of the median step when the stamps are not uniform (1 % rule)."""
    steps = np.diff(t)
    dt = float(np.median(steps))
    if dt <= 0.0:
        raise InputError("shaft/state: stamps are not increasing")
    if np.all(np.abs(steps - dt) <= 0.01 * dt):
        return t, list(series), dt
    grid = t[0] + dt * np.arange(math.floor((t[-1] - t[0]) / dt) + 1)
    return grid, [np.interp(grid, t, s) for s in series], dt


def savgol_derivative(
    x: FloatArray, dt: float, window: int, order: int = 2
) -> tuple[FloatArray, FloatArray, npt.NDArray[np.bool_]]:
    """Savitzky-Golay smoothing and first derivative of uniformly sampled ``x``.

    A polynomial of ``order`` is least-squares fitted over ``window`` (odd)
    samples centred on each sample; returns (smoothed x, dx/dt [x/s], valid
    mask).  The first and last ``window // 2`` samples are marked invalid.
    """
    if window % 2 == 0:
        window += 1
    if window < order + 2:
        raise InputError(f"--window {window}: must exceed the polynomial order + 1 ({order + 1})")
    if x.size < window:
        raise InputError(f"{x.size} samples: fewer than the derivative window ({window})")
    h = window // 2
    k = np.arange(-h, h + 1, dtype=np.float64)
    vander = np.vander(k, order + 1, increasing=True)
    pinv = np.linalg.pinv(vander)  # rows: coefficients c0, c1, ... as linear maps of the window
    smooth = np.convolve(x, pinv[0][::-1], mode="same")
    deriv = np.convolve(x, pinv[1][::-1], mode="same") / dt
    valid = np.zeros(x.size, dtype=bool)
    valid[h : x.size - h] = True
    return smooth, deriv, valid


# ---------------------------------------------------------------------------
# Open-water identification
# ---------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class OpenWaterPoint:
    """One steady window: means of omega [rad/s], u_a [m/s], T [N], Q [N m] and J, K_T, K_Q."""

    t_start: float
    t_end: float
    samples: int
    omega: float
    u_a: float
    thrust: float
    torque: float
    j: float
    kt: float
    kq: float


@dataclass(frozen=True, slots=True)
class OpenWaterResult:
    """Identified tables per direction (``forward``: omega >= 0) and the points behind them."""

    points: tuple[OpenWaterPoint, ...]
    forward: tuple[FloatArray, FloatArray, FloatArray] | None  # (j, kt, kq)
    reverse: tuple[FloatArray, FloatArray, FloatArray] | None
    residual_kt: float  # RMS spread of K_T within merged bins [-]
    residual_kq: float


def noise_std(x: FloatArray) -> float:
    """Robust white-noise level of a sampled signal: MAD of first differences / (0.6745 sqrt 2).

    Steps and ramps barely move the median of the differences, so this measures the noise only.
    """
    if x.size < 3:
        return 0.0
    d = np.diff(x)
    return float(np.median(np.abs(d - np.median(d))) / (0.6745 * math.sqrt(2.0)))


def _moving_std(x: FloatArray, window: int) -> FloatArray:
    """Centred moving standard deviation (NaN where the window does not fit)."""
    out = np.full(x.size, np.nan)
    if x.size < window:
        return out
    c1 = np.concatenate(([0.0], np.cumsum(x - x.mean())))
    c2 = np.concatenate(([0.0], np.cumsum((x - x.mean()) ** 2)))
    s1 = c1[window:] - c1[:-window]
    s2 = c2[window:] - c2[:-window]
    var = np.maximum(s2 / window - (s1 / window) ** 2, 0.0)
    h = window // 2
    out[h : h + var.size] = np.sqrt(var)
    return out


def steady_windows(
    t: FloatArray,
    signals: list[tuple[FloatArray, float]],
    *,
    window_s: float,
    min_duration_s: float,
) -> list[tuple[int, int]]:
    """Index ranges [i0, i1) where every signal's centred moving std is within its tolerance.

    ``signals`` holds (values, tolerance) pairs (same units as the values);
    the std is taken over ``window_s`` seconds; ranges shorter than
    ``min_duration_s`` are dropped.
    """
    dt = float(np.median(np.diff(t)))
    w = max(round(window_s / dt), 3)
    mask = np.ones(t.size, dtype=bool)
    for values, tol in signals:
        sd = _moving_std(values, w)
        mask &= np.nan_to_num(sd, nan=np.inf) <= tol
    ranges: list[tuple[int, int]] = []
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    for i0, i1 in zip(edges[::2], edges[1::2], strict=True):
        if t[i1 - 1] - t[i0] >= min_duration_s:
            ranges.append((int(i0), int(i1)))
    return ranges


def _merge_bins(
    pts: list[OpenWaterPoint], resolution: float
) -> tuple[tuple[FloatArray, FloatArray, FloatArray] | None, list[float], list[float]]:
    pts = sorted(pts, key=lambda p: p.j)
    bins: list[list[OpenWaterPoint]] = []
    for p in pts:
        if bins and p.j - bins[-1][0].j <= resolution:
            bins[-1].append(p)
        else:
            bins.append([p])
    dev_t: list[float] = []
    dev_q: list[float] = []
    j: list[float] = []
    kt: list[float] = []
    kq: list[float] = []
    for b in bins:
        wts = np.array([p.samples for p in b], dtype=np.float64)
        for arr, key in ((j, "j"), (kt, "kt"), (kq, "kq")):
            arr.append(float(np.average([getattr(p, key) for p in b], weights=wts)))
        dev_t += [p.kt - kt[-1] for p in b]
        dev_q += [p.kq - kq[-1] for p in b]
    if len(j) < 2:
        return None, dev_t, dev_q
    return (np.array(j), np.array(kt), np.array(kq)), dev_t, dev_q


def identify_open_water(
    t: FloatArray,
    omega: FloatArray,
    u_a: FloatArray,
    thrust: FloatArray,
    torque: FloatArray,
    *,
    diameter: float,
    water_density: float,
    window_s: float = 0.5,
    min_duration_s: float = 1.0,
    omega_tol: float | None = None,
    speed_tol: float | None = None,
    min_speed_fraction: float = 0.1,
    j_resolution: float = 0.01,
) -> OpenWaterResult:
    """K_T(J), K_Q(J) tables per direction from the steady windows of a run (M1-M3).

    Inputs are equal-length series on one time base ``t`` [s]. Tolerances on
    the moving std default to 0.5 % of max |omega| [rad/s] and 0.5 % of max
    |u_a| (at least 2 mm/s), raised to twice the measurement noise where that is
    larger (:func:`noise_std`); windows with |omega| below ``min_speed_fraction``
    of max |omega| are dropped (J is ill-conditioned there).
    """
    w_max = float(np.max(np.abs(omega)))
    u_max = float(np.max(np.abs(u_a)))
    if w_max <= 0.0:
        raise InputError("shaft/state: omega is 0 throughout; no open-water point can be formed")
    tol_w = omega_tol if omega_tol is not None else max(0.005 * w_max, 2.0 * noise_std(omega))
    tol_u = speed_tol if speed_tol is not None else max(0.005 * u_max, 2e-3, 2.0 * noise_std(u_a))
    ranges = steady_windows(
        t, [(omega, tol_w), (u_a, tol_u)], window_s=window_s, min_duration_s=min_duration_s
    )
    points: list[OpenWaterPoint] = []
    d, rho = diameter, water_density
    for i0, i1 in ranges:
        w = float(np.mean(omega[i0:i1]))
        if abs(w) < min_speed_fraction * w_max:
            continue
        ua = float(np.mean(u_a[i0:i1]))
        T = float(np.mean(thrust[i0:i1]))
        Q = float(np.mean(torque[i0:i1]))
        denom = rho * abs(w) * w
        points.append(
            OpenWaterPoint(
                t_start=float(t[i0]),
                t_end=float(t[i1 - 1]),
                samples=i1 - i0,
                omega=w,
                u_a=ua,
                thrust=T,
                torque=Q,
                j=2.0 * math.pi * ua / (w * d),
                kt=4.0 * math.pi**2 * T / (denom * d**4),
                kq=4.0 * math.pi**2 * Q / (denom * d**5),
            )
        )
    fwd, dt_f, dq_f = _merge_bins([p for p in points if p.omega >= 0], j_resolution)
    rev, dt_r, dq_r = _merge_bins([p for p in points if p.omega < 0], j_resolution)
    dev_t, dev_q = dt_f + dt_r, dq_f + dq_r
    return OpenWaterResult(
        points=tuple(points),
        forward=fwd,
        reverse=rev,
        residual_kt=float(np.sqrt(np.mean(np.square(dev_t)))) if dev_t else math.nan,
        residual_kq=float(np.sqrt(np.mean(np.square(dev_q)))) if dev_q else math.nan,
    )


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------
def _base_params(path: Path | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """(defaults merged with the base file, the base file alone or {})."""
    defaults = config.load_default_params(NODE_NAME)
    if path is None:
        return defaults, {}
    if not path.is_file():
        raise InputError(f"--base {str(path)!r}: no such file")
    base = config.load_params_file(path, NODE_NAME)
    return config.deep_merge(defaults, base), base


def _lookup(nested: Mapping[str, Any], dotted: str) -> Any:
    node: Any = nested
    for part in dotted.split("."):
        node = node[part]
    return node


def _validate(full: Mapping[str, Any]) -> None:
    """Refuse a result the estimator would not accept (same rules as replay and the node)."""
    from thrust_estimator.core.estimator import EstimatorParams

    EstimatorParams.from_mapping(full)


def _plain(value: Any) -> Any:
    """Nested mappings/lists of builtins only (numpy scalars and arrays converted)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray | list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _emit(
    args: argparse.Namespace, base: Mapping[str, Any], identified: Mapping[str, Any], header: str
) -> None:
    doc = config.deep_merge(base, identified)
    if args.output is None:
        text = yaml.safe_dump({NODE_NAME: {"ros__parameters": _plain(doc)}}, sort_keys=False, width=100)
        sys.stdout.write("".join(f"# {line}\n" for line in header.splitlines()) + text)
    else:
        config.write_params_file(args.output, NODE_NAME, doc, overwrite=args.overwrite, header=header)
        print(f"wrote {args.output}")


def _check_output(args: argparse.Namespace) -> None:
    """Refuse an existing --output (without --overwrite) before any work is done."""
    out = args.output
    if out is not None and out.exists() and not args.overwrite:
        raise InputError(f"--output {str(out)!r}: exists (pass --overwrite to replace it)")
    if out is not None and not out.parent.is_dir():
        raise InputError(f"--output {str(out)!r}: folder {str(out.parent)!r} does not exist")


def _run_friction(args: argparse.Namespace) -> int:
    _check_output(args)
    full, base = _base_params(args.base)
    gear = float(args.gear_ratio if args.gear_ratio is not None else _lookup(full, "shaft.gear_ratio"))
    eps = float(args.epsilon if args.epsilon is not None else _lookup(full, "shaft.friction.epsilon"))
    data = read_series(args.bag, {"state": args.state_topic, "torque": args.torque_topic}, args.joint)
    t, (omega, qm), dt = _uniform(data["state.t"], data["state.omega"], data["state.effort"])
    qp = np.interp(t, data["torque.t"], data["torque.tx"])
    inside = (t >= data["torque.t"][0]) & (t <= data["torque.t"][-1])
    window = max(round(args.window / dt) | 1, 7)
    fit, used, trimmed = fit_friction(
        t, omega, qm, qp, dt, window, gear_ratio=gear, epsilon=eps, valid=inside
    )
    f = fit.friction
    identified = {
        "shaft": {
            "inertia": fit.inertia,
            "gear_ratio": gear,
            "friction": {"kf1": f.kf1, "kf2": f.kf2, "kf3": f.kf3, "kf4": f.kf4, "epsilon": eps},
        }
    }
    _validate(config.deep_merge(full, identified))
    rows = [
        ("shaft.inertia", fit.inertia, "kg m^2"),
        ("shaft.friction.kf1", f.kf1, "N m"),
        ("shaft.friction.kf2", f.kf2, "N m s/rad"),
        ("shaft.friction.kf3", f.kf3, "N m"),
        ("shaft.friction.kf4", f.kf4, "s/rad"),
        ("shaft.friction.epsilon", eps, "rad/s (fixed)"),
        ("shaft.gear_ratio", gear, "- (fixed)"),
    ]
    out = sys.stdout if args.output is not None else sys.stderr
    print(
        f"friction identification (M13) from {args.bag}: {used} samples used ({trimmed} outliers trimmed), "
        f"dt = {dt * 1e3:.3g} ms, derivative window {window} samples",
        file=out,
    )
    print(f"{'parameter':<24} {'value':>13}  unit", file=out)
    for name, value, unit in rows:
        print(f"{name:<24} {value:>13.6g}  {unit}", file=out)
    print(f"{'fit residual (RMS)':<24} {fit.residual_rms:>13.4g}  N m", file=out)
    header = (
        f"thrust-estimator identify friction {args.bag}\n"
        f"M13 fit over {fit.samples} samples, residual RMS {fit.residual_rms:.4g} N m"
    )
    _emit(args, base, identified, header)
    return 0


def _run_open_water(args: argparse.Namespace) -> int:
    _check_output(args)
    full, base = _base_params(args.base)
    source = "--base" if args.base is not None else "the shipped config/estimator.yaml"
    diameter = float(args.diameter if args.diameter is not None else _lookup(full, "propeller.diameter"))
    rho = float(
        args.water_density if args.water_density is not None else _lookup(full, "propeller.water_density")
    )
    if not (diameter > 0 and math.isfinite(diameter)):
        raise InputError(f"--diameter {diameter!r}: must be > 0")
    if not (rho > 0 and math.isfinite(rho)):
        raise InputError(f"--water-density {rho!r}: must be > 0")
    topics = {"state": args.state_topic, "truth": args.truth_topic}
    if args.wake is not None:
        if not (0.0 <= args.wake < 1.0):
            raise InputError(f"--wake {args.wake!r}: must be in [0, 1)")
        topics["speed"] = args.velocity_topic
    else:
        topics["speed"] = args.inflow_topic
    data = read_series(args.bag, topics, args.joint)
    t = data["state.t"]
    lo = max(data["truth.t"][0], data["speed.t"][0])
    hi = min(data["truth.t"][-1], data["speed.t"][-1])
    keep = (t >= lo) & (t <= hi)
    t = t[keep]
    if t.size < 10:
        raise InputError("bag: shaft/state, thrust and speed topics overlap in fewer than 10 samples")
    omega = data["state.omega"][keep]
    u = np.interp(t, data["speed.t"], data["speed.x"])
    u_a = (1.0 - args.wake) * u if args.wake is not None else u
    res = identify_open_water(
        t,
        omega,
        u_a,
        np.interp(t, data["truth.t"], data["truth.x"]),
        np.interp(t, data["truth.t"], data["truth.tx"]),
        diameter=diameter,
        water_density=rho,
        window_s=args.window,
        min_duration_s=args.min_duration,
        j_resolution=args.j_resolution,
    )
    if res.forward is None and res.reverse is None:
        raise InputError(
            f"bag {str(args.bag)!r}: found {len(res.points)} steady points, need at least 2 in one direction"
        )
    prop: dict[str, Any] = {"diameter": diameter, "water_density": rho}
    out = sys.stdout if args.output is not None else sys.stderr
    print(f"open-water identification (M1-M3) from {args.bag}: {len(res.points)} steady windows", file=out)
    print(
        f"D = {diameter:g} m ({'--diameter' if args.diameter is not None else source}), "
        f"rho = {rho:g} kg/m^3 ({'--water-density' if args.water_density is not None else source})",
        file=out,
    )
    for key, table in (("forward", res.forward), ("reverse", res.reverse)):
        if table is None:
            print(f"{key}: fewer than 2 points, table not written (kept from --base/defaults)", file=out)
            continue
        j, kt, kq = table
        prop[key] = {"j": [float(v) for v in j], "kt": [float(v) for v in kt], "kq": [float(v) for v in kq]}
        print(f"{key} (omega {'>=' if key == 'forward' else '<'} 0): {j.size} points", file=out)
        print(f"  {'J':>8} {'K_T':>10} {'K_Q':>10}", file=out)
        for row in zip(j, kt, kq, strict=True):
            print(f"  {row[0]:>8.4f} {row[1]:>10.5f} {row[2]:>10.5f}", file=out)
    print(
        f"residual (RMS spread within merged J bins): K_T {res.residual_kt:.3g}, K_Q {res.residual_kq:.3g}",
        file=out,
    )
    identified = {"propeller": prop}
    _validate(config.deep_merge(full, identified))
    header = f"thrust-estimator identify open-water {args.bag}\n{len(res.points)} steady windows (M1-M3)"
    _emit(args, base, identified, header)
    return 0


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", type=Path, metavar="BAG", help="input rosbag2 folder (MCAP or sqlite3)")
    p.add_argument("--output", "-o", type=Path, metavar="FILE", default=None, help="params file to write")
    p.add_argument("--overwrite", action="store_true", help="replace FILE if it exists")
    p.add_argument(
        "--base", type=Path, metavar="FILE", default=None, help="params file to merge the result into"
    )
    p.add_argument("--state-topic", default="/shaft/state", help="JointState topic (default %(default)s)")
    p.add_argument(
        "--joint", default=DEFAULT_JOINT, help="joint name in JointState.name (default %(default)s)"
    )


def register(subparsers: Any) -> None:
    """Add ``identify friction`` and ``identify open-water`` to the dispatcher."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "identify",
        help="identify shaft friction (M13) or open-water K_T/K_Q tables from a bag",
        description="Identify estimator parameters from a recorded run and write a params file.",
    )
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    fr = sub.add_parser(
        "friction",
        help="shaft friction and inertia (M13) from a run with measured propeller torque",
        description="M13: kf1..kf4 and J_m by least squares on z = R_gb Q_m - Q_p.",
    )
    _common(fr)
    fr.add_argument(
        "--torque-topic",
        default="/truth/thrust",
        help="WrenchStamped with the measured propeller torque in torque.x (default %(default)s; "
        "on a rig: the propeller-torque transducer's topic)",
    )
    fr.add_argument("--window", type=float, default=0.05, help="derivative window [s] (default %(default)s)")
    fr.add_argument("--gear-ratio", type=float, default=None, help="R_gb (default: from --base / defaults)")
    fr.add_argument("--epsilon", type=float, default=None, help="M12 epsilon [rad/s] (default: --base)")
    ow = sub.add_parser(
        "open-water",
        help="K_T(J), K_Q(J) tables per direction from the steady points of a run",
        description="M1-M3 over the steady windows of omega and the advance speed.",
    )
    _common(ow)
    ow.add_argument("--truth-topic", default="/truth/thrust", help="WrenchStamped T (force.x), Q (torque.x)")
    ow.add_argument("--inflow-topic", default="/truth/inflow", help="TwistStamped u_a (linear.x)")
    ow.add_argument("--velocity-topic", default="/vessel/velocity", help="TwistStamped U, used with --wake")
    ow.add_argument("--wake", type=float, default=None, help="use vessel/velocity with u_a = (1 - W) U (M5)")
    ow.add_argument("--diameter", type=float, default=None, help="D [m] (default: from --base / defaults)")
    ow.add_argument("--water-density", type=float, default=None, help="rho [kg/m^3] (default: --base)")
    ow.add_argument("--window", type=float, default=0.5, help="steadiness window [s] (default %(default)s)")
    ow.add_argument("--min-duration", type=float, default=1.0, help="shortest steady window [s]")
    ow.add_argument("--j-resolution", type=float, default=0.01, help="merge points closer in J than this")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``identify friction`` or ``identify open-water``; 0 ok (bad input raises InputError -> exit 2)."""
    handlers = {"friction": _run_friction, "open-water": _run_open_water}
    return handlers[args.what](args)
