"""Cost of one ``shaft/state`` sample in the estimator node and in the pass-through node, in-process.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_callback.py [--samples 20000] [--cold 1000]

The decomposition behind ``bench_latency.py`` (docs/benchmarks.md, "Live latency"). Medians [us]
over serialized one-joint samples 5 ms apart in stamp time, for the ``estimator`` node (shipped
config/estimator.yaml), the pass-through node of :mod:`thrust_estimator.testing.passthrough`
and, for reference, the estimator core alone (``ThrustEstimator.update``):

- hot: the ``shaft/state`` callback (or ``update``) called back to back, ``--samples`` times;
- cold: the same, ``--cold`` times, each call after a 2 ms sleep and a sweep over 64 MiB of
  memory, so that it finds the caches as a sample at 200 Hz finds them on a shared machine;
- spin_once: a sample published in the same Context, 0.5 ms to arrive, then one
  ``SingleThreadedExecutor.spin_once`` that takes and handles it (rclpy rebuilds the wait set,
  as for every sample live), ``--cold`` times;
- the estimator node's callback and the core again with stamps jittered by +-1 us and +-50 us
  (uniform, seeded), as real drives stamp.

The nodes' outputs have no subscriber here. Wall-clock figures: informative, never asserted.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import rclpy
from _common import cpu_model
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from thrust_estimator.bag.codec import serialize_joint_state
from thrust_estimator.config.factory import build_estimator_for
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.nodes.qos import QOS_PUBLISHER
from thrust_estimator.testing.passthrough import PassThroughNode

PERIOD_NS = 5_000_000
JITTERS_NS = (1_000, 50_000)
"""Stamp jitter of the jittered rows [ns] (uniform +-jitter around the periodic stamp, seeded)."""
T0_NS = 1_700_000_000_000_000_000
_SWEEP = np.ones(64 * 2**20 // 8)  # 64 MiB


class _Samples:
    """Samples (stamp [ns], omega [rad/s], Q_m [N m]) with ever later stamps and a moving omega.

    ``jitter_ns``: each stamp moved by a uniform +-jitter from its periodic place (seeded).
    """

    def __init__(self, jitter_ns: int = 0, seed: int = 0) -> None:
        self.k = 0
        self.jitter_ns = jitter_ns
        self.rng = np.random.default_rng(seed)

    def take(self, n: int) -> list[tuple[int, float, float]]:
        j = self.jitter_ns
        out = [
            (
                T0_NS + k * PERIOD_NS + (int(self.rng.integers(-j, j + 1)) if j else 0),
                40.0 + 0.5 * math.sin(0.01 * k),
                2.0 + 0.05 * math.cos(0.01 * k),
            )
            for k in range(self.k + 1, self.k + n + 1)
        ]
        self.k += n
        return out

    def raw(self, n: int) -> list[bytes]:
        return [serialize_joint_state(*s) for s in self.take(n)]


def _median_us(call: Callable[[Any], object], inputs: Sequence[Any], *, cold: bool) -> float:
    """Median time [us] of ``call(x)`` over ``inputs`` (only the call is timed)."""
    times = []
    for x in inputs:
        if cold:
            time.sleep(0.002)
            _SWEEP.sum()
        t = time.perf_counter_ns()
        call(x)
        times.append(time.perf_counter_ns() - t)
    return statistics.median(times) / 1e3


def _node_rows(ctx: Context, make: Any, samples: int, cold: int, jitter_ns: int = 0) -> dict[str, float]:
    """hot, cold and (without jitter) spin_once figures of one node's shaft/state callback."""
    node = make(context=ctx)
    helper = Node("bench_callback_helper", context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    try:
        src = _Samples(jitter_ns)
        callback = node._on_state  # the node's shaft/state callback (one joint)
        for raw in src.raw(200):
            callback(raw)
        out = {
            "hot": _median_us(callback, src.raw(samples), cold=False),
            "cold": _median_us(callback, src.raw(cold), cold=True),
        }
        if jitter_ns:
            return out
        pub = helper.create_publisher(JointState, "shaft/state", QOS_PUBLISHER)
        deadline = time.monotonic() + 10.0
        while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        time.sleep(0.2)  # both sides matched
        times = []
        for raw in src.raw(cold):
            pub.publish(raw)
            time.sleep(0.0005)
            t = time.perf_counter_ns()
            executor.spin_once(timeout_sec=1.0)
            times.append(time.perf_counter_ns() - t)
        out["spin_once"] = statistics.median(times) / 1e3
        return out
    finally:
        executor.shutdown()
        helper.destroy_node()  # type: ignore[no-untyped-call]
        node.destroy_node()


def _core_rows(samples: int, cold: int, jitter_ns: int = 0) -> dict[str, float]:
    est = build_estimator_for(None)
    src = _Samples(jitter_ns)

    def update(sample: tuple[int, float, float]) -> None:
        est.update((sample[0] - T0_NS) * 1e-9, sample[1], sample[2])

    for sample in src.take(200):
        update(sample)
    return {
        "hot": _median_us(update, src.take(samples), cold=False),
        "cold": _median_us(update, src.take(cold), cold=True),
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--samples", type=int, default=20000, help="hot calls per figure (default 20000)")
    ap.add_argument("--cold", type=int, default=1000, help="cold calls and spins per figure (default 1000)")
    args = ap.parse_args(argv)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"
    load = os.getloadavg()
    print(f"# bench_callback: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"# load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; medians [us]")
    print()
    print("| what | hot [us] | cold [us] | spin_once with one message [us] |")
    print("|---|---:|---:|---:|")
    ctx = Context()
    rclpy.init(context=ctx)
    try:
        for label, make in (
            ("pass-through node, callback", PassThroughNode),
            ("estimator node, callback", EstimatorNode),
        ):
            r = _node_rows(ctx, make, args.samples, args.cold)
            print(f"| {label} | {r['hot']:.1f} | {r['cold']:.1f} | {r['spin_once']:.1f} |", flush=True)
        for jit in JITTERS_NS:
            r = _node_rows(ctx, EstimatorNode, args.samples, args.cold, jit)
            what = f"estimator node, callback, stamps +-{jit / 1e3:g} us"
            print(f"| {what} | {r['hot']:.1f} | {r['cold']:.1f} | |", flush=True)
    finally:
        ctx.try_shutdown()
    for jit in (0, *JITTERS_NS):
        r = _core_rows(args.samples, args.cold, jit)
        what = f", stamps +-{jit / 1e3:g} us" if jit else ""
        print(f"| estimator core, ThrustEstimator.update{what} | {r['hot']:.1f} | {r['cold']:.1f} | |")
    print(f"\n# load average at end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
