"""The plant's inflow dynamics: time-varying wake, disc-inflow lag and turbulence (docs/plant.md).

Each is off by default and leaves the existing scenarios bit-identical; each is checked on the
stepped plant against what it should produce (profile, time constant, std and correlation time).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_helpers import column, params, run

from thrust_estimator.config.scenario import load_plant_params, load_scenario
from thrust_estimator.core.plant import Plant, ScenarioSpec
from thrust_estimator.core.profiles import ConstantProfile, SinusoidProfile, StepsProfile

EXPLICIT_DEFAULTS = {
    "inflow": {
        "wake_variation": 0.0,
        "disc_lag": 0.0,
        "turbulence": {"enabled": False, "std": 0.04, "correlation_time": 0.5},
    }
}


@pytest.mark.parametrize("name", ["open_water_trapezoid", "waves"])
def test_the_defaults_leave_a_shipped_scenario_bit_identical(name: str) -> None:
    sc = load_scenario(name)
    base = load_plant_params()
    implicit = Plant(base, sc, seed=2)
    explicit = Plant(base.with_overrides(EXPLICIT_DEFAULTS), sc, seed=2)
    assert explicit.params.inflow == implicit.params.inflow
    for _ in range(3):
        a = run(implicit, 1.0)
        b = run(explicit, 1.0)
        assert [tuple(s) for s in a[::40]] == [tuple(s) for s in b[::40]]  # exactly, nan aside
    assert a[-1].thrust == b[-1].thrust


def _towed(u: object, **inflow: object) -> Plant:
    sc = ScenarioSpec(name="inflow", duration=300.0, surge_speed=u, shaft_speed=ConstantProfile(40.0))  # type: ignore[arg-type]
    return Plant(params(drive={"mode": "speed"}, inflow=inflow), sc, seed=7)


def test_the_disc_inflow_lag_has_its_time_constant() -> None:
    tau = 0.3
    plant = _towed(StepsProfile((0.0, 1.0), (0.0, 1.0)), wake_forward=0.2, disc_lag=tau)
    samples = run(plant, 3.0)
    t, ua = column(samples, "t"), column(samples, "u_a")
    assert np.all(ua[t < 1.0] == 0.0)  # starts at its quasi-steady value
    after = t > 1.0

    def step_response(tt: np.ndarray) -> np.ndarray:
        return 0.8 * (1.0 - np.exp(-np.maximum(tt - 1.0, 0.0) / tau))

    # the step of U at t = 1 s enters the plant step that ends at 1 s (its second stage): the
    # response lies between the exact one from 1 s and the one from a step (5 ms) earlier
    assert np.all(ua[after] >= step_response(t[after]) - 1e-4)
    assert np.all(ua[after] <= step_response(t[after] + 0.005) + 1e-4)
    # the fitted time constant of the tail: log(1 - u_a / u_ss) falls with slope -1/tau
    tail = (t > 1.2) & (t < 2.2)
    slope = np.polyfit(t[tail], np.log(1.0 - ua[tail] / 0.8), 1)[0]
    assert -1.0 / slope == pytest.approx(tau, rel=1e-2)


def test_turbulence_is_seeded_with_its_std_and_correlation_time() -> None:
    std, corr = 0.05, 0.2
    turb = {"enabled": True, "std": std, "correlation_time": corr}
    rate = 100.0
    samples = run(_towed(ConstantProfile(1.0), turbulence=turb), 200.0, rate)
    x = column(samples, "u_a") - 1.0
    again = column(run(_towed(ConstantProfile(1.0), turbulence=turb), 5.0, rate), "u_a") - 1.0
    assert np.array_equal(x[: again.size], again)  # same seed, same turbulence
    assert np.all(column(samples, "surge_speed_meas") == 1.0)  # the log does not see it
    assert x.std() == pytest.approx(std, rel=0.15)  # ~500 correlation times: ~3 % sampling error
    a = float(np.dot(x[1:], x[:-1]) / np.dot(x[:-1], x[:-1]))  # lag-1 autocorrelation exp(-dt/tau)
    assert -1.0 / (rate * math.log(a)) == pytest.approx(corr, rel=0.15)
    other = Plant(
        params(drive={"mode": "speed"}, inflow={"turbulence": turb}),
        ScenarioSpec(
            name="s", duration=5.0, surge_speed=ConstantProfile(1.0), shaft_speed=ConstantProfile(40.0)
        ),
        seed=8,
    )
    assert not np.array_equal(column(run(other, 1.0, rate), "u_a") - 1.0, x[:100])


def test_wake_variation_follows_its_profile() -> None:
    dw = {"type": "sinusoid", "amplitude": 0.1, "frequency": 1.0 / 15.0}
    samples = run(_towed(ConstantProfile(1.5), wake_forward=0.2, wake_variation=dw), 20.0)
    t, ua = column(samples, "t"), column(samples, "u_a")
    profile = SinusoidProfile(amplitude=0.1, frequency=1.0 / 15.0)
    expected = np.array([(1.0 - (0.2 + profile(float(ti)))) * 1.5 for ti in t])
    assert np.max(np.abs(ua - expected)) < 1e-12
    assert ua.min() == pytest.approx(1.5 * 0.7, rel=1e-4)
    assert ua.max() == pytest.approx(1.5 * 0.9, rel=1e-4)


def test_the_inflow_scenarios_run_their_inflow() -> None:
    dyn = Plant(load_plant_params(), load_scenario("inflow_dynamics"), seed=0)
    s = run(dyn, 4.0)
    gap = column(s, "u_a") - column(s, "surge_speed")  # no wake: the lag and the turbulence
    assert dyn.params.inflow.disc_lag == 0.3
    assert dyn.params.inflow.turbulence.enabled
    assert 0.005 < float(np.std(gap)) < 0.2
    var = Plant(load_plant_params(), load_scenario("wake_varying"), seed=0)
    assert var.params.inflow.wake_varies
    s = run(var, 20.0)
    u, ua = column(s, "surge_speed"), column(s, "u_a")
    fwd = u > 0.5
    w = 1.0 - ua[fwd] / u[fwd]
    assert w.min() == pytest.approx(0.1, abs=0.01)
    assert 0.25 < w.max() <= 0.3 + 1e-9  # the peak at 18.75 s falls in the slow-down
