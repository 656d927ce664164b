"""The plant's right-hand side: each equation it inlines for speed, held against its reference function.

Class form checked against procedure form (the filterpy habit): the closure of
:func:`~thrust_estimator.core.plant.rhs.build_rhs` against core.shaft.Friction.torque (M12),
FourQuadrantPropeller.thrust_torque (M6-M9), core.vessel (M5, M14, M15), core.losses.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from plant_helpers import params

from thrust_estimator.core.four_quadrant import advance_angle
from thrust_estimator.core.losses import unsteady_weight
from thrust_estimator.core.plant import Plant, ScenarioSpec
from thrust_estimator.core.plant.rhs import LoadFluctuation, RhsOutput, build_rhs, propeller_series
from thrust_estimator.core.profiles import ConstantProfile, PiecewiseLinearProfile
from thrust_estimator.core.vessel import (
    advance_speed,
    axial_flow_rate,
    axial_flow_steady,
    disc_inflow_rate,
    surge_acceleration,
)

OMEGAS = [*np.linspace(-120.0, 120.0, 25).tolist(), -3e-3, -1e-3, -1e-4, 0.0, 1e-4, 1e-3, 3e-3]
SPEEDS = np.linspace(-3.0, 3.0, 13).tolist()
RAMP = PiecewiseLinearProfile(times=(0.0, 6.0), values=(-3.0, 3.0))  # U(t) = t - 3 on [0, 6]
TIMES = np.linspace(0.0, 6.0, 13).tolist()


def _rhs(overrides: dict[str, Any], free_running: bool = False, surge: Any = RAMP) -> Any:
    p = params(**overrides)
    sc = ScenarioSpec(
        name="grid",
        duration=10.0,
        surge_speed=None if free_running else surge,
        free_running=free_running,
        motor_torque=ConstantProfile(0.0),
    )
    return p, build_rhs(p, sc, free_running, LoadFluctuation())


def test_rhs_output_names_twenty_three_slots_that_the_plant_reads_by_name() -> None:
    _, rhs = _rhs({})
    out = rhs(1.0, 10.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5)
    assert isinstance(out, RhsOutput)
    assert len(out) == 23
    assert out.motor_torque == out.torque_command == 0.5
    assert math.isnan(out.shaft_speed_reference)  # torque mode


def test_friction_is_m12_of_the_shaft_with_its_drift() -> None:
    p, rhs = _rhs({"losses": {"friction_drift": {"enabled": True, "time_constant": 2.0}}})
    fr, drift = p.shaft.friction, p.losses.friction_drift
    for t in (0.0, 1.0, 5.0):
        for w in OMEGAS:
            got = rhs(t, w, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0).friction_torque
            assert got == pytest.approx(drift.scale(t) * fr.torque(w), rel=1e-12, abs=1e-15)


def test_compiled_series_is_the_four_quadrant_propeller() -> None:
    p = params()
    series = propeller_series(p)
    for u in SPEEDS:
        for w in OMEGAS:
            t_ref, q_ref = p.propeller.thrust_torque(u, w)
            t, q = series(u, w)
            assert t == pytest.approx(t_ref, rel=1e-9, abs=1e-12)
            assert q == pytest.approx(q_ref, rel=1e-9, abs=1e-12)


def test_advance_speed_is_m5_times_the_wake_screen() -> None:
    overrides = {
        "inflow": {"wake_forward": 0.2, "wake_reverse": 0.1},
        "losses": {"wake_screen": {"enabled": True, "wake_forward": 0.3, "wake_reverse": 0.05}},
    }
    p, rhs = _rhs(overrides)
    for t in TIMES:
        out = rhs(t, 30.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
        u = RAMP(t)
        assert out.surge_speed == u
        expected = advance_speed(p.inflow, u) * p.losses.wake_screen.factor(u)
        assert out.u_map == pytest.approx(expected, rel=1e-12, abs=1e-15)
        t_ref, q_ref = p.propeller.thrust_torque(expected, 30.0)
        assert (out.thrust, out.torque) == (pytest.approx(t_ref, rel=1e-9), pytest.approx(q_ref, rel=1e-9))


def test_time_varying_wake_is_the_reference_wake_fraction() -> None:
    """The inlined w(t) = clamp(w + dw(t)) against vessel.advance_speed(inflow, U, t)."""
    overrides = {
        "inflow": {
            "wake_forward": 0.2,
            "wake_reverse": 0.05,
            "wake_variation": {"type": "sinusoid", "amplitude": 0.15, "frequency": 0.3},
        },
        "losses": {"wake_screen": {"enabled": True, "wake_forward": 0.3, "wake_reverse": 0.05}},
    }
    p, rhs = _rhs(overrides)
    for t in np.linspace(0.0, 6.0, 61).tolist():
        out = rhs(t, 30.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
        u = RAMP(t)
        expected = advance_speed(p.inflow, u, t) * p.losses.wake_screen.factor(u)
        assert out.u_target == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert out.u_map == out.u_target  # no lag, no turbulence
        assert (out.d_disc, out.j_disc) == (0.0, 0.0)


def test_disc_lag_is_the_reference_rate_and_turbulence_is_added() -> None:
    """With inflow.disc_lag the map sees the state u_d (+ the held turbulence), u_d lags u_target."""
    p = params(inflow={"wake_forward": 0.1, "disc_lag": 0.3, "turbulence": {"enabled": True}})
    sc = ScenarioSpec(name="lag", duration=10.0, surge_speed=RAMP, motor_torque=ConstantProfile(0.0))
    load = LoadFluctuation()
    rhs = build_rhs(p, sc, False, load)
    for t in TIMES:
        for u_d in (-1.0, 0.0, 0.4, 2.0):
            for turb in (0.0, -0.03, 0.05):
                load.turbulence = turb
                out = rhs(t, 30.0, 0.0, 0.0, 0.0, 0.0, 1.0, u_d, 0.0)
                target = advance_speed(p.inflow, RAMP(t), t)
                assert out.u_target == pytest.approx(target, rel=1e-12, abs=1e-15)
                rate, jac = disc_inflow_rate(p.inflow, u_d, target)
                assert (out.d_disc, out.j_disc) == (pytest.approx(rate, rel=1e-12), jac)
                assert out.u_map == u_d + turb
                t_ref, _ = p.propeller.thrust_torque(u_d + turb, 30.0)
                assert out.thrust == pytest.approx(t_ref, rel=1e-9)


def test_free_running_surge_is_m14() -> None:
    p, rhs = _rhs({"vessel": {"mode": "free_running"}}, free_running=True)
    for u in SPEEDS:
        for w in (-60.0, 0.0, 45.0):
            out = rhs(0.0, w, 0.0, 0.0, u, 0.0, 1.0, 0.0, 0.0)
            acc, jac = surge_acceleration(p.vessel, u, out.thrust)
            assert out.d_surge == pytest.approx(acc, rel=1e-12, abs=1e-14)
            assert out.j_surge == pytest.approx(jac, rel=1e-12, abs=1e-14)


def test_axial_flow_is_the_corrected_m15_and_its_steady_solution() -> None:
    p, rhs = _rhs({"inflow": {"axial_flow": {"enabled": True}}})
    af = p.inflow.axial_flow
    series = propeller_series(p)
    for t in TIMES:
        ua = RAMP(t)
        for w in (-60.0, -5.0, 0.0, 5.0, 60.0):
            for u_p in (ua - 0.5, ua, ua + 0.7):
                out = rhs(t, w, 0.0, 0.0, 0.0, u_p, 1.0, 0.0, 0.0)
                u_ss = axial_flow_steady(af, ua, series(ua, w)[0], u_p)
                assert out.u_map == pytest.approx(ua + (u_p - u_ss), rel=1e-12, abs=1e-12)
                rate, jac = axial_flow_rate(af, u_p, ua, out.thrust)
                assert (out.d_axial, out.j_axial) == (pytest.approx(rate), pytest.approx(jac))


def test_ventilation_is_the_two_speed_lag_and_the_torque_factor() -> None:
    p, rhs = _rhs({"losses": {"ventilation": {"enabled": True}}, "inflow": {"propeller_depth": 0.1}})
    vent = p.losses.ventilation
    ratio = 0.1 / 0.125
    for factor in (0.2, 0.5, 0.8, 1.0):
        out = rhs(3.5, 40.0, 0.0, 0.0, 0.0, 0.0, factor, 0.0, 0.0)  # U = 0.5 m/s
        assert out.submergence_ratio == pytest.approx(ratio)
        assert (out.d_vent, out.j_vent) == vent.rate(factor, ratio)
        t_ow, q_ow = p.propeller.thrust_torque(0.5, 40.0)
        assert out.thrust == pytest.approx(factor * t_ow, rel=1e-9)
        assert out.torque == pytest.approx(vent.torque_factor(factor) * q_ow, rel=1e-9)


def test_unsteady_weight_is_minus_sin_two_beta_of_m6() -> None:
    d = 0.25
    for u in SPEEDS:
        for w in OMEGAS:
            beta = advance_angle(u, w, d)
            expected = max(0.0, -math.sin(2.0 * beta)) if (u or w) else 0.0
            assert unsteady_weight(u, 0.35 * d * w) == pytest.approx(expected, abs=1e-12)


def test_speed_loop_starts_in_equilibrium_with_the_load() -> None:
    """The drive's PI (inlined in the rhs) holds omega_ref with no error from t = 0."""
    sc = ScenarioSpec(
        name="s", duration=1.0, surge_speed=ConstantProfile(0.5), shaft_speed=ConstantProfile(40.0)
    )
    plant = Plant(params(drive={"mode": "speed"}), sc)
    p = plant.params
    load = plant.sample.torque + plant.sample.friction_torque
    assert plant.sample.torque_command == pytest.approx(load, rel=1e-12)
    assert plant.sample.omega == 40.0
    assert p.drive.speed_loop_drive.ki == p.drive.speed_loop.ki
