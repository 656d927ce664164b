"""Batch runs: libraries above bag I/O and below the command line (no rclpy).

- :mod:`~thrust_estimator.runs.simulation`: plant [+ controller] [+ estimator] streamed to a bag;
- :mod:`~thrust_estimator.runs.replay`: the estimator replayed over a recorded bag;
- :mod:`~thrust_estimator.runs.identify`: the identification runs from bags;
- :mod:`~thrust_estimator.runs.demo`: the demo's closed loop;
- :mod:`~thrust_estimator.runs.report`: the report figures (matplotlib).
"""

from __future__ import annotations

__all__: list[str] = []
