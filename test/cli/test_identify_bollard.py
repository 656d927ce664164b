"""thrust-estimator identify bollard: K_T0, K_Q0 per direction from simulated bollard runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from thrust_estimator.cli import main
from thrust_estimator.config import factory
from thrust_estimator.core.series import four_quadrant_set
from thrust_estimator.runs.identify import read_series

KT_FACTOR, KQ_FACTOR = 0.9, 1.05  # the plant is a B4-55 with 10 % less thrust and 5 % more torque
D, RHO = 0.3, 1025.0


def _scenario(path: Path, speeds: list[float]) -> Path:
    times, values = [0.0], [speeds[0]]
    for i, w in enumerate(speeds):
        if i:
            times.append(4.0 * i + 0.3)
            values.append(w)
        times.append(4.0 * (i + 1))
        values.append(w)
    path.write_text(
        yaml.safe_dump(
            {
                "description": f"bollard run at {speeds} rad/s",
                "duration": 4.0 * len(speeds),
                "drive_mode": "speed",
                "surge_speed": {"type": "constant", "value": 0.0},
                "shaft_speed": {"type": "piecewise_linear", "times": times, "values": values},
            }
        )
    )
    return path


def _plant(path: Path) -> Path:
    fq = four_quadrant_set("B4-55", 1.0, D, RHO).to_mapping()
    c = fq["four_quadrant"]
    fq["four_quadrant"] = {
        "a_t": [KT_FACTOR * x for x in c["a_t"]],
        "b_t": [KT_FACTOR * x for x in c["b_t"]],
        "a_q": [KQ_FACTOR * x for x in c["a_q"]],
        "b_q": [KQ_FACTOR * x for x in c["b_q"]],
    }
    params = {"propeller": fq, "noise": {"enabled": True, "omega_std": 0.1, "motor_torque_std": 0.02}}
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}))
    return path


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("bollard")
    plant = _plant(tmp / "plant.yaml")
    out = []
    for name, speeds in (("ahead", [15.0, 25.0, 35.0, 45.0]), ("astern", [-15.0, -30.0, -45.0])):
        scenario = _scenario(tmp / f"{name}.yaml", speeds)
        bag = tmp / name
        argv = ["simulate", "--scenario", str(scenario), "--params", str(plant), "--rate", "100"]
        assert main([*argv, "--seed", "3", "--output", str(bag)]) == 0
        out.append(bag)
    return out[0], out[1]


ARGS = ["--series", "B4-55", "--pitch-ratio", "1.0", "--diameter", str(D), "--water-density", str(RHO)]


def test_bollard_runs_give_a_working_estimator_file(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est.yaml"
    assert main(["identify", "bollard", *map(str, bags), *ARGS, "-o", str(out)]) == 0
    report = capsys.readouterr().out
    assert "forward: K_T0 = " in report
    assert "from 4 windows at |omega| 15..45 rad/s" in report
    assert "from 3 windows at |omega| 15..45 rad/s" in report
    assert "residual RMS" in report
    params = factory.load_estimator_params(out)
    series = four_quadrant_set("B4-55", 1.0, D, RHO)
    for curve, reverse in ((params.propeller.forward, False), (params.propeller.reverse, True)):
        kt0, kq0 = series.kt_kq(0.0, reverse=reverse)
        assert curve.kt_at(0.0) == pytest.approx(KT_FACTOR * kt0, rel=0.005)
        assert curve.kq_at(0.0) == pytest.approx(KQ_FACTOR * kq0, rel=0.01)  # the drive's noisy Q_m
        kt, _ = series.kt_kq(curve.j, reverse=reverse)
        np.testing.assert_allclose(curve.kt / curve.kt_at(0.0), kt / kt0, rtol=1e-9, atol=1e-12)
    # the file works: the estimator on the astern run follows the true thrust
    est = factory.build_estimator_for(out)
    data = read_series(bags[1], {"state": "/shaft/state", "truth": "/truth/thrust"})
    got = []
    for t, w, q in zip(data["state.t"], data["state.omega"], data["state.effort"], strict=True):
        e = est.update(float(t), float(w), float(q))
        if e is not None and t > data["state.t"][-1] - 1.0:
            got.append(e.thrust)
    truth = data["truth.x"][data["truth.t"] > data["truth.t"][-1] - 1.0]
    assert np.mean(got) == pytest.approx(np.mean(truth), rel=0.02)


def test_a_transducer_topic_gives_the_torque(bags: tuple[Path, Path], tmp_path: Path) -> None:
    out = tmp_path / "est.yaml"
    argv = ["identify", "bollard", str(bags[0]), *ARGS, "--torque-topic", "/truth/thrust", "-o", str(out)]
    assert main(argv) == 0
    kq0 = four_quadrant_set("B4-55", 1.0, D, RHO).kt_kq(0.0, reverse=False)[1]
    assert factory.load_estimator_params(out).propeller.forward.kq_at(0.0) == pytest.approx(
        KQ_FACTOR * kq0, rel=1e-4
    )


def test_one_direction_says_the_other_is_the_series_unscaled_and_warns_on_coverage(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est.yaml"
    assert main(["identify", "bollard", str(bags[0]), *ARGS, "--min-duration", "3.2", "-o", str(out)]) == 0
    report = capsys.readouterr().out
    assert "reverse: no steady window; the B4-55 table is written unscaled" in report
    reverse = factory.load_estimator_params(out).propeller.reverse
    assert reverse.kt_at(0.0) == pytest.approx(four_quadrant_set("B4-55", 1.0, D, RHO).kt_kq(0.0, True)[0])


def test_bad_input_is_one_line_and_nothing_written(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "est.yaml"
    bad = [a if a != "1.0" else "0.9" for a in ARGS]
    assert main(["identify", "bollard", str(bags[0]), *bad, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error: --pitch-ratio 0.9: no four-quadrant set of B4-55")
    assert "\n" not in err
    step = Path(__file__).resolve().parents[2] / "bags" / "thrust_step"
    assert main(["identify", "bollard", str(step), *ARGS, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "no steady window" in err
    assert "bollard_test" in err
    assert not out.exists()


STEP_BAG = Path(__file__).resolve().parents[2] / "bags" / "thrust_step"


def test_open_water_refuses_to_replace_a_wide_table_by_a_narrow_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ow.yaml"
    assert main(["identify", "open-water", str(STEP_BAG), "-o", str(out)]) == 2
    captured = capsys.readouterr()
    assert "warning: forward: 3 points over J 0.431..0.55 only" in captured.out
    assert "narrower than those of the shipped config/estimator.yaml" in captured.err
    assert "--force" in captured.err
    assert not out.exists()
    assert main(["identify", "open-water", str(STEP_BAG), "-o", str(out), "--force"]) == 0
    report = capsys.readouterr().out
    assert "reverse: fewer than 2 points; the reverse table of the shipped config/estimator.yaml" in report
    written = factory.load_estimator_params(out).propeller  # both directions, loadable
    shipped = factory.load_estimator_params(None).propeller
    assert written.reverse == shipped.reverse
    assert written.forward.j_max == pytest.approx(0.55, abs=1e-3)


def test_open_water_on_a_bollard_run_says_which_run_it_needs(
    bags: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["identify", "open-water", str(bags[0])]) == 2
    err = capsys.readouterr().err
    assert "need at least 2 in one direction: an open-water run holds omega and the advance speed" in err
    assert "identify bollard" in err
