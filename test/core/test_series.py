"""Propellers by name: the 13 four-quadrant sets, the polynomials, tables to four-quadrant, YAML forms."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from thrust_estimator.config import factory, scenario
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.propeller import wageningen
from thrust_estimator.core.series import (
    check_own_propeller,
    expand_propeller,
    four_quadrant_set,
    has_four_quadrant,
    merge_propeller,
    parse_series,
    plant_propeller,
    polynomial_curve,
    series_fit,
    series_tables,
    tables_to_four_quadrant,
)
from thrust_estimator.core.wageningen_4q import FOUR_QUADRANT_SETS

K_PER_C = (math.pi / 8.0) * (0.7 * math.pi) ** 2  # M10 at J = 0

# shared/reference/README.md: K_T(beta=0), K_Q(beta=0), C_T-based K_T(beta=pi), K_Q(beta=pi)
CHECK_VALUES = {
    ("B4-70", 1.0): (0.4499, 0.06607, -0.3403, -0.06326),
    ("B4-55", 1.0): (0.4179, 0.05919, -0.2939, -0.05589),
    ("B4-70", 0.8): (0.3461, 0.04296, -0.2551, -0.03966),
    ("B3-65", 1.0): (0.4143, 0.06461, -0.3979, -0.06658),
}


@pytest.mark.parametrize(("key", "expected"), CHECK_VALUES.items())
def test_the_published_check_values_are_reproduced(
    key: tuple[str, float], expected: tuple[float, ...]
) -> None:
    fq = four_quadrant_set(key[0], key[1], 0.25, 1000.0)
    got = (fq.ct(0.0) * K_PER_C, fq.cq(0.0) * K_PER_C, fq.ct(math.pi) * K_PER_C, fq.cq(math.pi) * K_PER_C)
    for g, e in zip(got, expected, strict=True):
        assert g == pytest.approx(e, abs=6e-5)


def test_thirteen_sets_of_31_harmonics() -> None:
    assert len(FOUR_QUADRANT_SETS) == 13
    assert all(
        len(rows) == 31 and [r[0] for r in rows] == list(range(31)) for rows in FOUR_QUADRANT_SETS.values()
    )


def _agreement(name: str, pitch: float) -> tuple[float, float]:
    """Largest |4Q - polynomial| of K_T and of K_Q over J in [0, 0.8 J(K_T = 0)], per K_T(0), K_Q(0)."""
    z, area = parse_series(name)
    j0 = polynomial_curve(name, pitch, step=0.001).j_max
    j = np.linspace(0.0, 0.8 * j0, 41)
    kt, kq = four_quadrant_set(name, pitch, 1.0, 1000.0).kt_kq(j, reverse=False)
    pkt, pkq = wageningen(j, pitch, area, z)
    return float(np.max(np.abs(kt - pkt)) / pkt[0]), float(np.max(np.abs(kq - pkq)) / pkq[0])


OUTLIERS = {("B4-100", 1.0): "kt", ("B4-70", 0.6): "kq"}
"""The sets that stray from the polynomials (benchmarks/series_agreement.py): B4-100's K_T by 15.8 %
(its row k = 29; 5.1 % with 100 B_T[29] read as 0.31461), B4-70 P/D 0.6's K_Q by 19.5 %."""


@pytest.mark.parametrize("key", sorted(FOUR_QUADRANT_SETS))
def test_every_set_agrees_with_the_polynomials_in_the_first_quadrant(key: tuple[str, float]) -> None:
    d_kt, d_kq = _agreement(*key)
    assert (d_kt > 0.15) == (OUTLIERS.get(key) == "kt")
    assert (d_kq > 0.15) == (OUTLIERS.get(key) == "kq")
    if key not in OUTLIERS:
        assert d_kt < 0.075
        assert d_kq < 0.10


def test_b4_55_matches_the_polynomial_table_to_1_5_percent_at_bollard() -> None:
    kt, _ = four_quadrant_set("B4-55", 1.0, 1.0, 1000.0).kt_kq(0.0, reverse=False)
    assert kt == pytest.approx(0.4243, rel=0.016)
    assert abs(kt / 0.4243 - 1.0) > 0.01  # the README's 1.5 %: the sets are not the polynomials


def test_the_b4_100_caveat_row_is_most_of_its_disagreement() -> None:
    fq = four_quadrant_set("B4-100", 1.0, 1.0, 1000.0)
    b_t = fq.b_t.copy()
    assert b_t[29] == pytest.approx(0.031461)
    b_t[29] /= 10.0  # the neighbours' order of magnitude
    z, area = parse_series("B4-100")
    j = np.linspace(0.0, 0.8 * polynomial_curve("B4-100", 1.0, step=0.001).j_max, 41)
    pkt, _ = wageningen(j, 1.0, area, z)
    fixed = type(fq)(1.0, 1000.0, fq.a_t, b_t, fq.a_q, fq.b_q)
    as_published = float(np.max(np.abs(fq.kt_kq(j, reverse=False)[0] - pkt)) / pkt[0])
    corrected = float(np.max(np.abs(fixed.kt_kq(j, reverse=False)[0] - pkt)) / pkt[0])
    assert as_published > 0.15 > 0.06 > corrected


def test_b4_70_is_interpolated_between_its_pitch_ratios_and_others_refused() -> None:
    lo, hi = four_quadrant_set("B4-70", 0.8, 1.0, 1000.0), four_quadrant_set("B4-70", 1.0, 1.0, 1000.0)
    mid = four_quadrant_set("B4-70", 0.9, 1.0, 1000.0)
    np.testing.assert_allclose(mid.a_t, 0.5 * (lo.a_t + hi.a_t))
    assert has_four_quadrant("B4-70", 0.9)
    assert not has_four_quadrant("B4-55", 0.9)
    with pytest.raises(
        ParameterError, match=r"no four-quadrant set of B4-55 at this P/D .*B4-55.* at P/D 1\.0"
    ):
        four_quadrant_set("B4-55", 0.9, 1.0, 1000.0)
    with pytest.raises(ParameterError, match=r"B4-70 at P/D 0\.5, 0\.6, 0\.8, 1, 1\.2"):
        four_quadrant_set("B4-70", 1.3, 1.0, 1000.0)


@pytest.mark.parametrize("bad", ["B4_55", "b4-55", "B9-55", "B4-5", 4.55])
def test_a_bad_name_is_refused(bad: object) -> None:
    with pytest.raises(ParameterError, match="must name a B-series screw"):
        parse_series(bad)  # type: ignore[arg-type]


def test_without_a_set_the_controller_fit_comes_from_the_polynomials() -> None:
    fit = series_fit("B4-55", 0.9)
    curve = polynomial_curve("B4-55", 0.9)
    assert curve.j_min == 0.0
    assert curve.kt[-1] > 0.0 > wageningen(curve.j_max + 0.05, 0.9, 0.55, 4)[0]
    assert fit.alpha1 == pytest.approx(float(curve.kt_at(0.0)), rel=0.1)
    assert fit.alpha2 < 0.0
    assert fit.beta2 < 0.0


def test_tables_to_four_quadrant_reproduces_the_tables() -> None:
    tables = series_tables("B4-70", 1.0, 0.25, 1000.0)
    fq = tables_to_four_quadrant(tables)
    for curve, rev in ((tables.forward, False), (tables.reverse, True)):
        kt, kq = fq.kt_kq(curve.j, rev)
        assert float(np.max(np.abs(kt - curve.kt))) < 0.005
        assert float(np.max(np.abs(kq - curve.kq))) < 0.0007


def test_expand_gives_each_node_its_form() -> None:
    prop = {"series": "B4-55", "pitch_ratio": 1.0, "diameter": 0.3, "water_density": 1025.0}
    tables = expand_propeller(prop, "propeller", "tables")
    assert set(tables) == {"diameter", "water_density", "forward", "reverse", "four_quadrant"}
    assert set(expand_propeller(prop, "propeller", "four_quadrant")) == {
        "diameter",
        "water_density",
        "four_quadrant",
    }
    fit = expand_propeller({**prop, "inflow": "axial_flow"}, "propeller", "fit")
    assert fit["inflow"] == "axial_flow"
    assert {"alpha1", "beta2"} <= set(fit)
    # an empty series leaves the given characteristics, less the series keys
    assert expand_propeller({"series": "", "pitch_ratio": 1.0, "diameter": 1.0}, "p", "tables") == {
        "diameter": 1.0
    }
    with pytest.raises(ParameterError, match=r"^propeller\.diameter = None"):
        expand_propeller({"series": "B4-55"}, "propeller", "tables")


def test_a_section_with_a_series_and_tables_or_one_direction_is_refused() -> None:
    table = {"j": [0.0, 1.0], "kt": [0.4, 0.0], "kq": [0.06, 0.02]}
    with pytest.raises(ParameterError, match=r"^propeller\.series = 'B4-55': names a series; give either"):
        check_own_propeller({"series": "B4-55", "forward": table})
    with pytest.raises(
        ParameterError, match=r"^propeller\.reverse = None: is required with propeller\.forward"
    ):
        check_own_propeller({"forward": table})
    merged = merge_propeller(
        {"propeller": {"diameter": 0.25, "four_quadrant": {}}, "shaft": {}},
        {"propeller": {"series": "B4-55"}},
    )
    assert merged == {"propeller": {"diameter": 0.25}, "shaft": {}}


def _file(tmp_path: Path, propeller: dict[str, object]) -> Path:
    import yaml

    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"propeller": propeller}}}))
    return path


B4_55 = {"series": "B4-55", "pitch_ratio": 1.0, "diameter": 0.3, "water_density": 1025.0}


def test_estimator_controller_and_plant_take_the_same_one_key(tmp_path: Path) -> None:
    path = _file(tmp_path, B4_55)
    est = factory.load_estimator_params(path)
    plant = scenario.load_plant_params(path)
    ctrl = factory.load_node_params(factory.CONTROLLER_NODE, path)[0]
    assert est.propeller.diameter == plant.propeller.diameter == 0.3
    assert est.propeller.forward.kt_at(0.0) == pytest.approx(0.4179, abs=1e-4)
    assert plant.propeller == four_quadrant_set("B4-55", 1.0, 0.3, 1025.0)
    controller = factory.build_controller_for("nonlinear", path)
    assert controller is not None
    assert ctrl["propeller"]["series"] == "B4-55"


def test_a_file_with_a_series_and_tables_is_refused_in_one_line(tmp_path: Path) -> None:
    path = _file(tmp_path, {**B4_55, "forward": {"j": [0.0, 1.0], "kt": [0.4, 0.0], "kq": [0.06, 0.02]}})
    with pytest.raises(InputError, match="names a series") as err:
        factory.load_estimator_params(path)
    assert "\n" not in str(err.value)
    with pytest.raises(scenario.ParamsFileError, match="names a series"):
        scenario.load_plant_params(path)


def test_the_plant_takes_tables(tmp_path: Path) -> None:
    tables = series_tables("B4-70", 1.0, 0.25, 1000.0).to_mapping()
    plant = scenario.load_plant_params(_file(tmp_path, tables))
    kt, _ = plant.propeller.kt_kq(0.0, reverse=False)
    assert kt == pytest.approx(0.4499, rel=0.005)
    assert plant_propeller(tables) == plant.propeller


def test_the_controller_fit_script_takes_a_series_or_tables(tmp_path: Path) -> None:
    import subprocess
    import sys

    import yaml

    from thrust_estimator import config

    script = Path(__file__).resolve().parents[2] / "scripts" / "make_controller_config.py"
    inputs = {
        "series": {"series": "B4-55", "pitch_ratio": 0.9, "diameter": 0.3, "water_density": 1025.0},
        "tables": series_tables("B4-70", 1.0, 0.25, 1000.0).to_mapping(),
    }
    for name, data in inputs.items():
        (tmp_path / f"{name}.yaml").write_text(yaml.safe_dump(data))
        made = subprocess.run(
            [sys.executable, str(script), str(tmp_path / f"{name}.yaml"), str(tmp_path / f"c_{name}.yaml")],
            capture_output=True, text=True, timeout=120, check=False,
        )  # fmt: skip
        assert made.returncode == 0, made.stderr
    ctl = config.load_params_file(tmp_path / "c_series.yaml", "shaft_speed_controller")
    assert ctl["propeller"]["alpha1"] == pytest.approx(series_fit("B4-55", 0.9).alpha1, rel=1e-9)
    assert ctl["propeller"]["diameter"] == 0.3
    ctl = config.load_params_file(tmp_path / "c_tables.yaml", "shaft_speed_controller")
    assert ctl["propeller"]["alpha1"] == pytest.approx(series_fit("B4-70", 1.0).alpha1, rel=1e-9)
    both = {**inputs["series"], "forward": inputs["tables"]["forward"]}
    (tmp_path / "both.yaml").write_text(yaml.safe_dump(both))
    made = subprocess.run(
        [sys.executable, str(script), str(tmp_path / "both.yaml"), str(tmp_path / "c_both.yaml")],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert made.returncode == 2
    assert made.stderr.strip().count("\n") == 0
    assert "names a series" in made.stderr
    assert not (tmp_path / "c_both.yaml").exists()
