"""Tests of the axial-flow observer (000 Theorem 1) against an exact copy of M14-M16 written here."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rov_model import ROV_MODEL

from thrust_estimator.core.axial_flow import (
    AxialFlowModel,
    AxialFlowObserver,
    AxialFlowObserverParams,
    PropellerModel,
    steady_axial_flow,
)
from thrust_estimator.core.errors import InputError, ParameterError

BASE: dict[str, Any] = copy.deepcopy(ROV_MODEL)


def params(**changes: Any) -> AxialFlowObserverParams:
    data = copy.deepcopy(BASE)
    for dotted, value in changes.items():
        section, key = dotted.split("__")
        data[section][key] = value
    return AxialFlowObserverParams.from_mapping(data)


class TruePlant:
    """M14-M16 written out independently of the module under test (RK4, fine steps)."""

    def __init__(self, p: AxialFlowObserverParams, u0: float, up0: float) -> None:
        self.p = p
        self.x = np.array([u0, up0])

    def rhs(self, x: np.ndarray, n: float) -> np.ndarray:
        veh, af, pr = self.p.vehicle, self.p.axial_flow, self.p.propeller
        u, up = float(x[0]), float(x[1])
        ua = (1.0 - veh.wake_fraction) * u
        if pr.inflow == "axial_flow":
            v = up
        else:
            t_ow = pr.t_nn * abs(n) * n - pr.t_nu * abs(n) * ua
            v = ua + up - steady_axial_flow(af, ua, t_ow, up)
        thrust = pr.t_nn * abs(n) * n - pr.t_nu * abs(n) * v
        lam = 1.0 if af.linear_term == "induced" else 0.0
        du = (
            veh.linear_damping * u + veh.quadratic_damping * abs(u) * u + (1 - veh.thrust_deduction) * thrust
        ) / (veh.mass - veh.added_mass)
        dup = (
            thrust - af.linear_damping * (up - lam * ua) - af.quadratic_damping * abs(up) * (up - ua)
        ) / af.mass
        return np.array([du, dup])

    def step(self, dt: float, n: float, sub: int = 4) -> None:
        h = dt / sub
        for _ in range(sub):
            k1 = self.rhs(self.x, n)
            k2 = self.rhs(self.x + 0.5 * h * k1, n)
            k3 = self.rhs(self.x + 0.5 * h * k2, n)
            k4 = self.rhs(self.x + h * k3, n)
            self.x = self.x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def shaft_speed(t: float) -> float:
    """A shaft-speed profile [rev/s] that keeps A1 (n > 0) and excites the dynamics."""
    return 6.0 + 2.0 * math.sin(0.3 * t) + (1.5 if t > 10.0 else 0.0)


def run(
    p: AxialFlowObserverParams,
    *,
    duration: float,
    dt: float = 0.01,
    noise_u: float = 0.0,
    noise_n: float = 0.0,
    seed: int = 0,
) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    plant = TruePlant(p, 0.6, 0.9)
    obs = AxialFlowObserver(p, surge_speed=0.0, u_p=-0.5)  # wrong initial conditions
    steps = round(duration / dt)
    rec = {k: np.zeros(steps) for k in ("t", "u", "up", "u_hat", "up_hat", "u_meas")}
    for k in range(steps):
        t = k * dt
        n = shaft_speed(t)
        plant.step(dt, n)
        u_meas = float(plant.x[0]) + noise_u * rng.standard_normal()
        n_meas = n + noise_n * rng.standard_normal()
        est = obs.update(dt, u_meas, n_meas)
        rec["t"][k] = t + dt
        rec["u"][k], rec["up"][k] = plant.x
        rec["u_hat"][k], rec["up_hat"][k] = est.u_hat, est.u_p_hat
        rec["u_meas"][k] = u_meas
    return rec


@pytest.mark.parametrize("inflow", ["quasi_steady", "axial_flow"])
@pytest.mark.parametrize("linear_term", ["induced", "absolute"])
def test_converges_from_wrong_initial_conditions(inflow: str, linear_term: str) -> None:
    p = params(propeller__inflow=inflow, axial_flow__linear_term=linear_term)
    rec = run(p, duration=30.0)
    e_u = np.abs(rec["u"] - rec["u_hat"])
    e_up = np.abs(rec["up"] - rec["up_hat"])
    assert e_up[0] > 0.5  # it really started wrong
    late = rec["t"] > 25.0
    assert e_u[late].max() < 2e-3
    assert e_up[late].max() < 5e-3


def test_lyapunov_function_decays() -> None:
    p = params()
    rec = run(p, duration=20.0)
    big_m = p.vehicle.total_mass
    v = (
        0.5 * p.lyapunov_weight * big_m * (rec["u"] - rec["u_hat"]) ** 2
        + 0.5 * p.axial_flow.mass * (rec["up"] - rec["up_hat"]) ** 2
    )
    # sampled once a second: strictly decreasing, and by orders of magnitude overall
    per_second = v[99::100]
    assert np.all(np.diff(per_second[:12]) < 0.0)
    assert per_second[15] < 1e-4 * per_second[0]


def test_with_measurement_noise_of_the_case_study() -> None:
    # 000 case study: 0.1 m/s on U, 0.1 rps on n (seeded)
    p = params()
    rec = run(p, duration=40.0, noise_u=0.1, noise_n=0.1, seed=7)
    late = rec["t"] > 20.0
    e_up = rec["up"][late] - rec["up_hat"][late]
    e_u = rec["u"][late] - rec["u_hat"][late]
    assert abs(e_up.mean()) < 0.02
    assert np.sqrt(np.mean(e_up**2)) < 0.03
    # U_hat filters the measurement: its error is well below the 0.1 m/s noise
    assert np.sqrt(np.mean(e_u**2)) < 0.2 * np.std(rec["u_meas"][late] - rec["u"][late])


def test_a1_projection_keeps_sign_of_n() -> None:
    p = params()
    obs = AxialFlowObserver(p, surge_speed=1.0, u_p=-2.0)
    est = obs.update(0.01, 1.0, 5.0)
    assert est.u_p_hat >= 0.0
    est = obs.update(0.01, -1.0, -5.0)
    assert est.u_p_hat <= 0.0
    off = params(observer__a1_projection=False)
    obs = AxialFlowObserver(off, surge_speed=1.0, u_p=-2.0)
    assert obs.update(0.01, 1.0, 5.0).u_p_hat < 0.0


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"observer__k2": 0.0}, "observer.k2"),
        ({"observer__k2": -5.0}, "observer.k2"),
        ({"observer__k1": 0.0, "vehicle__linear_damping": 0.0}, "observer.k1"),
        ({"observer__k1": -30.0}, "observer.k1"),
        ({"vehicle__mass": -1.0}, "vehicle.mass"),
        ({"vehicle__added_mass": 5.0}, "vehicle.added_mass"),
        ({"vehicle__wake_fraction": 1.0}, "vehicle.wake_fraction"),
        ({"axial_flow__mass": 0.0}, "axial_flow.mass"),
        ({"axial_flow__linear_term": "other"}, "axial_flow.linear_term"),
        ({"propeller__alpha2": 0.5}, "propeller.t_nu"),
        ({"propeller__inflow": "u_a"}, "propeller.inflow"),
        ({"propeller__bogus": 1.0}, "propeller.bogus"),
    ],
)
def test_refuses_bad_parameters(changes: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        params(**changes)
    assert info.value.name == name
    assert name in str(info.value)


def test_gain_condition_message_names_the_rule() -> None:
    with pytest.raises(ParameterError, match="gain condition of Theorem 1"):
        params(observer__k2=-1.0)


def test_direct_coefficients_and_ints_are_accepted() -> None:
    data = copy.deepcopy(BASE)
    data["propeller"] = {"t_nn": 2, "t_nu": 5, "q_nn": 1, "q_nu": 0}
    data["vehicle"]["mass"] = 200
    p = AxialFlowObserverParams.from_mapping(data)
    assert p.propeller == PropellerModel.direct(2.0, 5.0, 1.0, 0.0)
    assert isinstance(p.vehicle.mass, float)
    data["propeller"]["alpha1"] = 0.4
    with pytest.raises(ParameterError, match=r"propeller\.alpha1"):
        AxialFlowObserverParams.from_mapping(data)


def test_fit_coefficients_follow_m16() -> None:
    p = params()
    d, rho = 0.25, 1000.0
    assert p.propeller.t_nn == pytest.approx(rho * d**4 * 0.4674)
    assert p.propeller.t_nu == pytest.approx(rho * d**3 * 0.4166)
    assert p.propeller.q_nn == pytest.approx(rho * d**5 * 0.07134)
    assert p.propeller.q_nu == pytest.approx(rho * d**4 * 0.05745)


@given(
    u_a=st.floats(-3.0, 3.0),
    thrust=st.floats(-200.0, 200.0),
    guess=st.floats(-3.0, 3.0),
    induced=st.booleans(),
)
def test_steady_axial_flow_solves_m15(u_a: float, thrust: float, guess: float, induced: bool) -> None:
    af = AxialFlowModel(6.0, 12.0, 98.2, "induced" if induced else "absolute")
    u = steady_axial_flow(af, u_a, thrust, guess)
    assert af.damping_force(u, u_a) == pytest.approx(thrust, abs=1e-6 * (1.0 + abs(thrust)))


def test_no_thrust_leaves_disc_flow_at_advance_speed_only_for_induced_term() -> None:
    induced = AxialFlowModel(6.0, 12.0, 98.2, "induced")
    absolute = AxialFlowModel(6.0, 12.0, 98.2, "absolute")
    assert steady_axial_flow(induced, 1.0, 0.0, 1.0) == pytest.approx(1.0)
    assert steady_axial_flow(absolute, 1.0, 0.0, 1.0) < 1.0  # MODEL.md's d_f0 u_p brakes the water


def test_damping_margin_and_inputs() -> None:
    p = params()
    obs = AxialFlowObserver(p)
    assert obs.global_damping_bound(0.0, 0.0) == pytest.approx(12.0)
    assert obs.global_damping_bound(8.0, 1.0) == pytest.approx(12.0 + p.propeller.t_nu * 8.0 - 98.2 * 0.8)
    obs.reset(1.0, u_p=1.3)
    assert obs.damping_margin(8.0, 1.0) == pytest.approx(12.0 + p.propeller.t_nu * 8.0 + 98.2 * (2.6 - 0.8))
    with pytest.raises(InputError):
        obs.update(0.0, 1.0, 1.0)
    with pytest.raises(InputError):
        obs.update(0.01, math.nan, 1.0)
    obs.update(0.01, 1.0, 5.0)
    obs.reset(0.5)
    assert obs.u_hat == 0.5
    assert obs.u_p_hat == pytest.approx(0.4)


def test_without_surge_model_for_a_towed_rig() -> None:
    # towed: U is imposed (not M14); the disc flow still follows M15 with the true u_a
    p = params(observer__surge_model=False, observer__k2=0.0, observer__k1=1000.0)  # U filter: M / k1 = 0.2 s
    af, pr = p.axial_flow, p.propeller
    obs = AxialFlowObserver(p, surge_speed=0.0, u_p=-0.3)
    up = 0.0
    dt = 0.005
    rng = np.random.default_rng(11)
    for k in range(int(20.0 / dt)):
        t = k * dt
        u = 0.8 + 0.3 * math.sin(0.2 * t)
        n = shaft_speed(t)
        ua = (1.0 - p.vehicle.wake_fraction) * u
        t_ow = pr.t_nn * abs(n) * n - pr.t_nu * abs(n) * ua
        v = ua + up - steady_axial_flow(af, ua, t_ow, up)
        thrust = pr.t_nn * abs(n) * n - pr.t_nu * abs(n) * v
        up += dt * (thrust - af.damping_force(up, ua)) / af.mass
        est = obs.update(dt, u + 0.1 * rng.standard_normal(), n)
    assert abs(est.u_p_hat - up) < 0.05
    assert abs(est.u_hat - u) < 0.05
    with pytest.raises(ParameterError, match=r"observer\.k1"):
        params(observer__surge_model=False, observer__k1=0.0)
