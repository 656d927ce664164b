"""Shared by the bag tests: a sample bag and the independent ``mcap`` + ``mcap_ros2`` readers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from thrust_estimator import bag as bagpkg
from thrust_estimator.bag import BagWriter, DiagnosticEntry

__all__ = [
    "SAMPLE_BAG_COUNTS",
    "TS",
    "T",
    "header",
    "mcap_chunks",
    "mcap_messages",
    "vec",
    "write_sample_bag",
]

TS = bagpkg.typestore()
T = TS.types


def header(stamp_ns: int, frame_id: str = "") -> object:
    sec, nsec = divmod(stamp_ns, 1_000_000_000)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec), frame_id=frame_id
    )


def vec(x: float, y: float = 0.0, z: float = 0.0) -> object:
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def mcap_messages(path: Path) -> list[tuple[str, int, Any]]:
    """(topic, log time, decoded message) by the independent ``mcap`` + ``mcap_ros2`` readers."""
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(ch.topic, m.log_time, ros) for _, ch, m, ros in reader.iter_decoded_messages()]


def mcap_chunks(path: Path) -> int:
    """Number of chunks in the MCAP summary (by the ``mcap`` reader)."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return len(summary.chunk_indexes)


SAMPLE_BAG_COUNTS = {
    "/shaft/state": 5,
    "/truth/thrust": 5,
    "/vessel/velocity": 5,
    "/thrust/setpoint": 5,
    "/diagnostics": 1,
    "/clock": 1,
}
"""Messages per topic that :func:`write_sample_bag` writes."""


def write_sample_bag(path: Path, storage: bagpkg.Storage = "mcap", n: int = 5) -> None:
    with BagWriter(path, storage=storage) as out:
        for k in range(n):
            stamp = 1_000_000_000 + k * 5_000_000
            out.write_joint_state("shaft/state", stamp, 10.0 + k, 2.0 * k)
            out.write_wrench("truth/thrust", stamp, 100.0 + k, 3.0 + k)
            out.write_twist("vessel/velocity", stamp, 0.5 * k)
            out.write_float64("thrust/setpoint", stamp, -7.5)
        out.write_diagnostics(
            1_000_000_000, [DiagnosticEntry("plant_simulator: plant", "ok", 0, "sim", {"rate_hz": "200"})]
        )
        out.write_clock(1_000_000_000)
