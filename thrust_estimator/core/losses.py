"""Thrust losses and disturbances of the simulated plant (001 §VI, 000 §I.A; MODEL.md "Losses").

Every effect is OFF by default (``enabled: false``) and configured by its own
frozen parameter set; :class:`LossParams` groups them under the YAML section
``losses`` and :class:`NoiseParams` is the section ``noise``.  All random parts
draw from :class:`NormalStream` generators spawned from one integer seed
(:func:`spawn_streams`), so a run is reproducible from that seed.

- :class:`WakeScreenParams`  wake screen (001 §VI-C, Fig. 17): scales the inflow,
  u_a -> (1 - w) u_a with w = ``wake_forward`` (0.3) for U > 0 and
  ``wake_reverse`` (0.0) for U < 0 (M5 with a second, hidden wake).
- :class:`WavesParams`       regular deep-water waves (001 §VI-D, Fig. 18):
  axial orbital velocity a omega_w exp(-k z) cos(omega_w t + phase) at the
  propeller depth z (k = omega_w^2 / g), free-surface elevation a cos(...),
  and a vertical sinusoidal motion of the propeller d(t) (positive up).
- :class:`VentilationParams` ventilation / in-and-out-of-water loss: factors
  vent_T, vent_Q in (0, 1] on thrust and torque that fall as h/R falls from
  ``onset_ratio`` to ``full_ratio``; vent_T follows its static value through a
  first-order lag that is faster on the way down (``tau_drop``) than up
  (``tau_recover``); vent_Q = vent_T ** ``torque_exponent`` (< 1: the torque
  drop is smaller than the thrust drop).
- :class:`UnsteadyLoadParams` ring-vortex load fluctuation in the 2nd and 4th
  quadrants (001 §IV-B.2): multiplicative, seeded coloured (Ornstein-Uhlenbeck)
  noise weighted by max(0, -sin 2 beta) of the advance angle beta (M6), 0 in quadrants 1 and 3.
- :class:`FrictionDriftParams` slow scaling of the friction torque with time
  (temperature of gears, bearings, oil; 001 §IV-A): s(t) = 1 + (final_scale - 1)(1 - exp(-t/tau)).
- :class:`NoiseParams`       seeded Gaussian measurement noise on omega [rad/s],
  Q_m [N m] and U [m/s] (000 §VII: 0.1 m/s on U, 0.1 rps on n).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import partial
from typing import Any

import numpy as np

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import (
    PARAM_SPEC,
    build_section,
    check_fields,
    finite,
    param,
    positive,
    section,
)

__all__ = [
    "GRAVITY",
    "FrictionDriftParams",
    "LossParams",
    "NoiseParams",
    "NormalStream",
    "OrnsteinUhlenbeck",
    "UnsteadyLoadParams",
    "VentilationParams",
    "WakeScreenParams",
    "WavesParams",
    "spawn_streams",
    "unsteady_weight",
]

GRAVITY = 9.81
"""Acceleration of gravity g [m/s^2], for the deep-water dispersion relation k = omega^2 / g."""

_FRACTION: dict[str, Any] = {"low": 0.0, "high": 1.0, "high_open": True}  # in [0, 1)


@dataclass(frozen=True, slots=True)
class WakeScreenParams:
    """Wake screen (001 §VI-C): u_a is multiplied by (1 - w), w depending on the sign of U (M5)."""

    enabled: bool = param(False, doc="wake screen upstream of the propeller (001 §VI-C)", kind="bool")
    wake_forward: float = param(0.3, doc="wake fraction w of the screen for U > 0", unit="-", **_FRACTION)
    wake_reverse: float = param(0.0, doc="wake fraction w of the screen for U < 0", unit="-", **_FRACTION)

    def __post_init__(self) -> None:
        check_fields(self)

    def factor(self, surge_speed: float) -> float:
        """(1 - w) for the sign of ``surge_speed`` U [m/s]; 1.0 when disabled."""
        if not self.enabled:
            return 1.0
        return 1.0 - (self.wake_forward if surge_speed >= 0.0 else self.wake_reverse)


@dataclass(frozen=True, slots=True)
class WavesParams:
    """Regular deep-water waves and vertical propeller motion (001 §VI-D, Fig. 18).

    The vertical sinusoidal motion d(t) = motion_amplitude sin(2 pi motion_frequency t +
    motion_phase) of the propeller is positive up, towards the surface.
    """

    enabled: bool = param(False, doc="regular deep-water waves and vertical propeller motion", kind="bool")
    amplitude: float = param(0.05, doc="wave amplitude a", unit="m", low=0.0)
    frequency: float = param(0.69, doc="wave frequency f_w", unit="Hz", low=0.0, low_open=True)
    phase: float = param(0.0, doc="wave phase", unit="rad", rule="finite")
    motion_amplitude: float = param(
        0.0, doc="vertical motion of the propeller (positive up)", unit="m", low=0.0
    )
    motion_frequency: float = param(
        0.1, doc="frequency of the vertical motion", unit="Hz", low=0.0, low_open=True
    )
    motion_phase: float = param(0.0, doc="phase of the vertical motion", unit="rad", rule="finite")

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("phase", "motion_phase"):
            finite(name, getattr(self, name))

    @property
    def wave_number(self) -> float:
        """k = omega_w^2 / g [1/m] (deep water)."""
        w = 2.0 * math.pi * self.frequency
        return w * w / GRAVITY

    def state(self, t: float, mean_depth: float) -> tuple[float, float]:
        """(axial orbital velocity [m/s], submergence h [m]) at time ``t`` [s].

        ``mean_depth`` [m] is the shaft depth below the still-water level without
        motion.  The propeller depth is z = mean_depth - d(t); the axial
        velocity is a omega_w exp(-k max(z, 0)) cos(omega_w t + phase), added to
        u_a (head waves: a crest raises the inflow); the submergence below the
        local free surface is h = z + a cos(omega_w t + phase).  Disabled: (0, mean_depth).
        """
        if not self.enabled:
            return 0.0, mean_depth
        w = 2.0 * math.pi * self.frequency
        c = math.cos(w * t + self.phase)
        z = mean_depth - self.motion_amplitude * math.sin(
            2.0 * math.pi * self.motion_frequency * t + self.motion_phase
        )
        k = w * w / GRAVITY
        u = self.amplitude * w * math.exp(-k * max(z, 0.0)) * c
        return u, z + self.amplitude * c


@dataclass(frozen=True, slots=True)
class VentilationParams:
    """Ventilation and in-and-out-of-water losses as the submergence ratio h/R falls.

    Static thrust factor vent_T,ss(h/R) = 1 - max_loss * s(x), x = (onset_ratio -
    h/R)/(onset_ratio - full_ratio) clipped to [0, 1], s(x) = 3x^2 - 2x^3 (smooth);
    the torque factor vent_Q = vent_T ** torque_exponent >= vent_T; vent_T follows
    vent_T,ss through a first-order lag with the time constant for the direction it moves.
    """

    enabled: bool = param(
        False, doc="thrust/torque loss as h/R falls (two-speed first-order lag)", kind="bool"
    )
    onset_ratio: float = param(1.5, doc="h/R where the loss starts", unit="-", rule="finite, > full_ratio")
    full_ratio: float = param(0.5, doc="h/R where the loss is full", unit="-", low=0.0)
    max_loss: float = param(0.8, doc="fraction of the thrust lost at full ventilation", unit="-", **_FRACTION)
    torque_exponent: float = param(
        0.8,
        doc="m in vent_Q = vent_T ** m; m < 1: the torque drops less than the thrust",
        unit="-",
        low=0.0,
        high=1.0,
        low_open=True,
    )
    tau_drop: float = param(0.03, doc="time constant of the drop", unit="s", low=0.0, low_open=True)
    tau_recover: float = param(
        0.4, doc="time constant of the recovery", unit="s", low=0.0, low_open=True, rule="> 0, >= tau_drop"
    )

    def __post_init__(self) -> None:
        check_fields(self)
        onset = finite("onset_ratio", self.onset_ratio)
        if onset <= self.full_ratio:
            raise ParameterError(
                "onset_ratio", self.onset_ratio, f"must be > full_ratio ({self.full_ratio:g})"
            )
        if self.tau_recover < self.tau_drop:
            raise ParameterError(
                "tau_recover", self.tau_recover, f"must be >= tau_drop ({self.tau_drop:g} s)"
            )

    def static_factor(self, submergence_ratio: float) -> float:
        """vent_T,ss [-] at ``submergence_ratio`` h/R; 1.0 when disabled."""
        if not self.enabled:
            return 1.0
        x = (self.onset_ratio - submergence_ratio) / (self.onset_ratio - self.full_ratio)
        if x <= 0.0:
            return 1.0
        if x >= 1.0:
            x = 1.0
        return 1.0 - self.max_loss * x * x * (3.0 - 2.0 * x)

    def rate(self, vent_factor: float, submergence_ratio: float) -> tuple[float, float]:
        """(d vent_T / dt [1/s], its derivative with respect to vent_T [1/s]) of the two-speed lag."""
        target = self.static_factor(submergence_ratio)
        tau = self.tau_drop if target < vent_factor else self.tau_recover
        return (target - vent_factor) / tau, -1.0 / tau

    def torque_factor(self, vent_factor: float) -> float:
        """vent_Q = vent_T ** torque_exponent [-] of the thrust factor ``vent_factor`` vent_T."""
        return vent_factor**self.torque_exponent if vent_factor > 0.0 else 0.0


@dataclass(frozen=True, slots=True)
class UnsteadyLoadParams:
    """Ring-vortex load fluctuation in the 2nd and 4th quadrants (001 §IV-B.2, Fig. 7).

    T -> T (1 + intensity g(beta) x_T), Q -> Q (1 + intensity g(beta) x_Q) with
    g(beta) = max(0, -sin 2 beta) of the advance angle beta (1 at beta = 135 deg and
    -45 deg, 0 in quadrants 1 and 3), x_T, x_Q unit-variance Ornstein-Uhlenbeck
    processes of ``correlation_time`` with mutual correlation ``thrust_torque_correlation``.
    """

    enabled: bool = param(
        False, doc="ring-vortex fluctuation in quadrants 2 and 4 (multiplicative)", kind="bool"
    )
    intensity: float = param(0.15, doc="relative std at the worst advance angle", unit="-", low=0.0)
    correlation_time: float = param(
        0.3, doc="correlation time of the fluctuation", unit="s", low=0.0, low_open=True
    )
    thrust_torque_correlation: float = param(
        0.8, doc="correlation of the thrust and torque fluctuations", unit="-", low=-1.0, high=1.0
    )

    def __post_init__(self) -> None:
        check_fields(self)


def unsteady_weight(u_a: float, blade_speed: float) -> float:
    """g(beta) = max(0, -sin 2 beta), beta = atan2(u_a, 0.7 R omega) (M6), without trig.

    ``u_a`` [m/s]; ``blade_speed`` = 0.7 R omega [m/s].  sin 2 beta =
    2 u_a x / (u_a^2 + x^2) with x = ``blade_speed``.  0 at u_a = omega = 0.
    """
    r2 = u_a * u_a + blade_speed * blade_speed
    if r2 <= 0.0:
        return 0.0
    s2 = 2.0 * u_a * blade_speed / r2
    return -s2 if s2 < 0.0 else 0.0


@dataclass(frozen=True, slots=True)
class FrictionDriftParams:
    """Friction that drifts with temperature: Q_f -> s(t) Q_f (M12 scaled).

    s(t) = 1 + (final_scale - 1)(1 - exp(-t / time_constant)).
    """

    enabled: bool = param(
        False, doc="Q_f scaled by s(t) = 1 + (final_scale - 1)(1 - exp(-t/tau)) (M12)", kind="bool"
    )
    final_scale: float = param(
        0.8,
        doc="final scale of the friction (0.8: warm oil, less friction)",
        unit="-",
        low=0.0,
        low_open=True,
    )
    time_constant: float = param(
        300.0, doc="time constant tau of the drift", unit="s", low=0.0, low_open=True
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def scale(self, t: float) -> float:
        """s(t) [-]; 1.0 when disabled."""
        if not self.enabled:
            return 1.0
        return 1.0 + (self.final_scale - 1.0) * (1.0 - math.exp(-t / self.time_constant))


@dataclass(frozen=True, slots=True)
class NoiseParams:
    """Gaussian measurement noise (section ``noise``): standard deviations per signal, off unless enabled."""

    enabled: bool = param(False, doc="Gaussian measurement noise, seeded", kind="bool")
    omega_std: float = param(0.1, doc="standard deviation of the measured omega", unit="rad/s", low=0.0)
    motor_torque_std: float = param(0.02, doc="standard deviation of the measured Q_m", unit="N m", low=0.0)
    surge_speed_std: float = param(0.01, doc="standard deviation of the measured U", unit="m/s", low=0.0)

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "noise") -> NoiseParams:
        """Build from the ``noise`` section (missing keys take their defaults)."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class LossParams:
    """The ``losses`` section: one sub-section per effect, each off by default."""

    wake_screen: WakeScreenParams = section(
        WakeScreenParams, doc="001 VI-C: u_a scaled by (1 - w)", default_factory=WakeScreenParams
    )
    waves: WavesParams = section(
        WavesParams,
        doc="001 VI-D: regular deep-water waves and vertical propeller motion",
        default_factory=WavesParams,
    )
    ventilation: VentilationParams = section(
        VentilationParams, doc="thrust/torque loss as h/R falls", default_factory=VentilationParams
    )
    unsteady_load: UnsteadyLoadParams = section(
        UnsteadyLoadParams,
        doc="ring-vortex fluctuation in quadrants 2 and 4",
        default_factory=UnsteadyLoadParams,
    )
    friction_drift: FrictionDriftParams = section(
        FrictionDriftParams, doc="slow drift of the friction torque", default_factory=FrictionDriftParams
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "losses") -> LossParams:
        """Build from the ``losses`` section; missing sub-sections and keys take their defaults."""
        nested = {
            f.name: partial(build_section, f.metadata[PARAM_SPEC].section)
            for f in fields(cls)
            if PARAM_SPEC in f.metadata
        }
        return build_section(cls, data, prefix, nested)


class NormalStream:
    """Standard normal variates from a seeded numpy generator, handed out as Python floats.

    Draws in blocks (``block`` values at a time) so that one variate costs a
    list index, not a numpy call.  The sequence depends only on the generator's seed.
    """

    __slots__ = ("_buf", "_i", "_rng", "block")

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        self._rng = rng
        self.block = block
        self._buf: list[float] = []
        self._i = 0

    def __call__(self) -> float:
        """The next N(0, 1) variate."""
        if self._i >= len(self._buf):
            self._buf = self._rng.standard_normal(self.block).tolist()
            self._i = 0
        v = self._buf[self._i]
        self._i += 1
        return v


def spawn_streams(seed: int, count: int) -> list[NormalStream]:
    """``count`` independent :class:`NormalStream` s from one integer ``seed`` (numpy SeedSequence.spawn)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError("seed", seed, "must be an integer >= 0")
    children = np.random.SeedSequence(int(seed)).spawn(count)
    return [NormalStream(np.random.default_rng(child)) for child in children]


class OrnsteinUhlenbeck:
    """Unit-variance Ornstein-Uhlenbeck (first-order coloured) noise, exactly discretised.

    x_{k+1} = a x_k + sqrt(1 - a^2) e_k, a = exp(-dt / tau), e_k ~ N(0, 1); stationary
    from the start (x_0 ~ N(0, 1)), so its statistics do not depend on dt.
    """

    __slots__ = ("_normal", "tau", "value")

    def __init__(self, tau: float, normal: NormalStream) -> None:
        self.tau = positive("correlation_time", tau)
        self._normal = normal
        self.value = normal()

    def step(self, dt: float) -> float:
        """Advance by ``dt`` [s] and return the new value."""
        a = math.exp(-dt / self.tau)
        self.value = a * self.value + math.sqrt(max(0.0, 1.0 - a * a)) * self._normal()
        return self.value
