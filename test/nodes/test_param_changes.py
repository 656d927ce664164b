"""A parameter change through ``set_parameters`` is refused with a reason or leaves a working node.

Live, through the parameter service: tables of zeros, an inertia that overflows the gain check,
an absurd density or diameter are refused with one line and the node keeps estimating; a build
that raises anything (not only a ParameterError) is a refusal, never an unanswered request; an
int for a double keeps the parameter DOUBLE; an exception in the per-sample path is counted and
diagnosed, and the node keeps running.
"""

from __future__ import annotations

import math
import os
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState

import thrust_estimator
from thrust_estimator.bag.codec import serialize_joint_state
from thrust_estimator.config.parameters import NodeParameter
from thrust_estimator.core.validation import ParamSpec
from thrust_estimator.nodes.binder import ParameterBinder
from thrust_estimator.nodes.estimator import EstimatorNode
from thrust_estimator.testing.harness import RosHarness

pytestmark = pytest.mark.ros
ROOT = Path(thrust_estimator.__file__).resolve().parents[1]


def _call(ros: RosHarness, future: Any) -> Any:
    assert ros.spin_until(future.done, timeout=10.0)
    return future.result()


def _zeros(node: Node) -> list[Parameter]:
    out = []
    for side in ("forward", "reverse"):
        for table in ("kt", "kq"):
            name = f"propeller.{side}.{table}"
            out.append(Parameter(name, value=[0.0] * len(node.get_parameter(name).value)))
    return out


class _Stream:
    """Samples at 200 Hz stamps into the node; each call waits for their estimates."""

    def __init__(self, ros: RosHarness) -> None:
        self.ros = ros
        self.got = ros.collect("thrust/estimate", WrenchStamped, raw=True)
        self.pub = ros.publisher("shaft/state", JointState)
        assert ros.wait_for_subscribers(self.pub)
        self.sent = 0

    def feed(self, n: int = 5) -> None:
        before = len(self.got)
        for _ in range(n):
            self.pub.publish(serialize_joint_state(1_000_000_000 + self.sent * 5_000_000, 30.0, 2.2))
            self.sent += 1
        assert self.ros.spin_until(lambda: len(self.got) >= before + n, timeout=10.0)


@pytest.mark.parametrize(
    ("change", "reason"),
    [
        ("zeros", "must not be all 0"),
        ([Parameter("shaft.inertia", value=1e-300)], "shaft.inertia"),
        ([Parameter("propeller.water_density", value=1e300)], "propeller.water_density"),
        ([Parameter("propeller.diameter", value=1e10)], "propeller.diameter"),
    ],
)
def test_a_change_the_math_cannot_use_is_refused_and_the_node_keeps_estimating(
    change: Any, reason: str
) -> None:
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        stream = _Stream(ros)
        assert ros.spin_until(lambda: node.count_subscribers("thrust/estimate") >= 1)
        client = AsyncParameterClient(ros.helper_node, "thrust_estimator")
        assert client.wait_for_services(timeout_sec=10.0)
        stream.feed()
        before = node.params
        params = _zeros(node) if change == "zeros" else change
        results = _call(ros, client.set_parameters(params)).results
        assert not any(r.successful for r in results)
        assert any(reason in r.reason for r in results), [r.reason for r in results]
        assert all("\n" not in r.reason for r in results)
        assert node.params is before
        stream.feed()  # still estimating, with the last good configuration
        assert all(math.isfinite(m.wrench.force.x) for m in _decoded(stream.got))


def _decoded(raw: list[Any]) -> list[WrenchStamped]:
    from rclpy.serialization import deserialize_message

    return [deserialize_message(m, WrenchStamped) for m in raw]


class _Boom:
    @staticmethod
    def build(data: Mapping[str, Any]) -> float:
        d = float(data["d"])
        return 1.0 / (d - 1.0) + math.exp(d)  # ZeroDivisionError at 1, OverflowError beyond ~710


def test_any_exception_of_validation_is_a_one_line_refusal() -> None:
    spec = ParamSpec(doc="d", unit="m")
    with RosHarness() as ros:
        node = ros.add(Node("boom", context=ros.context, **ParameterBinder.NODE_OPTIONS))
        binder = ParameterBinder(node, [NodeParameter.of("d", 2.0, spec)], _Boom.build)
        client = AsyncParameterClient(ros.helper_node, "boom")
        assert client.wait_for_services(timeout_sec=10.0)
        for value, kind in ((1.0, "ZeroDivisionError"), (1000.0, "OverflowError")):
            (result,) = _call(ros, client.set_parameters([Parameter("d", value=value)])).results
            assert not result.successful
            assert result.reason.startswith("d: refused")
            assert kind in result.reason
            assert "\n" not in result.reason
        assert binder.value == _Boom.build({"d": 2.0})
        assert node.get_parameter("d").value == 2.0


def test_an_int_for_a_double_keeps_the_parameter_double() -> None:
    with RosHarness() as ros:
        node = ros.add(
            EstimatorNode(context=ros.context, parameter_overrides=[Parameter("shaft.inertia", value=1)])
        )
        assert node.get_parameter("shaft.inertia").type_ == Parameter.Type.DOUBLE
        assert node.params.shaft.inertia == 1.0
        client = AsyncParameterClient(ros.helper_node, "thrust_estimator")
        assert client.wait_for_services(timeout_sec=10.0)
        (ok,) = _call(ros, client.set_parameters([Parameter("propeller.water_density", value=1025)])).results
        assert ok.successful, ok.reason
        assert node.get_parameter("propeller.water_density").type_ == Parameter.Type.DOUBLE
        table = [int(v) for v in range(3)]
        names = ("propeller.forward.j", "propeller.forward.kt", "propeller.forward.kq")
        res = _call(ros, client.set_parameters([Parameter(n, value=table) for n in names])).results
        assert all(r.successful for r in res), [r.reason for r in res]
        assert node.get_parameter("propeller.forward.kt").type_ == Parameter.Type.DOUBLE_ARRAY


def test_an_exception_in_the_sample_path_is_counted_and_diagnosed() -> None:
    with RosHarness() as ros:
        node = ros.add(EstimatorNode(context=ros.context))
        stream = _Stream(ros)
        stream.feed(3)
        channel = node._channels[0]
        real = channel.estimator

        class _Broken:
            def __getattr__(self, name: str) -> Any:
                return getattr(real, name)

            def update(self, *_: Any) -> None:
                raise ZeroDivisionError("float division by zero")

        channel.estimator = _Broken()  # type: ignore[assignment]
        before = len(stream.got)
        for i in range(4):
            stream.pub.publish(serialize_joint_state(2_000_000_000 + i * 5_000_000, 30.0, 2.2))
        assert ros.spin_until(lambda: node.diagnostic_values()["internal_errors"] == 4, timeout=10.0)
        assert len(stream.got) == before
        status = node._status(channel)
        assert status.level == bytes([2])  # ERROR
        assert "ZeroDivisionError" in status.message
        channel.estimator = real
        stream.feed(3)  # still running


@pytest.mark.parametrize(
    ("key", "change"),
    [
        ("propeller.forward.kt", lambda kt: [*kt[:-1], 1e300]),  # one element: named kt[52]
        ("propeller.forward.kq", lambda kq: [0.0] * len(kq)),  # a cross-element rule
        ("shaft.inertia", lambda _: 1e-300),  # beyond the declared range (rclpy's refusal)
    ],
)
def test_a_start_up_error_names_the_params_file(key: str, change: Any, tmp_path: Path) -> None:
    from thrust_estimator import config
    from thrust_estimator.config.params_file import write_params_file
    from thrust_estimator.testing.processes import find_executable

    nested = config.load_default_params("thrust_estimator")
    section, _, leaf = key.rpartition(".")
    target = nested
    for part in section.split("."):
        target = target[part]
    target[leaf] = change(target[leaf])
    path = write_params_file(tmp_path / "bad.yaml", "thrust_estimator", nested)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])  # this checkout's code
    proc = subprocess.run(
        [str(find_executable("estimator")), "--ros-args", "--params-file", str(path)],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith(f"error: {path}: "), lines[0]
    assert key in lines[0]


def test_an_accepted_change_that_cannot_be_applied_keeps_the_last_good_configuration() -> None:
    spec = ParamSpec(doc="d", unit="m")

    def apply(value: float) -> None:
        if value > 5.0:
            raise OverflowError("math range error")

    with RosHarness() as ros:
        node = ros.add(Node("apply", context=ros.context, **ParameterBinder.NODE_OPTIONS))
        binder = ParameterBinder(
            node, [NodeParameter.of("d", 2.0, spec)], lambda m: float(m["d"]), on_change=apply
        )
        assert node.set_parameters([Parameter("d", value=3.0)])[0].successful
        assert binder.value == 3.0
        assert node.set_parameters([Parameter("d", value=9.0)])[0].successful  # valid, but apply fails
        assert binder.value == 3.0
        assert binder.apply_failures == 1
