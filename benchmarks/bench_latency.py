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

Times are the DDS's own: a sample's publication time (system clock, taken just before
``publish``) against the ``received_timestamp`` of its estimate's message info (set by the DDS
when the message reached this process), so that this process's own Python executor, busy with
one node's estimate while the other's arrives, is not counted against the second one; the p50
at the callback (the arrival in this process's subscription callback) is printed too. Each case
runs ``--repeat`` times, the node started (and matched) first alternating, since the DDS sends a
sample to its readers in the order they matched; the table gives the median over the runs
(with an even number of runs the upper of the two middle values; loss: the sum); with
``--control`` each case also runs with a second pass-through in the estimator's place, so the
ratio that two identical nodes get on this machine shows how far the figures can be trusted.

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

from thrust_estimator.nodes.qos import QOS_PUBLISHER
from thrust_estimator.nodes.stamps import ns_to_stamp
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


def _commands(case: Case, control: bool) -> dict[str, list[str]]:
    params: dict[str, Any] = {"joint_names": case.names} if case.joints > 1 else {}
    if control:  # a second pass-through in the estimator's place, under the estimator's names
        est = [sys.executable, "-m", "thrust_estimator.testing.passthrough", *ros_args(parameters=params)]
    else:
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


def _cpu_seconds(proc: subprocess.Popen[bytes]) -> float:
    """User + system CPU time [s] of a child process so far (all its threads, /proc)."""
    fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _percentile(values: Sequence[float], q: float) -> float:
    s = sorted(values)
    if not s:
        return float("nan")
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def run_case(
    case: Case, seconds: float, warmup: float, log_dir: Path, control: bool = False, first: str = NODES[0]
) -> dict[str, dict[str, float]]:
    """Latencies [us] and loss of both nodes in one run of ``case`` (``control``: two pass-throughs).

    The node ``first`` is started and matched first: the DDS sends each sample to the matched
    readers in the order they matched, so :func:`main` alternates it over the runs.
    """
    domain = next_domain_id()
    env = process_env(domain)
    log_dir.mkdir(parents=True, exist_ok=True)
    procs: list[subprocess.Popen[bytes]] = []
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
        arrivals: dict[str, list[tuple[int, int, int]]] = {n: [] for n in NODES}

        def collector(store: list[tuple[int, int, int]]) -> Any:
            def on_msg(raw: bytes, info: Any) -> None:
                now = time.time_ns()
                sec = int.from_bytes(raw[4:8], "little", signed=True)
                nsec = int.from_bytes(raw[8:12], "little")
                store.append((sec * 1_000_000_000 + nsec, int(info["received_timestamp"]), now))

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
        commands = _commands(case, control)
        started = sorted(NODES, key=lambda n: n != first)
        for count, name in enumerate(started, start=1):
            tag = "_control" if control else ""
            log = (log_dir / f"{name}_{case.rate_hz:g}_{case.joints}{tag}.log").open("ab")
            procs.append(subprocess.Popen(commands[name], env=env, stdout=log, stderr=subprocess.STDOUT))
            deadline = time.monotonic() + 30.0  # this node up: its subscription and publishers matched
            while pub.get_subscription_count() < count or any(
                node.count_publishers(t) < 1 for t in _topics(case, name)
            ):
                if time.monotonic() > deadline:
                    raise RuntimeError(f"{name} did not come up; logs in {log_dir}")
                time.sleep(0.05)
        samples = _samples(case, round((warmup + seconds) * case.rate_hz))
        period = 1.0 / case.rate_hz
        start = time.perf_counter()
        cpu_start = {name: _cpu_seconds(proc) for name, proc in zip(started, procs, strict=True)}
        for k, (stamp, raw) in enumerate(samples):
            while (delay := start + k * period - time.perf_counter()) > 0:
                time.sleep(min(delay, 0.0005) if delay > 0.0002 else 0)
            sent[stamp] = time.time_ns()
            pub.publish(raw)
        time.sleep(1.0)  # the last estimates arrive
        cpu = {n: _cpu_seconds(p) - cpu_start[n] for n, p in zip(started, procs, strict=True)}
        executor.shutdown()
        counted = {s for k, (s, _) in enumerate(samples) if k >= warmup * case.rate_hz}
        result: dict[str, dict[str, float]] = {}
        for name in NODES:
            got = [(s, t, c) for s, t, c in list(arrivals[name]) if s in counted]
            lat = [(t - sent[s]) / 1e3 for s, t, _ in got]
            cb = [(c - sent[s]) / 1e3 for s, _, c in got]
            expected = len(counted) * case.joints
            result[name] = {
                "cpu_us": cpu[name] / len(samples) * 1e6,
                "p50": _percentile(lat, 0.5),
                "p99": _percentile(lat, 0.99),
                "p50_cb": _percentile(cb, 0.5),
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


def _median(values: Sequence[float]) -> float:
    return _percentile(values, 0.5)


def _rows(
    case: Case, runs: list[dict[str, dict[str, float]]], target: float, control: bool
) -> tuple[list[str], bool]:
    """The table rows of the runs of one case (medians over runs; loss summed); met (control: True)?"""
    rows = []
    met_all = True
    for name in ("pass_through", "estimator"):
        ratio = _median([r[name]["p50"] / r["pass_through"]["p50"] for r in runs])
        ratio_cb = _median([r[name]["p50_cb"] / r["pass_through"]["p50_cb"] for r in runs])
        lost = sum(r[name]["lost"] for r in runs)
        expected = sum(r[name]["expected"] for r in runs)
        met = goal = ""
        label = name
        if name == "estimator" and control:  # a second pass-through in its slot: no target
            label = "pass_through (control)"
        elif name == "estimator":
            good = ratio <= target and lost <= sum(r["pass_through"]["lost"] for r in runs)
            met_all = good
            met = "yes" if good else "NO"
            goal = f"<= {target:g}"
        p50 = _median([r[name]["p50"] for r in runs])
        p99 = _median([r[name]["p99"] for r in runs])
        p50_cb = _median([r[name]["p50_cb"] for r in runs])
        cpu = _median([r[name]["cpu_us"] for r in runs])
        rows.append(
            f"| {case.rate_hz:g} Hz | {case.joints} | {label} | {p50:.0f} | {p99:.0f} | "
            f"{lost:.0f} / {expected:.0f} | {ratio:.2f} | {goal} | {met} | "
            f"{p50_cb:.0f} | {ratio_cb:.2f} | {cpu:.0f} |"
        )
    return rows, met_all


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--seconds", type=float, default=10.0, help="counted seconds per case (default 10)")
    ap.add_argument("--warmup", type=float, default=1.0, help="seconds not counted (default 1)")
    ap.add_argument("--log-dir", type=Path, default=None, help="node logs (default: a new temporary folder)")
    ap.add_argument("--repeat", type=int, default=4, help="runs per case; medians are printed (default 4)")
    ap.add_argument("--control", action="store_true", help="also run each case with two pass-throughs")
    args = ap.parse_args(argv)
    if args.log_dir is None:
        args.log_dir = Path(tempfile.mkdtemp(prefix="bench_latency-"))
    cases = [(Case(200.0, 1), 1.15), (Case(1000.0, 1), 1.15), (Case(200.0, 8), 1.3)]
    load = os.getloadavg()
    print(f"# bench_latency: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"# load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; {args.seconds:g} s per run "
          f"after a {args.warmup:g} s warm-up; {args.repeat} runs per case, medians")  # fmt: skip
    print()
    print("| rate | joints | node | p50 [us] | p99 [us] | lost / counted | p50 ratio | target | met "
          "| p50 at callback [us] | ratio at callback | CPU per sample [us] |")  # fmt: skip
    print("|---:|---:|---|---:|---:|---:|---:|---:|---|---:|---:|---:|")
    ok = True
    for case, target in cases:
        for control in (False, True) if args.control else (False,):
            runs = [  # the node matched first alternates (the DDS sends in match order)
                run_case(case, args.seconds, args.warmup, args.log_dir, control, NODES[k % 2])
                for k in range(args.repeat)
            ]
            rows, met = _rows(case, runs, target, control)
            ok &= met
            print("\n".join(rows), flush=True)
    print(f"\n# load average at end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
