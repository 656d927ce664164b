#!/usr/bin/env python3
"""Write the plant simulator's parameter file: its values, each commented with its description.

    .venv/bin/python scripts/make_plant_config.py config/plant_simulator.yaml config/plant_simulator.yaml

The values are those of the input file (the shipped plant is tuned by hand: the 001 rig, the
thrust_step UUV); the comments are the parameters' descriptions (``describe()`` of the node's
config classes, ``thrust_estimator.config.parameters.node_comments``), so the file cannot drift
from the descriptors of ``ros2 param describe`` and the docs' tables.  ``--check`` exits 1 if
the output file differs instead of writing it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from thrust_estimator.config import load_params_file, node_key, render_params_file
from thrust_estimator.config.parameters import node_comments, section_docs

NODE = "plant_simulator"

HEADER = """\
Default plant of the `plant_simulator` node (and of `thrust-estimator simulate`).
Stands in for the propeller rig of Pivano, Johansen & Smogeli (001): an electrically driven
fixed-pitch propeller, D = 0.25 m, on a towing carriage, sampled at 200 Hz. SI units, omega in rad/s.
Equation numbers refer to MODEL.md. A scenario (config/scenarios/<name>.yaml) deep-merges its
`plant_overrides` (and its `losses`, `noise`, `drive_mode`) over these values.
Comments: each parameter's description [unit], rule (docs/plant.md lists them too). Regenerate with
  .venv/bin/python scripts/make_plant_config.py config/plant_simulator.yaml config/plant_simulator.yaml"""


def render(nested: dict[str, Any]) -> str:
    """The parameter file holding ``nested`` as text."""
    return render_params_file(
        node_key(NODE), nested, node_comments(NODE), sections=section_docs(NODE), header=HEADER
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("input", type=Path, help="parameter file to take the values from")
    ap.add_argument("output", type=Path, help="parameter file to write")
    ap.add_argument("--check", action="store_true", help="exit 1 if the output differs; write nothing")
    args = ap.parse_args(argv)
    text = render(load_params_file(args.input, NODE))
    if args.check:
        same = args.output.is_file() and args.output.read_text(encoding="utf-8") == text
        if not same:
            print(f"{args.output} is out of date; regenerate it with {Path(__file__).name}", file=sys.stderr)
        return 0 if same else 1
    args.output.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
