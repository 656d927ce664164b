"""Pure math of thrust_estimator: numpy only, no rclpy, no message packages.

Modules (equation numbers of MODEL.md):

- :mod:`~thrust_estimator.core.propeller`     open-water curves, B-series, M1–M5, M16
- :mod:`~thrust_estimator.core.four_quadrant` four-quadrant C_T/C_Q, M6–M10
- :mod:`~thrust_estimator.core.shaft`         shaft dynamics and friction, M11–M13
- :mod:`~thrust_estimator.core.motor`         drives and the unified DC-motor model

Submodules are imported on demand (``from thrust_estimator.core import shaft``).
"""

from thrust_estimator.core.errors import InputError, ParameterError, ThrustEstimatorError

__all__ = ["InputError", "ParameterError", "ThrustEstimatorError"]
