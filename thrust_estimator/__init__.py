"""Live thrust estimation and shaft-speed control for marine propellers (ROS 2 Jazzy)."""

__version__ = "0.1.0"
