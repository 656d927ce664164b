"""The plant: physics of the truth it produces, its randomness and its API."""

from __future__ import annotations

import math

import numpy as np
import pytest
from plant_helpers import (
    column,
    four_quadrant_scenario,
    params,
    run,
    speed_plant,
)

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.plant import Plant, ScenarioSpec
from thrust_estimator.core.profiles import (
    ConstantProfile,
    PiecewiseLinearProfile,
    StepsProfile,
)
from thrust_estimator.core.validation import deep_merge

# ------------------------------------------------------------------ physics


def test_steady_state_motor_torque_is_propeller_plus_friction() -> None:
    plant = speed_plant(40.0, 0.5)
    s = run(plant, 3.0)[-1]
    assert s.omega == pytest.approx(40.0, abs=1e-6)  # the drive's PI holds the speed
    assert s.motor_torque == pytest.approx(s.torque + s.friction_torque, abs=1e-6)  # M11 at rest
    assert s.motor_torque_meas == s.motor_torque  # no noise: measured = delivered
    assert s.u_a == pytest.approx(0.5)
    assert s.quadrant == 1


@pytest.mark.parametrize("mode", ["speed", "torque"])
def test_truth_lies_on_the_configured_four_quadrant_curves(mode: str) -> None:
    p = params(drive={"mode": mode})
    samples = run(Plant(p, four_quadrant_scenario(mode)), 8.0)
    w, ua = column(samples, "omega"), column(samples, "u_a")
    thrust, torque = column(samples, "thrust"), column(samples, "torque")
    keep = np.abs(w) > 5.0
    assert set(column(samples, "quadrant")[keep]) == {1, 2, 3, 4}
    d, rho = p.propeller.diameter, p.propeller.water_density
    w, ua, thrust, torque = w[keep], ua[keep], thrust[keep], torque[keep]
    j = 2.0 * math.pi * ua / (w * d)  # M1
    kt = thrust * 4.0 * math.pi**2 / (rho * np.abs(w) * w * d**4)  # M2
    kq = torque * 4.0 * math.pi**2 / (rho * np.abs(w) * w * d**5)  # M3
    for reverse in (False, True):
        sel = (w < 0.0) == reverse
        kt_ref, kq_ref = p.propeller.kt_kq(j[sel], reverse)  # M10
        assert np.max(np.abs(kt[sel] - kt_ref)) < 1e-3
        assert np.max(np.abs(kq[sel] - kq_ref)) < 1e-3


def test_wake_screen_scales_inflow_forward_only() -> None:
    screen = {"losses": {"wake_screen": {"enabled": True, "wake_forward": 0.3, "wake_reverse": 0.0}}}
    for u in (0.8, -0.8):
        clean = run(speed_plant(40.0, u), 2.0)[-1]
        screened = run(speed_plant(40.0, u, **screen), 2.0)[-1]
        assert screened.omega == pytest.approx(clean.omega, abs=1e-6)
        if u > 0.0:
            assert screened.u_a == pytest.approx(0.7 * clean.u_a)
            assert screened.thrust > clean.thrust + 5.0  # lower J, more thrust at the same omega
            assert screened.motor_torque > clean.motor_torque
        else:
            assert screened.u_a == clean.u_a
            assert screened.thrust == pytest.approx(clean.thrust, rel=1e-9)


def test_ventilation_drops_thrust_more_than_torque_and_recovers_slowly() -> None:
    """Propeller moved up through the surface and back (h/R 3.2 -> 0.8 -> 3.2) at constant omega."""
    motion = {
        "inflow": {"propeller_depth": 0.25},
        "losses": {
            "waves": {"enabled": True, "amplitude": 0.0, "motion_amplitude": 0.15, "motion_frequency": 0.1}
        },
    }
    vent = deep_merge(motion, {"losses": {"ventilation": {"enabled": True}}})
    sc = ScenarioSpec(
        name="v", duration=10.0, surge_speed=ConstantProfile(0.0), shaft_speed=ConstantProfile(38.0)
    )
    dry = run(Plant(params(drive={"mode": "speed"}, **motion), sc), 10.0)
    wet = run(Plant(params(drive={"mode": "speed"}, **vent), sc), 10.0)
    ratio_t = column(wet, "thrust") / column(dry, "thrust")
    ratio_q = column(wet, "torque") / column(dry, "torque")
    assert ratio_t.min() < 0.5  # a sharp drop, most of the thrust
    assert np.all(ratio_q >= ratio_t - 1e-12)  # torque drops less
    assert ratio_q.min() > ratio_t.min() + 0.02
    # hysteresis: at the same submergence, the thrust is lower on the way back down (recovering)
    h = column(wet, "submergence_ratio")
    t = column(wet, "t")
    going_up = (t < 2.5) | (t > 7.5)  # propeller rising towards the surface (h/R falling)
    i_down = np.argmin(np.where(going_up & (t < 2.5), np.abs(h - 1.2), np.inf))
    i_back = np.argmin(np.where(~going_up, np.abs(h - 1.2), np.inf))
    assert abs(h[i_down] - h[i_back]) < 0.02
    assert ratio_t[i_back] < ratio_t[i_down] - 0.05


def test_axial_flow_keeps_open_water_in_steady_state_and_lags_in_transients() -> None:
    af = {"inflow": {"axial_flow": {"enabled": True}}}
    steady_af = run(speed_plant(40.0, 0.6, **af), 4.0)[-1]
    steady = run(speed_plant(40.0, 0.6), 4.0)[-1]
    assert steady_af.u_a == pytest.approx(0.6, abs=1e-4)  # the map sees u_a in steady state
    assert steady_af.thrust == pytest.approx(steady.thrust, rel=1e-4)
    assert steady_af.axial_flow_speed > 0.6 + 0.1  # the induced velocity is there
    # a step in shaft speed: the water in the disc lags, the map sees a lower inflow at first
    ref = StepsProfile((0.0, 1.0), (20.0, 50.0))
    sc = ScenarioSpec(name="s", duration=3.0, surge_speed=ConstantProfile(0.6), shaft_speed=ref)
    samples = run(Plant(params(drive={"mode": "speed"}, **af), sc), 3.0)
    ua = column(samples, "u_a")
    assert ua.min() < 0.6 - 0.05
    assert ua[-1] == pytest.approx(0.6, abs=1e-3)


def test_free_running_vessel_with_thrust_setpoint_and_commands() -> None:
    sc = ScenarioSpec(
        name="free",
        duration=20.0,
        free_running=True,
        thrust_setpoint=StepsProfile((0.0, 5.0), (20.0, 60.0)),
    )
    plant = Plant(params(vessel={"mode": "free_running"}), sc)
    assert plant.sample.t == 0.0
    assert plant.sample.thrust_setpoint == 20.0
    samples = [plant.step(0.01, torque_command=3.0) for _ in range(1000)]
    u = column(samples, "surge_speed")
    assert u[-1] > 0.5
    assert np.all(np.diff(u[10:]) > -1e-9)  # accelerating from rest
    assert samples[-1].thrust_setpoint == 60.0
    assert samples[-1].motor_torque == 3.0
    assert math.isnan(samples[-1].shaft_speed_reference)


def test_torque_lag_and_limit() -> None:
    sc = ScenarioSpec(name="lag", duration=1.0, surge_speed=ConstantProfile(0.0))
    plant = Plant(params(drive={"mode": "torque", "max_torque": 10.0, "torque_time_constant": 0.05}), sc)
    assert plant.step(0.1, torque_command=0.0).motor_torque == 0.0
    s1 = plant.step(0.05, torque_command=50.0)  # held over the step
    assert s1.torque_command == 10.0  # clipped demand
    assert s1.motor_torque == pytest.approx(10.0 * (1.0 - math.exp(-1.0)), rel=1e-3)  # first-order lag
    s = [plant.step(0.01, torque_command=50.0) for _ in range(50)][-1]
    assert s.motor_torque == pytest.approx(10.0, rel=1e-3)


def test_friction_drift_scales_friction() -> None:
    drift = {"losses": {"friction_drift": {"enabled": True, "final_scale": 0.5, "time_constant": 1.0}}}
    s0 = run(speed_plant(30.0, 0.0), 4.0)[-1]
    s1 = run(speed_plant(30.0, 0.0, **drift), 4.0)[-1]
    assert s1.friction_torque == pytest.approx(
        s0.friction_torque * (1.0 - 0.5 * (1.0 - math.exp(-4.0))), rel=1e-4
    )


def test_no_nan_through_zero_shaft_speed_and_zero_inflow() -> None:
    sc = ScenarioSpec(
        name="zero",
        duration=4.0,
        surge_speed=PiecewiseLinearProfile((0.0, 1.0, 3.0), (0.0, 0.0, 0.5)),
        motor_torque=PiecewiseLinearProfile((0.0, 0.5, 2.0, 4.0), (0.0, 0.0, -3.0, 3.0)),
    )
    plant = Plant(params(), sc)
    first = plant.sample
    assert first.thrust == 0.0
    assert first.torque == 0.0
    assert first.quadrant == 1
    samples = run(plant, 4.0, rate=1000.0)
    for name in ("omega", "thrust", "torque", "u_a", "motor_torque", "friction_torque"):
        assert np.all(np.isfinite(column(samples, name))), name
    w = column(samples, "omega")
    assert w.min() < -1.0
    assert w.max() > 1.0  # crossed zero both ways
    assert np.max(np.abs(w[:500])) < 1e-9  # at rest with no torque: stays at rest


# ------------------------------------------------------------- randomness


def disturbed_plant(seed: int) -> Plant:
    overrides = {
        "drive": {"mode": "speed"},
        "noise": {"enabled": True},
        "losses": {"unsteady_load": {"enabled": True}},
    }
    sc = ScenarioSpec(
        name="q2", duration=3.0, surge_speed=ConstantProfile(1.0), shaft_speed=ConstantProfile(-40.0)
    )
    return Plant(params(**overrides), sc, seed=seed)


def test_noise_and_unsteady_loads_reproducible_from_the_seed() -> None:
    a = run(disturbed_plant(3), 2.0)
    b = run(disturbed_plant(3), 2.0)
    c = run(disturbed_plant(4), 2.0)
    for name in ("omega_meas", "motor_torque_meas", "surge_speed_meas", "thrust"):
        assert np.array_equal(column(a, name), column(b, name)), name
        assert not np.allclose(column(a, name), column(c, name)), name
    thrust = column(a, "thrust")
    assert thrust.std() > 0.02 * abs(thrust.mean())  # the ring-vortex fluctuation is there (Q2)
    noise = column(a, "omega_meas") - column(a, "omega")
    assert 0.07 < noise.std() < 0.13  # omega_std = 0.1 rad/s


# ---------------------------------------------------------------------- API


def test_api_errors() -> None:
    plant = speed_plant(30.0, 0.0)
    with pytest.raises(InputError):
        plant.step(0.0)
    with pytest.raises(InputError):
        plant.step(0.01, torque_command=1.0)  # speed mode
    sc = ScenarioSpec(name="no_ref", duration=1.0, surge_speed=ConstantProfile(0.0))
    with pytest.raises(ParameterError, match="shaft_speed"):
        Plant(params(drive={"mode": "speed"}), sc)
    plant.step(0.01)
    assert plant.t == pytest.approx(0.01)
    for _ in range(999):
        plant.step(0.01)
    assert plant.t == 10.0  # k dt, not a sum of 1000 rounded steps


def test_scenario_overrides_are_applied_by_the_plant() -> None:
    sc = ScenarioSpec(
        name="o",
        duration=1.0,
        surge_speed=ConstantProfile(0.0),
        shaft_speed=ConstantProfile(20.0),
        plant_overrides={"drive": {"mode": "speed"}, "inflow": {"propeller_depth": 0.25}},
    )
    plant = Plant(params(), sc)
    assert plant.params.drive.mode == "speed"
    assert plant.sample.submergence_ratio == pytest.approx(2.0)
