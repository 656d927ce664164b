"""Noise of T_hat and of the smoothed estimate on the steady steps of a recorded closed-loop bag.

    PYTHONPATH=. .venv/bin/python benchmarks/bench_smoothing.py [--bag bags/thrust_step]
                                                              [--tau 0.02,0.05,0.1,0.2] [--settle 5]

Replays the bag (``runs.replay.replay_bag``, shipped estimator parameters) once per time constant
tau of ``output.smoothing_time_constant`` and prints, for every steady step of ``thrust/setpoint``
(from ``--settle`` seconds after the set-point changed until it changes again), RMS(T_hat - T) and
RMS(T_hat_s - T) [N] with the true thrust T of ``truth/thrust`` interpolated to the estimate
stamps, and the ``thrust_noise_n`` the diagnostics report at the end of the replay (robust RMS of
T_hat minus its 0.1 s low-pass).  The smoothed estimate lags by tau at low frequency.
"""

from __future__ import annotations

import argparse
import itertools
import platform
import struct
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import numpy.typing as npt
from _common import cpu_model

from thrust_estimator.bag import iter_estimates
from thrust_estimator.bag.reader import open_bag_reader, reading
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.smoothing import OutputParams
from thrust_estimator.runs.replay import ESTIMATE_SMOOTHED_TOPIC, ESTIMATE_TOPIC, replay_bag

FloatArray = npt.NDArray[np.float64]


def _setpoint(bag: Path) -> tuple[npt.NDArray[np.int64], FloatArray]:
    """(log time [ns], T_d [N]) of ``thrust/setpoint`` (std_msgs/Float64: CDR header, one double)."""
    reader = open_bag_reader(bag)
    try:
        conns = [c for c in reader.connections if c.topic.lstrip("/") == "thrust/setpoint"]
        rows = [
            (t, struct.unpack_from("<d", raw, 4)[0]) for _c, t, raw in reading(bag, reader.messages(conns))
        ]
    finally:
        reader.close()
    if not rows:
        raise SystemExit(f"{bag}: no thrust/setpoint topic")
    return np.array([r[0] for r in rows], dtype=np.int64), np.array([r[1] for r in rows])


def _series(bag: Path, topic: str) -> tuple[npt.NDArray[np.int64], FloatArray]:
    rows = [(s, f) for _t, s, f, _q in iter_estimates(bag, topic)]
    return np.array([r[0] for r in rows], dtype=np.int64), np.array([r[1] for r in rows])


def _steps(t_ns: npt.NDArray[np.int64], sp: FloatArray, settle_ns: int) -> list[tuple[int, int, float]]:
    """(start, end [ns], T_d) of each steady step, ``settle_ns`` after the set-point changed."""
    change = np.flatnonzero(np.abs(np.diff(sp)) > 1e-9) + 1
    bounds = [0, *change.tolist(), len(sp)]
    out = []
    for a, b in itertools.pairwise(bounds):
        start, end = int(t_ns[a]) + settle_ns, int(t_ns[b - 1])
        if end > start:
            out.append((start, end, float(sp[a])))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bag", type=Path, default=Path("bags/thrust_step"))
    ap.add_argument("--tau", default="0.02,0.05,0.1,0.2", help="time constants [s], comma-separated")
    ap.add_argument("--settle", type=float, default=5.0, help="seconds left out after each set-point change")
    args = ap.parse_args(argv)
    taus = [float(x) for x in args.tau.split(",")]
    base = load_estimator_params(None)
    sp_t, sp = _setpoint(args.bag)
    tt, tT = _series(args.bag, "/truth/thrust")
    steps = _steps(sp_t, sp, int(args.settle * 1e9))
    print(f"{args.bag}: {len(steps)} steady steps; machine: {cpu_model()} ({platform.python_version()})")
    header = (
        f"{'tau [s]':>8} {'step T_d [N]':>13} {'samples':>8} {'RMS(T_hat-T) [N]':>17} {'RMS(T_s-T) [N]':>15}"
    )
    print(header)
    with tempfile.TemporaryDirectory() as tmp:
        for k, tau in enumerate(taus):
            params = replace(base, output=OutputParams(smoothing_time_constant=tau))
            out = Path(tmp) / f"out{k}"
            result = replay_bag(args.bag, params, out)
            et, eT = _series(out, ESTIMATE_TOPIC)
            st, sT = _series(out, ESTIMATE_SMOOTHED_TOPIC)
            if not np.array_equal(et, st):
                raise SystemExit("smoothed stamps differ from the estimate stamps")
            truth = np.interp(et.astype(np.float64), tt.astype(np.float64), tT)
            for start, end, td in steps:
                m = (et >= start) & (et <= end)
                raw = float(np.sqrt(np.mean((eT[m] - truth[m]) ** 2)))
                smooth = float(np.sqrt(np.mean((sT[m] - truth[m]) ** 2)))
                print(f"{tau:>8.3f} {td:>13.1f} {int(m.sum()):>8d} {raw:>17.3f} {smooth:>15.3f}")
            print(f"{'':>8} thrust_noise_n at the end: {result.thrust_noise:.3f} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
