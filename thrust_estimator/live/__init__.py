"""The live ROS 2 graph side of bags (rclpy): :mod:`.record` records topics, :mod:`.play` plays a bag.

- :func:`~thrust_estimator.live.record.record`: raw subscriptions -> a rosbag2 bag (atomic);
- :func:`~thrust_estimator.live.play.play`: a bag's raw messages -> publishers, timed or with ``/clock``;
- :mod:`~thrust_estimator.live.qos`: offered QoS profiles between rclpy and the bag metadata;
- :mod:`~thrust_estimator.live.session`: a private rclpy Context with an executor.

Nothing under :mod:`thrust_estimator.core` or :mod:`thrust_estimator.bag` imports this package.
"""

from __future__ import annotations

__all__: list[str] = []
