"""play(): a bag played into the live estimator node gives replay's estimates; record -> play -> record."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from live_helpers import simulated_bag, spun
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from thrust_estimator.bag.codec import parse_joint_state, parse_vector_stamped
from thrust_estimator.bag.reader import iter_estimates, open_bag_reader
from thrust_estimator.bag.writer import BagWriter
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.errors import InputError
from thrust_estimator.live.play import play
from thrust_estimator.live.qos import message_class
from thrust_estimator.live.record import record
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.runs.replay import replay_bag
from thrust_estimator.testing import joint_state_msg
from thrust_estimator.testing.env import poll_until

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


def _shaft_stamps(bag: Path) -> list[int]:
    reader = open_bag_reader(bag)
    try:
        conns = [c for c in reader.connections if c.topic == "/shaft/state"]
        return [parse_joint_state(bytes(raw))[0] for _c, _t, raw in reader.messages(connections=conns)]
    finally:
        reader.close()


def _shaft_samples_only(bag: Path, out: Path, stamps: set[int]) -> Path:
    """A copy of ``bag`` with the ``/shaft/state`` samples whose stamp is in ``stamps`` only, from the
    first of them on (the estimator counts its time from the first stamp it sees)."""
    first = min(stamps)
    reader = open_bag_reader(bag)
    try:
        with BagWriter(out) as writer:
            for conn, t, raw in reader.messages():
                if conn.topic == "/shaft/state" and parse_joint_state(bytes(raw))[0] not in stamps:
                    continue
                if conn.topic != "/shaft/state" and parse_vector_stamped(bytes(raw))[0] < first:
                    continue
                writer.write_raw(conn.topic, conn.msgtype, t, bytes(raw))
    finally:
        reader.close()
    return out


@pytest.mark.slow
def test_a_bag_played_into_the_estimator_node_gives_the_replay_estimates(tmp_path: Path) -> None:
    """Every estimate the node published equals, bit for bit, replay's over the samples it received.

    The node subscribes BEST_EFFORT (depth 5): a loaded machine may drop a sample on the way, and the
    observer then runs on the samples it got. The reference is replay over exactly those samples.
    """
    bag = simulated_bag(tmp_path / "sim", seconds=1.5)
    last_stamp = max(_shaft_stamps(bag))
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
            poll_until(lambda: all(r.get_publisher_count() >= 1 for r in readers), 10.0)

        # a pace the estimator keeps on an idle machine: a quarter of real time
        result = play(
            bag,
            rate=0.25,
            topics=["/shaft/state", "/vessel/velocity"],
            context=ctx,
            wait_subscribers=10,
            on_ready=both_sides_matched,
        )
        # a later sample on the same subscription: once its estimate is back, the node has taken
        # every sample of the bag that reached it (one subscription, in order)
        marker = collector.create_publisher(JointState, "shaft/state", 10)
        marker_stamp = last_stamp + 1_000_000_000
        deadline = time.monotonic() + 20
        markers = 0
        while marker_stamp not in got and time.monotonic() < deadline:
            markers += 1
            marker.publish(joint_state_msg(marker_stamp, {"propeller_shaft": (10.0, 0.1)}))
            poll_until(lambda: marker_stamp in got, 0.2)  # then publish another marker
        assert marker_stamp in got, "the node did not answer a sample after the bag"
        received = estimator.diagnostic_values()["samples"]
        estimator.destroy_node()
    del got[marker_stamp]
    assert result.counts["/shaft/state"] == 300
    # every sample of the bag the node received gave an estimate, and it arrived
    assert len(got) + 1 <= int(str(received)) <= len(got) + markers
    assert len(got) >= 100, f"only {len(got)} of 300 samples reached the node"
    print(f"{len(got)} of 300 samples reached the node")
    replayed = tmp_path / "replayed"
    received_bag = _shaft_samples_only(bag, tmp_path / "received", set(got))
    replay_bag(received_bag, load_estimator_params(None), replayed)
    want = {stamp: (thrust, torque) for _t, stamp, thrust, torque in iter_estimates(replayed)}
    assert len(want) == len(got)
    assert got == want  # sample by sample, bit for bit


@pytest.mark.slow
def test_record_play_record_gives_the_same_messages(tmp_path: Path) -> None:
    bag = simulated_bag(tmp_path / "sim", seconds=1.0)
    topics = ["/shaft/state", "/truth/thrust", "/vessel/velocity", "/truth/inflow"]
    first = _raw_by_topic(bag)
    reader = open_bag_reader(bag)
    try:  # the topic of the bag's last message, and its type
        *_, (last_conn, _t, _raw) = reader.messages([c for c in reader.connections if c.topic in topics])
        last_topic, last_type = last_conn.topic, last_conn.msgtype
    finally:
        reader.close()
    with spun("idle") as (ctx, (idle,), _ex):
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
        # a probe on the topic of the bag's last message, subscribed once the recorder is (the player
        # starts when every topic has a subscriber, and that must be the recorder): the stop waits
        # until the bag's last message has arrived
        assert ready.wait(30)
        probe: list[bytes] = []
        probe_qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
        idle.create_subscription(message_class(last_type), last_topic, probe.append, probe_qos, raw=True)
        player.join(60)
        arrived = poll_until(lambda: probe[-1:] == first[last_topic][-1:], 30.0)
        assert arrived, "the bag's last message did not arrive"
        stop.set()
        thread.join(30)
    assert ready.is_set()
    assert player_ready.is_set()
    second = _raw_by_topic(tmp_path / "rec")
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
