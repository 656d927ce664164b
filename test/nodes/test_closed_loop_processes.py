"""INTERFACE.md's promise: the three shipped YAMLs form a working closed loop, one process each.

The plant, the estimator and the controller run as separate processes started
from their console scripts with ``--params-file config/<file>.yaml`` (no
launch system; :func:`thrust_estimator.testing.start_processes`); this test
publishes a thrust set-point and checks that the true thrust follows it and
that the estimate tracks the true thrust. The plant runs at real time
(``real_time_factor``); the estimator and the controller compute from the
message stamps, so the pace does not change what they compute. Discovery is
kept on this host on a domain of its own.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped

from thrust_estimator.testing import next_domain_id, stamp_seconds, start_processes

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SETPOINT = 20.0  # N
SETTLE_S = 8.0  # simulated seconds before the figures are taken
WINDOW_S = 3.0  # simulated seconds averaged


def test_shipped_yamls_close_the_loop(tmp_path: Path) -> None:
    with start_processes(
        domain_id=next_domain_id(),
        log_dir=tmp_path,
        parameters={"plant_simulator": {"real_time_factor": 1.0}},
    ) as nodes:
        ros = nodes.ros
        assert ros is not None
        truth = ros.collect("truth/thrust", WrenchStamped)
        estimate = ros.collect("thrust/estimate", WrenchStamped)

        def settled() -> bool:
            ros.publish_setpoint(SETPOINT)
            nodes.check_running()
            if not truth or not estimate:
                return False
            first = stamp_seconds(truth[0])
            return (
                stamp_seconds(truth[-1]) - first > SETTLE_S + WINDOW_S
                and stamp_seconds(estimate[-1]) - first > SETTLE_S + WINDOW_S
            )

        assert ros.spin_until(settled, timeout=120.0), (
            f"no closed loop: {len(truth)} truth/thrust, {len(estimate)} thrust/estimate messages"
        )
        t_end = stamp_seconds(truth[-1])
        last = [m.wrench.force.x for m in truth if stamp_seconds(m) > t_end - WINDOW_S]
        est_end = stamp_seconds(estimate[-1])
        last_est = [m.wrench.force.x for m in estimate if stamp_seconds(m) > est_end - WINDOW_S]
    mean_truth = sum(last) / len(last)
    mean_est = sum(last_est) / len(last_est)
    print(f"closed loop: mean T = {mean_truth:.2f} N, mean T^ = {mean_est:.2f} N over {len(last)} samples")
    assert mean_truth == pytest.approx(SETPOINT, rel=0.05), "true thrust does not follow thrust/setpoint"
    assert mean_est == pytest.approx(mean_truth, rel=0.05), "thrust/estimate does not track truth/thrust"
