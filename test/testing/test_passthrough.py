"""The pass-through node: the stamp of each shaft/state sample comes back on thrust/estimate."""

from __future__ import annotations

import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.parameter import Parameter

from thrust_estimator.nodes.stamps import stamp_to_ns
from thrust_estimator.testing import RosHarness, next_domain_id
from thrust_estimator.testing.passthrough import PassThroughNode

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("joints", [[], ["j0", "j1"]])
def test_each_sample_comes_back_with_its_stamp_on_every_estimate_topic(joints: list[str]) -> None:
    topics = [f"{j}/thrust/estimate" for j in joints] or ["thrust/estimate"]
    overrides = [Parameter("joint_names", value=joints)] if joints else []
    with RosHarness(next_domain_id()) as ros:
        ros.add(PassThroughNode(context=ros.context, parameter_overrides=overrides))
        got = {t: ros.collect(t, WrenchStamped) for t in topics}
        assert ros.spin_until(lambda: all(ros.helper_node.count_publishers(t) == 1 for t in topics))
        assert ros.spin_until(lambda: ros.helper_node.count_subscribers("shaft/state") == 1)
        stamps = [1_700_000_000_000_000_000 + k * 5_000_000 for k in range(5)]
        warm = stamps[0] - 1_000_000_000  # a BEST_EFFORT reader drops what comes before it matched

        def ours(msgs: list[WrenchStamped]) -> list[int]:
            return [stamp_to_ns(m.header.stamp) for m in msgs if stamp_to_ns(m.header.stamp) != warm]

        def warmed_up() -> bool:
            return all(any(stamp_to_ns(m.header.stamp) == warm for m in v) for v in got.values())

        for _ in range(50):  # until a sample has come back on every topic: both sides matched
            ros.publish_joint_state(warm, {"propeller_shaft": (40.0, 2.0)})
            if ros.spin_until(warmed_up, timeout=0.2):
                break
        assert warmed_up()
        for k, stamp in enumerate(stamps, start=1):  # one at a time: the collectors are BEST_EFFORT
            ros.publish_joint_state(stamp, {"propeller_shaft": (40.0, 2.0)})
            assert ros.spin_until(lambda k=k: all(len(ours(v)) == k for v in got.values()))
        for topic in topics:
            assert ours(got[topic]) == stamps
            assert all(m.wrench.force.x == 0.0 for m in got[topic])
