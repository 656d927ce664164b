"""thrust_estimator.replay: the accuracy table and replay_bag (the library of `thrust-estimator replay`)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from replay_samples import state_stamps, write_sim_bag

from thrust_estimator.bag import iter_estimates
from thrust_estimator.factory import load_estimator_params
from thrust_estimator.replay import accuracy_table, replay_bag


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_sim_bag(tmp_path_factory.mktemp("sim") / "run")


def test_accuracy_table_known_errors() -> None:
    rng = np.random.default_rng(7)
    n = 4000
    stamps = np.arange(n, dtype=np.int64) * 1_000_000  # 1 kHz, 4 s
    omega = np.where(np.arange(n) < n // 2, 10.0, -10.0)
    truth = 100.0 * np.sin(np.linspace(0.0, 6.0, n))
    err = rng.normal(0.0, 2.0, n)
    rows = accuracy_table(
        stamps,
        omega,
        truth + err,
        err,
        np.full(n, np.nan),
        truth + 5.0,
        stamps,
        truth,
        np.zeros(n),
        stamps,
        np.where(np.arange(n) % 2 == 0, 1.0, -1.0),
    )
    by = {r.label: r for r in rows}
    keep = stamps >= 2_000_000_000
    peak = np.max(np.abs(truth[keep]))
    assert by["all"].samples == int(keep.sum())
    assert by["all"].nrmse == pytest.approx(100 * np.sqrt(np.mean(err[keep] ** 2)) / peak)
    assert by["all"].nrmse_static == pytest.approx(500.0 / peak)
    assert np.isnan(by["all"].nrmse_ct)
    assert by["all"].rms_torque == pytest.approx(np.sqrt(np.mean(err[keep] ** 2)))
    # after 2 s only omega < 0 remains: quadrants 2 and 3 only
    assert {r.label.split()[0] for r in rows} == {"all", "Q2", "Q3"}
    assert sum(r.samples for r in rows if r.label != "all") == by["all"].samples


def test_progress_bar_reaches_100_percent(sim_bag: Path, tmp_path: Path) -> None:
    stream = io.StringIO()
    res = replay_bag(sim_bag, load_estimator_params(None), tmp_path / "p", progress=stream)
    assert res.written == res.samples == 3000
    text = stream.getvalue()
    assert text.startswith("\rreplay [")
    assert "100.0% " in text.rsplit("\r", 1)[-1]
    assert text.endswith("\n")


def test_replay_bag_writes_what_it_estimates(sim_bag: Path, tmp_path: Path) -> None:
    seen: list[tuple[int, float, float]] = []
    res = replay_bag(
        sim_bag,
        load_estimator_params(None),
        tmp_path / "est",
        on_estimate=lambda stamp, est: seen.append((stamp, est.thrust, est.torque)),
    )
    written = [(stamp, thrust, torque) for _log, stamp, thrust, torque in iter_estimates(tmp_path / "est")]
    assert written == seen
    assert [s for s, _, _ in seen] == state_stamps(sim_bag)
    assert (res.samples, res.written, res.malformed, res.rejected) == (3000, 3000, {}, {})
    assert [r.label for r in res.accuracy][:1] == ["all"]
    assert np.isfinite(res.accuracy[0].nrmse)
