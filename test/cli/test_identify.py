"""thrust-estimator identify: params files from bags (the numerics: test/core/test_identification.py)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from thrust_estimator import config
from thrust_estimator.bag import BagWriter
from thrust_estimator.cli import main
from thrust_estimator.config.factory import load_estimator_params
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.shaft import Friction, Shaft


def _b4_70() -> FourQuadrantPropeller:
    data = yaml.safe_load((config.config_dir() / "propellers" / "b4_70.yaml").read_text())
    return FourQuadrantPropeller.from_mapping(data)


def test_params_file_round_trip(tmp_path: Path) -> None:
    """Written params are what load_params_file reads back (node key thrust_estimator)."""
    out = tmp_path / "p.yaml"
    config.write_params_file(out, "thrust_estimator", {"shaft": {"inertia": 0.5}})
    assert config.load_params_file(out, "thrust_estimator") == {"shaft": {"inertia": 0.5}}


def _shaft_run_bag(path: Path, shaft: Shaft, seed: int = 5, duration: float = 12.0) -> None:
    """A rig run of M11 at 1 kHz: a swept, sign-changing motor torque against a quadratic load."""
    rng = np.random.default_rng(seed)
    dt = 1e-3
    n = int(duration / dt)
    t = np.arange(n) * dt

    f = shaft.friction

    def q_m(s: float) -> float:  # continuous motor torque [N m], sampled by the "drive"
        return 1.2 * math.sin(2 * math.pi * (0.05 * s + 0.02 * s * s)) + 0.3 * math.sin(2 * math.pi * 1.3 * s)

    def acc(w: float, s: float) -> float:  # M11 with M12 and a quadratic propeller load
        q_f = f.kf1 * 2 / math.pi * math.atan(w / f.epsilon) + f.kf2 * w + f.kf3 * math.atan(f.kf4 * w)
        return (shaft.gear_ratio * q_m(s) - k_load * abs(w) * w - q_f) / shaft.inertia

    k_load = 2e-4
    qm = np.array([q_m(s) for s in t])
    omega = np.empty(n)
    w = 0.0
    sub = 5
    h = dt / sub
    for i in range(n):
        omega[i] = w
        for k in range(sub):  # RK2 (midpoint) sub-steps
            s0 = float(t[i]) + k * h
            wm = w + 0.5 * h * acc(w, s0)
            w += h * acc(wm, s0 + 0.5 * h)
    qp = k_load * np.abs(omega) * omega
    # the model is checked against the core's M11 at a few points
    for i in (10, n // 2):
        assert acc(omega[i], float(t[i])) == pytest.approx(shaft.acceleration(omega[i], qm[i], qp[i]))
    with BagWriter(path) as bag:
        for i in range(n):
            stamp = 1_000_000_000 + i * 1_000_000
            bag.write_joint_state("shaft/state", stamp, omega[i] + rng.normal(0.0, 1e-4), qm[i])
            bag.write_wrench("truth/thrust", stamp, 0.0, qp[i])


@pytest.mark.slow
def test_identify_friction_recovers_a_non_default_shaft(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    true = Shaft(0.012, 1.0, Friction(kf1=0.15, kf2=0.02, kf3=0.05, kf4=0.3, epsilon=0.01))
    bag = tmp_path / "rig"
    _shaft_run_bag(bag, true)
    out = tmp_path / "shaft.yaml"
    base = tmp_path / "base.yaml"
    config.write_params_file(
        base, "thrust_estimator", {"observer": {"l1": 2.0}, "shaft": {"gear_ratio": 1.0}}
    )
    status = main(
        ["identify", "friction", str(bag), "--output", str(out), "--base", str(base), "--epsilon", "0.01"]
    )
    assert status == 0
    text = capsys.readouterr().out
    assert "shaft.friction.kf1" in text
    assert "residual" in text
    got = config.load_params_file(out, "thrust_estimator")
    assert got["observer"] == {"l1": 2.0}  # merged into the base
    f = got["shaft"]["friction"]
    for key in ("kf1", "kf2", "kf3", "kf4"):
        assert f[key] == pytest.approx(getattr(true.friction, key), rel=0.02), key
    assert got["shaft"]["inertia"] == pytest.approx(true.inertia, rel=0.02)
    # the file is accepted by replay's loader (the node uses the same validation), which uses its shaft
    assert load_estimator_params(out).shaft == Shaft.from_mapping(got["shaft"])


def test_identify_bad_input_exits_2_and_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.yaml"
    assert main(["identify", "friction", str(tmp_path / "nope"), "--output", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:")
    assert "nope" in err
    bag = tmp_path / "b"
    with BagWriter(bag) as w:
        for i in range(20):
            w.write_joint_state("shaft/state", i * 1_000_000, 1.0, 0.5)
    assert main(["identify", "open-water", str(bag), "--output", str(out)]) == 2
    assert "truth/thrust" in capsys.readouterr().err
    assert not out.exists()


# ---------------------------------------------------------------------------
# Acceptance on the plant's own scenarios (bags written by `thrust-estimator simulate`).
# ---------------------------------------------------------------------------
def _simulate(tmp_path: Path, scenario: str, *extra: str) -> Path:
    bag = tmp_path / scenario
    assert main(["simulate", "--scenario", scenario, "--output", str(bag), *extra]) == 0
    return bag


def _plant_params() -> dict[str, Any]:
    return config.load_default_params("plant_simulator")


def _identify_friction_within_2_percent(bag: Path, out: Path) -> Path:
    """``identify friction`` on ``bag`` into ``out``: kf1..kf4 and J_m within 2 % of the plant's."""
    assert main(["identify", "friction", str(bag), "--output", str(out)]) == 0
    got = config.load_params_file(out, "thrust_estimator")["shaft"]
    true = _plant_params()["shaft"]
    for key in ("kf1", "kf2", "kf3", "kf4"):
        assert got["friction"][key] == pytest.approx(true["friction"][key], rel=0.02), key
    assert got["inertia"] == pytest.approx(true["inertia"], rel=0.02)
    return out


@pytest.mark.slow
def test_identify_friction_on_the_friction_test_scenario(tmp_path: Path) -> None:
    """M13 recovers the plant's kf1..kf4 and J_m within 2 % (15 s of the scenario at 1 kHz)."""
    bag = _simulate(tmp_path, "friction_test", "--duration", "15", "--rate", "1000")
    out = _identify_friction_within_2_percent(bag, tmp_path / "friction.yaml")
    shaft = config.load_params_file(out, "thrust_estimator")["shaft"]
    assert load_estimator_params(out).shaft == Shaft.from_mapping(shaft)


def test_identify_open_water_on_the_open_water_test_scenario(tmp_path: Path) -> None:
    """K_Q (and K_T) tables within 2 % of the plant's four-quadrant curves (M10) at the identified J."""
    bag = _simulate(tmp_path, "open_water_test", "--duration", "60", "--rate", "50")
    prop = FourQuadrantPropeller.from_mapping(_plant_params()["propeller"])
    tables = {}
    for name, extra in (("inflow", []), ("wake", ["--wake", "0.0"])):
        out = tmp_path / f"ow_{name}.yaml"
        assert main(["identify", "open-water", str(bag), "--output", str(out), *extra]) == 0
        tables[name] = config.load_params_file(out, "thrust_estimator")["propeller"]
        loaded = load_estimator_params(out).propeller  # replay's loader takes the identified tables
        np.testing.assert_array_equal(loaded.forward.kq, tables[name]["forward"]["kq"])
        np.testing.assert_array_equal(loaded.reverse.j, tables[name]["reverse"]["j"])
    got = tables["inflow"]
    assert got == tables["wake"]  # the plant's wake fraction is 0: vessel/velocity gives the same
    for key, reverse, count in (("forward", False, 12), ("reverse", True, 5)):
        j, kt, kq = (np.array(got[key][k]) for k in ("j", "kt", "kq"))
        assert j.size == count
        assert np.all(np.diff(j) > 0)
        kt_ref, kq_ref = prop.kt_kq(j, reverse=reverse)
        np.testing.assert_allclose(kq, kq_ref, rtol=0.02)
        np.testing.assert_allclose(kt, kt_ref, rtol=0.02, atol=1e-3)
    assert got["forward"]["j"][0] == pytest.approx(-1.5, abs=0.01)
    assert got["forward"]["j"][-1] == pytest.approx(1.1, abs=0.01)


def test_identify_open_water_cli_for_another_propeller(tmp_path: Path) -> None:
    """D = 0.4 m, sea water, K_Q 30 % higher than B4-70: the tables follow (no default-plant leak)."""
    b4 = _b4_70()
    prop = FourQuadrantPropeller(0.4, 1025.0, b4.a_t, b4.b_t, 1.3 * b4.a_q, 1.3 * b4.b_q)
    dt = 0.01
    bag = tmp_path / "other"
    levels = [(w, u) for w in (20.0, -20.0) for u in (-0.5, 0.0, 0.4, 0.8)]
    with BagWriter(bag) as w:
        i = 0
        for omega, u_a in levels:
            thrust, torque = prop.thrust_torque(u_a, omega)
            for _ in range(int(2.5 / dt)):
                stamp = 2_000_000_000 + i * 10_000_000
                w.write_joint_state("shaft/state", stamp, omega, 1.0)
                w.write_wrench("truth/thrust", stamp, thrust, torque)
                w.write_twist("truth/inflow", stamp, u_a)
                i += 1
    out = tmp_path / "prop.yaml"
    argv = [
        "identify",
        "open-water",
        str(bag),
        "-o",
        str(out),
        "--diameter",
        "0.4",
        "--water-density",
        "1025",
    ]
    assert main(argv) == 0
    got = config.load_params_file(out, "thrust_estimator")["propeller"]
    assert (got["diameter"], got["water_density"]) == (0.4, 1025.0)
    for key, reverse in (("forward", False), ("reverse", True)):
        j = np.array(got[key]["j"])
        assert j.size == 4
        kt_ref, kq_ref = prop.kt_kq(j, reverse=reverse)
        np.testing.assert_allclose(got[key]["kq"], kq_ref, rtol=1e-6)
        np.testing.assert_allclose(got[key]["kt"], kt_ref, rtol=1e-6, atol=1e-9)
    assert main(argv) == 2  # exists: refused without --overwrite
    assert main([*argv, "--overwrite"]) == 0


def test_identify_friction_on_the_full_friction_test_at_the_default_rate(tmp_path: Path) -> None:
    """The acceptance case as a user runs it: the whole scenario at the default 200 Hz."""
    bag = _simulate(tmp_path, "friction_test")
    _identify_friction_within_2_percent(bag, tmp_path / "friction.yaml")
