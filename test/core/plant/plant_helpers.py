"""Shared builders of the plant tests (imported as ``plant_helpers``, like test/core/rov_model.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from thrust_estimator.config import read_yaml
from thrust_estimator.core.plant import Plant, PlantParams, PlantSample, ScenarioSpec
from thrust_estimator.core.profiles import ConstantProfile, SinusoidProfile, SumProfile, TrapezoidProfile
from thrust_estimator.core.validation import deep_merge

__all__ = [
    "PROPELLER",
    "TORQUE",
    "TRAPEZOID_U",
    "TRAPEZOID_W",
    "column",
    "four_quadrant_scenario",
    "params",
    "run",
    "speed_plant",
]

PROPELLER = read_yaml(Path(__file__).resolve().parents[3] / "config" / "propellers" / "b4_70.yaml")


def params(**overrides: Any) -> PlantParams:
    return PlantParams.from_mapping(deep_merge({"propeller": PROPELLER}, overrides))


def run(plant: Plant, seconds: float, rate: float = 200.0) -> list[PlantSample]:
    dt = 1.0 / rate
    return [plant.step(dt) for _ in range(round(seconds * rate))]


def column(samples: list[PlantSample], name: str) -> np.ndarray:
    return np.array([getattr(s, name) for s in samples])


def speed_plant(omega: float, u: float, **overrides: Any) -> Plant:
    sc = ScenarioSpec(
        name="steady", duration=10.0, surge_speed=ConstantProfile(u), shaft_speed=ConstantProfile(omega)
    )
    return Plant(params(drive={"mode": "speed"}, **overrides), sc)


TRAPEZOID_U = TrapezoidProfile(low=-1.0, high=1.0, rise=2.0, hold=1.0, fall=2.0, period=6.0, delay=0.5)
TRAPEZOID_W = TrapezoidProfile(low=-60.0, high=60.0, rise=1.5, hold=1.0, fall=1.5, period=5.0)
TORQUE = SumProfile((SinusoidProfile(8.0, 0.25), SinusoidProfile(1.5, 1.1)))


def four_quadrant_scenario(mode: str) -> ScenarioSpec:
    return ScenarioSpec(
        name="four_quadrants",
        duration=8.0,
        surge_speed=TRAPEZOID_U,
        shaft_speed=TRAPEZOID_W if mode == "speed" else None,
        motor_torque=TORQUE if mode == "torque" else None,
    )
