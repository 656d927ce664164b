"""The estimator on a plant it was not shipped for: another propeller, shaft and friction.

Nothing in the estimator may depend on the default plant except through its
parameter file. Here the plant runs a propeller of another diameter and water
density whose four-quadrant curves are reshaped harmonic by harmonic, on a
heavier shaft with other friction and a stronger drive; the estimator gets that plant's
tables (M10), shaft and drive range (``input.*``, docs/estimator.md "Input faults") in its
parameter file, and nothing else.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from bagcheck import thrust_nrmse

from thrust_estimator import config
from thrust_estimator.cli import main
from thrust_estimator.core.estimator import output_limits
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.shaft import Friction

SHAFT: dict[str, Any] = {
    "inertia": 0.02,
    "gear_ratio": 1.0,
    "friction": {"kf1": 0.8, "kf2": 0.02, "kf3": 0.015, "kf4": 0.05, "epsilon": 1.0e-3},
}


def _other_propeller() -> dict[str, Any]:
    fq = config.load_default_params("plant_simulator")["propeller"]["four_quadrant"]
    warp = 1.0 + 0.15 * np.cos(0.7 * np.arange(len(fq["a_t"])))
    coeffs = {key: (np.array(fq[key]) * warp * (0.9 if key.endswith("_t") else 1.0)).tolist() for key in fq}
    return {"diameter": 0.35, "water_density": 1025.0, "four_quadrant": coeffs}


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    tmp = tmp_path_factory.mktemp("generality")
    prop = _other_propeller()
    plant = config.deep_merge(
        config.load_default_params("plant_simulator"),
        {
            "propeller": prop,
            "shaft": SHAFT,
            "drive": {"max_torque": 300.0, "speed_loop": {"kp": 2.0, "ki": 20.0}},
        },
    )
    config.write_params_file(tmp / "plant.yaml", "plant_simulator", plant)
    four_q = FourQuadrantPropeller.from_mapping(prop, prefix="propeller")
    tables = four_q.to_open_water(
        np.round(np.arange(-1.5, 1.1001, 0.05), 10), np.round(np.arange(-1.5, 0.9001, 0.05), 10)
    )
    max_speed, max_torque = 240.0, 1.5 * 300.0  # the drive's range, with a margin
    qp_max = output_limits(tables, max_speed)[1]
    friction = Friction.from_mapping(SHAFT["friction"])
    acc = (max_torque + qp_max + float(friction.torque(max_speed))) / SHAFT["inertia"]
    bounds = {"max_speed": max_speed, "max_motor_torque": max_torque, "max_acceleration": acc}
    est = config.deep_merge(
        config.load_default_params("thrust_estimator"),
        {"propeller": tables.to_mapping(), "shaft": SHAFT, "input": bounds},
    )
    config.write_params_file(tmp / "estimator.yaml", "thrust_estimator", est)
    return tmp, tmp / "plant.yaml", tmp / "estimator.yaml"


@pytest.mark.parametrize("scenario", ["open_water_sinusoid", "waves"])
def test_estimate_tracks_truth_on_another_plant(files: tuple[Path, Path, Path], scenario: str) -> None:
    tmp, plant, est = files
    bag, out = tmp / scenario, tmp / f"{scenario}_estimate"
    sim = [
        "simulate",
        "--scenario",
        scenario,
        "--params",
        str(plant),
        "--duration",
        "20",
        "--output",
        str(bag),
    ]
    assert main(sim) == 0
    assert main(["replay", str(bag), "--params", str(est), "--output", str(out), "--no-progress"]) == 0
    assert thrust_nrmse(bag, out) < 0.05


def test_the_shipped_estimator_file_is_wrong_for_that_plant(files: tuple[Path, Path, Path]) -> None:
    """The check above is not vacuous: the default propeller's tables misestimate this plant."""
    tmp, plant, _ = files
    bag, out = tmp / "mismatch", tmp / "mismatch_estimate"
    sim = [
        "simulate",
        "--scenario",
        "waves",
        "--params",
        str(plant),
        "--duration",
        "10",
        "--output",
        str(bag),
    ]
    assert main(sim) == 0
    shipped = config.config_dir() / "estimator.yaml"
    assert main(["replay", str(bag), "--params", str(shipped), "--output", str(out), "--no-progress"]) == 0
    assert thrust_nrmse(bag, out) > 0.2


def test_closed_loop_on_another_propeller_and_shaft(files: tuple[Path, Path, Path]) -> None:
    """The controller model generated for that propeller (scripts/make_controller_config.py) tracks thrust."""
    import subprocess
    import sys

    import yaml

    from thrust_estimator.bag import read_messages

    tmp, plant, est = files
    (tmp / "prop.yaml").write_text(yaml.safe_dump(_other_propeller()))
    script = Path(__file__).resolve().parents[2] / "scripts" / "make_controller_config.py"
    made = subprocess.run(
        [sys.executable, str(script), str(tmp / "prop.yaml"), str(tmp / "ctl0.yaml")],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    ctl = config.load_params_file(tmp / "ctl0.yaml", "shaft_speed_controller")
    assert ctl["propeller"]["diameter"] == 0.35
    ctl = config.deep_merge(ctl, {"shaft": {"inertia": SHAFT["inertia"], "friction": SHAFT["friction"]}})
    config.write_params_file(tmp / "ctl.yaml", "shaft_speed_controller", ctl)
    bag = tmp / "closed_loop"
    args = ["simulate", "--scenario", "thrust_step", "--params", str(plant), "--duration", "30"]
    args += ["--controller", "nonlinear", "--controller-params", str(tmp / "ctl.yaml")]
    assert main([*args, "--estimator-params", str(est), "--output", str(bag)]) == 0
    window = [(s, m.wrench.force.x) for _, s, m in read_messages(bag, ["/truth/thrust"]) if s > 22e9]
    estimate = {s: m.wrench.force.x for _, s, m in read_messages(bag, ["/thrust/estimate"]) if s > 22e9}
    mean_t = sum(t for _, t in window) / len(window)
    mean_e = sum(estimate[s] for s, _ in window) / len(window)
    assert mean_t == pytest.approx(20.0, rel=0.03)  # thrust_step demands 20 N until 40 s
    assert mean_e == pytest.approx(mean_t, rel=0.03)
