"""Another propeller, shaft, friction and drive than the shipped default: the generality fixture.

Nothing in the estimator or the controller may depend on the default plant except through its
parameter files.  The generality test (test/cli/test_generality.py) and the speed-aid benchmark
(benchmarks/bench_speed_aid.py) run the plant on this one and give the estimator only what its
parameter file would carry: the open-water tables of this propeller (M10), its shaft and the
drive's range (``input.*``).  No rclpy here.
"""

from __future__ import annotations

from typing import Any, Final

import numpy as np

from thrust_estimator import config
from thrust_estimator.core.estimator import output_limits
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.propeller import OpenWaterPropeller
from thrust_estimator.core.shaft import Friction

__all__ = [
    "OTHER_DRIVE",
    "OTHER_SHAFT",
    "other_estimator_overrides",
    "other_plant_overrides",
    "other_propeller",
    "other_tables",
]

OTHER_SHAFT: Final[dict[str, Any]] = {
    "inertia": 0.02,
    "gear_ratio": 1.0,
    "friction": {"kf1": 0.8, "kf2": 0.02, "kf3": 0.015, "kf4": 0.05, "epsilon": 1.0e-3},
}
"""A 3.3x heavier shaft with other friction (``shaft`` section)."""

OTHER_DRIVE: Final[dict[str, Any]] = {"max_torque": 300.0, "speed_loop": {"kp": 2.0, "ki": 20.0}}
"""A stronger drive (plant ``drive`` section)."""

MAX_SPEED: Final = 240.0
"""The shaft-speed bound [rad/s] the estimator is told (``input.max_speed``)."""


def other_propeller() -> dict[str, Any]:
    """The plant's ``propeller`` section: D 0.35 m, rho 1025, curves reshaped harmonic by harmonic."""
    fq = config.load_default_params("plant_simulator")["propeller"]["four_quadrant"]
    warp = 1.0 + 0.15 * np.cos(0.7 * np.arange(len(fq["a_t"])))
    coeffs = {key: (np.array(fq[key]) * warp * (0.9 if key.endswith("_t") else 1.0)).tolist() for key in fq}
    return {"diameter": 0.35, "water_density": 1025.0, "four_quadrant": coeffs}


def other_tables() -> OpenWaterPropeller:
    """The open-water tables of :func:`other_propeller` (M10), as the estimator's file carries them."""
    four_q = FourQuadrantPropeller.from_mapping(other_propeller(), prefix="propeller")
    return four_q.to_open_water(
        np.round(np.arange(-1.5, 1.1001, 0.05), 10), np.round(np.arange(-1.5, 0.9001, 0.05), 10)
    )


def other_plant_overrides() -> dict[str, Any]:
    """Plant parameter overrides: this propeller, shaft and drive."""
    return {"propeller": other_propeller(), "shaft": OTHER_SHAFT, "drive": OTHER_DRIVE}


def other_estimator_overrides() -> dict[str, Any]:
    """Estimator parameter overrides: the tables, the shaft and the drive's range (``input.*``).

    The bounds follow docs/estimator.md "Input faults": max_motor_torque = 1.5 x the drive's torque,
    max_acceleration = (R_gb Q_m,max + Q_p,max + Q_f(omega_max)) / J_m (M11).
    """
    tables = other_tables()
    max_torque = 1.5 * float(OTHER_DRIVE["max_torque"])
    qp_max = output_limits(tables, MAX_SPEED)[1]
    friction = Friction.from_mapping(OTHER_SHAFT["friction"])
    acc = (max_torque + qp_max + float(friction.torque(MAX_SPEED))) / float(OTHER_SHAFT["inertia"])
    bounds = {"max_speed": MAX_SPEED, "max_motor_torque": max_torque, "max_acceleration": acc}
    return {"propeller": tables.to_mapping(), "shaft": OTHER_SHAFT, "input": bounds}
