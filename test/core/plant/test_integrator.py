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
from thrust_estimator.core.plant.integrator import implicit_euler_step, rosenbrock_shaft_step, rosenbrock_step
from thrust_estimator.core.plant.rhs import LoadFluctuation, build_rhs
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


def test_the_shaft_only_rosenbrock_step_is_the_full_step_with_the_other_states_frozen() -> None:
    """rosenbrock_shaft_step (the fast path) against rosenbrock_step on the same shaft-only rhs."""
    sc = ScenarioSpec(
        name="shaft", duration=1.0, surge_speed=ConstantProfile(0.8), shaft_speed=ConstantProfile(45.0)
    )
    p = params(drive={"mode": "speed"})
    rhs = build_rhs(p, sc, False, LoadFluctuation())
    for w in (-60.0, -2.0, 0.5, 30.0, 80.0):
        for integ in (0.0, 1.5):
            y = (w, integ, 0.0, 0.0, 0.0, 1.0, 0.0)
            for h in (1e-3, 5e-3):
                full = rosenbrock_step(rhs, 0.3, h, y, None, None)
                fast = rosenbrock_shaft_step(rhs, 0.3, h, y, None, rhs(0.3, *y, None))
                assert fast == pytest.approx(full, rel=1e-12, abs=1e-12)
                assert fast[2:] == y[2:]


def test_implicit_euler_step_solves_its_equation() -> None:
    """y+ = y + h f(t + h, y+) to the Newton tolerance, also across the Coulomb switch."""
    sc = ScenarioSpec(
        name="ie", duration=1.0, surge_speed=ConstantProfile(0.0), motor_torque=ConstantProfile(0.3)
    )
    p = params()
    rhs = build_rhs(p, sc, False, LoadFluctuation())
    for w in (-0.01, -1e-4, 0.0, 2e-4, 0.05):
        y = (w, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)
        h = 1e-3 / 16
        y1 = implicit_euler_step(rhs, 0.0, h, y, None)
        f = rhs(h, *y1, None)
        assert y1[0] == pytest.approx(w + h * f.d_omega, abs=1e-9)
