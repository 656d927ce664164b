"""Test-wide settings: deterministic Hypothesis, hermetic ROS 2 discovery."""

from __future__ import annotations

import os

from hypothesis import settings

# Hermetic: no DDS traffic leaves this machine; set before any rclpy.init().
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")

settings.register_profile("ci", derandomize=True, max_examples=60, deadline=None, print_blob=True)
settings.load_profile("ci")
