"""thrust_estimator.config.parameters without rclpy: the nodes' parameter tables and validation.

No import of rclpy or a message package here (test/conftest.py would then demand
the ``ros`` marker); the first test checks that the module imports and works
with every ROS 2 package blocked.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from thrust_estimator import config
from thrust_estimator.config.parameters import (
    PLANT_SIMULATOR_DEFAULTS,
    PLANT_SIMULATOR_ONLY,
    build_simulator_config,
    check_series_edit,
    gain_condition_text,
    node_parameters,
    plant_part,
    with_own_propeller,
)
from thrust_estimator.config.scenario import list_scenarios
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.errors import ParameterError

REPO = Path(__file__).resolve().parents[2]

_WITHOUT_ROS = """
import importlib.abc, sys
class _Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        root = name.split(".")[0]
        if root in ("rclpy", "rosbags", "mcap") or root.startswith(("rosidl", "rmw")) or root.endswith(
            ("_msgs", "_interfaces")
        ):
            raise ImportError(f"blocked in this test: {name}")
        return None
sys.meta_path.insert(0, _Block())
from thrust_estimator import config
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.config import parameters as p
nested = config.deep_merge(p.PLANT_SIMULATOR_DEFAULTS, config.load_default_params("plant_simulator"))
print(p.build_simulator_config(nested).scenario.name)
print(p.gain_condition_text(ControllerConfig.from_mapping(config.load_default_params("shaft_speed_controller"))))
print(sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rosbags")))
"""


def _plant_defaults(**over: Any) -> dict[str, Any]:
    """What the plant_simulator node starts from: its fallbacks under config/plant_simulator.yaml."""
    nested = config.deep_merge(PLANT_SIMULATOR_DEFAULTS, config.load_default_params("plant_simulator"))
    return config.deep_merge(nested, over)


def test_imports_and_runs_with_ros_blocked() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", _WITHOUT_ROS],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    scenario, gains, loaded = proc.stdout.splitlines()
    assert scenario == "thrust_step"
    assert gains.startswith("ok (Thm 1: k1 - X_u = ")
    assert loaded == "[]"


# -- controller --------------------------------------------------------------------------------


def test_gain_condition_text_carries_the_configured_values() -> None:
    shipped = config.load_default_params("shaft_speed_controller")
    cfg = ControllerConfig.from_mapping(
        config.deep_merge(
            shipped, {"observer": {"k1": 40.0, "k2": 7.5}, "nonlinear": {"kp": 0.7, "kappa": 0.003}}
        )
    )
    x_u = cfg.vehicle.linear_damping
    assert x_u < 0.0  # so that k1 - X_u differs from k1
    assert gain_condition_text(cfg) == (
        f"ok (Thm 1: k1 - X_u = {40.0 - x_u:g} > 0, k2 = 7.5 > 0; Thm 2: K_p = 0.7 > 0, kappa = 0.003 > 0)"
    )
    default = gain_condition_text(ControllerConfig.from_mapping(shipped))
    assert default != gain_condition_text(cfg)
    assert "\n" not in default


# -- plant simulator ---------------------------------------------------------------------------


def test_the_shipped_plant_parameters_build_a_config() -> None:
    shipped = config.load_default_params("plant_simulator")
    assert set(PLANT_SIMULATOR_DEFAULTS) <= set(shipped)  # fallbacks of keys the file has
    assert not set(PLANT_SIMULATOR_ONLY) & set(shipped)
    cfg = build_simulator_config(_plant_defaults())
    assert cfg.scenario.name == shipped["scenario"] == "thrust_step"
    assert cfg.plant.rate_hz == shipped["rate_hz"]
    assert cfg.plant.seed == shipped["seed"]
    assert cfg.publish_setpoint is False
    assert dict(cfg.source) == _plant_defaults()
    on = build_simulator_config(_plant_defaults(publish_setpoint=True))
    assert on.publish_setpoint is True
    assert not set(PLANT_SIMULATOR_ONLY) & set(on.source)  # node settings are not plant parameters
    assert on.plant == cfg.plant


def test_the_fallbacks_fill_what_a_file_leaves_out() -> None:
    shipped = config.load_default_params("plant_simulator")
    partial = {k: v for k, v in shipped.items() if k not in PLANT_SIMULATOR_DEFAULTS}
    cfg = build_simulator_config(config.deep_merge(PLANT_SIMULATOR_DEFAULTS, partial))
    assert cfg.scenario.name == PLANT_SIMULATOR_DEFAULTS["scenario"]
    assert cfg.plant.rate_hz == PLANT_SIMULATOR_DEFAULTS["rate_hz"]


@pytest.mark.parametrize(
    ("over", "name", "fragment"),
    [
        ({"rate_hz": 0.5}, "rate_hz", "must be in [1, 1000]"),
        ({"rate_hz": 1001.0}, "rate_hz", "must be in [1, 1000]"),
        ({"real_time_factor": 0.0}, "real_time_factor", "must be > 0"),
        ({"real_time_factor": 101.0}, "real_time_factor", "must be in (0, 100]"),
        ({"publish_setpoint": "yes"}, "publish_setpoint", "must be true or false"),
        ({"seed": -1}, "seed", ">= 0"),
        ({"shaft": {"inertia": 0.0}}, "shaft.inertia", "must be in [1e-07, 1e+07]"),
        ({"colour": 1}, "colour", "is not a known parameter"),
    ],
)
def test_a_bad_value_is_refused_naming_it(over: dict[str, Any], name: str, fragment: str) -> None:
    with pytest.raises(ParameterError) as info:
        build_simulator_config(_plant_defaults(**over))
    assert info.value.name == name
    assert fragment in info.value.rule
    assert "\n" not in str(info.value)


def test_an_unknown_scenario_is_a_parameter_error_listing_the_known_ones() -> None:
    with pytest.raises(ParameterError) as info:
        build_simulator_config(_plant_defaults(scenario="no_such_scenario"))
    assert info.value.name == "scenario"
    assert info.value.value == "no_such_scenario"
    assert all(known in info.value.rule for known in list_scenarios())


def test_plant_part_leaves_out_only_the_pace_and_the_clock() -> None:
    source = dict(build_simulator_config(_plant_defaults()).source)
    part = plant_part(source)
    assert set(source) - set(part) == {"rate_hz", "real_time_factor", "publish_clock"}
    assert all(part[k] == source[k] for k in part)
    assert "rate_hz" in source  # plant_part returns a new mapping
    faster = plant_part({**source, "rate_hz": 100.0, "real_time_factor": 5.0, "publish_clock": True})
    assert faster == part  # a change of pace does not restart the scenario
    assert plant_part({**source, "seed": 7}) != part
    assert plant_part({**source, "shaft": {**source["shaft"], "inertia": 0.02}}) != part


@pytest.mark.parametrize(
    ("names", "nested", "refused"),
    [
        (["propeller.forward.j"], {"propeller": {"series": "B4-55"}}, "propeller.series is set ('B4-55')"),
        (["propeller.forward.j"], {"propeller": {"series": ""}}, None),
        (["propeller.alpha1"], {"propeller": {"series": "B4-55"}}, "propeller.series is set"),
        (["propeller.diameter", "propeller.series"], {"propeller": {"series": "B4-55"}}, None),
        (["shaft.inertia"], {"propeller": {"series": "B4-55"}}, None),
        # a joint's key: its own series, else the top-level one
        (
            ["joints.stbd.propeller.forward.kt"],
            {"propeller": {"series": "B4-55"}, "joints": {"stbd": {"propeller": {"series": ""}}}},
            None,
        ),
        (
            ["joints.stbd.propeller.forward.kt"],
            {"propeller": {"series": ""}, "joints": {"stbd": {"propeller": {"series": "B4-70"}}}},
            "joints.stbd.propeller.series is set ('B4-70')",
        ),
        (
            ["joints.port.propeller.forward.kt"],
            {"propeller": {"series": "B4-55"}, "joints": {"port": {"shaft": {}}}},
            "joints.port.propeller.series is set ('B4-55')",
        ),
        # a top-level key is refused only when no joint uses it
        (
            ["propeller.forward.kt"],
            {"propeller": {"series": "B4-55"}, "joints": {"stbd": {"propeller": {"series": ""}}}},
            None,
        ),
        (
            ["propeller.forward.kt"],
            {"propeller": {"series": "B4-55"}, "joints": {"stbd": {"propeller": {"diameter": 0.3}}}},
            "propeller.series is set",
        ),
    ],
)
def test_check_series_edit(names: list[str], nested: dict[str, Any], refused: str | None) -> None:
    if refused is None:
        check_series_edit(names, nested)
        return
    with pytest.raises(ParameterError) as err:
        check_series_edit(names, nested)
    assert err.value.name == names[0]
    assert refused in err.value.rule


def test_the_plant_declares_the_form_a_file_does_not_give_as_empty() -> None:
    params = node_parameters("plant_simulator")
    defaults = {p.name: p.default for p in params}
    assert defaults["propeller.forward.j"] == []
    assert len(defaults["propeller.four_quadrant.a_t"]) == 21
    tables = {"propeller.forward.j": [0.0, 1.0], "propeller.reverse.j": [0.0, 1.0]}
    for own, empty in (
        ({}, False),
        ({"propeller.diameter": 0.3}, False),
        (tables, True),
        ({"propeller.series": "B4-55"}, True),
        ({"propeller.series": ""}, False),
    ):
        got = {p.name: p.default for p in with_own_propeller(params, own)}
        assert (got["propeller.four_quadrant.a_t"] == []) is empty, own
        assert got["propeller.series"] == ""
        assert got["propeller.diameter"] == defaults["propeller.diameter"]
        assert got["shaft.inertia"] == defaults["shaft.inertia"]


def test_a_joint_of_the_plant_takes_its_own_tables() -> None:
    from thrust_estimator.config.parameters import build_per_joint, node_defaults
    from thrust_estimator.core.series import series_tables, tables_to_four_quadrant

    tables = series_tables("B4-55", 1.0, 0.25, 1000.0).to_mapping()
    own = {"propeller": {"forward": tables["forward"], "reverse": tables["reverse"]}}
    nested = config.deep_merge(node_defaults("plant_simulator"), {"joints": {"stbd": own}})
    built = build_per_joint(build_simulator_config, nested, ["port", "stbd"])
    assert built["stbd"].plant.propeller == tables_to_four_quadrant(series_tables("B4-55", 1.0, 0.25, 1000.0))
    assert (
        built["port"].plant.propeller
        == build_simulator_config(node_defaults("plant_simulator")).plant.propeller
    )
    own["propeller"].pop("reverse")
    nested = config.deep_merge(node_defaults("plant_simulator"), {"joints": {"stbd": own}})
    with pytest.raises(ParameterError, match=r"^joints\.stbd\.propeller\.reverse = None: is required"):
        build_per_joint(build_simulator_config, nested, ["port", "stbd"])
