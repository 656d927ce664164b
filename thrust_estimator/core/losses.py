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
  beta_T, beta_Q in (0, 1] on thrust and torque that fall as h/R falls from
  ``onset_ratio`` to ``full_ratio``; beta_T follows its static value through a
  first-order lag that is faster on the way down (``tau_drop``) than up
  (``tau_recover``); beta_Q = beta_T ** ``torque_exponent`` (< 1: the torque
  drop is smaller than the thrust drop).
- :class:`UnsteadyLoadParams` ring-vortex load fluctuation in the 2nd and 4th
  quadrants (001 §IV-B.2): multiplicative, seeded coloured (Ornstein-Uhlenbeck)
  noise weighted by max(0, -sin 2 beta), which is 0 in quadrants 1 and 3.
- :class:`FrictionDriftParams` slow scaling of the friction torque with time
  (temperature of gears, bearings, oil; 001 §IV-A): s(t) = 1 + (final_scale - 1)(1 - exp(-t/tau)).
- :class:`NoiseParams`       seeded Gaussian measurement noise on omega [rad/s],
  Q_m [N m] and U [m/s] (000 §VII: 0.1 m/s on U, 0.1 rps on n).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.validation import build_section, finite, in_range, nonnegative, positive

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


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ParameterError(name, value, "must be true or false")
    return value


def _section(data: Any, prefix: str) -> Mapping[str, Any]:
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ParameterError(prefix, data, "must be a mapping")
    return data


@dataclass(frozen=True, slots=True)
class WakeScreenParams:
    """Wake screen (001 §VI-C): u_a is multiplied by (1 - w), w depending on the sign of U.

    ``wake_forward`` w for U > 0 [-] in [0, 1) (001: 0.3), ``wake_reverse`` w for
    U < 0 (001: 0.0: the grid upstream does not affect a reversed inflow).
    """

    enabled: bool = False
    wake_forward: float = 0.3
    wake_reverse: float = 0.0

    def __post_init__(self) -> None:
        _flag("enabled", self.enabled)
        for name in ("wake_forward", "wake_reverse"):
            object.__setattr__(self, name, in_range(name, getattr(self, name), 0.0, 1.0, high_open=True))

    def factor(self, surge_speed: float) -> float:
        """(1 - w) for the sign of ``surge_speed`` U [m/s]; 1.0 when disabled."""
        if not self.enabled:
            return 1.0
        return 1.0 - (self.wake_forward if surge_speed >= 0.0 else self.wake_reverse)


@dataclass(frozen=True, slots=True)
class WavesParams:
    """Regular deep-water waves and vertical propeller motion (001 §VI-D, Fig. 18).

    ``amplitude`` a [m] (0.05), ``frequency`` f_w [Hz] (0.69), ``phase`` [rad];
    ``motion_amplitude`` [m] and ``motion_frequency`` [Hz] of the vertical
    sinusoidal motion d(t) = motion_amplitude sin(2 pi motion_frequency t +
    motion_phase) of the propeller (positive up, towards the surface).
    """

    enabled: bool = False
    amplitude: float = 0.05
    frequency: float = 0.69
    phase: float = 0.0
    motion_amplitude: float = 0.0
    motion_frequency: float = 0.1
    motion_phase: float = 0.0

    def __post_init__(self) -> None:
        _flag("enabled", self.enabled)
        object.__setattr__(self, "amplitude", nonnegative("amplitude", self.amplitude))
        object.__setattr__(self, "frequency", positive("frequency", self.frequency))
        object.__setattr__(self, "phase", finite("phase", self.phase))
        object.__setattr__(self, "motion_amplitude", nonnegative("motion_amplitude", self.motion_amplitude))
        object.__setattr__(self, "motion_frequency", positive("motion_frequency", self.motion_frequency))
        object.__setattr__(self, "motion_phase", finite("motion_phase", self.motion_phase))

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

    Static thrust factor beta_T,ss(h/R) = 1 - max_loss * s(x), x = (onset_ratio -
    h/R)/(onset_ratio - full_ratio) clipped to [0, 1], s(x) = 3x^2 - 2x^3
    (smooth).  ``onset_ratio`` (1.5) > ``full_ratio`` (0.5) >= 0 [-];
    ``max_loss`` in [0, 1) (0.8: "up to most of their value");
    ``torque_exponent`` m in (0, 1] (0.8): beta_Q = beta_T^m >= beta_T;
    ``tau_drop`` [s] (0.03) < ``tau_recover`` [s] (0.4): first-order lag of
    beta_T towards beta_T,ss with the time constant for the direction it moves.
    """

    enabled: bool = False
    onset_ratio: float = 1.5
    full_ratio: float = 0.5
    max_loss: float = 0.8
    torque_exponent: float = 0.8
    tau_drop: float = 0.03
    tau_recover: float = 0.4

    def __post_init__(self) -> None:
        _flag("enabled", self.enabled)
        object.__setattr__(self, "full_ratio", nonnegative("full_ratio", self.full_ratio))
        onset = finite("onset_ratio", self.onset_ratio)
        if onset <= self.full_ratio:
            raise ParameterError(
                "onset_ratio", self.onset_ratio, f"must be > full_ratio ({self.full_ratio:g})"
            )
        object.__setattr__(self, "onset_ratio", onset)
        object.__setattr__(self, "max_loss", in_range("max_loss", self.max_loss, 0.0, 1.0, high_open=True))
        object.__setattr__(
            self,
            "torque_exponent",
            in_range("torque_exponent", self.torque_exponent, 0.0, 1.0, low_open=True),
        )
        object.__setattr__(self, "tau_drop", positive("tau_drop", self.tau_drop))
        tau_r = positive("tau_recover", self.tau_recover)
        if tau_r < self.tau_drop:
            raise ParameterError(
                "tau_recover", self.tau_recover, f"must be >= tau_drop ({self.tau_drop:g} s)"
            )
        object.__setattr__(self, "tau_recover", tau_r)

    def static_factor(self, submergence_ratio: float) -> float:
        """beta_T,ss [-] at ``submergence_ratio`` h/R; 1.0 when disabled."""
        if not self.enabled:
            return 1.0
        x = (self.onset_ratio - submergence_ratio) / (self.onset_ratio - self.full_ratio)
        if x <= 0.0:
            return 1.0
        if x >= 1.0:
            x = 1.0
        return 1.0 - self.max_loss * x * x * (3.0 - 2.0 * x)

    def rate(self, beta: float, submergence_ratio: float) -> tuple[float, float]:
        """(d beta_T / dt [1/s], its derivative with respect to beta_T [1/s]) of the two-speed lag."""
        target = self.static_factor(submergence_ratio)
        tau = self.tau_drop if target < beta else self.tau_recover
        return (target - beta) / tau, -1.0 / tau

    def torque_factor(self, beta: float) -> float:
        """beta_Q = beta_T ** torque_exponent [-]."""
        return beta**self.torque_exponent if beta > 0.0 else 0.0


@dataclass(frozen=True, slots=True)
class UnsteadyLoadParams:
    """Ring-vortex load fluctuation in the 2nd and 4th quadrants (001 §IV-B.2, Fig. 7).

    T -> T (1 + intensity g(beta) x_T), Q -> Q (1 + intensity g(beta) x_Q) with
    g(beta) = max(0, -sin 2 beta) (1 at beta = 135 deg and -45 deg, 0 in
    quadrants 1 and 3), x_T, x_Q unit-variance Ornstein-Uhlenbeck processes of
    ``correlation_time`` [s] (0.3) and mutual correlation ``thrust_torque_correlation``
    in [-1, 1] (0.8).  ``intensity`` [-] >= 0 (0.15) is the relative std at g = 1.
    """

    enabled: bool = False
    intensity: float = 0.15
    correlation_time: float = 0.3
    thrust_torque_correlation: float = 0.8

    def __post_init__(self) -> None:
        _flag("enabled", self.enabled)
        object.__setattr__(self, "intensity", nonnegative("intensity", self.intensity))
        object.__setattr__(self, "correlation_time", positive("correlation_time", self.correlation_time))
        object.__setattr__(
            self,
            "thrust_torque_correlation",
            in_range("thrust_torque_correlation", self.thrust_torque_correlation, -1.0, 1.0),
        )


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

    s(t) = 1 + (final_scale - 1)(1 - exp(-t / time_constant)); ``final_scale`` [-] > 0
    (0.8: warm oil, less friction), ``time_constant`` [s] > 0 (300).
    """

    enabled: bool = False
    final_scale: float = 0.8
    time_constant: float = 300.0

    def __post_init__(self) -> None:
        _flag("enabled", self.enabled)
        object.__setattr__(self, "final_scale", positive("final_scale", self.final_scale))
        object.__setattr__(self, "time_constant", positive("time_constant", self.time_constant))

    def scale(self, t: float) -> float:
        """s(t) [-]; 1.0 when disabled."""
        if not self.enabled:
            return 1.0
        return 1.0 + (self.final_scale - 1.0) * (1.0 - math.exp(-t / self.time_constant))


@dataclass(frozen=True, slots=True)
class NoiseParams:
    """Gaussian measurement noise (section ``noise``): standard deviations per signal.

    ``omega_std`` [rad/s] (0.1), ``motor_torque_std`` [N m] (0.02),
    ``surge_speed_std`` [m/s] (0.01); all >= 0.  Off unless ``enabled``.
    """

    enabled: bool = False
    omega_std: float = 0.1
    motor_torque_std: float = 0.02
    surge_speed_std: float = 0.01

    def __post_init__(self) -> None:
        _flag("enabled", self.enabled)
        for name in ("omega_std", "motor_torque_std", "surge_speed_std"):
            object.__setattr__(self, name, nonnegative(name, getattr(self, name)))

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "noise") -> NoiseParams:
        """Build from the ``noise`` section (missing keys take their defaults)."""
        return build_section(cls, data, prefix)


@dataclass(frozen=True, slots=True)
class LossParams:
    """The ``losses`` section: one sub-section per effect, each off by default."""

    wake_screen: WakeScreenParams = field(default_factory=WakeScreenParams)
    waves: WavesParams = field(default_factory=WavesParams)
    ventilation: VentilationParams = field(default_factory=VentilationParams)
    unsteady_load: UnsteadyLoadParams = field(default_factory=UnsteadyLoadParams)
    friction_drift: FrictionDriftParams = field(default_factory=FrictionDriftParams)

    def __post_init__(self) -> None:
        kinds = {
            "wake_screen": WakeScreenParams,
            "waves": WavesParams,
            "ventilation": VentilationParams,
            "unsteady_load": UnsteadyLoadParams,
            "friction_drift": FrictionDriftParams,
        }
        for name, kind in kinds.items():
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(name, getattr(self, name), f"must be a {kind.__name__}")

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "losses") -> LossParams:
        """Build from the ``losses`` section; missing sub-sections and keys take their defaults."""
        section = _section(data, prefix)
        kinds: dict[str, Any] = {
            "wake_screen": WakeScreenParams,
            "waves": WavesParams,
            "ventilation": VentilationParams,
            "unsteady_load": UnsteadyLoadParams,
            "friction_drift": FrictionDriftParams,
        }
        for key in section:
            if key not in kinds:
                raise ParameterError(
                    f"{prefix}.{key}", section[key], "is not a known loss (" + ", ".join(kinds) + ")"
                )
        built = {
            name: build_section(kind, section.get(name), f"{prefix}.{name}") for name, kind in kinds.items()
        }
        return cls(**built)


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
