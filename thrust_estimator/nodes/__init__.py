"""ROS 2 nodes: thin rclpy wrappers over :mod:`thrust_estimator.core`."""
