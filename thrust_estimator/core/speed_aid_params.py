"""The speed aid's settings (YAML ``speed_aid.*``, MODEL.md S1–S14): a section of
:class:`~thrust_estimator.core.estimator.EstimatorParams`, in a module of its own so that the
estimator's parameters can hold it without importing the aided estimator
(:mod:`thrust_estimator.core.speed_aid`)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from thrust_estimator.core.validation import build_section, check_fields, param, param_mapping

__all__ = ["SpeedAidParams"]


@dataclass(frozen=True, slots=True)
class SpeedAidParams:
    """Settings of the speed aid (YAML ``speed_aid.*``); it also uses ``baseline.wake_fraction``,
    ``baseline.wake_fraction_reverse`` and ``baseline.max_age`` (docs/MODEL.md S1–S14)."""

    enabled: bool = param(False, kind="bool", doc="use the surge speed in the thrust map (S1-S14)")
    sigma_torque: float = param(
        0.005,
        doc="sigma_Q of the torque estimate in units of max|C_Q| q D (S4)",
        unit="-",
        low=0.0,
        low_open=True,
    )
    sigma_wake: float = param(
        0.1,
        doc="uncertainty of the told wake fraction (S3)",
        unit="-",
        low=0.0,
    )
    sigma_inflow: float = param(
        0.1,
        doc="uncertainty of the inflow not proportional to U: log noise, waves, turbulence (S3)",
        unit="m/s",
        low=0.0,
        low_open=True,
    )
    inflow_learning_time: float = param(
        10.0,
        doc="time constant of the least-squares inflow factor (S10; 0: off, the told wake is used)",
        unit="s",
        low=0.0,
    )
    torque_drift: float = param(
        0.5,
        doc="k_d of S10: the slow error (drift, bias) of the motor-torque channel in units of its learnt "
        "noise, which no window averages out; it limits what the inflow factor learns from the torque "
        "(0: off)",
        unit="-",
        low=0.0,
    )
    fall_time: float = param(
        0.0, doc="time constant of the weight when consistency drops (S8)", unit="s", low=0.0
    )
    rise_time: float = param(
        1.0, doc="time constant of the weight when consistency returns (S8)", unit="s", low=0.0
    )
    rise_noise: float = param(
        0.05,
        doc="r_0 of S8: the learnt noise of the motor-torque channel, in units of max|C_Q| q D, at which "
        "the weight rises in rise_time; a cleaner channel's weight rises more slowly (up to 3 times), a "
        "noisier one's faster (down to 0.3 times) (0: rise_time always)",
        unit="-",
        low=0.0,
    )
    fade_time: float = param(
        0.5,
        doc="time over which the weight fades in/out when the surge speed turns fresh/stale (S7)",
        unit="s",
        low=0.0,
        low_open=True,
    )
    speed_filter: float = param(
        0.05, doc="time constant of the low-pass on (1 - w) U (S2)", unit="s", low=0.0
    )

    torque_noise_gain: float = param(
        2.0,
        doc="k_n of S4: sigma_Q includes k_n times the noise of the motor-torque channel learnt online "
        "(0: off)",
        unit="-",
        low=0.0,
    )
    calibration_time: float = param(
        20.0,
        doc="time constant of the scale of sigma_Q^2 learnt so that the median of chi2(J*) is 0.455 "
        "(S11; 0: off)",
        unit="s",
        low=0.0,
    )

    inflow_calibration_time: float = param(
        10.0,
        doc="time constant of the speed side's error learnt beyond sigma_inflow and sigma_wake from the "
        "torque innovation where K_Q is steep (S13; 0: off, the uncertainty of S3 as configured)",
        unit="s",
        low=0.0,
    )

    fault_torque: float = param(
        0.05,
        doc="sigma_f of S12: the torque error of an inflow fault, in units of max|C_Q| q D, against "
        "which a torque above the speed side's prediction within the told table is tested "
        "(.inf: the test of S8)",
        unit="-",
        low=0.0,
        low_open=True,
        high=math.inf,
    )
    loss_torque: float = param(
        0.3,
        doc="sigma_l of S12: the torque error of a loss (ventilation, a thrust loss), in units of "
        "max|C_Q| q D, against which a torque below the speed side's prediction within the told table "
        "is tested (.inf: the test of S8)",
        unit="-",
        low=0.0,
        low_open=True,
        high=math.inf,
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "speed_aid") -> SpeedAidParams:
        """Build from the optional section ``speed_aid``; unknown keys are refused."""
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        return param_mapping(self)
