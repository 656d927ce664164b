"""``thrust-estimator identify``: estimator parameters from a recorded test run.

``thrust-estimator identify friction BAG [--output FILE] [--base FILE] [--torque-topic T]``
    Shaft friction and inertia by MODEL.md M13 (001 eq. 3-4) from a run where
    the propeller torque is measured: omega [rad/s] from ``shaft/state``
    velocity, Q_m [N m] from its effort, Q_p [N m] from ``torque.x`` of
    ``--torque-topic`` (default ``truth/thrust``, what the simulator records; on
    a real rig the propeller-torque transducer's WrenchStamped topic).  The
    acceleration is a Savitzky-Golay derivative (local polynomial fit over a
    ``--window`` of samples); then :func:`thrust_estimator.core.identification.fit_friction`.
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
The work is :mod:`thrust_estimator.runs.identify`; this module parses and prints.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any, TextIO

from thrust_estimator import config
from thrust_estimator.bag.metadata import SHAFT_JOINT as DEFAULT_JOINT
from thrust_estimator.cli import SUMMARIES
from thrust_estimator.cli.errors import in_file
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.series import expand_propeller
from thrust_estimator.core.shaft import Shaft
from thrust_estimator.runs import identify as ident

__all__ = ["register", "run"]


def _emit(args: argparse.Namespace, base: dict[str, Any], identified: dict[str, Any], header: str) -> None:
    if args.output is None:
        sys.stdout.write(ident.params_document(base, identified, header))
    else:
        ident.write_result(args.output, base, identified, header, overwrite=args.overwrite)
        print(f"wrote {args.output}")


def _report_stream(args: argparse.Namespace) -> TextIO:
    """The table goes to stdout, unless stdout carries the YAML (no --output): then stderr."""
    return sys.stdout if args.output is not None else sys.stderr


def _base(args: argparse.Namespace) -> tuple[dict[str, Any], dict[str, Any]]:
    """(defaults merged with --base, --base alone); a --base the estimator refuses: one line, first."""
    full, base = ident.base_params(args.base)
    try:
        ident.validate(full)
    except ParameterError as exc:
        raise in_file(str(args.base), exc) from None
    return full, base


def _run_friction(args: argparse.Namespace) -> int:
    ident.check_output(args.output, args.overwrite, [args.bag, args.base])
    full, base = _base(args)
    gear = float(args.gear_ratio if args.gear_ratio is not None else ident.lookup(full, "shaft.gear_ratio"))
    eps = float(args.epsilon if args.epsilon is not None else ident.lookup(full, "shaft.friction.epsilon"))
    res = ident.friction_from_bag(
        args.bag,
        state_topic=args.state_topic,
        torque_topic=args.torque_topic,
        joint=args.joint,
        window_s=args.window,
        gear_ratio=gear,
        epsilon=eps,
    )
    fit, f = res.fit, res.fit.friction
    identified = res.params()
    ident.validate(config.deep_merge(full, identified))
    rows = [
        ("shaft.inertia", fit.inertia, "kg m^2"),
        ("shaft.friction.kf1", f.kf1, "N m"),
        ("shaft.friction.kf2", f.kf2, "N m s/rad"),
        ("shaft.friction.kf3", f.kf3, "N m"),
        ("shaft.friction.kf4", f.kf4, "s/rad"),
        ("shaft.friction.epsilon", eps, "rad/s (fixed)"),
        ("shaft.gear_ratio", gear, "- (fixed)"),
    ]
    out = _report_stream(args)
    print(
        f"friction identification (M13) from {args.bag}: {res.used} samples used "
        f"({res.trimmed} outliers trimmed), dt = {res.dt * 1e3:.3g} ms, "
        f"derivative window {res.window} samples",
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


def _positive_option(option: str, value: float) -> float:
    if not (value > 0 and math.isfinite(value)):
        raise InputError(f"{option} {value!r}: must be > 0")
    return value


MIN_POINTS = 5
"""Fewer points in an identified table than this: a coverage warning."""
MIN_SPAN = 0.5
"""An identified table over a J range narrower than this: a coverage warning."""
NARROWER = 0.5
"""An identified table covering less than this fraction of the replaced one's J range needs --force
(when D is the replaced table's: the same propeller)."""


def _run_open_water(args: argparse.Namespace) -> int:
    ident.check_output(args.output, args.overwrite, [args.bag, args.base])
    full, base = _base(args)
    source = "--base" if args.base is not None else "the shipped config/estimator.yaml"
    diameter = float(args.diameter if args.diameter is not None else ident.lookup(full, "propeller.diameter"))
    rho = float(
        args.water_density
        if args.water_density is not None
        else ident.lookup(full, "propeller.water_density")
    )
    _positive_option("--diameter", diameter)
    _positive_option("--water-density", rho)
    if args.wake is not None and not (0.0 <= args.wake < 1.0):
        raise InputError(f"--wake {args.wake!r}: must be in [0, 1)")
    res = ident.open_water_from_bag(
        args.bag,
        state_topic=args.state_topic,
        truth_topic=args.truth_topic,
        speed_topic=args.velocity_topic if args.wake is not None else args.inflow_topic,
        wake=args.wake,
        joint=args.joint,
        diameter=diameter,
        water_density=rho,
        window_s=args.window,
        min_duration_s=args.min_duration,
        j_resolution=args.j_resolution,
    )
    out = _report_stream(args)
    print(f"open-water identification (M1-M3) from {args.bag}: {len(res.points)} steady windows", file=out)
    print(
        f"D = {diameter:g} m ({'--diameter' if args.diameter is not None else source}), "
        f"rho = {rho:g} kg/m^3 ({'--water-density' if args.water_density is not None else source})",
        file=out,
    )
    replaced = expand_propeller(full["propeller"], "propeller", "tables")
    identified = ident.open_water_params(res, diameter, rho)
    narrow: list[str] = []
    for key, table in (("forward", res.forward), ("reverse", res.reverse)):
        old = replaced[key]["j"]
        if table is None:
            identified["propeller"][key] = {k: replaced[key][k] for k in ("j", "kt", "kq")}
            print(
                f"{key}: fewer than 2 points; the {key} table of {source} (J {old[0]:g}..{old[-1]:g})"
                " is written unchanged",
                file=out,
            )
            continue
        j, kt, kq = table
        print(f"{key} (omega {'>=' if key == 'forward' else '<'} 0): {j.size} points", file=out)
        print(f"  {'J':>8} {'K_T':>10} {'K_Q':>10}", file=out)
        for row in zip(j, kt, kq, strict=True):
            print(f"  {row[0]:>8.4f} {row[1]:>10.5f} {row[2]:>10.5f}", file=out)
        span, old_span = float(j[-1] - j[0]), float(old[-1] - old[0])
        if j.size < MIN_POINTS or span < MIN_SPAN:
            print(
                f"warning: {key}: {j.size} points over J {j[0]:.3g}..{j[-1]:.3g} only; outside it the"
                " estimator holds K_T, K_Q at the table ends: record the operating range (scenario"
                " open_water_test: a staircase of advance speeds at constant omega, J -1.5..1.1)",
                file=out,
            )
        if span < NARROWER * old_span and diameter == float(replaced["diameter"]):  # the same propeller
            narrow.append(f"{key} J {j[0]:.3g}..{j[-1]:.3g} for J {old[0]:g}..{old[-1]:g}")
    print(
        f"residual (RMS spread within merged J bins): K_T {res.residual_kt:.3g}, K_Q {res.residual_kq:.3g}",
        file=out,
    )
    if narrow and not args.force:
        raise InputError(
            f"the identified tables are narrower than those of {source} they would replace"
            f" ({'; '.join(narrow)}): nothing written; --force to write them anyway"
        )
    ident.validate(config.deep_merge(full, identified))
    header = f"thrust-estimator identify open-water {args.bag}\n{len(res.points)} steady windows (M1-M3)"
    _emit(args, base, identified, header)
    return 0


def _run_bollard(args: argparse.Namespace) -> int:
    ident.check_output(args.output, args.overwrite, [*args.bag, args.base])
    full, base = _base(args)
    _positive_option("--diameter", args.diameter)
    _positive_option("--water-density", args.water_density)
    _positive_option("--pitch-ratio", args.pitch_ratio)
    shaft = None
    if args.torque_topic is None:
        shaft = Shaft.from_mapping(full["shaft"])
    try:
        res = ident.bollard_from_bags(
            args.bag,
            series=args.series,
            pitch_ratio=args.pitch_ratio,
            diameter=args.diameter,
            water_density=args.water_density,
            state_topic=args.state_topic,
            truth_topic=args.truth_topic,
            torque_topic=args.torque_topic,
            shaft=shaft,
            joint=args.joint,
            window_s=args.window,
            min_duration_s=args.min_duration,
            speed_topic=args.velocity_topic,
        )
    except ParameterError as exc:
        option = "--" + exc.name.replace("_", "-")
        raise InputError(f"{option} {exc.value!r}: {exc.rule}") from None
    out = _report_stream(args)
    torque = args.torque_topic or "the drive (R_gb Q_m - Q_f(omega), shaft.* of --base/defaults)"
    print(
        f"bollard identification (M2-M3 at J = 0) from {len(args.bag)} bag(s): thrust {args.truth_topic},"
        f" torque {torque}; D = {args.diameter:g} m, rho = {args.water_density:g} kg/m^3",
        file=out,
    )
    print(
        f"  {'bag':<28} {'omega [rad/s]':>13} {'T [N]':>10} {'Q [N m]':>10} {'K_T':>8} {'K_Q':>9}", file=out
    )
    for bag, pts in res.points:
        for p in pts:
            name = bag.name[-28:]
            row = f"{p.omega:>13.2f} {p.thrust:>10.3f} {p.torque:>10.4f} {p.kt:>8.4f} {p.kq:>9.5f}"
            print(f"  {name:<28} {row}", file=out)
        if not pts:
            print(f"  {bag.name[-28:]:<28} no steady window", file=out)
    if res.moving:
        print(
            f"{res.moving} steady windows dropped: the vessel moved ({args.velocity_topic}, |J| > 0.05)",
            file=out,
        )
    for bag in res.unchecked:
        print(f"warning: {bag}: no {args.velocity_topic}; its windows are taken as at the bollard", file=out)
    for key, fit in (("forward", res.forward), ("reverse", res.reverse)):
        if fit is None:
            print(
                f"{key}: no steady window; the {args.series} table is written unscaled"
                f" (run the bollard test {'ahead' if key == 'forward' else 'astern'} to fit it)",
                file=out,
            )
            continue
        print(
            f"{key}: K_T0 = {fit.kt0:.4f} (spread {fit.kt0_std:.2g}), K_Q0 = {fit.kq0:.5f}"
            f" (spread {fit.kq0_std:.2g}) from {fit.points} windows at |omega| {fit.omega_min:.3g}"
            f"..{fit.omega_max:.3g} rad/s; residual RMS T {fit.thrust_rms:.3g} N, Q {fit.torque_rms:.3g} N m",
            file=out,
        )
        if fit.points < 3 or fit.omega_max < 1.5 * fit.omega_min:
            print(
                f"warning: {key}: {fit.points} windows over |omega| {fit.omega_min:.3g}..{fit.omega_max:.3g}"
                " rad/s: run at least 3 shaft speeds over a range of 1.5:1 or more to check the fit",
                file=out,
            )
    identified = res.params()
    own = {
        **base,
        "propeller": {
            k: v for k, v in (base.get("propeller") or {}).items() if k not in ("series", "pitch_ratio")
        },
    }
    ident.validate(config.deep_merge(full, identified))
    header = (
        f"thrust-estimator identify bollard {' '.join(str(b) for b in args.bag)} --series {args.series}"
        f" --pitch-ratio {args.pitch_ratio:g}\n{args.series} P/D {args.pitch_ratio:g} tables scaled to the"
        " bollard K_T0, K_Q0 of each direction identified"
    )
    _emit(args, own, identified, header)
    return 0


def _common(p: argparse.ArgumentParser, bags: bool = False) -> None:
    if bags:
        p.add_argument(
            "bag", type=Path, nargs="+", metavar="BAG", help="input rosbag2 folders (MCAP or sqlite3)"
        )
    else:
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
        help=SUMMARIES["identify"],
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
    ow.add_argument(
        "--force",
        action="store_true",
        help="write a table that covers less than half the J range of the one it replaces",
    )
    bo = sub.add_parser(
        "bollard",
        help="K_T0, K_Q0 per direction from bollard runs; a named series' tables scaled to them",
        description="M2-M3 at J = 0 over the steady windows of bollard runs (zero vessel speed, several"
        " shaft speeds, ahead and astern); the tables of --series scaled to the fitted K_T0, K_Q0.",
    )
    _common(bo, bags=True)
    bo.add_argument("--series", required=True, help="Wageningen B-series of the propeller, e.g. B4-55")
    bo.add_argument("--pitch-ratio", type=float, required=True, help="P/D of the propeller")
    bo.add_argument("--diameter", type=float, required=True, help="D [m]")
    bo.add_argument("--water-density", type=float, required=True, help="rho [kg/m^3]")
    bo.add_argument(
        "--truth-topic", default="/truth/thrust", help="WrenchStamped with T in force.x (load cell)"
    )
    bo.add_argument(
        "--torque-topic",
        default=None,
        help="WrenchStamped with the propeller torque in torque.x (a transducer; e.g. /truth/thrust);"
        " default: the drive's, R_gb Q_m - Q_f(omega) with shaft.* of --base/defaults",
    )
    bo.add_argument(
        "--velocity-topic",
        default="/vessel/velocity",
        help="TwistStamped U: windows with |J| > 0.05 are dropped (default %(default)s; not needed)",
    )
    bo.add_argument("--window", type=float, default=0.5, help="steadiness window [s] (default %(default)s)")
    bo.add_argument("--min-duration", type=float, default=1.0, help="shortest steady window [s]")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``identify friction``, ``open-water`` or ``bollard``; 0 ok (bad input: InputError, exit 2)."""
    handlers = {"friction": _run_friction, "open-water": _run_open_water, "bollard": _run_bollard}
    return handlers[args.what](args)
