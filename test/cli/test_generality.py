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

import pytest
from bagcheck import thrust_nrmse

from thrust_estimator import config
from thrust_estimator.cli import main
from thrust_estimator.testing.other_plant import (
    OTHER_SHAFT,
    other_estimator_overrides,
    other_plant_overrides,
    other_propeller,
)

SHAFT = OTHER_SHAFT


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, Path]:
    tmp = tmp_path_factory.mktemp("generality")
    plant = config.deep_merge(config.load_default_params("plant_simulator"), other_plant_overrides())
    config.write_params_file(tmp / "plant.yaml", "plant_simulator", plant)
    est = config.deep_merge(config.load_default_params("thrust_estimator"), other_estimator_overrides())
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
    (tmp / "prop.yaml").write_text(yaml.safe_dump(other_propeller()))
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
