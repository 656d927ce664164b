"""Tests of config.factory: shipped defaults with a params file merged over them, estimators and
controllers built from them, and the one-line errors that name the file, the mode and the key."""

from __future__ import annotations

from pathlib import Path

import pytest

from thrust_estimator import config
from thrust_estimator.config.factory import (
    CONTROLLER_NODE,
    ESTIMATOR_NODE,
    build_controller_for,
    build_estimator_for,
    load_estimator_params,
    load_node_params,
)
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.estimator import EstimatorParams, ThrustEstimator
from thrust_estimator.core.speed_aid import SpeedAidedEstimator


def _params_file(path: Path, node: str, body: str) -> Path:
    path.write_text(f"/**/{node}:\n  ros__parameters:\n" + body, encoding="utf-8")
    return path


def test_without_a_file_the_shipped_defaults_are_used() -> None:
    for node in (ESTIMATOR_NODE, CONTROLLER_NODE):
        merged, own = load_node_params(node, None)
        assert merged == config.load_default_params(node)
        assert own == {}
    assert load_estimator_params(None) == EstimatorParams.from_mapping(
        config.load_default_params(ESTIMATOR_NODE)
    )


def test_a_partial_file_changes_only_the_keys_it_names(tmp_path: Path) -> None:
    path = _params_file(tmp_path / "e.yaml", ESTIMATOR_NODE, "    observer:\n      tau1: 7.0\n")
    shipped = config.load_default_params(ESTIMATOR_NODE)
    merged, own = load_node_params(ESTIMATOR_NODE, path)
    assert own == {"observer": {"tau1": 7.0}}
    assert merged["observer"]["tau1"] == 7.0
    assert {k: v for k, v in merged["observer"].items() if k != "tau1"} == {
        k: v for k, v in shipped["observer"].items() if k != "tau1"
    }
    assert {k: v for k, v in merged.items() if k != "observer"} == {
        k: v for k, v in shipped.items() if k != "observer"
    }
    params = load_estimator_params(path)
    assert params.observer.tau1 == 7.0
    assert params.propeller == load_estimator_params(None).propeller


def test_a_missing_file_is_named_with_the_option_that_gave_it(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    with pytest.raises(InputError, match=r"^--params '.*nope\.yaml': no such file$"):
        load_node_params(ESTIMATOR_NODE, missing, "--params")
    with pytest.raises(InputError, match=r"^--params '.*nope\.yaml': no such file$"):
        load_estimator_params(missing)
    with pytest.raises(InputError, match=r"nope\.yaml: cannot read"):  # no option: the reader's words
        load_node_params(ESTIMATOR_NODE, missing)


def test_a_bad_estimator_value_names_its_key_and_the_file(tmp_path: Path) -> None:
    path = _params_file(tmp_path / "e.yaml", ESTIMATOR_NODE, "    observer:\n      tau1: -7.0\n")
    with pytest.raises(ParameterError) as err:
        load_estimator_params(path)
    assert err.value.name == "observer.tau1"
    with pytest.raises(InputError) as one_line:
        build_estimator_for(path)
    assert str(one_line.value) == f"{path}: observer.tau1 = -7.0: must be in [1e-06, 1e+06]"


def test_the_estimator_is_speed_aided_only_when_the_file_says_so(tmp_path: Path) -> None:
    plain = build_estimator_for(None)
    assert type(plain) is ThrustEstimator
    on = _params_file(tmp_path / "aid.yaml", ESTIMATOR_NODE, "    speed_aid:\n      enabled: true\n")
    aided = build_estimator_for(on)
    assert isinstance(aided, SpeedAidedEstimator)
    assert aided.params.enabled is True


@pytest.mark.parametrize("mode", ["nonlinear", "pi", "thrust_feedback"])
def test_the_controller_runs_in_the_mode_asked_over_the_files_own(mode: str, tmp_path: Path) -> None:
    assert build_controller_for(mode).mode == mode
    other = "pi" if mode != "pi" else "nonlinear"
    path = _params_file(tmp_path / "c.yaml", CONTROLLER_NODE, f"    mode: {other}\n")
    assert build_controller_for(mode, path).mode == mode


def test_a_bad_controller_file_or_mode_is_one_line_naming_mode_file_and_key(tmp_path: Path) -> None:
    path = _params_file(tmp_path / "c.yaml", CONTROLLER_NODE, "    pi:\n      kp: -1.0\n")
    with pytest.raises(InputError) as err:
        build_controller_for("pi", path)
    assert str(err.value) == f"--controller pi ({path}): pi.kp = -1.0: must be > 0"
    with pytest.raises(InputError) as err:
        build_controller_for("bogus")
    assert str(err.value).startswith(
        f"--controller bogus (shipped {config.DEFAULT_FILES[CONTROLLER_NODE]}): mode"
    )
