"""Tests of the observer M17-M18 (001 eq. 15-16), its discretisation and check_gains.

The plant in these tests is a shaft written out here (M11 with the M12 friction,
RK4 on a fine grid), with a PRESCRIBED propeller torque, so nothing depends on
the plant package.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.observer import (
    CACHE_SIZE,
    SUBSTEP_SLACK,
    GainReport,
    Observer,
    ShaftObserverGains,
    check_gains,
    linear_step_matrices,
)
from thrust_estimator.core.shaft import Friction, Shaft

# 001 Table II and the paper's gains
PAPER_SHAFT = Shaft(6.07e-3, 1.0, Friction(0.397, 9.28e-3, 6.61e-3, 8.94e-2, 1.0e-3))
PAPER_GAINS = ShaftObserverGains(3.0, 80.0, 10.0)
# another shaft: heavier, geared, other friction (Coulomb 4x smaller and smoother, viscous 5x)
OTHER_SHAFT = Shaft(0.02, 2.0, Friction(0.1, 0.05, 0.02, 0.2, 1.0e-2))
OTHER_GAINS = ShaftObserverGains(8.0, 300.0, 5.0)

Signal = Callable[[float], float]


def _friction(shaft: Shaft, w: float) -> float:
    f = shaft.friction
    return f.kf1 * (2.0 / math.pi) * math.atan(w / f.epsilon) + f.kf2 * w + f.kf3 * math.atan(f.kf4 * w)


def _joint_rk4(
    shaft: Shaft,
    gains: ShaftObserverGains,
    qm: Signal,
    qp: Signal,
    t_end: float,
    h: float,
    w0: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Plant omega (M11) and the CONTINUOUS observer (M17-M18), one RK4 on a fine grid.

    Returns t, omega, omega_hat, Qp_hat; the observer starts as Observer.initialise does.
    """
    jm, r = shaft.inertia, shaft.gear_ratio
    l1, l2, tau1 = gains.l1, gains.l2, gains.tau1
    fr = shaft.friction
    c1, kf2, kf3, kf4, eps = fr.kf1 * 2.0 / math.pi, fr.kf2, fr.kf3, fr.kf4, fr.epsilon
    atan = math.atan

    def f(t: float, w: float, wh: float, qh: float) -> tuple[float, float, float]:
        q_m = r * qm(t)
        e = w - wh
        dw = (q_m - qp(t) - c1 * atan(w / eps) - kf2 * w - kf3 * atan(kf4 * w)) / jm
        dwh = (q_m - qh - c1 * atan(wh / eps) - kf2 * wh - kf3 * atan(kf4 * wh) + l1 * e) / jm
        return dw, dwh, -qh / tau1 - l2 * e

    n = round(t_end / h)
    out = np.empty((n + 1, 3))
    w, wh, qh = w0, w0, r * qm(0.0) - _friction(shaft, w0)
    out[0] = (w, wh, qh)
    h2 = h / 2.0
    for i in range(n):
        t = i * h
        a1, b1, c1_ = f(t, w, wh, qh)
        a2, b2, c2 = f(t + h2, w + h2 * a1, wh + h2 * b1, qh + h2 * c1_)
        a3, b3, c3 = f(t + h2, w + h2 * a2, wh + h2 * b2, qh + h2 * c2)
        a4, b4, c4 = f(t + h, w + h * a3, wh + h * b3, qh + h * c3)
        w += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        wh += h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        qh += h / 6.0 * (c1_ + 2.0 * c2 + 2.0 * c3 + c4)
        out[i + 1] = (w, wh, qh)
    t_arr = np.arange(n + 1) * h
    return t_arr, out[:, 0], out[:, 1], out[:, 2]


def _run_sampled(
    shaft: Shaft, gains: ShaftObserverGains, t: np.ndarray, w: np.ndarray, qm: Signal, every: int, **kw: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    obs = Observer(shaft, gains, **kw)
    idx = np.arange(0, t.size, every)
    wh = np.empty(idx.size)
    qh = np.empty(idx.size)
    obs.initialise(float(w[0]), qm(0.0))
    wh[0], qh[0] = obs.omega_hat, obs.torque_hat
    for k in range(1, idx.size):
        i, i0 = idx[k], idx[k - 1]
        wh[k], qh[k] = obs.step(float(t[i] - t[i0]), float(w[i]), qm(float(t[i])))
    return idx, wh, qh


# ---------------------------------------------------------------------------
# gains
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"l1": math.nan, "l2": 80.0, "tau1": 10.0}, "l1"),
        ({"l1": 3.0, "l2": 0.0, "tau1": 10.0}, "l2"),
        ({"l1": 3.0, "l2": -5.0, "tau1": 10.0}, "l2"),
        ({"l1": 3.0, "l2": 80.0, "tau1": 0.0}, "tau1"),
        ({"l1": 3.0, "l2": 80.0, "tau1": math.inf}, "tau1"),
    ],
)
def test_gains_refuse_bad_values(kwargs: dict[str, float], name: str) -> None:
    with pytest.raises(ParameterError) as err:
        ShaftObserverGains(**kwargs)
    assert err.value.name == name


def test_gains_from_mapping_names_the_yaml_path() -> None:
    assert ShaftObserverGains.from_mapping({"l1": 3, "l2": 80, "tau1": 10}) == PAPER_GAINS
    with pytest.raises(ParameterError, match=r"^observer\.l2 = -1"):
        ShaftObserverGains.from_mapping({"l1": 3, "l2": -1, "tau1": 10})
    with pytest.raises(ParameterError, match=r"^observer\.tau1 = None: is required"):
        ShaftObserverGains.from_mapping({"l1": 3, "l2": 80})


def test_paper_gains_are_stable_with_the_poles_of_the_linear_error_dynamics() -> None:
    rep = check_gains(PAPER_SHAFT, PAPER_GAINS)
    assert isinstance(rep, GainReport)
    assert rep.stable
    jm, kf2 = PAPER_SHAFT.inertia, PAPER_SHAFT.friction.kf2
    a = np.array([[-(kf2 + 3.0) / jm, -1.0 / jm], [80.0, -0.1]])
    want = np.sort(np.linalg.eigvals(a).real)
    got = np.sort([p.real for p in rep.poles])
    np.testing.assert_allclose(got, want, rtol=1e-12)
    # the fast pole "near -500 1/s" of the brief; the slow one near -28 1/s
    assert -480.0 < got[0] < -460.0
    assert -29.0 < got[1] < -27.0
    # at omega_hat = 0 the Coulomb slope makes it ~ -(alpha + kf2 + l1)/J_m
    alpha = PAPER_SHAFT.friction.sector_bound()
    assert min(p.real for p in rep.poles_stiff) == pytest.approx(-(alpha + kf2 + 3.0) / jm, rel=1e-3)
    # leak of the torque model: (kf2 + l1) / (kf2 + l1 + l2 tau1)
    assert rep.torque_bias == pytest.approx(3.00928 / (3.00928 + 800.0))
    assert "stable" in rep.summary()


def test_unstable_l1_is_refused_naming_the_trace_condition() -> None:
    jm, kf2 = PAPER_SHAFT.inertia, PAPER_SHAFT.friction.kf2
    bound = -kf2 - jm / 10.0
    with pytest.raises(ParameterError) as err:
        check_gains(PAPER_SHAFT, ShaftObserverGains(bound - 1e-6, 80.0, 10.0))
    assert err.value.name == "observer.l1"
    assert "S1" in err.value.rule
    # just inside the exact bound it is stable (MODEL.md's l1 > -kf2 is only sufficient) ...
    rep = check_gains(PAPER_SHAFT, ShaftObserverGains(bound + 1e-4, 80.0, 10.0))
    assert all(p.real < 0 for p in rep.poles)
    # ... but Proposition 1 cannot be shown there (A5 needs l1 > -kf2)
    assert not rep.prop1_holds
    assert "A5" in rep.prop1_reason


def test_unstable_l2_is_refused_naming_the_determinant_condition() -> None:
    jm, kf2, tau1 = PAPER_SHAFT.inertia, PAPER_SHAFT.friction.kf2, 0.01
    l1 = -kf2 - 0.5 * jm / tau1  # trace fine, kf2 + l1 < 0
    s2 = -(kf2 + l1) / tau1
    with pytest.raises(ParameterError) as err:
        check_gains(PAPER_SHAFT, ShaftObserverGains(l1, 0.9 * s2, tau1))
    assert err.value.name == "observer.l2"
    assert "S2" in err.value.rule
    rep = check_gains(PAPER_SHAFT, ShaftObserverGains(l1, 1.1 * s2, tau1))
    assert all(p.real < 0 for p in rep.poles)


def test_stability_boundary_matches_the_eigenvalues() -> None:
    """Refused exactly when an eigenvalue of the linearised error matrix is in the right half-plane."""
    rng = np.random.default_rng(4)
    jm, kf2 = OTHER_SHAFT.inertia, OTHER_SHAFT.friction.kf2
    for _ in range(200):
        l1 = float(rng.uniform(-0.5, 1.0))
        l2 = float(10 ** rng.uniform(-3, 3))
        tau1 = float(10 ** rng.uniform(-2, 2))
        a = np.array([[-(kf2 + l1) / jm, -1.0 / jm], [l2, -1.0 / tau1]])
        stable = bool(np.all(np.linalg.eigvals(a).real < 0))
        try:
            check_gains(OTHER_SHAFT, ShaftObserverGains(l1, l2, tau1))
            refused = False
        except ParameterError:
            refused = True
        assert refused == (not stable), (l1, l2, tau1)


def test_proposition_1_reproduces_the_papers_example_bounds() -> None:
    """001 §V: with its kappa, mu the conditions read l1 > 4.1e-2 + 3.5e-12 l2, 0 < l2 < 5e20."""
    a = PAPER_SHAFT.friction.sector_bound() / PAPER_SHAFT.inertia
    kappa = 1.0 / (3.5e-12 * a**2)
    mu = 1.0 / (2.0 * kappa * (0.041 + 9.28e-3))  # makes -kf2 + 1/(2 mu kappa) = 4.1e-2
    rep = check_gains(PAPER_SHAFT, PAPER_GAINS, kappa=kappa, mu=mu)
    assert rep.a4_bound == pytest.approx(5.0e20, rel=0.02)
    assert rep.a5_bound == pytest.approx(0.041 + 3.5e-12 * 80.0, rel=1e-6)
    assert rep.prop1_holds
    # the certificate: P1 > 0, q1 > 0, q2 > 0 (001 eq. 41-44)
    assert rep.p11 > 0
    assert rep.p11 * rep.p22 - rep.p12**2 > 0
    assert rep.q1 > 0
    assert rep.q2 > 0


def test_proposition_1_certificate_found_for_other_shafts() -> None:
    for shaft, gains in ((PAPER_SHAFT, PAPER_GAINS), (OTHER_SHAFT, OTHER_GAINS)):
        rep = check_gains(shaft, gains)
        assert rep.prop1_holds, rep.prop1_reason
        assert gains.l1 > rep.a5_bound
        assert gains.l2 < rep.a4_bound
        assert rep.mu < 2.0 / shaft.inertia


def test_proposition_1_fails_for_a_given_kappa_that_is_too_small() -> None:
    rep = check_gains(PAPER_SHAFT, PAPER_GAINS, kappa=1e-12)
    assert not rep.prop1_holds
    assert rep.prop1_reason.startswith("A4")
    with pytest.raises(ParameterError, match=r"^mu = "):
        check_gains(PAPER_SHAFT, PAPER_GAINS, mu=3.0 / PAPER_SHAFT.inertia)


# ---------------------------------------------------------------------------
# exact step matrices
# ---------------------------------------------------------------------------


def _expm(m: np.ndarray) -> np.ndarray:
    s = max(0, math.ceil(math.log2(max(float(np.abs(m).sum(axis=1).max()), 1e-300))) + 4)
    a = m / 2.0**s
    e = np.eye(m.shape[0])
    term = np.eye(m.shape[0])
    for k in range(1, 30):
        term = term @ a / k
        e = e + term
    for _ in range(s):
        e = e @ e
    return e


@pytest.mark.parametrize(
    "a",
    [
        (-495.8, -164.7, 80.0, -0.1),  # the paper's observer: real poles
        (-2.0, 1.0, -1.0, 0.0),  # double eigenvalue -1
        (-1.0, -20.0, 20.0, -1.0),  # complex pair
        (-3.0, 1.0, -1.0, -1.0),  # double eigenvalue -2, not diagonalisable
        (-4.2e4, -164.7, 80.0, -0.1),  # stiff
    ],
)
@pytest.mark.parametrize("h", [1e-6, 1e-3, 5e-3, 2e-2])
def test_linear_step_matrices_match_the_augmented_matrix_exponential(
    a: tuple[float, float, float, float], h: float
) -> None:
    big = np.zeros((6, 6))
    big[:2, :2] = np.array(a).reshape(2, 2) * h
    big[:2, 2:4] = np.eye(2) * h
    big[2:4, 4:6] = np.eye(2)
    ref = _expm(big)
    e, p, k = linear_step_matrices(a, h)
    for got, want in ((e, ref[:2, :2]), (p, ref[:2, 2:4]), (k, ref[:2, 4:6])):
        np.testing.assert_allclose(
            np.array(got).reshape(2, 2), want, rtol=1e-7, atol=1e-12 * np.abs(want).max()
        )


# ---------------------------------------------------------------------------
# the observer on simulated data
# ---------------------------------------------------------------------------


def test_friction_is_the_shaft_friction() -> None:
    obs = Observer(OTHER_SHAFT, OTHER_GAINS)
    for w in (-50.0, -0.01, 0.0, 1e-4, 3.0, 80.0):
        assert obs.friction(w) == pytest.approx(float(OTHER_SHAFT.friction.torque(w)), rel=1e-12, abs=1e-15)


def test_initialise_from_motor_torque_minus_friction() -> None:
    obs = Observer(OTHER_SHAFT, OTHER_GAINS)
    assert not obs.initialised
    obs.step(0.005, 20.0, 1.5)  # not initialised: initialises
    assert obs.initialised
    assert obs.omega_hat == 20.0
    assert obs.torque_hat == pytest.approx(2.0 * 1.5 - float(OTHER_SHAFT.friction.torque(20.0)))
    with pytest.raises(ValueError, match="dt"):
        obs.step(0.0, 20.0, 1.5)
    obs.reset()
    assert not obs.initialised


def _step_and_ramp(t: float) -> float:
    """A propeller torque step at 1 s and a ramp from 2 s to 3 s [N m]."""
    q = 0.6 if t < 1.0 else 1.6
    if t > 2.0:
        q += 0.8 * min(t - 2.0, 1.0)
    return q


def _qm_speed_up(t: float) -> float:
    return 1.0 + 0.8 * t + 0.3 * math.sin(3.0 * t)


def test_observer_tracks_a_torque_step_and_ramp() -> None:
    t, w, _, _ = _joint_rk4(PAPER_SHAFT, PAPER_GAINS, _qm_speed_up, _step_and_ramp, 4.0, 1e-4, 30.0)
    assert w.min() > 10.0
    idx, wh, qh = _run_sampled(PAPER_SHAFT, PAPER_GAINS, t, w, _qm_speed_up, 50)  # 5 ms
    qp = np.array([_step_and_ramp(float(x)) for x in t[idx]])
    ts = t[idx]
    settled = ((ts > 1.3) & (ts < 2.0)) | (ts > 3.3)
    # after the step: the leak bias of the torque model (0.37 %) and nothing else
    assert np.max(np.abs(qh[settled] - qp[settled]) / qp[settled]) < 0.01
    # during the ramp (r = 0.8 N m/s) the steady lag of the linear error dynamics:
    # e2 = -(A^-1)_22 (r + Q_p/tau1) = (kf2 + l1) (r + Q_p/tau1) / ((kf2 + l1)/tau1 + l2)
    ramp = (ts > 2.3) & (ts < 3.0)
    k = PAPER_SHAFT.friction.kf2 + PAPER_GAINS.l1
    lag = k * (0.8 + qp[ramp] / PAPER_GAINS.tau1) / (k / PAPER_GAINS.tau1 + PAPER_GAINS.l2)
    np.testing.assert_allclose(qp[ramp] - qh[ramp], lag, atol=2e-3)
    # shortly after the step the estimate has moved most of the way (slow pole ~ 28 1/s)
    i = int(np.argmin(np.abs(ts - 1.15)))
    assert (qh[i] - 0.6) / 1.0 > 0.9
    # omega_hat: the step kicks e1 by at most dQ / (kf2 + l1) = 0.33 rad/s, else it is tight
    assert np.max(np.abs(wh - w[idx])) < 1.0 / (PAPER_SHAFT.friction.kf2 + PAPER_GAINS.l1)
    assert np.max(np.abs(wh - w[idx])[settled]) < 0.02


@pytest.mark.parametrize("every", [10, 50, 200])  # dt = 1, 5, 20 ms
def test_any_dt_agrees_with_the_continuous_observer(every: int) -> None:
    """Away from omega = 0: dt = 1, 5, 20 ms against RK4 of the continuous M17-M18 at 0.1 ms."""

    def qp(t: float) -> float:
        return 0.8 + 0.4 * math.sin(1.3 * t)

    def qm(t: float) -> float:
        return 1.5 + 1.0 * math.sin(0.9 * t)

    t, w, wh_ref, qh_ref = _joint_rk4(OTHER_SHAFT, OTHER_GAINS, qm, qp, 4.0, 1e-4, 20.0)
    assert w.min() > 5.0
    idx, wh, qh = _run_sampled(OTHER_SHAFT, OTHER_GAINS, t, w, qm, every)
    # stated tolerance: 1e-3 N m on Qp_hat (0.1 % of the torque), 2e-3 rad/s on omega_hat
    # (the rest is the first-order hold of omega between samples, at dt = 20 ms)
    assert np.max(np.abs(qh - qh_ref[idx])) < 1e-3
    assert np.max(np.abs(wh - wh_ref[idx])) < 2e-3


def _qm_reversal(t: float) -> float:
    return 1.8 * math.sin(2.0 * t)


def _qp_reversal(t: float) -> float:
    return 0.3 * math.sin(2.0 * t - 0.4)


@functools.cache
def _reversal_reference() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    # 20 us grid: RK4 stays stable on the Coulomb slope (alpha / J_m ~ 4e4 1/s)
    return _joint_rk4(PAPER_SHAFT, PAPER_GAINS, _qm_reversal, _qp_reversal, 3.4, 2e-5, 0.0)


@pytest.mark.parametrize("every", [25, 250, 1000])  # dt = 0.5, 5, 20 ms on a 20 us grid
def test_bounded_and_close_with_omega_through_zero(every: int) -> None:
    """omega reverses twice; the Coulomb term (slope 4e4 1/s at 0) must not upset any dt."""
    t, w, wh_ref, qh_ref = _reversal_reference()
    assert w.min() < -5.0
    assert w.max() > 5.0
    assert np.count_nonzero(np.diff(np.sign(w[t > 0.2]))) >= 2
    idx, wh, qh = _run_sampled(PAPER_SHAFT, PAPER_GAINS, t, w, _qm_reversal, every)
    assert np.all(np.isfinite(wh))
    assert np.all(np.isfinite(qh))
    # bounded: never beyond the torques in play (|Q_m| <= 1.8, |Q_f| <= 0.41)
    assert np.max(np.abs(qh)) < 2.5
    err_q = np.abs(qh - qh_ref[idx])
    err_w = np.abs(wh - wh_ref[idx])
    # stated tolerances: through the Coulomb switch the implicit friction shifts it by
    # at most one sub-step: <= 0.08 N m right after a reversal, <= 0.03 N m elsewhere
    assert np.max(err_q) < 0.08
    assert np.max(err_w) < 0.5
    far = np.abs(w[idx]) > 3.0
    assert np.max(err_q[far]) < 0.03


def test_another_shaft_and_friction_are_tracked() -> None:

    def qp(t: float) -> float:
        return 2.0 + (1.0 if t > 1.0 else 0.0)

    def qm(t: float) -> float:
        return 2.5 + 0.5 * t

    t, w, _, _ = _joint_rk4(OTHER_SHAFT, OTHER_GAINS, qm, qp, 3.0, 1e-4, 10.0)
    idx, _wh, qh = _run_sampled(OTHER_SHAFT, OTHER_GAINS, t, w, qm, 50)
    ts = t[idx]
    tail = ts > 1.5
    want = np.array([qp(float(x)) for x in ts[tail]])
    bias = check_gains(OTHER_SHAFT, OTHER_GAINS).torque_bias
    np.testing.assert_allclose(qh[tail], want * (1.0 - bias), rtol=0.01)


def test_reconfigure_keeps_the_state_and_refuses_unstable_gains() -> None:
    obs = Observer(PAPER_SHAFT, PAPER_GAINS)
    obs.initialise(25.0, 1.2)
    obs.step(0.005, 25.1, 1.2)
    state = (obs.omega_hat, obs.torque_hat)
    obs.reconfigure(OTHER_SHAFT, OTHER_GAINS)
    assert (obs.omega_hat, obs.torque_hat) == state
    assert obs.shaft is OTHER_SHAFT
    with pytest.raises(ParameterError):
        obs.reconfigure(PAPER_SHAFT, ShaftObserverGains(-5.0, 80.0, 10.0))
    assert obs.shaft is OTHER_SHAFT
    assert obs.gains is OTHER_GAINS
    assert (obs.omega_hat, obs.torque_hat) == state
    with pytest.raises(ParameterError, match=r"observer\.max_substep"):
        Observer(PAPER_SHAFT, PAPER_GAINS, max_substep=0.0)


@pytest.mark.parametrize("shaft", [PAPER_SHAFT, OTHER_SHAFT])
def test_inline_friction_matches_m12(shaft: Shaft) -> None:
    """The N(omega) that step evaluates (inside _solve_friction) is M12 of Friction.torque less kf2 omega.

    _solve_friction returns the root w of w + c N(w) = a0 and N(w) in the hot loop's own form;
    both are held against the reference M12 over omega through 0 and c from 0 to stiff.
    """
    obs = Observer(shaft, PAPER_GAINS if shaft is PAPER_SHAFT else OTHER_GAINS)
    kf2 = shaft.friction.kf2
    targets = np.concatenate((np.linspace(-80.0, 80.0, 401), [-1e-4, -1e-6, 0.0, 1e-6, 1e-4]))
    for c in (0.0, 1e-3, 0.1, 5.0):
        for a0 in targets:
            w, n_w = obs._solve_friction(float(a0), c, float(a0))
            ref = float(shaft.friction.torque(w)) - kf2 * w
            assert n_w == pytest.approx(ref, rel=1e-12, abs=1e-15)
            assert w + c * ref == pytest.approx(float(a0), rel=1e-9, abs=1e-9 * shaft.friction.epsilon)
    for w in (-50.0, -0.01, 0.0, 1e-4, 3.0, 80.0):
        assert obs.nonlinear_friction(w) == float(shaft.friction.torque(w)) - kf2 * w
        assert obs.friction(w) == float(shaft.friction.torque(w))


def _reference_step(obs: Observer, ref: Observer, dt_ns: int, omega: float, qm: float) -> None:
    """Step ``ref`` with the matrices of linear_step_matrices, for the same sub-steps as ``obs``."""
    n, *_ = obs.step_matrices(dt_ns)
    e, p, k = linear_step_matrices(ref._a, dt_ns * 1e-9 / n)
    ref._cache[dt_ns] = (n, e, p, k)
    ref.step_ns(dt_ns, omega, qm)


@pytest.mark.parametrize("jitter_ns", [0, 1_000, 50_000, 2_000_000])
def test_jittered_steps_match_the_reference_matrices(jitter_ns: int) -> None:
    """Stamps 5 ms apart +- jitter: closed-form matrices (cached by the ns step) as the reference."""
    rng = np.random.default_rng(7)
    obs = Observer(PAPER_SHAFT, PAPER_GAINS)
    ref = Observer(PAPER_SHAFT, PAPER_GAINS)
    obs.initialise(20.0, 1.0)
    ref.initialise(20.0, 1.0)
    for i in range(400):
        dt_ns = 5_000_000 + int(rng.integers(-jitter_ns, jitter_ns + 1))
        w = 20.0 + 25.0 * math.sin(0.02 * i)  # through 0 and back
        q = 0.5 * math.sin(0.02 * i + 0.3)
        obs.step_ns(dt_ns, w, q)
        _reference_step(obs, ref, dt_ns, w, q)
        assert obs.omega_hat == pytest.approx(ref.omega_hat, rel=1e-10, abs=1e-10)
        assert obs.torque_hat == pytest.approx(ref.torque_hat, rel=1e-10, abs=1e-10)


def test_the_matrix_cache_is_bounded_and_does_not_change_results() -> None:
    """Thousands of distinct steps: the cache keeps CACHE_SIZE, and a cold observer agrees bit for bit."""
    rng = np.random.default_rng(3)
    steps = [5_000_000 + int(x) for x in rng.integers(-50_000, 50_001, 3000)]
    hot = Observer(PAPER_SHAFT, PAPER_GAINS)
    hot.initialise(10.0, 0.5)
    for i, dt_ns in enumerate(steps):
        hot.step_ns(dt_ns, 10.0 + math.sin(0.01 * i), 0.5)
    assert len(hot._cache) == CACHE_SIZE
    for i, dt_ns in enumerate(steps[-10:]):
        cold = Observer(PAPER_SHAFT, PAPER_GAINS)
        assert cold.step_matrices(dt_ns) == hot.step_matrices(dt_ns)
        assert steps[-10 + i] in hot._cache


def test_step_in_seconds_is_the_step_to_the_nanosecond() -> None:
    a = Observer(PAPER_SHAFT, PAPER_GAINS)
    b = Observer(PAPER_SHAFT, PAPER_GAINS)
    for obs in (a, b):
        obs.initialise(15.0, 0.8)
    t0 = 1000.0  # stamps in float seconds: each dt carries a different rounding
    for i in range(1, 50):
        dt = (t0 + i * 0.005) - (t0 + (i - 1) * 0.005)
        a.step(dt, 15.0 + 0.1 * i, 0.8)
        b.step_ns(5_000_000, 15.0 + 0.1 * i, 0.8)
    assert (a.omega_hat, a.torque_hat) == (b.omega_hat, b.torque_hat)


@given(
    st.integers(0, 2**32 - 1),
    st.sampled_from([0, 1, 50_000, 2_000_000]),
    st.sampled_from([5_000_000, 1_000_000, 20_000_000]),
)
def test_step_ns_is_step_ns_reference_bit_for_bit(seed: int, jitter_ns: int, period_ns: int) -> None:
    """The inlined one-sub-step form against the plain form: random steps (one and several
    sub-steps), omega through 0 and exactly 0, +-0.0 inputs, torque steps; the states are equal bit
    for bit after every step."""
    rng = np.random.default_rng(seed)
    fast = Observer(PAPER_SHAFT, PAPER_GAINS)
    ref = Observer(PAPER_SHAFT, PAPER_GAINS)
    for i in range(300):
        dt_ns = max(1, period_ns + int(rng.integers(-jitter_ns, jitter_ns + 1)))
        w = float(rng.choice([0.0, -0.0, 30.0 * math.sin(0.03 * i) + float(rng.normal(0.0, 0.5))]))
        q = float(rng.choice([0.0, -0.0, float(rng.uniform(-2.0, 2.0))]))
        a = fast.step_ns(dt_ns, w, q)
        b = ref.step_ns_reference(dt_ns, w, q)
        assert [math.copysign(1.0, x) for x in a] == [math.copysign(1.0, x) for x in b]
        assert a == b
        assert (fast._n_hat, fast.residual, fast._omega_in, fast._qm_in) == (
            ref._n_hat,
            ref.residual,
            ref._omega_in,
            ref._qm_in,
        )


@given(st.integers(1, 100_000_000))
def test_substep_count_is_the_least_within_the_slack(dt_ns: int) -> None:
    """n of step_matrices is max(1, ceil(dt / (SUBSTEP_SLACK max_substep) - 1e-9)) (P[0][0] > 0 here)."""
    obs = Observer(PAPER_SHAFT, PAPER_GAINS)
    n, _, p, _ = obs.step_matrices(dt_ns)
    assert n == max(1, math.ceil(dt_ns * 1e-9 / (SUBSTEP_SLACK * obs.max_substep) - 1e-9))
    assert p[0] > 0.0
