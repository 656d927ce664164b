"""The speed-aided thrust map (core.speed_aid; docs/speed_aid.md S1–S8)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from thrust_estimator import config
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import BaselineParams, EstimatorParams, ThrustEstimator
from thrust_estimator.core.speed_aid import (
    SpeedAidedEstimator,
    SpeedAidParams,
    aided_thrust,
    consistency,
    fade,
    measured_advance_ratio,
    weight_filter,
)
from thrust_estimator.core.thrust_map import ThrustMap

RATE = 200.0
DT = 1.0 / RATE


@pytest.fixture(scope="module")
def params() -> EstimatorParams:
    return EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))


def _torque(tmap: ThrustMap, u_a: float, omega: float) -> float:
    """The table torque at (u_a, omega) (the torque the aid predicts from a consistent speed)."""
    cm = tmap.curve_map(omega)
    j = measured_advance_ratio(cm, u_a, omega)
    return aided_thrust(cm, j, omega, u_a, 0.0, tmap.propeller.water_density, 0.0)[1]


def _drive(est: ThrustEstimator | SpeedAidedEstimator, tmap: ThrustMap, n: int, u: float, w: float,
           loss: float = 1.0, t0: float = 0.0, speed: bool = True) -> list[float]:  # fmt: skip
    """Feed n samples of a steady run: omega = w, Q_m = friction + loss * table torque; return thrusts."""
    params = est.base.params if isinstance(est, SpeedAidedEstimator) else est.params
    q = loss * _torque(tmap, u, w) + float(params.shaft.friction.torque(w))
    out = []
    for k in range(n):
        t = t0 + k * DT
        if speed:
            est.update_velocity(t, u)
        e = est.update(t, w, q / params.shaft.gear_ratio)
        assert e is not None
        out.append(e.thrust)
    return out


def test_params_defaults_and_validation() -> None:
    p = SpeedAidParams()
    assert p.enabled is False
    assert SpeedAidParams.from_mapping(p.to_mapping()) == p
    with pytest.raises(ParameterError) as err:
        SpeedAidParams.from_mapping({"sigma": 0.0})
    assert err.value.name == "speed_aid.sigma"
    with pytest.raises(ParameterError) as err:
        SpeedAidParams.from_mapping({"sigmaa": 1.0})
    assert err.value.name == "speed_aid.sigmaa"
    with pytest.raises(ParameterError):
        SpeedAidParams(torque_gain=1.5)


def test_consistency_weight_is_one_when_consistent_and_zero_when_not() -> None:
    assert consistency(10.0, 10.0, 5.0, 0.05) == (0.0, 1.0)
    r, c = consistency(10.0, 5.0, 5.0, 0.05)  # torque 100 % of the scale above the prediction
    assert r == pytest.approx(1.0)
    assert c < 1e-80
    assert consistency(1.0, 0.0, 0.0, 0.05) == (0.0, 0.0)  # no flow and no shaft speed: no weight


def test_weight_filter_and_fade() -> None:
    assert weight_filter(1.0, 0.0, 0.05, 0.05, 0.5) == pytest.approx(math.exp(-1.0))
    assert weight_filter(0.0, 1.0, 0.5, 0.05, 0.5) == pytest.approx(1.0 - math.exp(-1.0))
    assert weight_filter(0.3, 1.0, 0.01, 0.0, 0.0) == 1.0
    assert fade(0.0, True, 0.1, 0.5) == pytest.approx(0.2)
    assert fade(0.1, False, 0.5, 0.5) == 0.0
    assert fade(0.9, True, 1.0, 0.5) == 1.0


def test_measured_ratio_and_thrust_are_finite_through_omega_zero(params: EstimatorParams) -> None:
    tmap = ThrustMap(params.propeller, params.thrust_map)
    rho = params.propeller.water_density
    last = None
    for w in np.linspace(-1.0, 1.0, 401):
        cm = tmap.curve_map(float(w))
        j = measured_advance_ratio(cm, 0.5, float(w))
        t, q = aided_thrust(cm, j, float(w), 0.5, 2.0, rho)
        assert math.isfinite(j)
        assert math.isfinite(t)
        assert math.isfinite(q)
        if last is not None:
            assert abs(t - last) < 5.0  # continuous through omega = 0 (no jump)
        last = t
    assert measured_advance_ratio(tmap.forward, 0.0, 0.0) == 0.0


def test_reduces_to_the_001_scheme_when_disabled(params: EstimatorParams) -> None:
    rng = np.random.default_rng(3)
    plain = ThrustEstimator(params)
    aided = SpeedAidedEstimator(params, SpeedAidParams(enabled=False))
    for k in range(600):
        t = k * DT
        w = 60.0 * math.sin(0.5 * t) + rng.normal(0.0, 0.5)
        q = 2.0 * math.sin(0.5 * t + 0.3) + rng.normal(0.0, 0.05)
        u = math.sin(0.3 * t)
        assert plain.update_velocity(t, u) == aided.update_velocity(t, u)
        assert plain.update(t, w, q) == aided.update(t, w, q)


def test_consistent_speed_gets_full_weight_and_the_table_thrust(params: EstimatorParams) -> None:
    est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True))
    tmap = est.base.thrust_map
    thrust = _drive(est, tmap, 600, 0.5, 40.0)
    assert est.aid.weight > 0.99
    assert est.aid.in_use
    cm = tmap.forward
    j = 2.0 * math.pi * 0.5 / (40.0 * cm.diameter)
    rho, d = params.propeller.water_density, params.propeller.diameter
    truth = cm.kt_at(j) * rho * d**4 * 40.0**2 / (4.0 * math.pi**2)
    assert thrust[-1] == pytest.approx(truth, rel=5e-3)  # the observer's torque bias (0.37 %) passes G_QT
    assert est.aid.j_used == pytest.approx(j, rel=1e-3)


def test_inconsistent_torque_takes_the_weight_away(params: EstimatorParams) -> None:
    """A torque 50 % below the prediction (ventilation, or a speed log that lies): the 001 map."""
    est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True))
    thrust = _drive(est, est.base.thrust_map, 600, 0.5, 40.0, loss=0.5)
    assert est.aid.weight < 0.02
    assert est.aid.consistency < 0.02
    assert thrust[-1] == pytest.approx(est.aid.thrust_001, rel=0.01)


def test_stale_speed_fades_to_001_without_a_jump(params: EstimatorParams) -> None:
    aid = SpeedAidParams(enabled=True, fade_time=0.5)
    est = SpeedAidedEstimator(params, aid)
    tmap = est.base.thrust_map
    on = _drive(est, tmap, 800, 0.8, 40.0)
    assert est.aid.weight > 0.99
    off = _drive(est, tmap, 400, 0.8, 40.0, t0=800 * DT, speed=False)
    steps = np.abs(np.diff([on[-1], *off]))
    assert float(np.max(steps)) < 0.02 * abs(on[-1])  # no jump when U goes stale
    assert est.aid.weight == 0.0
    assert not est.aid.fresh
    assert off[-1] == est.aid.thrust_001  # back on the 001 map exactly


def test_wrong_wake_keeps_thrust_on_the_torque_side(params: EstimatorParams) -> None:
    """Told a wake wrong by 0.6: the predicted torque disagrees, the weight falls."""
    wrong = replace(params, baseline=BaselineParams(True, 0.6, 0.6, params.baseline.max_age))
    est = SpeedAidedEstimator(wrong, SpeedAidParams(enabled=True))
    plain = ThrustEstimator(params)
    tmap = est.base.thrust_map
    t_aid = _drive(est, tmap, 600, 0.8, 30.0)
    t_001 = _drive(plain, tmap, 600, 0.8, 30.0)
    assert est.aid.weight < 0.05
    assert t_aid[-1] == pytest.approx(t_001[-1], rel=0.02)
