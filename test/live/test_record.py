"""record(): raw subscriptions -> a rosbag2 bag; nothing lost on four topics; QoS kept."""

from __future__ import annotations

import subprocess
import threading
from pathlib import Path

import pytest
from geometry_msgs.msg import TwistStamped, WrenchStamped
from live_helpers import spun
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.bag.reader import open_bag_reader, read_messages
from thrust_estimator.bag.writer import partial_name
from thrust_estimator.core.errors import InputError
from thrust_estimator.live.record import record
from thrust_estimator.testing.env import poll_until

pytestmark = [pytest.mark.ros]

TOPICS = {"/a/state": JointState, "/a/wrench": WrenchStamped, "/a/twist": TwistStamped, "/a/value": Float64}
N = 400  # per topic: 2 s of stamps at 200 Hz
ACK_WAIT = Duration(seconds=10)


def _stamp(msg: object, k: int) -> None:
    header = getattr(msg, "header", None)
    if header is not None:
        header.stamp.sec, header.stamp.nanosec = divmod(k * 5_000_000, 1_000_000_000)


def _dead_pid() -> int:
    """The pid of a process that has ended (its leftover folder is stale)."""
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


@pytest.mark.slow
def test_record_loses_nothing_on_four_topics_and_keeps_the_qos(tmp_path: Path) -> None:
    """Paced by the recorder: each message is published once the previous ones are acknowledged
    (RELIABLE, so they are in the recorder's queue); a stop after the last one takes every message."""
    out = tmp_path / "rec"
    stale = tmp_path / partial_name(out, _dead_pid())  # what a SIGKILLed run leaves
    (stale / "rec").mkdir(parents=True)
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    with spun("talker") as (ctx, (talker,), _ex):
        pubs = {t: talker.create_publisher(cls, t, qos) for t, cls in TOPICS.items()}
        stop = threading.Event()
        ready = threading.Event()
        box: dict[str, object] = {}

        def run() -> None:
            try:
                box["result"] = record(
                    out, list(TOPICS), stop=stop, context=ctx, on_ready=lambda _t: ready.set()
                )
            except BaseException as err:  # reported by the assertion below
                box["error"] = err

        thread = threading.Thread(target=run)
        thread.start()
        assert ready.wait(20), box
        matched = poll_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 10.0)
        assert matched, "the recorder's subscriptions did not match the publishers"
        for k in range(N):
            for topic, cls in TOPICS.items():
                msg = cls()
                _stamp(msg, k)
                if cls is Float64:
                    msg.data = float(k)
                elif cls is JointState:
                    msg.name, msg.velocity, msg.effort = ["propeller_shaft"], [float(k)], [0.5]
                pubs[topic].publish(msg)
            for topic, pub in pubs.items():
                assert pub.wait_for_all_acked(ACK_WAIT), f"{topic}: message {k} not acknowledged"
        stop.set()
        thread.join(30)
    assert "error" not in box, box
    result = box["result"]
    assert result.counts == dict.fromkeys(TOPICS, N)  # type: ignore[attr-defined]
    assert result.cleaned == [stale]
    assert not stale.exists()  # type: ignore[attr-defined]
    values = [m.data for _t, _s, m in read_messages(out, ["/a/value"])]
    assert values == [float(k) for k in range(N)]
    reader = open_bag_reader(out)
    try:
        profiles = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
    finally:
        reader.close()
    for topic in TOPICS:
        (p,) = profiles[topic]
        assert p.reliability.value == int(ReliabilityPolicy.RELIABLE)  # the graph reports no depth (0)
    assert "offered_qos_profiles" in (out / "metadata.yaml").read_text()
    assert not list(tmp_path.glob(".rec.partial-*"))


def test_a_topic_that_never_appears_is_named_and_nothing_is_left(tmp_path: Path) -> None:
    with spun("idle") as (ctx, _nodes, _ex), pytest.raises(InputError, match="/no/such/topic did not appear"):
        record(tmp_path / "rec", ["/no/such/topic"], wait_s=0.3, context=ctx)
    assert list(tmp_path.iterdir()) == []


def test_an_existing_output_is_refused(tmp_path: Path) -> None:
    (tmp_path / "rec").mkdir()
    with pytest.raises(InputError, match="exists already"):
        record(tmp_path / "rec", ["/x"], wait_s=0.1)
