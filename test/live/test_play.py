"""play(): a bag played into the live estimator node gives replay's estimates; record -> play -> record."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from live_helpers import simulated_bag, spun
from rclpy.qos import QoSProfile, ReliabilityPolicy

from thrust_estimator.bag.reader import iter_estimates, open_bag_reader
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.errors import InputError
from thrust_estimator.live.play import play
from thrust_estimator.live.record import record
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.runs.replay import replay_bag

pytestmark = [pytest.mark.ros]


def _raw_by_topic(bag: Path) -> dict[str, list[bytes]]:
    reader = open_bag_reader(bag)
    try:
        out: dict[str, list[bytes]] = {}
        for conn, _t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(bytes(raw))
        return out
    finally:
        reader.close()


@pytest.mark.slow
def test_a_bag_played_into_the_estimator_node_gives_the_replay_estimates(tmp_path: Path) -> None:
    bag = simulated_bag(tmp_path / "sim", seconds=1.5)
    replayed = tmp_path / "replayed"
    replay_bag(bag, load_estimator_params(None), replayed)
    want = {stamp: (thrust, torque) for _t, stamp, thrust, torque in iter_estimates(replayed)}
    got: dict[int, tuple[float, float]] = {}
    with spun("collector") as (ctx, (collector,), executor):
        estimator = EstimatorNode(context=ctx)
        executor.add_node(estimator)

        def keep(msg: WrenchStamped) -> None:
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            got[stamp] = (msg.wrench.force.x, msg.wrench.torque.x)

        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        sub = collector.create_subscription(WrenchStamped, "thrust/estimate", keep, qos)

        def both_sides_matched(_types: dict[str, str]) -> None:
            # play waits until its publishers have matched a subscriber; a reader that has not yet
            # matched the writer drops the first samples (seen under load), so wait for the readers too
            readers = (estimator._sub_state, sub)
            deadline = time.monotonic() + 10
            while any(r.get_publisher_count() < 1 for r in readers) and time.monotonic() < deadline:
                time.sleep(0.01)

        # a pace the estimator keeps (its subscription is BEST_EFFORT depth 5): a quarter of real time
        result = play(
            bag,
            rate=0.25,
            topics=["/shaft/state", "/vessel/velocity"],
            context=ctx,
            wait_subscribers=10,
            on_ready=both_sides_matched,
        )
        deadline = time.monotonic() + 10
        while len(got) < len(want) and time.monotonic() < deadline:
            time.sleep(0.05)
        estimator.destroy_node()
    assert result.counts["/shaft/state"] == 300
    assert len(want) == 300
    assert got == want  # sample by sample, bit for bit


@pytest.mark.slow
def test_record_play_record_gives_the_same_messages(tmp_path: Path) -> None:
    bag = simulated_bag(tmp_path / "sim", seconds=1.0)
    topics = ["/shaft/state", "/truth/thrust", "/vessel/velocity", "/truth/inflow"]
    with spun("idle") as (ctx, _nodes, _ex):
        stop, ready, box = threading.Event(), threading.Event(), {}

        def rec() -> None:
            box["result"] = record(
                tmp_path / "rec", topics, stop=stop, context=ctx, on_ready=lambda _t: ready.set()
            )

        player_ready = threading.Event()
        thread = threading.Thread(target=rec)
        # the player's publishers must exist for the recorder to see the topics: publish after both are up
        player = threading.Thread(
            target=lambda: box.setdefault(
                "play",
                play(
                    bag,
                    rate=0.5,
                    topics=topics,
                    context=ctx,
                    wait_subscribers=15,
                    on_ready=lambda _t: player_ready.set(),
                ),
            )
        )
        player.start()
        thread.start()
        player.join(60)
        time.sleep(1.0)
        stop.set()
        thread.join(30)
    assert ready.is_set()
    assert player_ready.is_set()
    first, second = _raw_by_topic(bag), _raw_by_topic(tmp_path / "rec")
    assert {t: len(v) for t, v in second.items()} == {t: len(first[t]) for t in topics}
    for topic in topics:
        assert second[topic] == first[topic], topic


def test_play_refuses_a_topic_the_bag_lacks(tmp_path: Path) -> None:
    bag = simulated_bag(tmp_path / "sim", seconds=0.1)
    with pytest.raises(InputError, match="no topic /nope"):
        play(bag, topics=["/nope"])


def test_play_refuses_a_missing_bag(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        play(tmp_path / "nothing")


def test_play_refuses_a_topic_the_graph_has_with_another_type(tmp_path: Path) -> None:
    from std_msgs.msg import Float64

    bag = simulated_bag(tmp_path / "sim", seconds=0.1)
    with spun("other") as (ctx, (other,), _ex):
        other.create_publisher(Float64, "/shaft/state", 10)
        with pytest.raises(InputError, match="the graph has it as std_msgs/msg/Float64"):
            play(bag, topics=["/shaft/state"], context=ctx)
