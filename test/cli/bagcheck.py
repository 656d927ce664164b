"""Shared by the CLI tests: compare a replayed estimate bag with the truth of its input bag."""

from __future__ import annotations

import math
from pathlib import Path

from thrust_estimator.bag import read_messages

__all__ = ["thrust_nrmse"]


def thrust_nrmse(bag: Path, estimate_bag: Path, *, skip_s: float = 2.0) -> float:
    """RMS of T^ - T over peak |T| after the first ``skip_s`` seconds; checks one estimate per sample."""
    truth = {stamp: msg.wrench.force.x for _, stamp, msg in read_messages(bag, ["/truth/thrust"])}
    shaft = [stamp for _, stamp, _ in read_messages(bag, ["/shaft/state"])]
    est = {stamp: msg.wrench.force.x for _, stamp, msg in read_messages(estimate_bag, ["/thrust/estimate"])}
    assert sorted(est) == shaft, "not one estimate per shaft/state sample with the same stamps"
    start = shaft[0] + round(skip_s * 1e9)
    kept = [s for s in shaft if s >= start]
    errors = [est[s] - truth[s] for s in kept]
    peak = max(abs(truth[s]) for s in kept)
    return math.sqrt(sum(e * e for e in errors) / len(errors)) / peak
