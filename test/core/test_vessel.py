"""Vessel surge (M14), wake (M5) and the corrected axial-flow model (M15)."""

from __future__ import annotations

import pytest

from thrust_estimator.core.axial_flow import AxialFlowModel
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.vessel import (
    WAKE_MAX,
    AxialFlowParams,
    InflowParams,
    TurbulenceParams,
    VesselParams,
    advance_speed,
    axial_flow_rate,
    axial_flow_steady,
    disc_inflow_rate,
    steady_axial_flow,
    surge_acceleration,
    wake_fraction,
)


def test_wake_by_sign_of_u() -> None:
    inflow = InflowParams(wake_forward=0.2, wake_reverse=0.05)
    assert advance_speed(inflow, 2.0) == pytest.approx(1.6)  # M5
    assert advance_speed(inflow, -2.0) == pytest.approx(-1.9)
    assert advance_speed(inflow, 0.0) == 0.0


def test_wake_variation_is_added_to_the_wake_and_clamped() -> None:
    sine = {"type": "sinusoid", "amplitude": 0.1, "frequency": 0.25}  # period 4 s
    inflow = InflowParams.from_mapping({"wake_forward": 0.2, "wake_reverse": 0.05, "wake_variation": sine})
    assert inflow.wake_varies
    assert wake_fraction(inflow, 1.0, 1.0) == pytest.approx(0.3)  # sin(pi/2) = 1
    assert wake_fraction(inflow, -1.0, 3.0) == 0.0  # 0.05 - 0.1 clamped at 0
    assert advance_speed(inflow, 2.0, 3.0) == pytest.approx(2.0 * (1.0 - 0.1))
    big = InflowParams.from_mapping({"wake_forward": 0.9, "wake_variation": 0.2})
    assert wake_fraction(big, 1.0, 0.0) == WAKE_MAX
    plain = InflowParams(wake_forward=0.9)
    assert not plain.wake_varies
    assert wake_fraction(plain, 1.0, 7.0) == 0.9  # no variation: the M5 wake as given, no clamp


def test_wake_variation_refuses_what_is_not_a_profile() -> None:
    with pytest.raises(ParameterError) as err:
        InflowParams.from_mapping({"wake_variation": {"type": "sinusoid", "amplitude": 0.1}})
    assert err.value.name == "inflow.wake_variation.frequency"
    with pytest.raises(ParameterError) as err:
        InflowParams.from_mapping({"wake_variation": "big"})
    assert err.value.name == "inflow.wake_variation"


def test_disc_inflow_lag_and_turbulence_parameters() -> None:
    inflow = InflowParams(disc_lag=0.25)
    rate, jac = disc_inflow_rate(inflow, 0.5, 1.5)
    assert rate == pytest.approx((1.5 - 0.5) / 0.25)
    assert jac == pytest.approx(-4.0)
    with pytest.raises(ParameterError) as err:
        InflowParams.from_mapping({"disc_lag": -0.1})
    assert err.value.name == "inflow.disc_lag"
    with pytest.raises(ParameterError) as err:
        InflowParams.from_mapping({"turbulence": {"correlation_time": 0.0}})
    assert err.value.name == "inflow.turbulence.correlation_time"
    assert TurbulenceParams() == TurbulenceParams(enabled=False, std=0.04, correlation_time=0.5)


def test_surge_steady_state_balances_thrust() -> None:
    v = VesselParams(mode="free_running", linear_damping=-20.0, quadratic_damping=-30.0, thrust_deduction=0.1)
    u = 1.5
    thrust = (20.0 * u + 30.0 * u * u) / 0.9  # (1 - t) T = -X_u U - X_|u|u |U| U
    acc, jac = surge_acceleration(v, u, thrust)
    assert acc == pytest.approx(0.0, abs=1e-12)
    assert jac < 0.0  # damping
    acc_more, _ = surge_acceleration(v, u, thrust + 21.0)
    assert acc_more == pytest.approx(0.9 * 21.0 / v.total_mass)


def test_axial_flow_settles_at_ambient_inflow_without_thrust() -> None:
    """The correction of M15: with T = 0 the water in the disc moves at u_a (d_f0 acts on u_p - u_a)."""
    af = AxialFlowParams(enabled=True, mass=6.0, linear_damping=12.0, quadratic_damping=98.2)
    for u_a in (-1.0, 0.0, 0.7):
        rate, _ = axial_flow_rate(af, u_a, u_a, 0.0)
        assert rate == 0.0
        assert axial_flow_steady(af, u_a, 0.0, u_a) == pytest.approx(u_a)


def test_axial_flow_steady_solution_solves_m15() -> None:
    af = AxialFlowParams(enabled=True)
    for u_a, thrust in ((0.0, 150.0), (1.0, 80.0), (-0.5, -60.0), (0.8, -20.0)):
        u = axial_flow_steady(af, u_a, thrust, u_a)
        rate, _ = axial_flow_rate(af, u, u_a, thrust)
        assert rate == pytest.approx(0.0, abs=1e-9)
    # momentum theory at the bollard: T = 2 rho A_p u_p^2
    u0 = axial_flow_steady(AxialFlowParams(enabled=True, linear_damping=0.0), 0.0, 98.2, 0.0)
    assert u0 == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("factory", "name"),
    [
        (lambda: VesselParams(mode="sailing"), "mode"),
        (lambda: VesselParams(mass=0.0), "mass"),
        (lambda: VesselParams(linear_damping=5.0), "linear_damping"),
        (lambda: VesselParams(thrust_deduction=1.0), "thrust_deduction"),
        (lambda: InflowParams(wake_forward=-0.1), "wake_forward"),
        (lambda: InflowParams(propeller_depth=0.0), "propeller_depth"),
        (lambda: AxialFlowParams(mass=-1.0), "mass"),
    ],
)
def test_bad_values_are_refused(factory: object, name: str) -> None:
    with pytest.raises(ParameterError) as info:
        factory()  # type: ignore[operator]
    assert info.value.name == name


def test_from_mapping_names_dotted_keys() -> None:
    with pytest.raises(ParameterError) as info:
        InflowParams.from_mapping({"axial_flow": {"mass": -3.0}})
    assert info.value.name == "inflow.axial_flow.mass"
    with pytest.raises(ParameterError) as info:
        VesselParams.from_mapping({"weight": 3.0})
    assert info.value.name == "vessel.weight"
    assert VesselParams.from_mapping({"mass": 50.0}).mass == 50.0


def test_steady_m15_has_one_home_for_the_plant_and_the_observer() -> None:
    """The plant's corrected M15 is the observer model's with linear_term 'induced' (lam = 1)."""
    plant = AxialFlowParams(enabled=True, mass=6.0, linear_damping=12.0, quadratic_damping=98.2)
    observer = AxialFlowModel(6.0, 12.0, 98.2, "induced")
    assert plant.lam == observer.lam == 1.0
    for u_a in (-2.0, -0.5, 0.0, 0.4, 1.5):
        for thrust in (-80.0, -5.0, 0.0, 3.0, 60.0):
            for guess in (-3.0, 0.0, 2.5):
                u = axial_flow_steady(plant, u_a, thrust, guess)
                assert u == steady_axial_flow(observer, u_a, thrust, guess)
                rate, _ = axial_flow_rate(plant, u, u_a, thrust)
                assert rate == pytest.approx(0.0, abs=1e-9)  # it solves M15
