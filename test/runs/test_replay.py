"""runs.replay: the accuracy table and replay_bag (the library of `thrust-estimator replay`)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from replay_samples import state_stamps, write_sim_bag

from thrust_estimator.bag import iter_estimates
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.runs.replay import accuracy_table, replay_bag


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


# -- the speed aid (speed_aid.enabled, MODEL.md S1-S14) ----------------------------------------


@pytest.fixture(scope="module")
def trapezoid_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """open_water_trapezoid at 200 Hz, seed 0 (the speed-aid benchmark's case; 48 s, four quadrants)."""
    from thrust_estimator.bag import BagWriter
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.runs.simulation import run_simulation

    out = tmp_path_factory.mktemp("trap") / "run"
    with BagWriter(out) as bag:
        run_simulation(
            load_plant_params(), load_scenario("open_water_trapezoid"), rate_hz=200.0, seed=0, writer=bag
        )
    return out


def _aid_file(tmp_path: Path, enabled: bool) -> Path:
    path = tmp_path / f"aid_{enabled}.yaml"
    path.write_text(
        f"thrust_estimator:\n  ros__parameters:\n    speed_aid:\n      enabled: {str(enabled).lower()}\n"
    )
    return path


def _direct_001(bag: Path) -> list[tuple[int, float, float]]:
    """The plain 001 ThrustEstimator fed the bag's state and velocity messages in log order."""
    from rosbags.rosbag2 import Reader

    from thrust_estimator.bag import parse_joint_state
    from thrust_estimator.bag.codec import parse_vector_stamped
    from thrust_estimator.core.estimator import ThrustEstimator

    est = ThrustEstimator(load_estimator_params(None))
    t0: int | None = None
    out: list[tuple[int, float, float]] = []
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic in ("/shaft/state", "/vessel/velocity")]
        for conn, _t, raw in reader.messages(connections=conns):
            if conn.topic == "/vessel/velocity":
                stamp, values = parse_vector_stamped(raw)
                t0 = stamp if t0 is None else t0
                est.update_velocity((stamp - t0) * 1e-9, values[0])
                continue
            stamp, omega, qm = parse_joint_state(raw)
            t0 = stamp if t0 is None else t0
            e = est.update((stamp - t0) * 1e-9, omega, qm)
            if e is not None:
                out.append((stamp, e.thrust, e.torque))
    return out


@pytest.mark.slow
def test_speed_aid_from_a_params_file_lowers_the_thrust_error(trapezoid_bag: Path, tmp_path: Path) -> None:
    """speed_aid.enabled: true in a params file: NRMSE 1.21 % against the 001 scheme's 3.52 % (1.84 %
    with torque_noise_gain 0, the fixed uncertainties); the summary says the aid was in use and how
    much the measured ratio weighed."""
    off_file, on_file = _aid_file(tmp_path, False), _aid_file(tmp_path, True)
    off = replay_bag(trapezoid_bag, load_estimator_params(off_file), tmp_path / "off")
    on = replay_bag(trapezoid_bag, load_estimator_params(on_file), tmp_path / "on")
    nrmse_off, nrmse_on = off.accuracy[0].nrmse, on.accuracy[0].nrmse
    assert off.accuracy[0].label == on.accuracy[0].label == "all"
    assert nrmse_off == pytest.approx(3.52, abs=0.01)  # the 001 figure is unchanged
    assert nrmse_on < 1.5
    assert nrmse_on < nrmse_off - 2.0
    assert (off.aid_in_use, np.isnan(off.aid_weight_mean)) == (-1, True)
    assert on.written > on.aid_in_use > 0.9 * on.written
    assert 0.5 < on.aid_weight_mean < 0.95
    assert on.accuracy[0].nrmse_ct == off.accuracy[0].nrmse_ct  # the C_T baseline is untouched


@pytest.mark.slow
def test_speed_aid_off_is_bit_identical_to_the_001_estimator(trapezoid_bag: Path, tmp_path: Path) -> None:
    replay_bag(trapezoid_bag, load_estimator_params(_aid_file(tmp_path, False)), tmp_path / "off")
    written = [(stamp, thrust, torque) for _log, stamp, thrust, torque in iter_estimates(tmp_path / "off")]
    assert written == _direct_001(trapezoid_bag)
    assert len(written) == 9600


@pytest.mark.slow
def test_simulate_with_the_estimator_feeds_it_the_surge_speed(tmp_path: Path) -> None:
    """`simulate --estimator --estimator-params FILE` builds through the factory; the run's logged surge
    speed reaches the estimator, so the aid lowers the thrust error and the 001 figure is unchanged."""
    from thrust_estimator.config.factory import build_estimator_for
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.core.speed_aid import SpeedAidedEstimator
    from thrust_estimator.runs.simulation import run_simulation

    rms = {}
    for enabled in (False, True):
        est = build_estimator_for(_aid_file(tmp_path, enabled))
        assert isinstance(est, SpeedAidedEstimator) is enabled
        summary = run_simulation(
            load_plant_params(), load_scenario("open_water_trapezoid"), rate_hz=200.0, seed=0, estimator=est
        )
        rms[enabled] = summary.thrust_error_rms
        assert est.counters["velocity_accepted"] == 9600
    assert rms[False] == pytest.approx(5.635, abs=0.001)  # as before the aid existed
    assert rms[True] < 0.6 * rms[False]


@pytest.mark.slow
def test_report_replays_with_the_speed_aid(trapezoid_bag: Path, tmp_path: Path) -> None:
    from thrust_estimator.runs.report import load_report

    rep = load_report(trapezoid_bag, load_estimator_params(_aid_file(tmp_path, True)))
    row = rep.row()
    assert row is not None
    assert row.nrmse < 2.2
    assert 0.5 < rep.aid_weight_mean < 0.95
    assert np.isnan(load_report(trapezoid_bag, load_estimator_params(None)).aid_weight_mean)
