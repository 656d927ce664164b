"""Benchmark of the estimator core, ``thrust-estimator replay`` and the live node; prints a table.

    .venv/bin/python benchmarks/bench_replay.py [--seconds 30] [--live-seconds 3]

1. core: ThrustEstimator.update cost per sample [us] (MODEL.md M17-M23 + baselines).
2. replay: messages per second of ``replay_bag`` (read, decode, estimate, write the
   MCAP output) against a hand-written ``rosbags`` loop that reads the same topics and
   writes the same output (deserialise, estimate, serialise, write), in the same run;
   target: replay at most 1.5x as long as that loop.
3. live node: JointState published at 1 kHz (paced by the monotonic clock) for a few
   seconds; estimates counted (target: all): in-process with the SingleThreadedExecutor
   and with the EventsExecutor (publisher thread and node share one GIL), and with the
   node in its own process started through ``main()`` as ``ros2 run`` does.

Whole processes (replay against the hand-written loop, as a user runs them)::

    .venv/bin/python benchmarks/bench_replay.py make-bag r300 300 200 50   # 300 s, 200 Hz, +-50 us
    .venv/bin/python benchmarks/bench_process.py -n 5 \\
        --vs ".venv/bin/python benchmarks/bench_replay.py plain-loop r300 r300_plain" \\
        -- .venv/bin/python -m thrust_estimator replay r300 -o r300_out --overwrite --no-progress

Not run by ``make test``; it measures wall-clock speed, which tests never assert.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from _common import cpu_model

from thrust_estimator import config
from thrust_estimator.bag import BagWriter
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.estimator import ThrustEstimator
from thrust_estimator.runs.replay import replay_bag

RATE_HZ = 1000


def make_bag(path: Path, seconds: float, seed: int = 1, rate: float = RATE_HZ, jitter_us: float = 0.0) -> int:
    """A run with shaft/state, vessel/velocity, truth/thrust, truth/inflow; returns messages.

    ``rate`` [Hz]; each stamp moved by a uniform +-``jitter_us`` [us] (seeded), as real drives stamp.
    """
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    period_ns = round(1e9 / rate)
    j = round(jitter_us * 1e3)
    jitter = rng.integers(-j, j + 1, n) if j else np.zeros(n, dtype=np.int64)
    omega = 35.0 * np.sin(2 * np.pi * 0.05 * t) + rng.normal(0.0, 0.05, n)
    qm = 1.6e-3 * np.abs(omega) * omega + 0.4 * np.sign(omega) + rng.normal(0.0, 0.01, n)
    u = 0.5 + 0.3 * np.sin(2 * np.pi * 0.02 * t)
    thrust = 0.09 * np.abs(omega) * omega
    with BagWriter(path) as bag:
        for i in range(n):
            stamp = 1_000_000_000 + i * period_ns + int(jitter[i])
            bag.write_joint_state("shaft/state", stamp, float(omega[i]), float(qm[i]))
            bag.write_twist("vessel/velocity", stamp, float(u[i]))
            bag.write_wrench("truth/thrust", stamp, float(thrust[i]), float(qm[i]) - 0.4)
            bag.write_twist("truth/inflow", stamp, float(u[i]))
    return 4 * n


def bench_core(samples: int) -> float:
    """Microseconds per ThrustEstimator.update (with a surge speed every sample)."""
    params = load_estimator_params(None)
    est = ThrustEstimator(params)
    rng = np.random.default_rng(2)
    omega = 30.0 + rng.normal(0.0, 0.1, samples)
    qm = 2.2 + rng.normal(0.0, 0.01, samples)
    t0 = time.perf_counter()
    for i in range(samples):
        s = i * 1e-3
        est.update_velocity(s, 0.5)
        est.update(s, float(omega[i]), float(qm[i]))
    return (time.perf_counter() - t0) / samples * 1e6


def bench_plain_loop(bag: Path, out: Path) -> tuple[int, int, float]:
    """(input messages, estimates, seconds) of a hand-written rosbags loop doing replay's work.

    It reads the same four topics, deserialises every message with the rosbags typestore, runs
    the same ThrustEstimator and serialises and writes the same output messages
    (thrust/estimate, inflow/estimate and, with the CT baseline, thrust/estimate_ct) to an MCAP
    bag with rosbags' Writer; it skips replay's accuracy table and atomic rename.
    """
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    wrench_t, twist_t = "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/TwistStamped"
    Wrench, Twist, Vector3 = (types[f"geometry_msgs/msg/{n}"] for n in ("Wrench", "Twist", "Vector3"))
    WrenchStamped, TwistStamped = types[wrench_t], types[twist_t]
    params = load_estimator_params(None)
    est = ThrustEstimator(params)
    use_velocity = bool(params.baseline.enabled)
    wanted = {"/shaft/state", "/truth/thrust", "/truth/inflow"} | (
        {"/vessel/velocity"} if use_velocity else set()
    )
    zero = Vector3(x=0.0, y=0.0, z=0.0)
    t_start = time.perf_counter()
    count = written = 0
    first: int | None = None
    truth: list[tuple[int, float]] = []
    with Reader(bag) as reader, Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        c_est = writer.add_connection("/thrust/estimate", wrench_t, typestore=store)
        c_inflow = writer.add_connection("/inflow/estimate", twist_t, typestore=store)
        c_ct = writer.add_connection("/thrust/estimate_ct", wrench_t, typestore=store)
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, _t, raw in reader.messages(connections=conns):
            msg: Any = store.deserialize_cdr(raw, conn.msgtype)
            count += 1
            stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            if first is None:
                first = stamp
            s = (stamp - first) * 1e-9
            if conn.topic == "/shaft/state":
                e = est.update(s, float(msg.velocity[0]), float(msg.effort[0]))
                if e is None:
                    continue
                hdr = msg.header
                wr = Wrench(force=Vector3(x=e.thrust, y=0.0, z=0.0), torque=Vector3(x=e.torque, y=0.0, z=0.0))
                writer.write(
                    c_est, stamp, store.serialize_cdr(WrenchStamped(header=hdr, wrench=wr), wrench_t)
                )
                tw = Twist(linear=Vector3(x=e.u_a_hat, y=0.0, z=0.0), angular=zero)
                writer.write(
                    c_inflow, stamp, store.serialize_cdr(TwistStamped(header=hdr, twist=tw), twist_t)
                )
                if use_velocity and math.isfinite(e.thrust_ct):
                    ct = Wrench(
                        force=Vector3(x=e.thrust_ct, y=0.0, z=0.0), torque=Vector3(x=math.nan, y=0.0, z=0.0)
                    )
                    writer.write(
                        c_ct, stamp, store.serialize_cdr(WrenchStamped(header=hdr, wrench=ct), wrench_t)
                    )
                written += 1
            elif conn.topic == "/vessel/velocity":
                est.update_velocity(s, float(msg.twist.linear.x))
            elif conn.topic == "/truth/thrust":
                truth.append((stamp, float(msg.wrench.force.x)))
    return count, written, time.perf_counter() - t_start


def bench_replay(bag: Path, out: Path) -> tuple[int, int, float]:
    """(input messages, estimates, seconds) of replay_bag, progress off."""
    params = load_estimator_params(None)
    t0 = time.perf_counter()
    res = replay_bag(bag, params, out, overwrite=True)
    return res.samples * 4, res.written, time.perf_counter() - t0


def _spin_in_thread(executor: Any) -> Callable[[], None]:
    """Spin ``executor`` in a daemon thread; returns the function that stops and joins it."""
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.01)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()

    def stop_spinning() -> None:
        stop.set()
        spinner.join()

    return stop_spinning


def _feed_shaft_state(pub: Any, msg: Any, seconds: float) -> int:
    """Publish the JointState ``msg`` at RATE_HZ (paced by the monotonic clock) for ``seconds``; returns n."""
    msg.name = ["propeller_shaft"]
    n = int(seconds * RATE_HZ)
    start = time.monotonic()
    for i in range(n):
        delay = start + i / RATE_HZ - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        stamp = 1_000_000_000 + i * 1_000_000
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        msg.velocity = [30.0 + 0.1 * math.sin(i * 1e-2)]
        msg.effort = [2.2]
        pub.publish(msg)
    return n


def bench_live(seconds: float, *, events: bool = False, listen: bool = True) -> tuple[int, int, int]:
    """(published, estimates produced by the node, estimates received) for 1 kHz input.

    ``events``: spin with rclpy's EventsExecutor instead of the SingleThreadedExecutor;
    ``listen``: a subscriber in the same process counts the estimates it receives.
    """
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from thrust_estimator.nodes.estimator import EstimatorNode
    from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER

    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        node = EstimatorNode(context=ctx)
        helper = Node("bench_helper", context=ctx)
        received = [0]

        def on_estimate(_msg: WrenchStamped) -> None:
            received[0] += 1

        if listen:
            helper.create_subscription(WrenchStamped, "thrust/estimate", on_estimate, QOS_SUBSCRIBER)
        pub = helper.create_publisher(JointState, "shaft/state", QOS_PUBLISHER)
        executor: Any = EventsExecutor(context=ctx) if events else SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        executor.add_node(helper)
        deadline = time.monotonic() + 5.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        stop_spinning = _spin_in_thread(executor)
        n = _feed_shaft_state(pub, JointState(), seconds)
        time.sleep(0.5)
        stop_spinning()
        produced = int(node.diagnostic_values()["estimates"])  # type: ignore[call-overload]
        executor.shutdown()
        node.destroy_node()  # type: ignore[no-untyped-call]
        helper.destroy_node()  # type: ignore[no-untyped-call]
        return n, produced, received[0]
    finally:
        rclpy.try_shutdown(context=ctx)


def bench_live_process(seconds: float) -> tuple[int, int, int]:
    """The node in its own process (``main()``, as ``ros2 run`` starts it), fed at 1 kHz from here.

    Returns (published, estimates the node reports in /diagnostics, estimates received here).
    Discovery is limited to this host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, random domain).
    """
    import subprocess
    import sys

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER

    domain = 100 + os.getpid() % 100
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain))
    code = "import sys; from thrust_estimator.nodes.estimator import main; sys.exit(main())"
    proc = subprocess.Popen([sys.executable, "-c", code], env=env)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain)
    try:
        helper = Node("bench_feeder", context=ctx)
        received = [0]
        reported = [0]

        def on_estimate(_msg: WrenchStamped) -> None:
            received[0] += 1

        def on_diag(msg: DiagnosticArray) -> None:
            for status in msg.status:
                for kv in status.values:
                    if kv.key == "estimates":
                        reported[0] = int(kv.value)

        helper.create_subscription(WrenchStamped, "thrust/estimate", on_estimate, QOS_SUBSCRIBER)
        helper.create_subscription(DiagnosticArray, "/diagnostics", on_diag, QOS_SUBSCRIBER)
        pub = helper.create_publisher(JointState, "shaft/state", QOS_PUBLISHER)
        executor = EventsExecutor(context=ctx)
        executor.add_node(helper)
        stop_spinning = _spin_in_thread(executor)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        n = _feed_shaft_state(pub, JointState(), seconds)
        time.sleep(2.5)  # let the 1 Hz diagnostics report the final count
        stop_spinning()
        executor.shutdown()
        helper.destroy_node()  # type: ignore[no-untyped-call]
        return n, reported[0], received[0]
    finally:
        rclpy.try_shutdown(context=ctx)
        proc.terminate()
        proc.wait(timeout=10)


def whole_process(argv: list[str]) -> int:
    """``make-bag PATH SECONDS RATE JITTER_US`` or ``plain-loop BAG OUT``: one step, for bench_process.py."""
    if argv[0] == "make-bag":
        path, seconds, rate, jitter = Path(argv[1]), float(argv[2]), float(argv[3]), float(argv[4])
        shutil.rmtree(path, ignore_errors=True)
        print(make_bag(path, seconds, rate=rate, jitter_us=jitter), "messages")
        return 0
    if argv[0] == "plain-loop":
        out = Path(argv[2])
        shutil.rmtree(out, ignore_errors=True)
        n, written, sec = bench_plain_loop(Path(argv[1]), out)
        print(n, "messages,", written, "estimates,", f"{sec:.3f} s")
        return 0
    raise SystemExit(f"unknown step {argv[0]!r}")


def main() -> int:
    """Run the three benchmarks and print the table (or one step of the whole-process comparison)."""
    if len(sys.argv) > 1 and sys.argv[1] in ("make-bag", "plain-loop"):
        return whole_process(sys.argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0, help="length of the 1 kHz test bag [s]")
    ap.add_argument("--live-seconds", type=float, default=3.0, help="length of the live 1 kHz run [s]")
    ap.add_argument("--core-samples", type=int, default=20000)
    args = ap.parse_args()
    config.config_dir()  # fail early outside a checkout
    tmp = Path(tempfile.mkdtemp(prefix="bench_replay_"))
    try:
        bag = tmp / "in"
        make_bag(bag, args.seconds)
        us = bench_core(args.core_samples)
        plain_n, plain_est, plain_s = bench_plain_loop(bag, tmp / "plain_out")
        rep_n, rep_est, rep_s = bench_replay(bag, tmp / "out")
        live_pub, live_prod, live_recv = bench_live(args.live_seconds)
        ev_pub, ev_prod, ev_recv = bench_live(args.live_seconds, events=True)
        pr_pub, pr_prod, pr_recv = bench_live_process(args.live_seconds)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ratio = rep_s / plain_s
    print(f"machine: nproc = {os.cpu_count()}, CPU = {cpu_model()}, Python {platform.python_version()}")
    print(f"bag: {args.seconds:g} s at {RATE_HZ} Hz, 4 topics, {plain_n} messages")
    print()
    print(f"{'measurement':<52} {'value':>14}  target")
    print(f"{'core ThrustEstimator.update [us/sample]':<52} {us:>14.1f}  < 1000 (1 kHz)")
    print(f"{'hand-written rosbags loop (same output) [msg/s]':<52} {plain_n / plain_s:>14,.0f}")
    print(f"{'hand-written loop estimates written':<52} {plain_est:>14d}  = replay's")
    print(f"{'replay (read, estimate, write MCAP) [msg/s]':<52} {rep_n / rep_s:>14,.0f}")
    print(f"{'replay estimates written':<52} {rep_est:>14d}  = samples")
    print(
        f"{'replay time / hand-written loop time':<52} {ratio:>14.2f}  <= 1.5 "
        + ("ok" if ratio <= 1.5 else "MISSED")
    )
    print()
    print(f"live node at 1 kHz ({args.live_seconds:g} s)            published   produced   received  share")
    for label, (n_pub, n_prod, n_recv) in (
        ("in-process, SingleThreadedExecutor", (live_pub, live_prod, live_recv)),
        ("in-process, EventsExecutor", (ev_pub, ev_prod, ev_recv)),
        ("own process (main(), rclpy.spin)", (pr_pub, pr_prod, pr_recv)),
    ):
        print(f"{label:<42} {n_pub:>10d} {n_prod:>10d} {n_recv:>10d} {100.0 * n_prod / max(n_pub, 1):5.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
