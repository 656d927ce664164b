"""core.pipeline: the one per-sample path of the estimator node and replay, smoothed estimate included."""

from __future__ import annotations

import math

import numpy as np

from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.pipeline import SamplePipeline
from thrust_estimator.core.smoothing import OutputFilter, OutputParams
from thrust_estimator.core.speed_aid import build_estimator

SEC = 1_000_000_000
T0 = 1_700_000_000 * SEC


def _real_stream(seed: int, n: int = 600) -> list[tuple[int, float, float]]:
    """About 200 Hz with +-50 us stamp jitter, noisy torque, lost samples, a 0.4 s gap, a duplicate,
    an out-of-order stamp, an omega glitch, a non-finite torque and a negative stamp."""
    rng = np.random.default_rng(seed)
    stamp, out = T0, []
    for k in range(n):
        stamp += 5_000_000 + int(rng.integers(-50_000, 50_001))
        if rng.random() < 0.05:  # a lost sample
            continue
        if k == n // 2:
            stamp += 400_000_000
        omega = 30.0 + 2.0 * math.sin(k / 50.0) + rng.normal(0.0, 0.05)
        out.append((stamp, omega, 2.2 + 0.3 * math.sin(k / 50.0) + rng.normal(0.0, 0.2)))
    out[60] = (out[59][0], *out[60][1:])
    out[90] = (out[89][0] - 1_000, *out[90][1:])
    out[120] = (out[120][0], 5.0 * out[120][1], out[120][2])
    out[150] = (out[150][0], out[150][1], math.nan)
    out[170] = (-5_000_000, *out[170][1:])
    return out


def _params(tau: float) -> OutputParams:
    return OutputParams(smoothing_time_constant=tau)


def test_the_pipeline_smooths_as_an_output_filter_beside_it_bit_for_bit() -> None:
    """The smoothed estimate held by the pipeline is what an OutputFilter fed each estimate gives,
    on a stream with jitter, losses, a gap (restart), drops and a glitch; no value without an estimate."""
    params = load_estimator_params(None)
    pipe = SamplePipeline(build_estimator(params), output=OutputFilter(_params(0.05)))
    alone = build_estimator(params)
    beside = OutputFilter(_params(0.05))
    t0 = _real_stream(1)[0][0]
    smoothed = 0
    for stamp, omega, torque in _real_stream(1):
        est = pipe.state(stamp, omega, torque)
        ref = None if stamp < 0 else alone.update((stamp - t0) * 1e-9, omega, torque)
        assert (est is None) == (ref is None)
        if est is None or ref is None:
            continue
        assert (est.thrust, est.torque) == (ref.thrust, ref.torque)
        want = beside.update(stamp, ref.thrust, ref.torque, ref.reinitialised)
        assert want is not None
        assert (pipe.output.thrust, pipe.output.torque) == want
        smoothed += 1
    assert smoothed > 500
    assert pipe.output.noise == beside.noise
    counters = pipe.counters
    assert counters["negative_stamp"] == 1
    assert counters["gap"] >= 1


def test_smoothing_off_leaves_no_smoothed_value_and_still_measures_the_noise() -> None:
    pipe = SamplePipeline(build_estimator(load_estimator_params(None)))
    assert not pipe.output.smoothing
    for stamp, omega, torque in _real_stream(2):
        pipe.state(stamp, omega, torque)
    assert math.isnan(pipe.output.thrust)
    assert math.isnan(pipe.output.torque)
    assert math.isfinite(pipe.output.noise)


def test_reset_restarts_the_estimator_and_the_smoothing_and_keeps_the_counters() -> None:
    pipe = SamplePipeline(build_estimator(load_estimator_params(None)), output=OutputFilter(_params(1.0)))
    stream = _real_stream(3)
    for stamp, omega, torque in stream[:100]:
        pipe.state(stamp, omega, torque)
    counted = pipe.counters
    pipe.reset()
    assert math.isnan(pipe.output.noise)
    stamp, omega, torque = stream[100]
    est = pipe.state(stamp, omega, torque)
    assert est is not None
    assert est.reinitialised
    assert (pipe.output.thrust, pipe.output.torque) == (est.thrust, est.torque)  # starts from it
    assert pipe.counters["accepted"] == counted["accepted"] + 1


def test_the_controller_pipeline_refuses_counts_and_otherwise_gives_the_input_rules_actions() -> None:
    """On a real-looking stream (jitter, losses, a gap, a duplicate, a step back, a NaN speed, a
    negative stamp) the controller's path refuses and counts what cannot be real, under the
    estimator's counter names, and gives ControllerInput's actions for every other sample."""
    from thrust_estimator.core.input_policy import ControllerInput
    from thrust_estimator.core.pipeline import (
        CONTROLLER_COUNTER_KEYS,
        CONTROLLER_DROP_KEYS,
        CONTROLLER_REINIT_KEYS,
        NONFINITE,
        REINIT_KEYS,
        SAMPLE_DROP_KEYS,
        ControllerPipeline,
    )

    assert set(CONTROLLER_DROP_KEYS) <= set(SAMPLE_DROP_KEYS)  # one taxonomy
    assert set(CONTROLLER_REINIT_KEYS) <= set(REINIT_KEYS)
    stream = [(stamp, torque) for stamp, torque, _q in _real_stream(4)]  # (stamp, omega)
    stream[200] = (stream[200][0], math.nan)
    pipe = ControllerPipeline(ControllerInput(0.2, 0.5, 0))
    alone = ControllerInput(0.2, 0.5, 0)
    have = False
    actions = []
    for stamp, omega in stream:
        got = pipe.state(stamp, omega, stamp, have)
        if stamp < 0 or not math.isfinite(omega):
            assert got is None
            continue
        want = alone.state(stamp, stamp, have)
        assert got is not None
        assert got[0] == want[0]
        assert got[1] == want[1] or math.isnan(want[1])
        actions.append(got[0])
        have = True
    counters = pipe.counters
    assert set(counters) == set(CONTROLLER_COUNTER_KEYS)
    assert counters[NONFINITE] == 1
    assert counters["negative_stamp"] == 1
    assert pipe.refused == 2
    assert pipe.refusal == NONFINITE
    assert counters["duplicate"] == 1  # the last command repeated
    assert counters["gap"] == actions.count("resume") == 1
    assert counters["time_backwards"] == 1  # the controller has no out-of-order band
    assert counters["accepted"] == len(actions) - actions.count("repeat")
    assert pipe.velocity(10, 1.25)
    assert not pipe.velocity(20, math.nan)  # refused and counted; the last U holds
    assert (pipe.surge.speed, pipe.surge.time) == (1.25, 10)
    assert (pipe.counters["velocity_accepted"], pipe.counters["velocity_rejected"]) == (1, 1)
