"""Shared by the replay tests: a simulated four-quadrant bag with truth topics, its shaft/state stamps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import Reader

from thrust_estimator import config
from thrust_estimator.bag import BagWriter, parse_joint_state
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller

__all__ = ["state_stamps", "write_sim_bag"]


def write_sim_bag(out: Path) -> Path:
    """A 6 s, 500 Hz run of M11 with a four-quadrant propeller load (B4-70) and truth topics."""
    prop = FourQuadrantPropeller.from_mapping(
        yaml.safe_load((config.config_dir() / "propellers" / "b4_70.yaml").read_text())
    )
    rng = np.random.default_rng(4)
    dt, n = 0.002, 3000
    t = np.arange(n) * dt
    omega = 40.0 * np.sin(2 * np.pi * 0.12 * t + 0.3)
    u_a = 0.6 * np.cos(2 * np.pi * 0.1 * t)
    thrust, torque = prop.thrust_torque(u_a, omega)
    qm = torque + 0.4 * np.sign(omega) + 0.01 * omega  # quasi-static shaft
    with BagWriter(out) as bag:
        for i in range(n):
            stamp = 1_700_000_000 * 1_000_000_000 + i * 2_000_000
            bag.write_joint_state("shaft/state", stamp, omega[i] + rng.normal(0.0, 0.01), qm[i])
            bag.write_twist("vessel/velocity", stamp, u_a[i])
            bag.write_wrench("truth/thrust", stamp, thrust[i], torque[i])
            bag.write_twist("truth/inflow", stamp, u_a[i])
    return out


def state_stamps(bag: Path) -> list[int]:
    """The header stamps [ns] of every shaft/state message of ``bag``."""
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == "/shaft/state"]
        return [parse_joint_state(raw)[0] for _c, _t, raw in reader.messages(connections=conns)]
