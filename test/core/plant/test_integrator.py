"""The plant's integrators: substep convergence and the stiff Coulomb friction (M12)."""

from __future__ import annotations

import numpy as np
import pytest
from plant_helpers import (
    column,
    four_quadrant_scenario,
    params,
    run,
)

from thrust_estimator.core.plant import Plant, ScenarioSpec
from thrust_estimator.core.profiles import (
    ConstantProfile,
)

# ----------------------------------------------------------------- numerics


@pytest.mark.parametrize("mode", ["speed", "torque"])
@pytest.mark.parametrize(("rate", "substep"), [(50.0, 5e-3), (1000.0, 1e-3)])
def test_halving_the_substep_changes_the_trajectory_by_less_than_0p1_percent(
    mode: str, rate: float, substep: float
) -> None:
    def trajectory(max_substep: float) -> np.ndarray:
        plant = Plant(params(drive={"mode": mode}, max_substep=max_substep), four_quadrant_scenario(mode))
        samples = run(plant, 8.0, rate)
        return np.column_stack([column(samples, "omega"), column(samples, "thrust")])

    coarse, fine = trajectory(substep), trajectory(substep / 2.0)
    assert np.min(np.abs(coarse[:, 0])) < 1.0  # the run passes through omega = 0
    rel = np.max(np.abs(coarse - fine), axis=0) / np.max(np.abs(fine), axis=0)
    assert np.all(rel < 1e-3), rel


def test_stiff_coulomb_friction_is_stable_at_a_long_substep() -> None:
    """Below the Coulomb torque the shaft sticks; the integrator finds that equilibrium at any substep."""
    sc = ScenarioSpec(
        name="stiff", duration=2.0, surge_speed=ConstantProfile(0.0), motor_torque=ConstantProfile(0.2)
    )
    p = params(max_substep=0.02)  # friction pole ~ -4e4 1/s, h = 20 ms
    samples = run(Plant(p, sc), 2.0, rate=50.0)
    w = column(samples, "omega")
    assert np.all(np.isfinite(w))
    assert np.max(np.abs(w)) < 2e-3  # stuck: omega of the order of eps
    assert p.shaft.friction.torque(float(w[-1])) == pytest.approx(0.2, abs=1e-6)  # exactly at Q_f = Q_m
