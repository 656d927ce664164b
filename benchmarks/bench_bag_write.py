"""Cost of writing one message into an MCAP bag: BagWriter against rosbags' Writer; prints a table.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_bag_write.py [--samples 20000] [--topics 8]

The same serialised JointState messages (``--samples`` stamps, one message per topic each) are
written with :meth:`BagWriter.write_raw` (MCAP through ``bag/mcap_storage.py``) and with
``rosbags.rosbag2.Writer.write`` (MCAP, its own storage); best of three, closing the bag
included.  Wall-clock figures: informative, never asserted.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

from _common import cpu_model

from thrust_estimator.bag import BagWriter
from thrust_estimator.bag.codec import serialize_joint_state
from thrust_estimator.bag.metadata import JOINT_STATE, typestore


def _ours(path: Path, data: list[bytes], topics: int) -> float:
    t0 = time.perf_counter()
    with BagWriter(path) as bag:
        for i, raw in enumerate(data):
            for k in range(topics):
                bag.write_raw(f"/a{k}", JOINT_STATE, i * 5_000_000, raw)
    return time.perf_counter() - t0


def _rosbags(path: Path, data: list[bytes], topics: int) -> float:
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = typestore()
    t0 = time.perf_counter()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = [writer.add_connection(f"/a{k}", JOINT_STATE, typestore=store) for k in range(topics)]
        for i, raw in enumerate(data):
            for conn in conns:
                writer.write(conn, i * 5_000_000, raw)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--topics", type=int, default=8)
    args = ap.parse_args(argv)
    data = [serialize_joint_state(i * 5_000_000, 0.01 * i, 1.0) for i in range(args.samples)]
    n = args.samples * args.topics
    tmp = Path(tempfile.mkdtemp(prefix="bench_bag_write_"))
    try:
        best = {"BagWriter.write_raw (McapStorage)": float("inf"), "rosbags Writer.write": float("inf")}
        for rep in range(3):
            for label, fn in (
                ("BagWriter.write_raw (McapStorage)", _ours),
                ("rosbags Writer.write", _rosbags),
            ):
                path = tmp / f"{rep}_{fn.__name__}"
                best[label] = min(best[label], fn(path, data, args.topics))
                shutil.rmtree(path, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    load = os.getloadavg()
    print(f"# bench_bag_write: {cpu_model()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"# {args.samples} samples x {args.topics} topics; load average {load[0]:.2f}")
    print("| writer | us a message |")
    print("|---|---:|")
    for label, sec in best.items():
        print(f"| {label} | {sec / n * 1e6:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
