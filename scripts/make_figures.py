#!/usr/bin/env python3
"""Draw the figures of the manual: the report of every shipped recording, and the estimator figure.

    PYTHONPATH=. .venv/bin/python scripts/make_figures.py [--reports-only] [--output FILE]

(``make figures`` runs it; ``--output`` is the estimator figure, docs/img/estimator_waves_trapezoid.png.)
The reports: ``thrust-estimator report bags/NAME --png docs/img/report_NAME.png`` for each
recording of :data:`REPORTS` (each PNG under 250 kB; docs/recordings.md shows them).

The estimator figure:

Runs the public command line only (``thrust-estimator simulate`` then
``thrust-estimator replay`` with the shipped parameter files, seed 0, 200 Hz)
on two shipped scenarios, reads the bags with ``rosbags`` and plots the true
thrust, the 001 estimate T_hat and the C_T baseline: ``waves`` (001 Fig. 18,
where the C_T baseline fails) and ``open_water_trapezoid`` (all four quadrants,
001 Figs. 13-14).  matplotlib with the Agg backend; the PNG stays under 200 kB.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_OUTPUT = ROOT / "docs" / "img" / "estimator_waves_trapezoid.png"
Series = tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]


def _run(args: Sequence[str]) -> None:
    command = [sys.executable, "-m", "thrust_estimator", *args]
    subprocess.run(command, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)


def _force_x(bag: Path, topic: str) -> Series:
    """(time [s], wrench.force.x [N]) of one WrenchStamped topic, by header stamp."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    t: list[float] = []
    f: list[float] = []
    with AnyReader([bag], default_typestore=typestore) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        for connection, _, raw in reader.messages(connections=connections):
            msg: Any = reader.deserialize(raw, connection.msgtype)
            t.append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
            f.append(msg.wrench.force.x)
    return np.asarray(t), np.asarray(f)


def _scenario(name: str, work: Path) -> dict[str, Series]:
    sim, est = work / f"{name}_sim", work / f"{name}_est"
    _run(["simulate", "--scenario", name, "--seed", "0", "--output", str(sim)])
    _run(["replay", str(sim), "--output", str(est), "--no-progress"])
    return {
        "truth": _force_x(sim, "/truth/thrust"),
        "estimate": _force_x(est, "/thrust/estimate"),
        "ct": _force_x(est, "/thrust/estimate_ct"),
    }


REPORTS = {
    "open_water_trapezoid": "open_water_trapezoid, recorded live: first open-water test (001 Figs. 13-14)",
    "open_water_sinusoid": "open_water_sinusoid, recorded live: second open-water test (001 Figs. 15-16)",
    "wake_screen": "wake_screen, recorded live: wake screen, w = 0.3 for U > 0 (001 Fig. 17)",
    "waves": "waves, recorded live: ventilation in waves (001 Fig. 18)",
    "thrust_step": "thrust_step, recorded live: closed loop, T_d 20 -> 60 -> 30 N (000 Figs. 5, 6, 8)",
}
"""The shipped recordings (bags/NAME) with the title of their report figure."""


def reports(img: Path = ROOT / "docs" / "img") -> None:
    """Draw docs/img/report_NAME.png for every recording of :data:`REPORTS`."""
    for name, title in REPORTS.items():
        png = img / f"report_{name}.png"
        _run(["report", str(ROOT / "bags" / name), "--png", str(png), "--overwrite", "--title", title])
        size = png.stat().st_size
        if size >= 250_000:
            raise SystemExit(f"{png}: {size / 1024:.0f} kB, over the 250 kB of a docs figure")
        print(f"wrote {png} ({size / 1024:.0f} kB)")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=Path, default=DEFAULT_OUTPUT)
    ap.add_argument("--reports-only", action="store_true", help="only the reports of the shipped recordings")
    args = ap.parse_args(argv)
    reports()
    if args.reports_only:
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        runs = {name: _scenario(name, Path(tmp)) for name in ("waves", "open_water_trapezoid")}
    fig, axes = plt.subplots(2, 1, figsize=(8.0, 5.6))
    windows = {"waves": (10.0, 30.0), "open_water_trapezoid": (0.0, 48.0)}
    titles = {
        "waves": "waves: U = 0, ω = 38 rad/s, ventilation near the surface (001 Fig. 18)",
        "open_water_trapezoid": "open_water_trapezoid: all four quadrants (001 Figs. 13-14)",
    }
    for ax, (name, series) in zip(axes, runs.items(), strict=True):
        lo, hi = windows[name]
        for key, label, style in (
            ("truth", "true thrust T_p", {"color": "k", "lw": 1.6}),
            ("ct", "C_T baseline (needs U and the wake)", {"color": "tab:orange", "lw": 0.9, "ls": "--"}),
            ("estimate", "001 estimate (from ω and Q_m only)", {"color": "tab:blue", "lw": 1.0}),
        ):
            t, f = series[key]
            keep = (t >= lo) & (t <= hi)
            ax.plot(t[keep], f[keep], label=label, **style)  # type: ignore[arg-type]
        ax.set_title(titles[name], fontsize=9)
        ax.set_ylabel("thrust [N]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    args.output.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.output, dpi=80)
    print(f"wrote {args.output} ({args.output.stat().st_size / 1024:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
