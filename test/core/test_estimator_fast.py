"""ThrustEstimator.update (the per-sample form) against update_reference (the plain form), bit for bit."""

from __future__ import annotations

import dataclasses
import math
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator import config
from thrust_estimator.core.estimator import Estimate, EstimatorParams, ThrustEstimator
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller

PARAMS = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
_SERIES = {"a_t": [0.02, 0.18], "b_t": [0.0, -0.75], "a_q": [0.002, 0.027], "b_q": [0.0, -0.11]}
FOUR_Q = dataclasses.replace(
    PARAMS,
    four_quadrant=FourQuadrantPropeller.from_mapping(
        {"diameter": PARAMS.propeller.diameter, "water_density": 1025.0, "four_quadrant": _SERIES}
    ),
)


def _variant(which: int) -> EstimatorParams:
    """The shipped parameters (0), the dynamic test off (1), a stuck-sensor count and tight output
    limits (2), no C_T baseline (3), wake fractions of the C_T baseline (4)."""
    inp = PARAMS.input
    if which == 1:
        return dataclasses.replace(PARAMS, input=dataclasses.replace(inp, spike_sigmas=math.inf))
    if which == 2:
        tight = dataclasses.replace(inp, stuck_samples=3, max_speed=45.0)
        return dataclasses.replace(PARAMS, input=tight)
    if which == 3:
        return dataclasses.replace(PARAMS, baseline=dataclasses.replace(PARAMS.baseline, enabled=False))
    if which == 4:
        wake = dataclasses.replace(PARAMS.baseline, wake_fraction=0.2, wake_fraction_reverse=0.1)
        return dataclasses.replace(PARAMS, baseline=wake)
    return PARAMS


def _stream(seed: int, n: int) -> list[tuple[object, object, object, float | None]]:
    """(stamp [s], omega, Q_m, surge speed or None) of a shaft run with the faults of real streams:
    +-50 us stamp jitter, omega and torque glitches, torque steps, gaps, duplicates, stamps back
    a little and a lot, non-finite values, stuck readings, np.float64 and int inputs."""
    rng = np.random.default_rng(seed)
    rows: list[tuple[object, object, object, float | None]] = []
    t = 0.0
    q_level = 5.0
    w = 0.0
    stuck = 0
    for i in range(n):
        h = 0.005 + float(rng.uniform(-50e-6, 50e-6))
        t += h
        s: float = round(t * 1e9) * 1e-9
        if rng.random() < 0.01:
            q_level = float(rng.uniform(-20.0, 20.0))  # a torque step of the drive
        q = q_level + 6.0 * math.sin(0.8 * s)
        for _ in range(10):  # the shaft: J dw/dt = Q_m - 0.01 w |w| - 0.05 w (M11, a simple load)
            w += 0.1 * h * (q - 0.01 * w * abs(w) - 0.05 * w) / PARAMS.shaft.inertia
        omega = w + float(rng.normal(0.0, 0.02))
        q = q + float(rng.normal(0.0, 0.05))
        u: float | None = float(rng.normal(0.5, 1.0)) if i % 5 == 0 else None
        fault = rng.random()
        row: tuple[object, object, object, float | None] = (s, omega, q, u)
        if fault < 0.02:
            row = (s, omega + float(rng.choice([-1.0, 1.0])) * float(rng.uniform(2.0, 80.0)), q, u)
        elif fault < 0.04:
            row = (s, omega, q + float(rng.uniform(-40.0, 40.0)), u)
        elif fault < 0.045:
            t += float(rng.uniform(0.05, 0.3))  # a gap (or a step a little under max_gap)
        elif fault < 0.05:
            row = (s - float(rng.choice([0.002, 0.02, 2.0])), omega, q, u)  # back: out of order / far
        elif fault < 0.055 and rows:
            row = (rows[-1][0], omega, q, u)  # duplicate
        elif fault < 0.06:
            row = (s, float(rng.choice([math.nan, math.inf])), q, u)
        elif fault < 0.065:
            row = (np.float64(s), np.float64(omega), round(q), u)
        elif fault < 0.07 and rows:
            stuck = 6
        if stuck and rows:
            stuck -= 1
            row = (row[0], rows[-1][1], row[2], u)  # a frozen (stuck) reading
        rows.append(row)
    return rows


def _key(e: Estimate | None) -> bytes:
    if e is None:
        return b"-"
    assert type(e.zone) is int
    assert type(e.reinitialised) is bool
    return struct.pack("<10d?", *e[:6], float(e.zone), *e[7:10], e.reinitialised)


def _state(est: ThrustEstimator) -> bytes:
    """Everything update reads or writes besides the estimate, as bits (NaN equal to NaN)."""
    dyn, obs, stamps = est._dyn, est.observer, est._stamps
    values: list[object] = [
        obs.omega_hat,
        obs.torque_hat,
        obs.residual,
        obs._n_hat,
        obs._omega_in,
        obs._qm_in,
        obs.initialised,
        stamps.last_stamp,
        stamps.dt,
        est._spikes.last,
        est._same,
        est._held,
        dyn.omega_last,
        dyn.q_last,
        dyn.slope,
        dyn.q_bar,
        dyn.pending,
        dyn.last_rejected,
        dyn.held_time,
        tuple(dyn._loads),
        tuple(dyn._torques),
        dyn.omega_scale.median,
        dyn.omega_scale._n,
        dyn.torque_scale.median,
        dyn.torque_scale._n,
    ]
    return repr([struct.pack("<d", v) if isinstance(v, float) else v for v in values]).encode()


@given(st.integers(0, 2**32 - 1), st.sampled_from([0, 1, 2, 3, 4]))
def test_update_is_update_reference_bit_for_bit(seed: int, which: int) -> None:
    params = _variant(which)
    fast, ref = ThrustEstimator(params), ThrustEstimator(params)
    for k, (stamp, omega, q, u) in enumerate(_stream(seed, 600)):
        if k == 300:  # new parameters mid-stream: the fast form's constants follow them
            for est in (fast, ref):
                est.reconfigure(_variant((which + 2) % 5))
        if u is not None:
            assert fast.update_velocity(stamp, u) == ref.update_velocity(stamp, u)  # type: ignore[arg-type]
        a = fast.update(stamp, omega, q)  # type: ignore[arg-type]
        b = ref.update_reference(stamp, omega, q)  # type: ignore[arg-type]
        assert _key(a) == _key(b)
        assert _state(fast) == _state(ref)
    assert fast.counters == ref.counters
    assert fast.stuck == ref.stuck
    assert fast.last_stamp == ref.last_stamp


def test_the_random_streams_reach_every_counter_and_mostly_the_fast_form(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The property above is worth what its streams exercise: every counter but velocity_rejected
    and spike_restart, and most samples through the inlined form (not the reference it falls back to)."""
    plain = ThrustEstimator.update_reference
    calls = [0]

    def counted(self: ThrustEstimator, *args: float) -> Estimate | None:
        calls[0] += 1
        return plain(self, *args)

    monkeypatch.setattr(ThrustEstimator, "update_reference", counted)
    seen: dict[str, int] = {}
    n = 4000
    for which in (0, 2):
        est = ThrustEstimator(_variant(which))
        for stamp, omega, q, u in _stream(7, n):
            if u is not None:
                est.update_velocity(stamp, u)  # type: ignore[arg-type]
            est.update(stamp, omega, q)  # type: ignore[arg-type]
        for k, v in est.counters.items():
            seen[k] = seen.get(k, 0) + v
    assert {k for k, v in seen.items() if v == 0} <= {"velocity_rejected", "spike_restart"}
    assert calls[0] < 0.3 * 2 * n


_BASELINES = [ThrustEstimator(_variant(0))._baselines, ThrustEstimator(FOUR_Q)._baselines]


@given(
    st.sampled_from([0, 1]),
    st.one_of(st.floats(-8.0, 8.0), st.sampled_from([0.0, -0.0])),
    st.one_of(st.floats(-300.0, 300.0), st.sampled_from([0.0, -0.0, 1e-300, -1e-300])),
)
def test_ct_fast_is_ct_bit_for_bit(which: int, u_a: float, omega: float) -> None:
    base = _BASELINES[which]
    a, b = base.ct_fast(u_a, omega), base.ct(u_a, omega)
    assert a == b or (math.isnan(a) and math.isnan(b))
    assert math.copysign(1.0, a) == math.copysign(1.0, b)
