"""core.torque_noise: the learnt noise of the motor-torque channel (S4)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.torque_noise import TorqueNoise

SHAFT = load_estimator_params(None).shaft


def _run(sigma_q: float, sigma_w: float, seed: int, accelerate: bool = False) -> float:
    """A shaft whose motor torque balances friction, inertia and a smooth propeller torque exactly,
    measured with white noise of ``sigma_q`` [N m] on Q_m and ``sigma_w`` [rad/s] on omega."""
    rng = np.random.default_rng(seed)
    tn = TorqueNoise(SHAFT)
    t, dt = 0.0, 0.005
    for i in range(4000):
        step = dt * (1.0 + 0.1 * rng.uniform(-1.0, 1.0))  # jittered stamps
        t += step
        w = 30.0 + (20.0 * math.sin(0.5 * t) if accelerate else 0.0)
        dw = 10.0 * math.cos(0.5 * t) if accelerate else 0.0
        q_p = 1.5 + 0.3 * math.sin(0.7 * t)
        qm = (q_p + float(SHAFT.friction.torque(w)) + SHAFT.inertia * dw) / SHAFT.gear_ratio
        tn.update(step if i else 0.0, w + rng.normal(0.0, sigma_w), qm + rng.normal(0.0, sigma_q))
    return tn.rms


@pytest.mark.parametrize("sigma_q", [0.05, 0.2, 0.6])
def test_learns_the_white_noise_of_the_torque_channel(sigma_q: float) -> None:
    assert _run(sigma_q, 0.01, seed=2) * SHAFT.gear_ratio == pytest.approx(
        sigma_q * SHAFT.gear_ratio, rel=0.2
    )


def test_a_clean_channel_on_an_accelerating_shaft_reads_little_noise() -> None:
    assert _run(0.0, 0.01, seed=3, accelerate=True) < 0.02


def test_a_restart_keeps_the_learnt_value_and_reset_forgets_it() -> None:
    tn = TorqueNoise(SHAFT)
    assert math.isnan(tn.rms)
    rng = np.random.default_rng(1)
    for i in range(500):
        tn.update(0.005 if i else 0.0, 30.0, 2.0 + rng.normal(0.0, 0.3))
    learnt = tn.rms
    assert learnt > 0.1
    assert tn.update(0.0, 30.0, 50.0) == learnt  # a restart: the jump is not taken as noise
    assert tn.update(0.005, 30.0, 50.0) == learnt
    tn.reset()
    assert math.isnan(tn.rms)


def test_a_quantised_channel_that_starts_steady_still_learns_its_noise() -> None:
    """A drive reporting Q_m in steps of 0.1 N m and omega in whole rad/s: at steady state the first
    residuals are exactly 0, which must not freeze the mean square at 0 (it restarts while it is 0)."""
    tn = TorqueNoise(SHAFT)
    rng = np.random.default_rng(4)
    for i in range(200):
        tn.update(0.005 if i else 0.0, 30.0, 2.0)
    assert tn.rms == 0.0
    for _ in range(1000):
        tn.update(0.005, 30.0, round(2.0 + rng.normal(0.0, 0.3), 1))
    assert tn.rms * SHAFT.gear_ratio == pytest.approx(0.3 * SHAFT.gear_ratio, rel=0.3)


@settings(max_examples=300, deadline=None)
@given(omega=st.floats(-1e4, 1e4), kf1=st.floats(1e-3, 10.0), eps=st.floats(1e-6, 1.0))
def test_the_scalar_friction_is_m12(omega: float, kf1: float, eps: float) -> None:
    shaft = replace(SHAFT, friction=replace(SHAFT.friction, kf1=kf1, epsilon=eps))
    tn = TorqueNoise(SHAFT)
    tn.configure(shaft)
    assert tn.friction(omega) == pytest.approx(float(shaft.friction.torque(omega)), rel=1e-12, abs=1e-12)
