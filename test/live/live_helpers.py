"""Helpers of the live record/play tests: a private Context spun in a thread, a small simulated bag."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from thrust_estimator.cli import main

REPO = Path(__file__).resolve().parents[2]


@contextmanager
def spun(*names: str) -> Iterator[tuple[Context, list[Node], SingleThreadedExecutor]]:
    """A fresh Context with nodes ``names``, spun by a background thread until the block ends."""
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = [Node(n, context=ctx) for n in names]
    for n in nodes:
        executor.add_node(n)
    done = threading.Event()

    def spin() -> None:
        while not done.is_set() and ctx.ok():
            executor.spin_once(timeout_sec=0.02)

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    try:
        yield ctx, nodes, executor
    finally:
        done.set()
        thread.join(timeout=5)
        executor.shutdown()
        for n in nodes:
            n.destroy_node()
        ctx.try_shutdown()


def simulated_bag(path: Path, seconds: float = 1.0, scenario: str = "waves") -> Path:
    """A plant bag of ``seconds`` written by `thrust-estimator simulate` (seed 3)."""
    args = [
        "simulate",
        "--scenario",
        scenario,
        "--duration",
        str(seconds),
        "--seed",
        "3",
        "--output",
        str(path),
    ]
    assert main(args) == 0
    return path
