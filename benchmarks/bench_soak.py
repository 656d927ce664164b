"""Soak test of the live estimator node: 1 kHz of shaft/state for ``--minutes``; prints a table.

    .venv/bin/python benchmarks/bench_soak.py [--minutes 10] [--rate 1000] [--sample-s 10]

Starts two processes on a domain of their own (discovery on this host): the ``estimator``
executable and a pass-through node (this script with ``--passthrough``: it republishes every
serialized shaft/state on ``passthrough/state`` untouched, the least a node can do). This
process publishes serialized JointState samples at ``--rate`` Hz (paced in bursts by the
monotonic clock, one stamp step 1/rate apart) and counts what comes back on
``thrust/estimate`` and ``passthrough/state``.

Reported: RSS of both node processes at start (after a 10 s warm-up) and at the end, the
slope of a least-squares line through the RSS samples [KiB/min], and the loss of each: at its
input (1 - samples the node received / published; the estimator's ``samples`` diagnostic,
the pass-through's own count) and at its output as this process received it (the verdict;
the sink's own misses, 'in' minus 'out', have been nil). "No loss beyond a pass-through
node's" means the estimator's loss is at most the pass-through's plus 0.3 percentage points.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _common import cpu_model

WARMUP_S = 10.0


def _rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def _slope(points: list[tuple[float, int]]) -> float:
    """Least-squares slope of (minutes, KiB)."""
    n = len(points)
    if n < 2:
        return 0.0
    mx = sum(p[0] for p in points) / n
    my = sum(p[1] for p in points) / n
    sxx = sum((p[0] - mx) ** 2 for p in points)
    return sum((p[0] - mx) * (p[1] - my) for p in points) / sxx if sxx > 0 else 0.0


def passthrough() -> int:
    """The pass-through node: shaft/state -> passthrough/state, serialized, nothing else."""
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER

    rclpy.init()
    node = Node("passthrough")
    pub = node.create_publisher(JointState, "passthrough/state", QOS_PUBLISHER)
    arrivals = [0]

    def relay(raw: bytes) -> None:
        arrivals[0] += 1
        pub.publish(raw)

    def report() -> None:  # the count once a second: a kill or a slow exit loses at most 1 s of it
        print(f"arrivals {arrivals[0]}", flush=True)

    node.create_subscription(JointState, "shaft/state", relay, QOS_SUBSCRIBER, raw=True)
    node.create_timer(1.0, report)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        report()
        node.destroy_node()  # type: ignore[no-untyped-call]
        rclpy.try_shutdown()
    return 0


def soak(minutes: float, rate: float, sample_s: float) -> dict[str, Any]:
    """Run the soak; return the figures."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from thrust_estimator.bag.codec import serialize_joint_state
    from thrust_estimator.nodes.qos import QOS_PUBLISHER
    from thrust_estimator.testing.env import process_env
    from thrust_estimator.testing.processes import find_executable

    domain = random.Random(os.getpid()).randint(150, 230)
    env = process_env(domain)
    os.environ.update({k: env[k] for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")})
    os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = env["FASTDDS_BUILTIN_TRANSPORTS"]
    counts_file = tempfile.TemporaryFile("w+")  # noqa: SIM115 - the pass-through's "arrivals N" lines
    procs: dict[str, subprocess.Popen[Any]] = {
        "estimator": subprocess.Popen([str(find_executable("estimator"))], env=env),
        "passthrough": subprocess.Popen(
            [sys.executable, __file__, "--passthrough"], env=env, stdout=counts_file, text=True
        ),
    }
    ctx = Context()
    rclpy.init(context=ctx)
    node = Node("soak_source", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    counts = {"estimator": 0, "passthrough": 0}
    arrivals = {"estimator": 0, "passthrough": 0}

    def on_diagnostics(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if "thrust estimator" in status.name:
                values = {kv.key: kv.value for kv in status.values}
                arrivals["estimator"] = max(arrivals["estimator"], int(values.get("samples", 0)))

    def counter(key: str) -> Any:
        def cb(_raw: bytes) -> None:
            counts[key] += 1

        return cb

    sink = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)  # type: ignore[no-untyped-call]
    node.create_subscription(WrenchStamped, "thrust/estimate", counter("estimator"), sink, raw=True)
    node.create_subscription(JointState, "passthrough/state", counter("passthrough"), sink, raw=True)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    pub = node.create_publisher(JointState, "shaft/state", QOS_PUBLISHER)
    try:
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 2 or node.count_publishers("thrust/estimate") < 1:
            ex.spin_once(timeout_sec=0.1)
            if time.monotonic() > deadline:
                raise SystemExit("error: the node processes did not come up within 30 s")
        ex.spin_once(timeout_sec=1.0)
        published = 0
        step_ns = round(1e9 / rate)
        t0 = time.monotonic()
        end = t0 + WARMUP_S + minutes * 60.0
        next_sample = t0 + WARMUP_S
        rss: dict[str, list[tuple[float, int]]] = {k: [] for k in procs}
        while True:
            now = time.monotonic()
            if now >= end:
                break
            due = int((now - t0) * rate)
            while published < due:
                k = published
                omega = 10.0 + 2.0 * math.sin(2 * math.pi * 0.1 * k / rate)
                pub.publish(serialize_joint_state(1_000_000_000 + k * step_ns, omega, 5.0 + 0.04 * omega**2))
                published += 1
            if now >= next_sample:
                for key, proc in procs.items():
                    if proc.poll() is not None:
                        raise SystemExit(f"error: {key} exited with {proc.returncode}")
                    rss[key].append(((now - t0 - WARMUP_S) / 60.0, _rss_kib(proc.pid)))
                next_sample += sample_s
            ex.spin_once(timeout_sec=0.002)
        settle = time.monotonic() + 3.0  # the estimator's last 1 Hz diagnostics hold its final count
        while time.monotonic() < settle:
            ex.spin_once(timeout_sec=0.05)
    finally:
        for proc in procs.values():
            proc.send_signal(signal.SIGINT)
        for proc in procs.values():
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        counts_file.seek(0)
        for line in counts_file.read().splitlines():
            if line.startswith("arrivals "):
                arrivals["passthrough"] = int(line.split()[1])
        counts_file.close()
        ex.shutdown()
        node.destroy_node()  # type: ignore[no-untyped-call]
        rclpy.try_shutdown(context=ctx)
    return {
        "published": published,
        "counts": counts,
        "arrivals": arrivals,
        "rss": rss,
        "elapsed_s": time.monotonic() - t0,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0, help="soak duration after the warm-up")
    ap.add_argument("--rate", type=float, default=1000.0, help="shaft/state rate [Hz]")
    ap.add_argument("--sample-s", type=float, default=10.0, help="RSS sampling period [s]")
    ap.add_argument("--passthrough", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.passthrough:
        return passthrough()
    r = soak(args.minutes, args.rate, args.sample_s)
    mem = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    print(f"# soak: {args.minutes:g} min at {args.rate:g} Hz after {WARMUP_S:g} s warm-up")
    print(f"# machine: {os.cpu_count()} cores {cpu_model()} {platform.machine()}, {mem:.0f} GiB,"
          f" Python {platform.python_version()}")  # fmt: skip
    print(f"# load average at the end (1, 5, 15 min): {', '.join(f'{x:.1f}' for x in os.getloadavg())}")
    print(f"# published {r['published']} samples in {r['elapsed_s']:.0f} s")
    print("| node | RSS start [MiB] | RSS end [MiB] | slope [KiB/min] | in: received | in: loss [%] "
          "| out: at the sink | out: loss [%] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    loss: dict[str, float] = {}
    pub = r["published"] or 1
    for key in ("estimator", "passthrough"):
        pts = r["rss"][key]
        start, end = (pts[0][1], pts[-1][1]) if pts else (0, 0)
        got, came = r["counts"][key], r["arrivals"][key]
        loss[key] = 100.0 * (1.0 - got / pub)
        mib = (f"{start / 1024:.1f}", f"{end / 1024:.1f}", f"{_slope(pts):.1f}")
        came_text = f"{100.0 * (1.0 - came / pub):.3f}" if came >= got else "n/a (count not reported)"
        row = (key, *mib, came, came_text, got, f"{loss[key]:.3f}")
        print("| " + " | ".join(str(c) for c in row) + " |")
    extra = loss["estimator"] - loss["passthrough"]
    verdict = "ok" if extra <= 0.3 else "FAIL"
    print(f"# estimator loss (out) beyond the pass-through's: {extra:+.3f} percentage points ({verdict});"
          " 'in' is what each node says it received")  # fmt: skip
    return 0 if verdict == "ok" else 1


if __name__ == "__main__":
    raise SystemExit(main())
