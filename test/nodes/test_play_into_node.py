"""``thrust-estimator play`` into an estimator process: the node gets the bag from its first sample.

A best-effort reader drops what it is sent before it has matched the new publisher, and play cannot
see that match; ``--wait-subscribers`` waits until play's writer has matched the node's reader, and
the default settle delay (``--settle``, 1 s) then lets the reader's side of the match finish, so the
node's estimates start where replay's do (without them, about the first 0.4 s were lost).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped

from thrust_estimator.bag.codec import parse_joint_state
from thrust_estimator.bag.reader import iter_estimates, open_bag_reader
from thrust_estimator.cli import main
from thrust_estimator.testing import next_domain_id, start_processes
from thrust_estimator.testing.env import process_env

pytestmark = [pytest.mark.ros, pytest.mark.slow]

NS = 1_000_000_000


def _first_stamps(bag: Path, n: int) -> list[int]:
    reader = open_bag_reader(bag)
    try:
        conns = [c for c in reader.connections if c.topic == "/shaft/state"]
        out = []
        for _c, _t, raw in reader.messages(connections=conns):
            out.append(parse_joint_state(bytes(raw))[0])
            if len(out) == n:
                break
        return out
    finally:
        reader.close()


def test_play_reaches_the_node_from_the_first_sample(tmp_path: Path) -> None:
    bag = tmp_path / "sim"
    assert (
        main(["simulate", "--scenario", "waves", "--duration", "1.0", "--seed", "3", "--output", str(bag)])
        == 0
    )
    assert main(["replay", str(bag), "--output", str(tmp_path / "est"), "--no-progress"]) == 0
    first = [stamp for _t, stamp, _f, _q in iter_estimates(tmp_path / "est")][:20]
    assert _first_stamps(bag, 1)[0] <= first[0]
    domain = next_domain_id()
    with start_processes(domain_id=domain, log_dir=tmp_path / "logs", executables=["estimator"]) as nodes:
        ros = nodes.ros
        assert ros is not None
        estimates = ros.collect("thrust/estimate", WrenchStamped)
        node = ros.helper_node

        (collector,) = [s for s in node.subscriptions if s.topic_name.endswith("thrust/estimate")]

        def subscribed() -> bool:
            nodes.check_running()
            # the estimator's reader is up, and this test's reader of its estimates has matched it
            return node.count_subscribers("/shaft/state") > 0 and collector.get_publisher_count() > 0

        assert ros.spin_until(subscribed, timeout=60.0), "the estimator did not subscribe to shaft/state"
        cmd = [
            sys.executable,
            "-m",
            "thrust_estimator",
            "play",
            str(bag),
            "--topics",
            "/shaft/state",
            "--rate",
            "0.5",
            "--wait-subscribers",  # until play's writer has matched the node's reader; then the settle
            "60",
        ]
        player = subprocess.Popen(
            cmd, env=process_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        try:
            assert ros.spin_until(lambda: player.poll() is not None, timeout=120.0), "play did not end"
            ros.spin_until(lambda: len(estimates) >= len(first), timeout=10.0)
        finally:
            if player.poll() is None:
                player.kill()
            out, err = player.communicate(timeout=30)
        assert player.returncode == 0, err
        assert len(estimates) >= len(first), (len(estimates), out, err)
    stamps = [m.header.stamp.sec * NS + m.header.stamp.nanosec for m in estimates]
    # the start is not lost: the node's first estimate is replay's first (a loaded machine may still
    # drop a later sample on the way to a best-effort reader; that is not what the settle is for)
    assert stamps[0] == first[0], (stamps[:5], first[:5])
    assert set(stamps) <= set(stamp for _t, stamp, _f, _q in iter_estimates(tmp_path / "est"))
