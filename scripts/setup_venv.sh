#!/usr/bin/env bash
# Create (or complete) the virtual environment .venv/ at the repository root.
# Idempotent: re-running installs only what is missing. Versions come from
# requirements/constraints.txt, so a fresh machine gets what CI tested.
# Where a ROS 2 Jazzy install is sourced (ROS_DISTRO=jazzy and its rclpy
# importable), the venv uses that install and no rclpy wheel is installed.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
ros_sourced=0
if [ "${ROS_DISTRO:-}" = "jazzy" ] && "$PYTHON" -c "import rclpy" >/dev/null 2>&1; then
  ros_sourced=1
fi
if [ ! -x .venv/bin/python ]; then
  if [ "$ros_sourced" = 1 ]; then
    echo "setup: using the sourced ROS 2 Jazzy install (venv with --system-site-packages)"
    "$PYTHON" -m venv --system-site-packages .venv
  else
    "$PYTHON" -m venv .venv
  fi
fi
PIP=(.venv/bin/python -m pip install --disable-pip-version-check -q -c requirements/constraints.txt)
if [ "$ros_sourced" = 0 ]; then
  "${PIP[@]}" -r requirements/ros.txt
fi
"${PIP[@]}" -r requirements/dev.txt
"${PIP[@]}" -e '.[plot]'
.venv/bin/python -c "import rclpy, sensor_msgs.msg, rosbags, numpy" \
  || { echo "setup: rclpy or its messages do not import in .venv" >&2; exit 1; }
