"""The ``ros`` marker rule of test/conftest.py: ROS 2 imports found directly, via helpers, via the package."""

from __future__ import annotations

from pathlib import Path

from conftest import is_ros_module, ros_import_chain

TEST = Path(__file__).resolve().parent


def test_ros_modules_are_recognised() -> None:
    for name in ("rclpy", "rclpy.node", "sensor_msgs.msg", "builtin_interfaces.msg", "rosidl_runtime_py"):
        assert is_ros_module(name), name
    for name in ("rosbags.rosbag2", "mcap_ros2.decoder", "yaml", "thrust_estimator.nodes", "msgs"):
        assert not is_ros_module(name), name


def test_chains_through_a_helper_the_package_or_directly(tmp_path: Path) -> None:
    assert ros_import_chain(TEST / "nodes" / "test_binder.py")[-1].endswith("_msgs.msg")
    (tmp_path / "helper.py").write_text("import os\nfrom rclpy.node import Node\n")
    lazy = tmp_path / "test_lazy.py"
    lazy.write_text("def test_x() -> None:\n    import helper\n")
    assert ros_import_chain(lazy) == ("helper", "rclpy.node")
    via_package = tmp_path / "test_via_package.py"
    via_package.write_text("from thrust_estimator.nodes.estimator import EstimatorNode\n")
    chain = ros_import_chain(via_package)
    assert chain[0] == "thrust_estimator.nodes.estimator"
    assert is_ros_module(chain[-1])


def test_no_chain_where_there_is_no_ros() -> None:
    for path in (
        "config/test_parameters.py",
        "core/test_estimator.py",
        "bag/test_codec.py",
        "cli/test_replay_command.py",
    ):
        assert ros_import_chain(TEST / path) == (), path
