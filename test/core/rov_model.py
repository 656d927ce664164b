"""The ROV of 000 (§VIII) as parameter sections, shared by test_axial_flow.py and test_controller.py.

Take a ``copy.deepcopy`` before changing anything.
"""

from __future__ import annotations

from typing import Any

ROV_MODEL: dict[str, Any] = {
    "propeller": {
        "diameter": 0.25,
        "water_density": 1000.0,
        "alpha1": 0.4674,
        "alpha2": -0.4166,
        "beta1": 0.07134,
        "beta2": -0.05745,
    },
    "vehicle": {
        "mass": 200.0,
        "added_mass": -10.0,
        "linear_damping": -21.0,
        "quadratic_damping": -12.6,
        "thrust_deduction": 0.1,
        "wake_fraction": 0.2,
    },
    "axial_flow": {"mass": 6.0, "linear_damping": 12.0, "quadratic_damping": 98.2},
    "observer": {"k1": 50.0, "k2": 20.0},
}
"""Sections propeller (M16 fit), vehicle (M14), axial_flow (M15) and observer gains (000 Thm 1)."""
