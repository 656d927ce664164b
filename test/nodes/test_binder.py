"""Tests of thrust_estimator.nodes.binder (ParameterBinder, descriptors) in a private Context."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from geometry_msgs.msg import WrenchStamped
from harness import RosHarness
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState

from thrust_estimator.config.parameters import NODES, NodeParameter, node_parameters
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import ParamSpec, positive
from thrust_estimator.nodes.binder import ParameterBinder, descriptor, parameter_overrides

pytestmark = pytest.mark.ros


@dataclass(frozen=True, slots=True)
class _Cfg:
    diameter: float
    gains: tuple[float, ...]

    @classmethod
    def build(cls, data: Mapping[str, Any]) -> _Cfg:
        d = positive("propeller.diameter", data["propeller"]["diameter"])
        gains = tuple(float(g) for g in data["gains"])
        if len(gains) != 2:
            raise ParameterError("gains", data["gains"], "must hold 2 values")
        return cls(d, gains)


_DIAMETER = ParamSpec(doc="D", unit="m", low=0.0, high=10.0, low_open=True)
_PARAMETERS = [
    NodeParameter.of("joint_name", "shaft", ParamSpec(doc="joint", kind="str"), read_only=True),
    NodeParameter.of("propeller.diameter", 0.25, _DIAMETER),
    NodeParameter("gains", [1.0, 2.0], "gains [-]"),
]


def test_descriptor_ranges_follow_the_spec() -> None:
    d = descriptor(_PARAMETERS[1])
    assert (d.name, d.description, d.read_only, d.dynamic_typing) == (
        "propeller.diameter",
        "D [m], in (0, 10]",
        False,
        True,
    )
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, 10.0)
    assert not d.integer_range
    seed = descriptor(NodeParameter.of("seed", 0, ParamSpec(doc="seed", kind="int", low=0.0)))
    assert (seed.integer_range[0].from_value, seed.integer_range[0].to_value) == (0, 2**63 - 1)
    assert not seed.floating_point_range
    assert not descriptor(_PARAMETERS[2]).floating_point_range  # unbounded: no range
    assert descriptor(_PARAMETERS[0]).read_only


def test_binder_accepts_int_for_float_and_refuses_bad_change() -> None:
    seen: list[_Cfg] = []
    with RosHarness() as ros:
        node = ros.add(Node("binder_test", context=ros.context, **ParameterBinder.NODE_OPTIONS))
        binder = ParameterBinder(node, _PARAMETERS, _Cfg.build, on_change=seen.append)
        desc = node.describe_parameter("propeller.diameter")
        assert desc.description == "D [m], in (0, 10]"
        assert (desc.floating_point_range[0].from_value, desc.floating_point_range[0].to_value) == (0.0, 10.0)
        out_of_range = node.set_parameters([Parameter("propeller.diameter", value=11.0)])
        assert not out_of_range[0].successful
        assert "propeller.diameter" in out_of_range[0].reason
        assert binder.value.diameter == 0.25
        assert binder.value == _Cfg(0.25, (1.0, 2.0))
        assert sorted(binder.names) == ["gains", "propeller.diameter"]
        assert binder.fixed == {"joint_name": "shaft"}
        bad = node.set_parameters([Parameter("propeller.diameter", value=0.0)])  # in range, refused by build
        assert not bad[0].successful
        assert bad[0].reason == "propeller.diameter = 0.0: must be > 0"
        assert binder.value.diameter == 0.25
        assert node.get_parameter("propeller.diameter").value == 0.25
        unknown = node.set_parameters([Parameter("propeller.pitch", value=1.0)])
        assert not unknown[0].successful
        assert unknown[0].reason == "propeller.pitch = 1.0: is not a known parameter"
        assert not node.has_parameter("propeller.pitch")
        assert not node.set_parameters([Parameter("joint_name", value="x")])[0].successful  # read-only
        assert binder.fixed == {"joint_name": "shaft"}
        assert node.set_parameters([Parameter("use_sim_time", value=False)])[0].successful  # rclpy's own
        ok = node.set_parameters([Parameter("propeller.diameter", value=1)])  # an int is accepted
        assert ok[0].successful
        assert binder.value.diameter == 1.0
        assert seen == [_Cfg(1.0, (1.0, 2.0))]
        assert binder.nested() == {"propeller": {"diameter": 1.0}, "gains": [1.0, 2.0]}
        assert node.get_parameter("propeller.diameter").type_ == Parameter.Type.DOUBLE  # kept: not INTEGER


def test_params_file_int_for_a_float_is_a_double_and_an_unknown_key_stays_undeclared(tmp_path: Path) -> None:
    path = tmp_path / "binder_test.yaml"
    path.write_text(
        "binder_test:\n  ros__parameters:\n    propeller:\n      diameter: 1\n"
        "    gains: [3, 4]\n    joint_name: port\n    bogus: 2\n"
    )
    args = ["--ros-args", "--params-file", str(path), "-p", "use_sim_time:=true"]
    with RosHarness() as ros:
        options = ParameterBinder.NODE_OPTIONS
        node = ros.add(Node("binder_test", context=ros.context, cli_args=args, **options))
        assert parameter_overrides(node) == {
            "propeller.diameter": 1,
            "gains": [3, 4],
            "joint_name": "port",
            "bogus": 2,
            "use_sim_time": True,
        }
        binder = ParameterBinder(node, _PARAMETERS, _Cfg.build)
        diameter = node.get_parameter("propeller.diameter")
        assert diameter.type_ == Parameter.Type.DOUBLE
        assert isinstance(diameter.value, float)
        assert diameter.value == 1.0
        assert node.get_parameter("gains").type_ == Parameter.Type.DOUBLE_ARRAY
        assert binder.value == _Cfg(1.0, (3.0, 4.0))
        assert binder.fixed == {"joint_name": "port"}
        assert node.describe_parameter("propeller.diameter").description == "D [m], in (0, 10]"
        assert node.describe_parameter("joint_name").read_only
        assert not node.has_parameter("bogus")  # not a parameter of the node: left undeclared
        assert node.get_parameter("use_sim_time").value is True  # rclpy's own, as given
        unknown = node.set_parameters([Parameter("bogus", value=3)])
        assert unknown[0].reason == "bogus = 3: is not a known parameter"


def test_parameter_overrides_leaves_out_rclpys_own_parameters_at_their_values() -> None:
    with RosHarness() as ros:
        node = ros.add(Node("plain", context=ros.context, **ParameterBinder.NODE_OPTIONS))
        assert node.has_parameter("use_sim_time")
        assert parameter_overrides(node) == {}


# -- the live nodes ----------------------------------------------------------------------------------


_ROS_OWN = {"use_sim_time", "start_type_description_service"}  # declared by rclpy itself


def _node(name: str, context: Any) -> Any:
    if name == "thrust_estimator":
        from thrust_estimator.nodes.estimator import EstimatorNode

        return EstimatorNode(context=context)
    if name == "shaft_speed_controller":
        from thrust_estimator.nodes.controller import ControllerNode

        return ControllerNode(context=context)
    from thrust_estimator.nodes.plant_simulator import PlantSimulatorNode

    return PlantSimulatorNode(context=context)


@pytest.mark.parametrize("node_name", sorted(NODES))
def test_live_descriptors_equal_the_specs(node_name: str) -> None:
    with RosHarness() as ros:
        node = ros.add(_node(node_name, ros.context))
        expected = {p.name: p for p in node_parameters(node_name)}
        declared = set(node.get_parameters_by_prefix("")) - _ROS_OWN
        assert declared == set(expected)
        for name, p in expected.items():
            d = node.describe_parameter(name)
            assert d.description == p.description, name
            assert d.read_only == p.read_only, name
            if p.bounds is None:
                assert not d.floating_point_range, name
                assert not d.integer_range, name
            elif p.integer:
                low, high = p.bounds
                r = d.integer_range[0]
                assert r.from_value == (int(low) if math.isfinite(low) else -(2**63)), name
                assert r.to_value == (int(high) if math.isfinite(high) else 2**63 - 1), name
            else:
                r = d.floating_point_range[0]
                assert (r.from_value, r.to_value) == p.bounds, name
        result = node.set_parameters([Parameter("no_such.parameter", value=1.0)])[0]
        assert not result.successful
        assert result.reason == "no_such.parameter = 1.0: is not a known parameter"


# -- one set_parameters request is one candidate set ----------------------------------------------------
def _table(node: Node, step: int) -> list[Parameter]:
    names = ("propeller.forward.j", "propeller.forward.kt", "propeller.forward.kq")
    return [Parameter(n, value=list(node.get_parameter(n).value)[::step]) for n in names]


def _call(ros: RosHarness, future: Any) -> Any:
    assert ros.spin_until(future.done, timeout=10.0)
    return future.result()


def test_set_parameters_service_validates_one_request_as_one_candidate_set() -> None:
    from thrust_estimator.nodes.estimator import EstimatorNode

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        client = AsyncParameterClient(ros.helper_node, "thrust_estimator")
        assert client.wait_for_services(timeout_sec=10.0)
        full = _table(node, 1)
        half = _table(node, 2)
        assert len(half[0].value) < len(full[0].value)
        # one key alone is inconsistent (j no longer as long as kt): refused, naming it
        alone = _call(ros, client.set_parameters(half[:1])).results
        assert [r.successful for r in alone] == [False]
        assert "propeller.forward" in alone[0].reason
        # the three keys in one set_parameters request: one consistent candidate set, accepted
        before = node.params
        together = _call(ros, client.set_parameters(half)).results
        assert [r.successful for r in together] == [True, True, True], [r.reason for r in together]
        assert node.params is not before
        assert [len(node.get_parameter(p.name).value) for p in half] == [len(half[0].value)] * 3
        # a request that is not consistent as a whole falls back to key by key, each refusal named
        bad = [Parameter("propeller.forward.j", value=full[0].value), Parameter("observer.l3", value=1.0)]
        results = _call(ros, client.set_parameters(bad)).results
        assert [r.successful for r in results] == [False, False]
        assert "propeller.forward" in results[0].reason
        assert results[1].reason == "observer.l3 = 1.0: is not a known parameter"
        assert not node.has_parameter("observer.l3")
        assert len(node.get_parameter("propeller.forward.j").value) == len(half[0].value)
        # set_parameters_atomically does the same for one aggregate result
        atomic = _call(ros, client.set_parameters_atomically(full)).result
        assert atomic.successful, atomic.reason
        assert len(node.get_parameter("propeller.forward.kq").value) == len(full[2].value)


def test_parameter_changes_under_load_keep_the_node_estimating() -> None:
    """Valid and invalid changes through the parameter service while samples stream (200 Hz stamps)."""
    from thrust_estimator.bag.codec import serialize_joint_state
    from thrust_estimator.nodes.estimator import EstimatorNode

    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        got = ros.collect("thrust/estimate", WrenchStamped, raw=True)
        pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(pub)
        assert ros.spin_until(lambda: node.count_subscribers("thrust/estimate") >= 1)
        client = AsyncParameterClient(ros.helper_node, "thrust_estimator")
        assert client.wait_for_services(timeout_sec=10.0)
        changes = [
            [Parameter("observer.tau1", value=3.0)],  # valid
            [Parameter("propeller.diameter", value=-1.0)],  # out of range
            [Parameter("observer.l3", value=1.0)],  # undeclared
            [Parameter("observer.tau1", value="slow")],  # wrong type
            [Parameter("observer.tau1", value=2.0)],  # valid
        ]
        futures = []
        sent = 0
        for batch in range(100):
            if batch % 20 == 0:
                futures.append(client.set_parameters(changes[batch // 20]))
            before = len(got)
            for _ in range(4):
                pub.publish(serialize_joint_state(1_000_000_000 + sent * 5_000_000, 30.0, 2.2))
                sent += 1
            assert ros.spin_until(lambda b=before: len(got) >= b + 4, timeout=10.0), (batch, len(got))
        assert ros.spin_until(lambda: all(f.done() for f in futures), timeout=10.0)
        ok = [all(r.successful for r in f.result().results) for f in futures]
        assert ok == [True, False, False, False, True]
        assert len(got) == sent  # every sample estimated, through every change
        assert node.params.observer.tau1 == pytest.approx(2.0)
        assert node.get_parameter("propeller.diameter").value == pytest.approx(0.25)
