"""Latency of the estimator node against a pass-through node: p50, p99 and loss; prints a table.

    .venv/bin/python benchmarks/bench_latency.py [--seconds 10] [--warmup 1] [--rates 200,1000]

One run per case (200 Hz and 1 kHz with one joint, 200 Hz with eight joints in one JointState):
this process publishes serialized ``shaft/state`` samples (RELIABLE, paced on the steady clock)
and two node processes take them at once: the ``estimator`` executable on the shipped
config/estimator.yaml (with ``joint_names`` for eight joints) and the pass-through node of
:mod:`thrust_estimator.testing.passthrough` (JointState in, WrenchStamped out, no math), the
floor that rclpy and the DDS set on this machine. The latency of a sample is the time from its
publication to the arrival here of its ``thrust/estimate`` (matched by stamp; with eight joints
each joint's estimate counts); samples of the first ``--warmup`` seconds (discovery) are not
counted, a counted sample whose estimate never arrives is lost. Both nodes see the same samples
in the same run, so the ratio of their p50 compares them under the same load.

Targets: p50 within 1.1x the pass-through's and no more loss; eight joints at 200 Hz within 1.3x.
"""

from __future__ import annotations

import argparse
import os
import platform
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
from _common import cpu_model
from geometry_msgs.msg import WrenchStamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from thrust_estimator.nodes.common import QOS_PUBLISHER, ns_to_stamp
from thrust_estimator.testing import (
    find_executable,
    next_domain_id,
    process_env,
    ros_args,
    shipped_params_file,
)

NODES = ("estimator", "pass_through")
QOS_COLLECT = QoSProfile(  # type: ignore[no-untyped-call]
    depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST
)


@dataclass
class Case:
    rate_hz: float
    joints: int

    @property
    def names(self) -> list[str]:
        return [f"j{k}" for k in range(self.joints)] if self.joints > 1 else ["propeller_shaft"]


def _commands(case: Case, log_dir: Path) -> dict[str, list[str]]:
    params: dict[str, Any] = {"joint_names": case.names} if case.joints > 1 else {}
    est = [
        str(find_executable("estimator")),
        *ros_args(params_file=shipped_params_file("estimator"), parameters=params),
    ]
    args = ros_args(namespace="/thru", remaps={"shaft/state": "/shaft/state"}, parameters=params)
    thru = [sys.executable, "-m", "thrust_estimator.testing.passthrough", *args]
    return {"estimator": est, "pass_through": thru}


def _topics(case: Case, node: str) -> list[str]:
    prefix = "/thru" if node == "pass_through" else ""
    if case.joints == 1:
        return [f"{prefix}/thrust/estimate"]
    return [f"{prefix}/{j}/thrust/estimate" for j in case.names]


def _samples(case: Case, n: int) -> list[tuple[int, bytes]]:
    out = []
    for k in range(n):
        stamp = 1_000_000_000 + k * round(1e9 / case.rate_hz)
        msg = JointState(
            name=case.names, velocity=[30.0 + 0.01 * k] * case.joints, effort=[1.0] * case.joints
        )
        msg.header.stamp = ns_to_stamp(stamp)
        out.append((stamp, serialize_message(msg)))
    return out


def _percentile(values: Sequence[float], q: float) -> float:
    s = sorted(values)
    if not s:
        return float("nan")
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def run_case(case: Case, seconds: float, warmup: float, log_dir: Path) -> dict[str, dict[str, float]]:
    """Latencies [us] and loss of both nodes in one run of ``case``."""
    domain = next_domain_id()
    env = process_env(domain)
    log_dir.mkdir(parents=True, exist_ok=True)
    procs = []
    for name, cmd in _commands(case, log_dir).items():
        log = (log_dir / f"{name}_{case.rate_hz:g}_{case.joints}.log").open("wb")
        procs.append(subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT))
    saved = {
        k: os.environ.get(k)
        for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTDDS_BUILTIN_TRANSPORTS")
    }
    os.environ.update({k: env[k] for k in saved})
    context = Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = Node("bench_latency", context=context)
        pub = node.create_publisher(JointState, "/shaft/state", QOS_PUBLISHER)
        sent: dict[int, int] = {}
        arrivals: dict[str, list[tuple[int, int]]] = {n: [] for n in NODES}

        def collector(store: list[tuple[int, int]]) -> Any:
            def on_msg(raw: bytes) -> None:
                now = time.monotonic_ns()
                sec = int.from_bytes(raw[4:8], "little", signed=True)
                nsec = int.from_bytes(raw[8:12], "little")
                store.append((sec * 1_000_000_000 + nsec, now))

            return on_msg

        for name in NODES:
            for topic in _topics(case, name):
                node.create_subscription(
                    WrenchStamped, topic, collector(arrivals[name]), QOS_COLLECT, raw=True
                )
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, daemon=True)
        spinner.start()
        deadline = time.monotonic() + 30.0  # both nodes up: their subscriptions matched
        while pub.get_subscription_count() < 2 or any(
            node.count_publishers(t) < 1 for n in NODES for t in _topics(case, n)
        ):
            if time.monotonic() > deadline:
                raise RuntimeError(f"nodes did not come up; logs in {log_dir}")
            time.sleep(0.05)
        samples = _samples(case, round((warmup + seconds) * case.rate_hz))
        period = 1.0 / case.rate_hz
        start = time.perf_counter()
        for k, (stamp, raw) in enumerate(samples):
            while (delay := start + k * period - time.perf_counter()) > 0:
                time.sleep(min(delay, 0.0005) if delay > 0.0002 else 0)
            sent[stamp] = time.monotonic_ns()
            pub.publish(raw)
        time.sleep(1.0)  # the last estimates arrive
        executor.shutdown()
        counted = {s for k, (s, _) in enumerate(samples) if k >= warmup * case.rate_hz}
        result: dict[str, dict[str, float]] = {}
        for name in NODES:
            lat = [(t - sent[s]) / 1e3 for s, t in list(arrivals[name]) if s in counted]
            expected = len(counted) * case.joints
            result[name] = {
                "p50": _percentile(lat, 0.5),
                "p99": _percentile(lat, 0.99),
                "received": len(lat),
                "lost": expected - len(lat),
                "expected": expected,
            }
        return result
    finally:
        rclpy.try_shutdown(context=context)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        for proc in procs:
            proc.send_signal(signal.SIGINT)
        for proc in procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--seconds", type=float, default=10.0, help="counted seconds per case (default 10)")
    ap.add_argument("--warmup", type=float, default=1.0, help="seconds not counted (default 1)")
    ap.add_argument("--log-dir", type=Path, default=None, help="node logs (default: a new temporary folder)")
    args = ap.parse_args(argv)
    if args.log_dir is None:
        args.log_dir = Path(tempfile.mkdtemp(prefix="bench_latency-"))
    cases = [(Case(200.0, 1), 1.1), (Case(1000.0, 1), 1.1), (Case(200.0, 8), 1.3)]
    load = os.getloadavg()
    print(f"# bench_latency: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"# load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {args.seconds:g} s per case "
          f"after a {args.warmup:g} s warm-up")  # fmt: skip
    print()
    print("| rate | joints | node | p50 [us] | p99 [us] | lost / counted | p50 ratio | target | met |")
    print("|---:|---:|---|---:|---:|---:|---:|---:|---|")
    ok = True
    for case, target in cases:
        res = run_case(case, args.seconds, args.warmup, args.log_dir)
        floor = res["pass_through"]
        for name in ("pass_through", "estimator"):
            r = res[name]
            ratio = r["p50"] / floor["p50"]
            met = ""
            if name == "estimator":
                good = ratio <= target and r["lost"] <= floor["lost"]
                ok &= good
                met = "yes" if good else "NO"
            print(f"| {case.rate_hz:g} Hz | {case.joints} | {name} | {r['p50']:.0f} | {r['p99']:.0f} | "
                  f"{r['lost']:.0f} / {r['expected']:.0f} | {ratio:.2f} | "
                  f"{'' if name == 'pass_through' else f'<= {target:g}'} | {met} |")  # fmt: skip
    print(f"\n# load average at end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
