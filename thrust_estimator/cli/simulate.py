"""``thrust-estimator simulate``: run a named scenario as fast as the CPU allows and write a bag.

::

    thrust-estimator simulate --scenario NAME [--duration S] [--seed N] [--rate HZ]
                              [--output BAG | --no-bag] [--storage mcap|sqlite3] [--overwrite] [--clock]
                              [--params FILE] [--controller MODE] [--estimator [--estimator-params FILE]]
    thrust-estimator simulate --list

The plant parameters are the shipped ``config/plant_simulator.yaml`` (node
``plant_simulator``), or ``--params FILE``, with the scenario's
``plant_overrides`` merged over them.  ``--rate`` and ``--seed`` default to
the file's ``rate_hz`` and ``seed``.  Without ``--output`` the bag is written
to ``./sim_<scenario>_<YYYY_MM_DD-HH_MM_SS>`` (UTC), as ``ros2 bag record``
names its bags; ``--no-bag`` writes none.  The bag appears only when the run
succeeds (see :class:`thrust_estimator.bag.BagWriter`).

Exit status: 0 success; 2 bad input (unknown scenario, invalid scenario or
parameter file, existing output without ``--overwrite``, an output that would
replace, sit in or hold an input file (:func:`thrust_estimator.config.paths.check_output_paths`),
an output that cannot be written, a controller or estimator that cannot be
built), always as one line.
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path
from typing import Any

from thrust_estimator.cli import SUMMARIES
from thrust_estimator.cli.errors import in_file
from thrust_estimator.config.factory import build_controller_for, build_estimator_for
from thrust_estimator.config.paths import check_output_paths, output_error
from thrust_estimator.core.errors import InputError, ParameterError

__all__ = ["register", "run"]


def register(subparsers: Any) -> None:
    """Add the ``simulate`` parser to the dispatcher's ``subparsers``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "simulate",
        help=SUMMARIES["simulate"],
        description="Run a named plant scenario (optionally closed-loop with the controller and the "
        "estimator) as fast as the CPU allows and write a rosbag2 bag of the INTERFACE.md topics.",
    )
    p.add_argument("--scenario", metavar="NAME", help="scenario name (see --list) or path to a scenario YAML")
    p.add_argument("--list", action="store_true", help="list the known scenarios and exit")
    p.add_argument("--duration", type=float, metavar="S", help="simulated time [s] (default: the scenario's)")
    p.add_argument(
        "--seed", type=int, metavar="N", help="noise/disturbance seed (default: the params file's, 0)"
    )
    p.add_argument(
        "--rate", type=float, metavar="HZ", help="output rate, 50..1000 Hz (default: rate_hz, 200)"
    )
    p.add_argument(
        "--output", "-o", metavar="BAG", help="bag folder to write (default: ./sim_<scenario>_<time>)"
    )
    p.add_argument("--no-bag", action="store_true", help="write no bag; print the summary only")
    p.add_argument(
        "--storage", choices=("mcap", "sqlite3"), default="mcap", help="bag storage (default mcap)"
    )
    p.add_argument("--overwrite", action="store_true", help="replace an existing output bag")
    p.add_argument("--clock", action="store_true", help="also write /clock at every sample")
    p.add_argument(
        "--params", metavar="FILE", help="plant_simulator parameter file (default: the shipped one)"
    )
    p.add_argument(
        "--controller",
        metavar="MODE",
        help="close the loop with the shaft-speed controller in MODE (nonlinear, pi, thrust_feedback; "
        "thrust_feedback runs the estimator too)",
    )
    p.add_argument(
        "--controller-params",
        metavar="FILE",
        help="shaft_speed_controller parameter file for --controller (default: the shipped one)",
    )
    p.add_argument(
        "--estimator", action="store_true", help="run the thrust estimator and write thrust/estimate"
    )
    p.add_argument(
        "--estimator-params",
        metavar="FILE",
        help="thrust_estimator parameter file (default: the shipped one)",
    )
    p.set_defaults(func=run)


def _list(out: Any) -> int:
    from thrust_estimator.config.scenario import list_scenarios, load_scenario

    rows: list[tuple[str, str, str]] = []
    for item in list_scenarios():
        name = item if isinstance(item, str) else str(item.name)
        try:
            spec = item if not isinstance(item, str) else load_scenario(name)
            rows.append((name, f"{spec.duration:g}", " ".join(str(spec.description).split())))
        except (InputError, ParameterError) as exc:
            rows.append((name, "-", f"(invalid: {exc})"))
    width = max([len(r[0]) for r in rows] + [8])
    print(f"{'scenario':<{width}}  {'dur [s]':>7}  description", file=out)
    for name, dur, desc in rows:
        print(f"{name:<{width}}  {dur:>7}  {desc}", file=out)
    return 0


def _load(args: argparse.Namespace) -> tuple[Any, Any]:
    """The scenario and the plant parameters, or an InputError naming the file, key, value and rule."""
    from thrust_estimator.config.scenario import UnknownScenarioError, load_plant_params, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except UnknownScenarioError as exc:
        known = ", ".join(sorted(getattr(exc, "known", ()))) or "none"
        raise InputError(f"unknown scenario {args.scenario!r}; known scenarios: {known}") from None
    except ParameterError as exc:
        raise in_file(str(args.scenario), exc) from None
    try:
        params = load_plant_params(args.params, overrides=scenario.plant_overrides)
    except ParameterError as exc:
        raise in_file(str(args.params or "config/plant_simulator.yaml"), exc) from None
    return scenario, params


def _default_output(scenario: Any) -> Path:
    now = datetime.datetime.now(datetime.UTC).strftime("%Y_%m_%d-%H_%M_%S")
    return Path(f"sim_{scenario.name}_{now}")


def run(args: argparse.Namespace) -> int:
    """Run ``simulate``; return the exit status (0 ok, 2 bad input)."""
    from thrust_estimator.bag import BagWriter
    from thrust_estimator.runs.simulation import run_simulation

    if args.list:
        return _list(sys.stdout)
    if not args.scenario:
        raise InputError("simulate: --scenario NAME is required (see --list)")
    if args.no_bag and args.output:
        raise InputError("simulate: --output and --no-bag exclude each other")
    scenario, params = _load(args)
    rate = float(args.rate) if args.rate is not None else float(getattr(params, "rate_hz", 200.0))
    seed = int(args.seed) if args.seed is not None else int(getattr(params, "seed", 0))
    if args.controller_params and not args.controller:
        raise InputError("simulate: --controller-params needs --controller MODE")
    controller = build_controller_for(args.controller, args.controller_params) if args.controller else None
    estimator = (
        build_estimator_for(args.estimator_params)
        if (args.estimator or args.estimator_params or args.controller == "thrust_feedback")
        else None
    )
    kwargs: dict[str, Any] = {
        "rate_hz": rate,
        "duration": args.duration,
        "seed": seed,
        "controller": controller,
        "estimator": estimator,
    }
    output: Path | None = None
    if args.no_bag:
        summary = run_simulation(params, scenario, **kwargs)
    else:
        output = Path(args.output) if args.output else _default_output(scenario)
        inputs = [args.params, args.controller_params, args.estimator_params]
        if Path(args.scenario).is_file():
            inputs.append(args.scenario)
        check_output_paths(inputs, output, args.overwrite, make_parents=True)
        writer = BagWriter(output, storage=args.storage, overwrite=args.overwrite)  # refuses an existing path
        try:
            with writer as bag:
                summary = run_simulation(params, scenario, writer=bag, clock=args.clock, **kwargs)
        except OSError as err:  # the inputs are read above: this is the output
            raise output_error(output, err) from None
    print(summary.table())
    if output is not None:
        total = sum(summary.messages.values())
        print(f"{'bag':<19}  {output} ({args.storage}, {total} messages)")
    return 0
