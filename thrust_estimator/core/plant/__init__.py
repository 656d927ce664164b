"""The simulated plant (no I/O): parameters, right-hand side, integrators and the stepped :class:`Plant`.

- :mod:`~thrust_estimator.core.plant.params`: :class:`PlantParams`, :class:`DriveParams`,
  :class:`SpeedLoopParams`, :class:`ScenarioSpec`;
- :mod:`~thrust_estimator.core.plant.rhs`: the right-hand side with its compiled C_T/C_Q series
  (M5-M9, M11-M12, M14, M15), :class:`~thrust_estimator.core.plant.rhs.RhsOutput`;
- :mod:`~thrust_estimator.core.plant.integrator`: the L-stable Rosenbrock method and implicit Euler;
- :mod:`~thrust_estimator.core.plant.plant`: :class:`Plant` and :class:`PlantSample`.
"""

from thrust_estimator.core.plant.params import (
    DEFAULT_SHAFT,
    DRIVE_MODES,
    NODE_KEYS,
    DriveParams,
    PlantParams,
    ScenarioSpec,
    SpeedLoopParams,
)
from thrust_estimator.core.plant.plant import Plant, PlantSample

__all__ = [
    "DEFAULT_SHAFT",
    "DRIVE_MODES",
    "NODE_KEYS",
    "DriveParams",
    "Plant",
    "PlantParams",
    "PlantSample",
    "ScenarioSpec",
    "SpeedLoopParams",
]
