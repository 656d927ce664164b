"""Properties of the estimator core (hypothesis, the derandomised ``ci`` profile of test/conftest.py).

- ISS (001 Proposition 1): for bounded measurement noise, a bounded friction-model error and any
  admissible input (a drive torque within its range, a propeller load that keeps the shaft
  turning one way), the observer's errors stay bounded by a gain times those bounds;
- no output of the estimator is NaN or infinite for any finite input (with the shipped bounds,
  any finite float; with every bound off, |x| <= 1e6);
- the thrust map is continuous in K_Q_hat (Qp_hat at fixed omega_hat) across the zone and blend
  boundaries and in omega_hat through omega_hat = 0.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from thrust_estimator import config
from thrust_estimator.core.estimator import EstimatorParams, InputParams, ThrustEstimator
from thrust_estimator.core.observer import Observer

SHIPPED = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
UNBOUNDED = EstimatorParams(
    propeller=SHIPPED.propeller,
    shaft=SHIPPED.shaft,
    observer=SHIPPED.observer,
    input=InputParams(),
    thrust_map=SHIPPED.thrust_map,
    baseline=SHIPPED.baseline,
)
FAST = settings(max_examples=25)


def _true_run(
    q_m: list[float], dist: list[float], friction_scale: float, dt: float, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M11 with a friction of ``friction_scale`` times the model's (M12) and a propeller load
    Q_p = 4e-3 |w| w + d(t); Q_m and d piecewise constant (equal parts of the run); RK4, 2 sub-steps."""
    shaft = SHIPPED.shaft
    f = shaft.friction
    c1 = f.kf1 * 2.0 / math.pi

    def acc(x: float, qm: float, d: float) -> float:
        qf = friction_scale * (c1 * math.atan(x / f.epsilon) + f.kf2 * x + f.kf3 * math.atan(f.kf4 * x))
        return (shaft.gear_ratio * qm - (4e-3 * abs(x) * x + d) - qf) / shaft.inertia

    w, h = 30.0, dt / 2
    ws, qps, qms = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        qm, d = q_m[k * len(q_m) // n], dist[k * len(dist) // n]
        ws[k], qps[k], qms[k] = w, 4e-3 * abs(w) * w + d, qm
        for _ in range(2):
            a1 = acc(w, qm, d)
            a2 = acc(w + 0.5 * h * a1, qm, d)
            a3 = acc(w + 0.5 * h * a2, qm, d)
            a4 = acc(w + h * a3, qm, d)
            w += h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return ws, qps, qms


@FAST
@given(
    levels=st.lists(st.floats(2.0, 10.0), min_size=4, max_size=4),
    dist=st.lists(st.floats(-0.5, 0.5), min_size=4, max_size=4),
    noise=st.floats(0.0, 0.5),
    friction_error=st.floats(-0.2, 0.2),
    seed=st.integers(0, 2**16),
)
def test_observer_error_is_input_to_state_bounded(
    levels: list[float], dist: list[float], noise: float, friction_error: float, seed: int
) -> None:
    """Proposition 1 (ISS): after the transient, |e| <= gamma_w1 sup|w1| + gamma_n noise + gamma_f dQ_f.

    w1 = dQ_p/dt + Q_p/tau1 is what the torque model of M18 (001 eq. 14) leaves out; the gains
    gamma are about 3x the largest ratios seen over random runs of the shipped shaft and gains.
    """
    dt, n = 0.005, 600  # 200 Hz, 3 s
    ws, qps, qms = _true_run(levels, dist, 1.0 + friction_error, dt, n)
    assert ws.min() > 5.0  # admissible: the shaft keeps turning one way (no Coulomb crossing)
    meas = ws + np.random.default_rng(seed).uniform(-noise, noise, n)
    obs = Observer(SHIPPED.shaft, SHIPPED.observer, SHIPPED.max_substep)
    assert obs.report.stable
    obs.initialise(float(meas[0]), float(qms[0]))
    e_w, e_q = np.empty(n - 1), np.empty(n - 1)
    for k in range(1, n):
        obs.step(dt, float(meas[k]), float(qms[k]))
        e_w[k - 1] = obs.omega_hat - ws[k]
        e_q[k - 1] = obs.torque_hat - qps[k]
    w1 = float(np.max(np.abs(np.diff(qps) / dt + qps[1:] / SHIPPED.observer.tau1)))
    d_qf = abs(friction_error) * float(SHIPPED.shaft.friction.torque(float(ws.max())))
    after = slice(200, None)  # after 1 s
    assert np.max(np.abs(e_w[after])) <= 0.02 * w1 + 3.0 * noise + 0.5 * d_qf + 0.05
    assert np.max(np.abs(e_q[after])) <= 0.04 * w1 + 5.0 * noise + 3.0 * d_qf + 0.05


@FAST
@given(
    st.lists(
        st.tuples(
            st.floats(-0.05, 0.3, allow_nan=False),  # stamp step [s], may go back
            st.floats(allow_nan=False, allow_infinity=False),
            st.floats(allow_nan=False, allow_infinity=False),
            st.floats(-20.0, 20.0),
        ),
        min_size=1,
        max_size=60,
    )
)
def test_no_output_is_nan_or_infinite_for_any_finite_input(
    samples: list[tuple[float, float, float, float]],
) -> None:
    """Shipped bounds: any finite float; every bound off: |omega|, |Q_m| <= 1e6."""
    for params, limit in ((SHIPPED, math.inf), (UNBOUNDED, 1e6)):
        est = ThrustEstimator(params)
        t = 0.0
        for step, w_raw, q_raw, u in samples:
            t += step
            w, q = (min(limit, max(-limit, x)) for x in (w_raw, q_raw))
            est.update_velocity(t, u)
            e = est.update(t, w, q)
            if e is None:
                continue
            for v in (e.thrust, e.torque, e.omega_hat, e.j_hat, e.u_a_hat, e.thrust_static, e.residual):
                assert math.isfinite(v), (params is SHIPPED, w, q, e)
            assert math.isfinite(e.thrust_ct) or math.isnan(e.thrust_ct)
            t_max, q_max = est.output_limits
            assert abs(e.thrust) <= t_max
            assert abs(e.torque) <= q_max


def _boundaries(cm: object) -> list[float]:
    kq_lo, kq_hi = getattr(cm, "kq_lo"), getattr(cm, "kq_hi")  # noqa: B009
    band = getattr(cm, "blend_band")  # noqa: B009
    return [v for v in (kq_lo, kq_hi, *band) if math.isfinite(v)]


@FAST
@given(
    omega=st.floats(1.0, 200.0),
    direction=st.sampled_from([1.0, -1.0]),
    which=st.integers(0, 3),
    eps=st.floats(-1.0, 1.0),
)
def test_thrust_map_is_continuous_in_kq_across_the_zone_boundaries(
    omega: float, direction: float, which: int, eps: float
) -> None:
    est = ThrustEstimator(SHIPPED)
    tm = est.thrust_map
    w = direction * omega
    cm = tm.curve_map(w)
    borders = _boundaries(cm)
    assert borders, "the shipped curves have a zone 2"
    kq = borders[which % len(borders)]
    rho, d = SHIPPED.propeller.water_density, SHIPPED.propeller.diameter
    c = rho * d**5 * abs(w) * w / (4.0 * math.pi**2)  # Qp_hat of K_Q_hat = 1
    dq = 1e-7 * abs(c)
    q0 = kq * c  # K_Q_hat = kq (M19)
    assert math.isclose(cm.kq_hat(w, q0, rho), kq, rel_tol=1e-9, abs_tol=1e-12)
    a = tm.evaluate(w, q0 + eps * dq)
    b = tm.evaluate(w, q0 - eps * dq)
    # |dT/dQp| <= the largest bounded G_QT (about 1/(D kq_floor)) times a blend factor
    lipschitz = 3.0 * max(abs(x) for x in (cm.gqt_bounded(j) for j in np.linspace(-1.5, 1.1, 200)))
    assert abs(a.thrust - b.thrust) <= lipschitz * 2.0 * abs(eps) * dq + 1e-9 * (1.0 + abs(a.thrust))
    # and in omega_hat at the same boundary: T = c K_T(J) scales with omega^2 on the branches
    dw = 1e-7 * abs(w) * eps
    e, f = tm.evaluate(w + dw, q0), tm.evaluate(w - dw, q0)
    assert abs(e.thrust - f.thrust) <= 1e-4 * (1.0 + abs(a.thrust)) + lipschitz * 1e-6 * abs(q0)


@FAST
@given(q=st.floats(-30.0, 30.0), delta=st.floats(1e-9, 1e-4))
def test_thrust_map_is_continuous_through_zero_speed(q: float, delta: float) -> None:
    tm = ThrustEstimator(SHIPPED).thrust_map
    up, down, zero = tm.evaluate(delta, q), tm.evaluate(-delta, q), tm.evaluate(0.0, q)
    scale = 1.0 + abs(q) * 50.0
    assert abs(up.thrust - down.thrust) <= 1e-2 * scale
    assert abs(up.thrust - zero.thrust) <= 1e-2 * scale
