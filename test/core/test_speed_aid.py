"""The speed-aided thrust map (core.speed_aid; docs/MODEL.md S1–S14) and its section speed_aid.*."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrust_estimator import config
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import BaselineParams, EstimatorParams, ThrustEstimator
from thrust_estimator.core.speed_aid import (
    RISE_SCALE_RANGE,
    SpeedAidedEstimator,
    SpeedAidParams,
    SpeedBlend,
    aid_diagnostics,
    build_estimator,
    fade,
    fault_consistency,
    fuse_ratio,
    measured_advance_ratio,
    ratio_weight,
    reconfigure_estimator,
    rise_scale,
    torque_share,
    weight_filter,
)
from thrust_estimator.core.thrust_map import ThrustMap
from thrust_estimator.core.validation import describe

RATE = 200.0
DT = 1.0 / RATE


@pytest.fixture(scope="module")
def params() -> EstimatorParams:
    return EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))


def _torque(tmap: ThrustMap, u_a: float, omega: float) -> float:
    """The table torque K_Q(J) rho |omega| omega D^5 / (4 pi^2) at (u_a, omega) (M1, M3)."""
    cm = tmap.curve_map(omega)
    j = measured_advance_ratio(cm, u_a, omega)
    d = cm.diameter
    return cm.kq_at(j) * tmap.propeller.water_density * abs(omega) * omega * d**5 / (4.0 * math.pi**2)


def _drive(
    est: ThrustEstimator | SpeedAidedEstimator,
    tmap: ThrustMap,
    n: int,
    u: float,
    w: float,
    loss: float = 1.0,
    t0: float = 0.0,
    speed: bool = True,
    u_true: float | None = None,
) -> list[float]:
    """Feed n samples of a steady run: omega = w, Q_m = friction + loss * table torque at the true
    inflow ``u_true`` (default: u, the logged one); return the thrusts."""
    params = est.base.params if isinstance(est, SpeedAidedEstimator) else est.params
    q = loss * _torque(tmap, u if u_true is None else u_true, w) + float(params.shaft.friction.torque(w))
    out = []
    for k in range(n):
        t = t0 + k * DT
        if speed:
            est.update_velocity(t, u)
        e = est.update(t, w, q / params.shaft.gear_ratio)
        assert e is not None
        out.append(e.thrust)
    return out


def _run_signals(
    est: SpeedAidedEstimator, n: int, w: float, log: Callable[[float], float], q_m: Callable[[float], float]
) -> tuple[list[float], list[float]]:
    """Feed n samples at omega = w with the speed log ``log(t)`` and the motor torque ``q_m(t)`` (at the
    motor, each asked once a sample in that order); return the thrusts and the aid's weights."""
    thrust, weight = [], []
    for k in range(n):
        t = k * DT
        est.update_velocity(t, log(t))
        e = est.update(t, w, q_m(t))
        assert e is not None
        thrust.append(e.thrust)
        weight.append(est.aid.weight)
    return thrust, weight


def _rms(values: list[float], truth: float) -> float:
    return float(np.sqrt(np.mean((np.array(values) - truth) ** 2)))


def _table_thrust(tmap: ThrustMap, u_a: float, omega: float) -> float:
    cm = tmap.curve_map(omega)
    j = 2.0 * math.pi * u_a / (omega * cm.diameter)
    return cm.kt_at(j) * tmap.propeller.water_density * cm.diameter**4 * omega**2 / (4.0 * math.pi**2)


def test_params_defaults_and_validation() -> None:
    p = SpeedAidParams()
    assert p.enabled is False
    assert SpeedAidParams.from_mapping(p.to_mapping()) == p
    with pytest.raises(ParameterError) as err:
        SpeedAidParams.from_mapping({"sigma_torque": 0.0})
    assert err.value.name == "speed_aid.sigma_torque"
    with pytest.raises(ParameterError) as err:
        SpeedAidParams.from_mapping({"sigmaa": 1.0})
    assert err.value.name == "speed_aid.sigmaa"
    with pytest.raises(ParameterError):
        SpeedAidParams(sigma_inflow=0.0)


def _cost(
    js: list[float], ks: list[float], j: float, j_m: float, a: float, g: float, q: float, s: float
) -> float:
    e = (g * float(np.interp(j, js, ks)) - q) / s
    return a * (j - j_m) ** 2 + e * e


@pytest.mark.parametrize("a", [0.0, 1.0, 30.0, 1e4])
def test_fuse_ratio_is_the_minimum_of_the_fused_cost(a: float) -> None:
    """The segment walk (S5) against a brute-force search of the same cost on a fine grid."""
    rng = np.random.default_rng(7)
    js = np.linspace(-1.0, 1.0, 21).tolist()
    ks = (0.05 - 0.03 * np.array(js) + 0.004 * rng.standard_normal(21)).tolist()  # falls, with wiggles
    grid = np.linspace(-1.0, 1.0, 40001)
    for _ in range(40):
        j_m, q = float(rng.uniform(-0.8, 0.8)), float(rng.uniform(0.5, 2.5))
        g, s = 40.0, 0.05
        j, chi2 = fuse_ratio(js, ks, j_m, a, g, q, s, j_m)
        assert chi2 == pytest.approx(_cost(js, ks, j, j_m, a, g, q, s), rel=1e-9, abs=1e-12)
        # a local minimum: no better point nearby on either side
        for dj in (-1e-3, 1e-3):
            jj = min(max(j + dj, -1.0), 1.0)
            assert _cost(js, ks, jj, j_m, a, g, q, s) >= chi2 - 1e-9
    lin = (0.05 - 0.03 * np.array(js)).tolist()  # a linear table: the cost is one quadratic
    for _ in range(20):
        j_m, q = float(rng.uniform(-0.8, 0.8)), float(rng.uniform(0.5, 2.5))
        j, chi2 = fuse_ratio(js, lin, j_m, a, 40.0, q, 0.05, -0.9)
        costs = [_cost(js, lin, float(x), j_m, a, 40.0, q, 0.05) for x in grid[::40]]
        assert chi2 <= min(costs) + 1e-6  # the global minimum, walking from the far end


def test_fuse_ratio_limits() -> None:
    js, ks = [0.0, 0.5, 1.0], [0.06, 0.04, 0.02]
    j, chi2 = fuse_ratio(js, ks, 0.3, 0.0, 100.0, 100.0 * 0.03, 0.1, 0.3)  # torque only: the inverse
    assert j == pytest.approx(0.75)
    assert chi2 == pytest.approx(0.0, abs=1e-20)
    j, _ = fuse_ratio(js, ks, 0.3, 1.0, 0.0, 1.0, 0.1, 0.9)  # no torque information: J_m
    assert j == pytest.approx(0.3)
    assert ratio_weight(0.0, 0.25, 0.1) == 0.0  # omega_hat = 0: the measured ratio has no weight


def test_fuse_ratio_stays_on_a_segment_too_steep_for_its_cost() -> None:
    """A segment so steep against sigma_q that s^2 overflows gives a J on it, not NaN."""
    js, kqs = [0.0, 1e-6, 1.0], [0.0, 1e300, 1e300]
    j, chi2 = fuse_ratio(js, kqs, 0.5, 1.0, 1e10, 1.0, 1e-10, 0.5e-6)
    assert 0.0 <= j <= 1e-6
    assert not math.isnan(chi2)


def test_torque_share_between_speed_and_torque() -> None:
    # torque exact (sigma_q -> 0): the M21 form (kappa = 1); torque noisy: the table thrust (kappa -> 0)
    assert torque_share(-10.0, -8.0, 26.0, 100.0, 3.0, 1e-9) == 1.0
    assert torque_share(-10.0, -8.0, 26.0, 100.0, 3.0, 10.0) < 0.01
    k = torque_share(-10.0, -8.0, 26.0, 100.0, 3.0, 0.02)
    assert 0.0 < k < 1.0
    assert torque_share(-10.0, 0.0, 26.0, 0.0, 0.0, 0.02) == 1.0  # nothing known of J: M21


@pytest.mark.parametrize("noise", [0.005, 0.02, 0.05])
def test_torque_share_minimises_the_error_variance(noise: float) -> None:
    """S6 against a grid search of E(kappa) = (beta - kappa gamma)^2 v + kappa^2 G^2 sigma_q^2."""
    beta, gamma, gb, a, s = -10.0, -8.0, 26.0, 100.0, 3.0
    v = 1.0 / (a + s * s)
    ks = np.linspace(0.0, 1.0, 100001)
    var = (beta - ks * gamma) ** 2 * v + ks**2 * gb**2 * noise**2
    assert torque_share(beta, gamma, gb, a, s, noise) == pytest.approx(float(ks[np.argmin(var)]), abs=1e-4)


@settings(max_examples=200)
@given(
    chi2=st.floats(0.0, 50.0),
    a=st.floats(1e-3, 1e4),
    s=st.floats(0.0, 1e2),
    sigma_q=st.floats(1e-3, 10.0),
    fault=st.floats(1e-3, 10.0),
)
def test_fault_consistency_is_the_likelihood_ratio_of_s12(
    chi2: float, a: float, s: float, sigma_q: float, fault: float
) -> None:
    """exp(-chi2 F / 2 (S + F)) is N(D; 0, S) / N(D; 0, S + F), normalised at D = 0, for the
    disagreement D = sqrt(chi2 S) of variance S = sigma_q^2 (a + s^2) / a (S12)."""
    var = sigma_q**2 * (a + s * s) / a
    d2 = chi2 * var
    ratio = math.exp(-0.5 * d2 / var) / math.exp(-0.5 * d2 / (var + fault**2))
    assert fault_consistency(chi2, a, s, sigma_q, fault) == pytest.approx(ratio, rel=1e-9, abs=1e-300)
    assert fault_consistency(chi2, a, s, sigma_q, fault) >= math.exp(-0.5 * chi2)


def test_fault_consistency_limits() -> None:
    """.inf is the consistency of S8; no weight of the speed (a = 0): no evidence of a fault;
    a fault far larger than the disagreement's spread: S8 again; far smaller: no evidence."""
    assert fault_consistency(3.0, 2.0, 1.0, 0.5, math.inf) == math.exp(-1.5)
    assert fault_consistency(3.0, 0.0, 1.0, 0.5, 0.1) == 1.0
    assert fault_consistency(3.0, 2.0, 1.0, 0.5, 1e6) == pytest.approx(math.exp(-1.5), rel=1e-9)
    assert fault_consistency(3.0, 2.0, 1.0, 0.5, 1e-6) == pytest.approx(1.0, abs=1e-9)
    assert fault_consistency(0.0, 2.0, 1.0, 0.5, 0.1) == 1.0


def test_weight_filter_and_fade() -> None:
    assert weight_filter(1.0, 0.0, 0.05, 0.05, 0.5) == pytest.approx(math.exp(-1.0))
    assert weight_filter(0.0, 1.0, 0.5, 0.05, 0.5) == pytest.approx(1.0 - math.exp(-1.0))
    assert weight_filter(0.3, 1.0, 0.01, 0.0, 0.0) == 1.0
    assert weight_filter(0.9, 0.2, 0.01, 0.0, 1.0) == 0.2  # fall_time 0: trust is lost at once
    assert fade(0.0, True, 0.1, 0.5) == pytest.approx(0.2)
    assert fade(0.1, False, 0.5, 0.5) == 0.0
    assert fade(0.9, True, 1.0, 0.5) == 1.0


def test_finite_and_continuous_through_omega_zero(params: EstimatorParams) -> None:
    """A shaft reversal through omega = 0 against a current: every output finite, no jump."""
    est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True))
    tmap = est.base.thrust_map
    fr = params.shaft.friction
    last = None
    for k in range(1601):
        t = k * DT
        w = 40.0 - 0.05 * k  # 40 -> -40 rad/s over 8 s, through 0
        est.update_velocity(t, 0.5)
        e = est.update(t, w, (_torque(tmap, 0.5, w) + float(fr.torque(w))) / params.shaft.gear_ratio)
        assert e is not None
        a = est.aid
        assert all(math.isfinite(x) for x in (e.thrust, e.j_hat, e.u_a_hat, a.weight))
        if k > 0:  # from the second sample on the aid is computed (availability > 0)
            assert a.availability > 0.0
            assert all(math.isfinite(x) for x in (a.thrust_fused, a.j_fused, a.chi2, a.consistency))
        if last is not None:  # continuous: 1 N per 5 ms, or the step of the table it reads (at omega = 0)
            step = abs(
                _torque_free_table_thrust(tmap, 0.5, w) - _torque_free_table_thrust(tmap, 0.5, w + 0.05)
            )
            assert abs(e.thrust - last) < max(1.0, step)
        last = e.thrust
    assert measured_advance_ratio(tmap.forward, 0.0, 0.0) == 0.0


def _torque_free_table_thrust(tmap: ThrustMap, u_a: float, omega: float) -> float:
    """The table thrust K_T(J_m) rho |omega| omega D^4 / (4 pi^2) with J_m of S1 (clamped; 0 at omega = 0)."""
    cm = tmap.curve_map(omega)
    j = measured_advance_ratio(cm, u_a, omega)
    return (
        cm.kt_at(j) * tmap.propeller.water_density * abs(omega) * omega * cm.diameter**4 / (4.0 * math.pi**2)
    )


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
    thrust = _drive(est, tmap, 3000, 0.5, 40.0)  # 15 s: 5 rise times of a clean channel (S8: 3 s)
    assert est.aid.weight > 0.99
    assert est.aid.in_use
    j = 2.0 * math.pi * 0.5 / (40.0 * tmap.forward.diameter)
    assert thrust[-1] == pytest.approx(_table_thrust(tmap, 0.5, 40.0), rel=5e-3)
    assert est.aid.j_used == pytest.approx(j, abs=0.01)


def test_zone2_speed_decides_where_torque_cannot(params: EstimatorParams) -> None:
    """In zone 2 (K_Q flat, J = -0.3) the 001 map reads G_QT at j_rep; the aid reads the table at J_m."""
    plain = ThrustEstimator(params)
    est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True))
    tmap = est.base.thrust_map
    u = -0.3 * 40.0 * tmap.forward.diameter / (2.0 * math.pi)
    truth = _table_thrust(tmap, u, 40.0)
    t_001 = _drive(plain, tmap, 1800, u, 40.0)[-1]
    t_aid = _drive(est, tmap, 1800, u, 40.0)[-1]
    assert abs(t_aid - truth) < 0.5 * abs(t_001 - truth)
    assert est.aid.j_fused == pytest.approx(-0.3, abs=0.03)


@pytest.mark.parametrize("tau_u", [0.0, 10.0])
def test_a_torque_loss_takes_the_weight_away(params: EstimatorParams, tau_u: float) -> None:
    """A torque 30 % below the prediction (ventilation, or a speed log that lies): the 001 map. With
    S13 (``inflow_calibration_time`` 10 s) part of the disagreement is learnt as the speed side's
    error within the second, so the consistency is less small, the weight still near 0."""
    est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True, inflow_calibration_time=tau_u))
    tmap = est.base.thrust_map
    _drive(est, tmap, 1800, 0.5, 40.0)  # 9 s: 3 rise times of a clean channel (S8)
    assert est.aid.weight > 0.9
    thrust = _drive(est, tmap, 200, 0.5, 40.0, loss=0.7, t0=9.0)
    assert est.aid.weight < 0.02
    assert est.aid.consistency < (0.02 if tau_u == 0.0 else 0.1)
    assert thrust[-1] == pytest.approx(est.aid.thrust_001, rel=0.01)


def _weight_after_a_loss(params: EstimatorParams, aid: SpeedAidParams, noise: float) -> float:
    """The weight 1 s after a 30 % torque loss of 1 s ends (omega 40 rad/s, log 0.5 m/s), with Q_m
    noisy by ``noise`` of the table torque throughout (seed 3)."""
    est = SpeedAidedEstimator(params, aid)
    tmap = ThrustMap(params.propeller, params.thrust_map)
    q_true = _torque(tmap, 0.5, 40.0)
    q_f = float(params.shaft.friction.torque(40.0))
    rng = np.random.default_rng(3)

    def q_m(t: float) -> float:
        loss = 0.7 if 4.0 <= t < 5.0 else 1.0
        return (loss * q_true + q_f + rng.normal(0.0, noise * q_true)) / params.shaft.gear_ratio

    _, weight = _run_signals(est, 1200, 40.0, lambda _t: 0.5, q_m)  # the loss ends at 5 s
    return weight[-1]


def test_the_weight_returns_slower_for_a_clean_torque_and_faster_for_a_noisy_one(
    params: EstimatorParams,
) -> None:
    """S8 with ``rise_noise``: after a loss, the weight of a clean torque channel (whose 001 estimate
    is good on its own) rises more slowly than in ``rise_time``, that of a noisy one faster."""
    fixed = SpeedAidParams(enabled=True, rise_noise=0.0)
    scaled = SpeedAidParams(enabled=True)
    assert _weight_after_a_loss(params, scaled, 0.0) < _weight_after_a_loss(params, fixed, 0.0) - 0.1
    assert _weight_after_a_loss(params, scaled, 0.2) > _weight_after_a_loss(params, fixed, 0.2) + 0.02


def test_the_rise_scale_follows_the_learnt_noise_within_its_bounds() -> None:
    lo, hi = RISE_SCALE_RANGE
    assert rise_scale(0.05, 0.05) == 1.0
    assert rise_scale(0.1, 0.05) == pytest.approx(max(0.25, lo))
    assert rise_scale(0.04, 0.05) == pytest.approx(1.5625)
    assert rise_scale(0.001, 0.05) == hi
    assert rise_scale(0.0, 0.05) == hi  # a channel with no noise learnt: the slowest return
    assert rise_scale(1.0, 0.05) == lo


def test_stale_speed_fades_to_001_without_a_jump(params: EstimatorParams) -> None:
    aid = SpeedAidParams(enabled=True, fade_time=0.5)
    est = SpeedAidedEstimator(params, aid)
    tmap = est.base.thrust_map
    on = _drive(est, tmap, 3000, 0.8, 40.0)  # 5 rise times of a clean channel (S8)
    assert est.aid.weight > 0.99
    off = _drive(est, tmap, 400, 0.8, 40.0, t0=3000 * DT, speed=False)
    steps = np.abs(np.diff([on[-1], *off]))
    assert float(np.max(steps)) < 0.02 * abs(on[-1])  # no jump when U goes stale
    assert est.aid.weight == 0.0
    assert not est.aid.fresh
    assert off[-1] == est.aid.thrust_001  # back on the 001 map exactly


@pytest.mark.parametrize("tau_u", [0.0, 10.0])
def test_wrong_wake_keeps_thrust_on_the_torque_side(params: EstimatorParams, tau_u: float) -> None:
    """Told a wake wrong by 0.6 (S10 off): the predicted torque disagrees, the weight falls; S13 learns
    part of it as the speed side's error, the weight falls less, and the thrust stays the torque's."""
    wrong = replace(params, baseline=BaselineParams(True, 0.6, 0.6, params.baseline.max_age))
    aid = SpeedAidParams(enabled=True, inflow_learning_time=0.0, inflow_calibration_time=tau_u)
    est = SpeedAidedEstimator(wrong, aid)
    plain = ThrustEstimator(params)
    tmap = est.base.thrust_map
    t_aid = _drive(est, tmap, 600, 0.8, 30.0)
    t_001 = _drive(plain, tmap, 600, 0.8, 30.0)
    assert est.aid.weight < (0.05 if tau_u == 0.0 else 0.15)
    assert (est.inflow_excess > 0.1) is (tau_u > 0.0)
    assert t_aid[-1] == pytest.approx(t_001[-1], rel=0.02)


@pytest.mark.slow
def test_a_wrong_wake_is_learnt_where_k_q_is_steep(params: EstimatorParams) -> None:
    """True wake 0, told 0.2 (S3): the inflow factor eta -> 1 / 0.8, J_m -> the true J."""
    wrong = replace(params, baseline=BaselineParams(True, 0.2, 0.2, params.baseline.max_age))
    est = SpeedAidedEstimator(wrong, SpeedAidParams(enabled=True))
    tmap = est.base.thrust_map
    first = SpeedAidedEstimator(wrong, SpeedAidParams(enabled=True))
    _drive(first, tmap, 2, 0.9, 30.0)
    assert first.aid.j_m == pytest.approx(0.8 * 0.754, abs=0.01)  # J_m from the told wake
    thrust = _drive(est, tmap, 12000, 0.9, 30.0)  # J = 0.754, zone 3: the torque knows J
    assert est.aid.j_m == pytest.approx(0.754, abs=0.01)  # J_m with the learnt inflow factor
    assert est.aid.weight > 0.9
    assert thrust[-1] == pytest.approx(_table_thrust(tmap, 0.9, 30.0), rel=1e-2)  # observer bias 0.37 %


def _biased_torque_eta(params: EstimatorParams, aid: SpeedAidParams) -> tuple[float, float]:
    """(eta ahead, RMS thrust error [N] over the last 10 s) after 30 s at omega = 40 rad/s and a true
    log of 0.5 m/s, the wake told right, with Q_m 10 % above the truth and noisy by 20 % of it
    (seed 5)."""
    tmap = ThrustMap(params.propeller, params.thrust_map)
    q_true = _torque(tmap, 0.5, 40.0)
    q_f = float(params.shaft.friction.torque(40.0))
    rng = np.random.default_rng(5)

    def q_m(_t: float) -> float:
        return (1.1 * q_true + q_f + rng.normal(0.0, 0.2 * q_true)) / params.shaft.gear_ratio

    est = SpeedAidedEstimator(params, aid)
    thrust, _ = _run_signals(est, 6000, 40.0, lambda _t: 0.5, q_m)
    return est.inflow_factor[0], _rms(thrust[4000:], _table_thrust(tmap, 0.5, 40.0))


def test_a_biased_noisy_torque_does_not_teach_a_wake(params: EstimatorParams) -> None:
    """A torque signal 10 % high and noisy by 20 %, the wake told right: without ``torque_drift``
    (S10) the inflow factor learns the torque's bias as a wake error; with it (0.5, the default)
    the slow error it allows the noisy channel, shared by the whole window, keeps eta near 1, and
    the thrust closer to the truth."""
    eta_off, err_off = _biased_torque_eta(params, SpeedAidParams(enabled=True, torque_drift=0.0))
    eta_on, err_on = _biased_torque_eta(params, SpeedAidParams(enabled=True))
    assert abs(eta_off - 1.0) > 0.1
    assert abs(eta_on - 1.0) < 0.5 * abs(eta_off - 1.0)
    assert err_on < 0.6 * err_off


# -- the speed_aid section of EstimatorParams, the factory, the diagnostics ---------------------


def _with_aid(params: EstimatorParams, **aid: object) -> EstimatorParams:
    return EstimatorParams.from_mapping({**params.to_mapping(), "speed_aid": aid})


def test_the_section_is_described_validated_and_off_by_default(params: EstimatorParams) -> None:
    keys = describe(EstimatorParams)
    aid = describe(SpeedAidParams)
    assert {k for k in keys if k.startswith("speed_aid.")} == {f"speed_aid.{k}" for k in aid}
    assert keys["speed_aid.enabled"].kind == "bool"
    assert "S1-S14" in keys["speed_aid.enabled"].describe()
    assert params.speed_aid == SpeedAidParams()  # the shipped file lists the section, disabled
    assert EstimatorParams.from_mapping(params.to_mapping()) == params
    on = _with_aid(params, enabled=True, rise_time=2.0)
    assert (on.speed_aid.enabled, on.speed_aid.rise_time) == (True, 2.0)
    assert EstimatorParams.from_mapping(on.to_mapping()) == on
    with pytest.raises(ParameterError) as err:
        _with_aid(params, enabled=True, fade_time=0.0)
    assert err.value.name == "speed_aid.fade_time"
    with pytest.raises(ParameterError) as err:
        _with_aid(params, enable=True)
    assert err.value.name == "speed_aid.enable"


def test_build_estimator_picks_the_aided_one_only_when_enabled(params: EstimatorParams) -> None:
    plain = build_estimator(params)
    assert type(plain) is ThrustEstimator
    assert aid_diagnostics(plain) == {"speed_aid": "off"}
    aided = build_estimator(_with_aid(params, enabled=True))
    assert isinstance(aided, SpeedAidedEstimator)
    assert aided.params.enabled
    assert aid_diagnostics(aided)["speed_aid"] == "idle"  # no surge speed yet
    tmap = aided.thrust_map
    _drive(aided, tmap, 2000, 0.5, 40.0)  # 10 s: over 3 rise times of a clean channel (S8)
    diag = aid_diagnostics(aided)
    assert diag["speed_aid"] == "in use"
    assert diag["speed_aid.weight"] == aided.aid.weight
    assert float(str(diag["speed_aid.weight"])) > 0.9
    assert diag["speed_aid.speed_fresh"] is True
    ahead, astern = aided.inflow_factor
    assert (diag["speed_aid.inflow_factor_ahead"], diag["speed_aid.inflow_factor_astern"]) == (ahead, astern)
    assert astern == 1.0  # nothing learnt astern
    _drive(aided, tmap, 200, 0.5, 40.0, t0=10.0, speed=False)  # U stale: faded out (S7)
    diag = aid_diagnostics(aided)
    assert (diag["speed_aid"], diag["speed_aid.weight"], diag["speed_aid.speed_fresh"]) == (
        "idle",
        0.0,
        False,
    )


def test_reconfigure_switches_the_aid_keeping_the_001_state(params: EstimatorParams) -> None:
    est = build_estimator(params)
    tmap = est.thrust_map
    _drive(est, tmap, 100, 0.5, 40.0)
    counters = est.counters
    on = reconfigure_estimator(est, _with_aid(params, enabled=True))
    assert isinstance(on, SpeedAidedEstimator)
    assert on.base is est  # the running observer, stamps and counters are kept
    assert on.counters == counters
    _drive(on, tmap, 400, 0.5, 40.0, t0=0.5)
    assert on.aid.in_use
    off = reconfigure_estimator(on, params)
    assert off is on
    assert aid_diagnostics(off) == {"speed_aid": "off"}
    # switched off: the estimates are the composed 001 estimator's, bit for bit
    twin = ThrustEstimator(params)
    _drive(twin, tmap, 100, 0.5, 40.0)
    _drive(twin, tmap, 400, 0.5, 40.0, t0=0.5)
    for k in range(50):
        t = 2.5 + k * DT
        assert off.update(t, 40.0 + 0.1 * k, 1.0) == twin.update(t, 40.0 + 0.1 * k, 1.0)
    assert type(reconfigure_estimator(build_estimator(params), params)) is ThrustEstimator
    assert reconfigure_estimator(off, _with_aid(params, enabled=True)).aid.weight == 0.0  # state forgotten


@settings(max_examples=100, deadline=None)
@given(st.floats(-5.0, 5.0), st.floats(-200.0, 200.0))
def test_measured_advance_ratio_is_m1_clamped(u_a: float, omega: float) -> None:
    """The inline J of S1 against the one home of M1 (propeller.advance_ratio), clamped to the curve."""
    from thrust_estimator.core.propeller import advance_ratio

    tmap = ThrustEstimator(
        EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
    ).thrust_map
    cm = tmap.curve_map(omega)
    ref = float(np.clip(advance_ratio(u_a, omega, cm.diameter), cm.curve.j_min, cm.curve.j_max))
    assert measured_advance_ratio(cm, u_a, omega) == pytest.approx(ref, rel=1e-12, abs=1e-12)


def test_a_noisy_drifting_torque_signal_loses_its_weight_to_the_speed(params: EstimatorParams) -> None:
    """Q_m 20 % off and noisy by 20 %: the learnt noise (S4) lets the consistent speed log carry the
    thrust; with torque_noise_gain 0 the fixed sigma_torque trusts the torque and the weight stays low."""
    rng = np.random.default_rng(8)
    tmap = ThrustMap(params.propeller, params.thrust_map)
    w, u = 40.0, 0.5
    q_true = _torque(tmap, u, w)
    q_f = float(params.shaft.friction.torque(w))
    truth = _table_thrust(tmap, u, w)
    results = {}
    for gain in (0.0, 3.0):
        est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True, torque_noise_gain=gain))
        thrust, _ = _run_signals(
            est,
            2000,
            w,
            lambda _t: u,
            lambda _t: (1.2 * q_true + q_f + rng.normal(0.0, 0.2 * q_true)) / params.shaft.gear_ratio,
        )
        results[gain] = (_rms(thrust[1000:], truth), est.aid.weight, aid_diagnostics(est))
    err0, weight0, _ = results[0.0]
    err3, weight3, diag = results[3.0]
    assert weight0 < 0.2 < 0.8 < weight3
    assert err3 < 0.5 * err0
    noise = float(str(diag["speed_aid.torque_noise_n_m"]))
    assert noise == pytest.approx(0.2 * q_true, rel=0.3)
    assert float(str(diag["speed_aid.sigma_q_n_m"])) >= 3.0 * noise


def _drifting_torque_run(
    params: EstimatorParams, w: float, u: float, noise: float, aid: SpeedAidParams
) -> tuple[float, float]:
    """(RMS thrust error [N], mean weight) after the first 5 s of 20 s at omega = ``w`` and a true
    speed log ``u``, with Q_m around the truth drifting by 30 % (period 8 s) and noisy by ``noise``
    of it (seed 9)."""
    tmap = ThrustMap(params.propeller, params.thrust_map)
    q_true = _torque(tmap, u, w)
    q_f = float(params.shaft.friction.torque(w))
    rng = np.random.default_rng(9)

    def q_m(t: float) -> float:
        drift = 0.3 * q_true * math.sin(2.0 * math.pi * t / 8.0)
        return (q_true + drift + q_f + rng.normal(0.0, noise * q_true)) / params.shaft.gear_ratio

    thrust, weight = _run_signals(SpeedAidedEstimator(params, aid), 4000, w, lambda _t: u, q_m)
    return _rms(thrust[1000:], _table_thrust(tmap, u, w)), float(np.mean(weight[1000:]))


def test_a_noisy_torque_above_the_prediction_is_not_a_fault(params: EstimatorParams) -> None:
    """Q_m noisy by 10 % and drifting by 30 % (period 8 s) around the truth: with S12 a torque above
    the speed side's prediction is tested against an inflow fault of the size ``fault_torque``, so the
    consistent speed log keeps more weight and the thrust is closer than with the test of S8 there
    (``fault_torque: .inf``); a torque loss still takes the weight away
    (test_a_torque_loss_takes_the_weight_away)."""
    out = {
        fault: _drifting_torque_run(params, 40.0, 0.5, 0.1, SpeedAidParams(enabled=True, fault_torque=fault))
        for fault in (0.05, math.inf)
    }
    assert out[0.05][1] > out[math.inf][1] + 0.1
    assert out[0.05][0] < 0.8 * out[math.inf][0]


def test_a_noisy_torque_below_the_prediction_is_not_a_loss(params: EstimatorParams) -> None:
    """Q_m noisy by 30 % and drifting by 30 % (period 8 s) around the truth: with S12 on the loss side
    too (``loss_torque`` 0.3) a torque below the prediction is tested against a loss of finite size,
    so the consistent speed log keeps more weight and the thrust is closer than with S8 there
    (``loss_torque: .inf``); a real loss still takes the weight away
    (test_a_torque_loss_takes_the_weight_away, the default 0.3)."""
    out = {
        loss: _drifting_torque_run(params, 60.0, 1.0, 0.3, SpeedAidParams(enabled=True, loss_torque=loss))
        for loss in (0.3, math.inf)
    }
    assert out[0.3][1] > out[math.inf][1] + 0.01
    assert out[0.3][0] < 0.95 * out[math.inf][0]


def test_the_calibration_of_s11_follows_a_disagreement_larger_than_modelled(
    params: EstimatorParams,
) -> None:
    """Q_m with a slow drift of 30 % (no fast noise for S4 to learn): lambda of S11 rises above 1,
    the weight of the consistent speed log is higher than without it, and the thrust closer; a
    torque that agrees (no drift) keeps lambda at 1."""
    tmap = ThrustMap(params.propeller, params.thrust_map)
    w, u = 40.0, 0.5
    q_true = _torque(tmap, u, w)
    q_f = float(params.shaft.friction.torque(w))
    truth = _table_thrust(tmap, u, w)
    out = {}
    for drift in (0.0, 0.3):
        for tau in (0.0, 5.0):
            est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True, calibration_time=tau))

            def q_m(t: float, drift: float = drift) -> float:
                return (
                    q_true * (1.0 + drift * math.sin(2.0 * math.pi * t / 8.0)) + q_f
                ) / params.shaft.gear_ratio

            thrust, weight = _run_signals(est, 6000, w, lambda _t: u, q_m)
            out[drift, tau] = (
                _rms(thrust[2000:], truth),
                float(np.mean(weight[2000:])),
                est.calibration,
                aid_diagnostics(est),
            )
    assert out[0.0, 5.0][2] == 1.0
    assert out[0.0, 5.0][0] == pytest.approx(out[0.0, 0.0][0], abs=1e-9)
    assert out[0.3, 0.0][2] == 1.0
    assert out[0.3, 5.0][2] > 2.0
    assert out[0.3, 5.0][3]["speed_aid.calibration"] == out[0.3, 5.0][2]
    assert out[0.3, 5.0][1] > out[0.3, 0.0][1] + 0.1
    assert out[0.3, 5.0][0] < out[0.3, 0.0][0]


def test_the_speed_side_s_error_is_learnt_where_k_q_is_steep(params: EstimatorParams) -> None:
    """A speed log that lies by 0.3 m/s (period 4 s) around the true inflow while the torque is exact,
    where K_Q is steep: S13 learns an excess delta_u of the speed side, sigma_u grows beyond S3's, the
    consistency no longer takes the weight away as often, and the thrust is no worse; a log that agrees
    teaches nothing (delta_u = 0, the same estimates as with S13 off, which is S3 as configured)."""
    tmap = ThrustMap(params.propeller, params.thrust_map)
    w, u = 40.0, 0.5
    q = _torque(tmap, u, w) + float(params.shaft.friction.torque(w))
    truth = _table_thrust(tmap, u, w)
    out = {}
    for lie in (0.0, 0.3):
        for tau in (0.0, 5.0):
            est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True, inflow_calibration_time=tau))

            def log(t: float, lie: float = lie) -> float:
                return u + lie * math.sin(2.0 * math.pi * t / 4.0)

            thrust, weight = _run_signals(est, 6000, w, log, lambda _t: q / params.shaft.gear_ratio)
            out[lie, tau] = (
                _rms(thrust[2000:], truth),
                float(np.mean(weight[2000:])),
                est.inflow_excess,
                thrust,
                aid_diagnostics(est),
            )
    assert out[0.0, 5.0][2] == 0.0
    assert out[0.0, 5.0][3] == out[0.0, 0.0][3]  # bit-identical: nothing learnt, S3 as configured
    assert out[0.3, 0.0][2] == 0.0
    assert 0.05 < out[0.3, 5.0][2] < 0.3
    assert out[0.3, 5.0][1] > out[0.3, 0.0][1] + 0.1
    assert out[0.3, 5.0][0] <= out[0.3, 0.0][0]
    diag = out[0.3, 5.0][4]
    assert diag["speed_aid.inflow_excess_m_s"] == out[0.3, 5.0][2]
    s3 = math.hypot(0.1 * u, 0.1)  # sigma_wake (1 - w) U / (1 - w) and sigma_inflow of S3, w = 0
    assert float(str(diag["speed_aid.sigma_u_m_s"])) > s3
    assert float(str(out[0.0, 5.0][4]["speed_aid.sigma_u_m_s"])) == pytest.approx(s3, rel=1e-9)


@pytest.mark.parametrize(
    ("encoder", "observer", "low", "high"),
    [(0.01, 1.0, 0.95, 1.0), (0.6, 0.0, 0.0, 0.1), (0.3, 0.3, 0.3, 0.7)],
)
def test_the_speed_blend_weighs_encoder_and_observer_by_their_noise(
    encoder: float, observer: float, low: float, high: float
) -> None:
    """S14: omega = truth + white noise (std ``encoder``), omega_hat = truth + a slow error (RMS
    ``observer``, correlation ~0.5 s); k = v / (v + sigma_e^2) is learnt from the data alone, and
    omega_s is no worse than the better of the two readings."""
    rng = np.random.default_rng(14)
    n = 4000
    t = np.arange(n) * DT
    truth = 40.0 + 5.0 * np.sin(2.0 * math.pi * t / 7.0)
    slow = np.zeros(n)
    for k in range(1, n):  # Ornstein-Uhlenbeck, correlation 0.5 s, stationary RMS 1
        slow[k] = (
            slow[k - 1] * math.exp(-DT / 0.5) + math.sqrt(1.0 - math.exp(-2.0 * DT / 0.5)) * rng.normal()
        )
    omega = truth + encoder * rng.normal(size=n)
    omega_hat = truth + observer * slow
    blend = SpeedBlend()
    assert blend.gain == 0.0
    out = np.array([blend.update(DT if k else 0.0, omega[k], omega_hat[k]) for k in range(n)])
    assert low <= blend.gain <= high
    tail = slice(n // 2, n)
    err = {
        name: float(np.sqrt(np.mean((x[tail] - truth[tail]) ** 2)))
        for name, x in (("s", out), ("m", omega), ("o", omega_hat))
    }
    assert err["s"] <= 1.05 * min(err["m"], err["o"]) + 0.01 * encoder
    blend.reset()
    assert blend.gain == 0.0


def test_the_speed_side_reads_the_measured_omega_when_the_torque_is_poor(params: EstimatorParams) -> None:
    """A clean encoder and a torque signal noisy by 20 % (drifting): the observer's omega_hat wanders,
    S14 gives the measured omega nearly all the weight (speed_aid.speed_blend > 0.9), and the aided
    thrust is closer to the table's than with the observer's omega_hat (the blend forced to 0)."""
    rng = np.random.default_rng(15)
    tmap = ThrustMap(params.propeller, params.thrust_map)
    w, u = 40.0, 0.5
    q_true = _torque(tmap, u, w) + float(params.shaft.friction.torque(w))
    truth = _table_thrust(tmap, u, w)
    drift = [0.0]

    def q_m(_t: float) -> float:
        drift[0] = drift[0] * math.exp(-DT / 2.0) + 0.02 * q_true * rng.normal()
        return (q_true + drift[0] + rng.normal(0.0, 0.2 * q_true)) / params.shaft.gear_ratio

    def omega_meas(k: int) -> float:
        return w + 0.005 * math.sin(1.3 * k)  # a clean encoder

    results = {}
    for forced in (False, True):
        est = SpeedAidedEstimator(params, SpeedAidParams(enabled=True))
        thrust = []
        for k in range(3000):
            t = k * DT
            est.update_velocity(t, u)
            if forced:
                est._blend.reset()  # k stays 0: the speed side reads omega_hat
            e = est.update(t, omega_meas(k), q_m(t))
            assert e is not None
            thrust.append(e.thrust)
        results[forced] = (_rms(thrust[1500:], truth), aid_diagnostics(est))
    (err_blend, diag), (err_hat, _) = results[False], results[True]
    assert float(str(diag["speed_aid.speed_blend"])) > 0.9
    assert err_blend < err_hat
