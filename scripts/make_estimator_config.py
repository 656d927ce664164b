#!/usr/bin/env python3
"""Write the estimator's parameter file from a four-quadrant propeller file.

    .venv/bin/python scripts/make_estimator_config.py config/propellers/b4_70.yaml config/estimator.yaml

The open-water tables K_T(J), K_Q(J) of both shaft directions are computed from
the Fourier coefficients with MODEL.md M10 (``FourQuadrantPropeller.kt_kq``)
on a regular J grid (forward J in [-1.5, 1.1], reverse J in [-1.5, 0.9], the
ranges of the 001 rig); shaft and observer values are those of 001 Table II and
§V.  The input-fault bounds (``input.*``, docs/estimator.md "Input faults") come from the shipped
plant (config/plant_simulator.yaml: drive torque limit 20 N m; the controller's speed limit
25 rev/s = 157 rad/s), each with a margin of 1.5, and the acceleration bound from them by M11.
The layout is the one of docs/INTERFACE.md.  Every number is
written with a decimal point, so YAML loaders read it as a float.  The comments
are the parameters' descriptions (``describe()`` of the node's config classes,
``thrust_estimator.config.parameters.node_comments``).
"""

from __future__ import annotations

import argparse
import functools
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from thrust_estimator.config import node_key, render_params_file, yaml_float
from thrust_estimator.config.parameters import node_comments, section_docs
from thrust_estimator.core.estimator import InputParams, output_limits
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.propeller import OpenWaterPropeller
from thrust_estimator.core.shaft import Friction
from thrust_estimator.core.smoothing import OutputParams
from thrust_estimator.core.speed_aid_params import SpeedAidParams

FORWARD_J = (-1.5, 1.1)
REVERSE_J = (-1.5, 0.9)
STEP = 0.05

# 001 Table II (shaft) and §V (observer gains)
INERTIA = 6.07e-3
GEAR_RATIO = 1.0
FRICTION = {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1.0e-3}
OBSERVER = {"l1": 3.0, "l2": 80.0, "tau1": 10.0}

# input-fault bounds: the shipped plant's ranges times a margin
MARGIN = 1.5
DRIVE_MAX_TORQUE = 20.0  # config/plant_simulator.yaml drive.max_torque [N m]
SPEED_LIMIT = 160.0  # about the controller's reference.max_speed, 25 rev/s [rad/s]
OMEGA_NOISE = 5.0  # bound of the omega noise [rad/s]: 8 sigma of the noisiest scenario (thrust_step)


def input_bounds(ow: OpenWaterPropeller) -> dict[str, float]:
    """``input.*``: max_speed, max_motor_torque, the M11 acceleration bound, the noise bound.

    max_acceleration = (R_gb Q_m,max + Qp_max + Q_f(omega_max)) / J_m with Qp_max the largest
    propeller torque the tables allow at omega_max (:func:`output_limits`).
    """
    max_speed = MARGIN * SPEED_LIMIT
    max_torque = MARGIN * DRIVE_MAX_TORQUE
    _t_max, qp_max = output_limits(ow, max_speed)
    q_f = float(Friction(**FRICTION).torque(max_speed))
    acc = (GEAR_RATIO * max_torque + qp_max + q_f) / INERTIA
    return {
        "max_speed": max_speed,
        "max_motor_torque": max_torque,
        "max_acceleration": float(f"{acc:.3g}"),
        "omega_noise": OMEGA_NOISE,
        "spike_sigmas": InputParams().spike_sigmas,
        "spike_omega_floor": InputParams().spike_omega_floor,
        "spike_torque_floor": InputParams().spike_torque_floor,
        "spike_max_time": InputParams().spike_max_time,
    }


def grid(low: float, high: float, step: float) -> npt.NDArray[np.float64]:
    """J from ``low`` to ``high`` inclusive in steps of ``step`` (rounded to 10 decimals)."""
    count = round((high - low) / step)
    if count < 1 or not math.isclose(low + count * step, high, abs_tol=1e-9):
        raise SystemExit(f"step {step} does not divide [{low}, {high}]")
    return np.round(low + step * np.arange(count + 1), 10)


NODE = "thrust_estimator"
fmt = functools.partial(yaml_float, digits=10)
"""A float as YAML text with a decimal point, 10 significant digits (1e-05 -> 1.0e-05, 0 -> 0.0)."""


def values(propeller: FourQuadrantPropeller, step: float) -> dict[str, Any]:
    """The nested parameters: open-water tables on the J grids, shaft and observer of 001, input bounds,
    the speed aid's defaults (disabled)."""
    jf = grid(*FORWARD_J, step)
    jr = grid(*REVERSE_J, step)
    ow = propeller.to_open_water(jf, jr)
    return {
        "propeller": {
            "diameter": ow.diameter,
            "water_density": ow.water_density,
            "forward": {"j": ow.forward.j, "kt": ow.forward.kt, "kq": ow.forward.kq},
            "reverse": {"j": ow.reverse.j, "kt": ow.reverse.kt, "kq": ow.reverse.kq},
        },
        "shaft": {"inertia": INERTIA, "gear_ratio": GEAR_RATIO, "friction": dict(FRICTION)},
        "observer": dict(OBSERVER),
        "input": input_bounds(ow),
        "speed_aid": SpeedAidParams().to_mapping(),  # listed, off: the 001 scheme is the default
        "output": OutputParams().to_mapping(),  # listed, smoothing off
    }


def render(source: Path, propeller: FourQuadrantPropeller, step: float) -> str:
    """The parameter file as text."""
    header = "\n".join(
        [
            "Parameters of the thrust estimator node (layout: docs/INTERFACE.md).",
            f"Generated by scripts/make_estimator_config.py from {source.as_posix()}:",
            "K_T(J), K_Q(J) from the four-quadrant Fourier series by MODEL.md M10, on a J grid of",
            f"step {fmt(step)}; shaft inertia and friction from 001 Table II, observer gains from 001 §V.",
            "Comments: each parameter's description [unit], rule (docs/estimator.md lists them too).",
            "Regenerate:",
            f"  .venv/bin/python scripts/make_estimator_config.py {source.as_posix()} <this file>",
        ]
    )
    return render_params_file(
        node_key(NODE),
        values(propeller, step),
        node_comments(NODE),
        sections=section_docs(NODE),
        header=header,
        number=fmt,
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument(
        "propeller", type=Path, help="four-quadrant propeller YAML (e.g. config/propellers/b4_70.yaml)"
    )
    parser.add_argument("output", type=Path, help="parameter file to write (e.g. config/estimator.yaml)")
    parser.add_argument("--step", type=float, default=STEP, help=f"J spacing of the tables (default {STEP})")
    args = parser.parse_args(argv)
    with args.propeller.open(encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    propeller = FourQuadrantPropeller.from_mapping(data)
    text = render(args.propeller, propeller, args.step)
    # round trip: the text must load back to the same numbers
    check = yaml.safe_load(text)[node_key(NODE)]["ros__parameters"]
    assert check["propeller"]["diameter"] == propeller.diameter
    args.output.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
