"""thrust/estimate_smoothed: published only with output.smoothing_time_constant > 0, and the replay of
the same samples writes the same smoothed series (the shared core.smoothing.OutputFilter)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from harness import RosHarness
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from thrust_estimator.bag import BagWriter, iter_estimates
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.runs.replay import ESTIMATE_SMOOTHED_TOPIC, replay_bag

pytestmark = pytest.mark.ros

SEC = 1_000_000_000
T0 = 1_700_000_000 * SEC


def _samples(n: int, seed: int) -> list[tuple[int, float, float]]:
    """n jittered samples near 200 Hz with noisy torque and one stamp gap (the observer restarts)."""
    rng = np.random.default_rng(seed)
    stamp, out = T0, []
    for i in range(n):
        stamp += int(rng.integers(3_000_000, 7_000_000)) + (300_000_000 if i == n // 2 else 0)
        out.append((stamp, 30.0 + rng.normal(0.0, 0.05), 2.2 + rng.normal(0.0, 0.2)))
    return out


def _msg(stamp_ns: int, omega: float, torque: float) -> Any:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, SEC)
    msg.name = ["propeller_shaft"]
    msg.velocity, msg.effort = [omega], [torque]
    return msg


def _stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * SEC + int(msg.header.stamp.nanosec)


def _feed(ros: RosHarness, pub: Any, got: list[Any], samples: list[tuple[int, float, float]]) -> None:
    for stamp, omega, torque in samples:
        before = len(got)
        pub.publish(_msg(stamp, omega, torque))
        assert ros.spin_until(lambda b=before: len(got) > b, timeout=5.0)


def test_smoothed_topic_only_when_enabled_and_the_replay_writes_the_same(tmp_path: Path) -> None:
    samples = _samples(60, seed=5)
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped)
        smoothed = ros.collect("thrust/estimate_smoothed", WrenchStamped)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        assert ros.spin_until(lambda: node.count_subscribers("thrust/estimate_smoothed") >= 1)
        assert node.params.output.smoothing_time_constant == 0.0
        _feed(ros, pub, got, samples[:10])  # off: thrust/estimate only
        assert math.isfinite(float(str(node.diagnostic_values()["thrust_noise_n"])))
        assert node.diagnostic_values()["smoothing_time_constant_s"] == 0.0
        assert node.set_parameters([Parameter("output.smoothing_time_constant", value=0.05)])[0].successful
        _feed(ros, pub, got, samples[10:])
        assert ros.spin_until(lambda: len(smoothed) >= len(samples) - 10, timeout=5.0)
        assert [_stamp(m) for m in smoothed] == [s[0] for s in samples[10:]]  # nothing while off
        live = [(m.wrench.force.x, m.wrench.torque.x) for m in smoothed]
        raw = [m.wrench.force.x for m in got[10:]]
        assert live[0] == (got[10].wrench.force.x, got[10].wrench.torque.x)  # starts from the first
        assert np.std(np.diff([t for t, _ in live[1:29]])) < np.std(np.diff(raw[1:29]))
        refused = node.set_parameters([Parameter("output.smoothing_time_constant", value=-1.0)])[0]
        assert not refused.successful
        assert "output.smoothing_time_constant" in refused.reason
        params = node.params

    bag = tmp_path / "in"
    with BagWriter(bag) as writer:
        for stamp, omega, torque in samples[10:]:
            writer.write_joint_state("shaft/state", stamp, omega, torque)
    result = replay_bag(bag, params, tmp_path / "out")
    assert result.written_smoothed == len(samples) - 10
    assert math.isfinite(result.thrust_noise)
    replayed = [(s, t, q) for _log, s, t, q in iter_estimates(tmp_path / "out", ESTIMATE_SMOOTHED_TOPIC)]
    # the node's observer was already running when its smoothing started, the replay's starts there:
    # the series agree from the observer restart at the gap on
    gap = len(samples) // 2 - 10
    assert [s for s, _t, _q in replayed] == [s[0] for s in samples[10:]]
    flat = [v for _s, t, q in replayed[gap:] for v in (t, q)]
    assert flat == pytest.approx([v for pair in live[gap:] for v in pair], rel=1e-9, abs=1e-9)
