"""Configuration: the ROS-free layer between the core and everything that reads files.

- :mod:`~thrust_estimator.config.params_file`: params files in the ROS layout (read, render, write
  atomically); its public names are exported here (``from thrust_estimator.config import
  load_params_file``);
- :mod:`~thrust_estimator.config.parameters`: the nodes' parameter sets (the one source of the
  descriptors, the YAML comments and the docs tables);
- :mod:`~thrust_estimator.config.ros_args`: a node's ``--ros-args`` checked before ``rclpy.init``;
- :mod:`~thrust_estimator.config.scenario`: named scenarios and the plant parameters file;
- :mod:`~thrust_estimator.config.factory`: the estimator and controller built from a params file;
- :mod:`~thrust_estimator.config.paths`: the output-path safety of every command that writes.

Imports the core, the stdlib and PyYAML; never rclpy, message packages or rosbags.
"""

from __future__ import annotations

from thrust_estimator.config import params_file
from thrust_estimator.config.params_file import *  # noqa: F403  (the names of params_file.__all__)

__all__: list[str] = []
__all__ += params_file.__all__  # one list: params_file's own (mypy and ruff read it through)
