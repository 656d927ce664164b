"""The smoothed estimate and the per-sample noise of T_hat (YAML ``output.*``, docs/estimator.md
"Smoothed estimate").

:class:`LowPass` is a first-order low-pass, exact for irregular stamps: with Delta t from the
integer-ns stamps, y_k = y_(k-1) + alpha (x_k - y_(k-1)), alpha = 1 - exp(-Delta t / tau) (the
solution of tau dy/dt = x - y with x_k held over the interval before its stamp); it restarts at
y = x on an observer restart or a stamp that does not advance.  :class:`OutputFilter` is noted once
per estimate by the per-sample path (:class:`~thrust_estimator.core.pipeline.SamplePipeline`, which
the node and replay share): the smoothed T_hat and Qp_hat of
``thrust/estimate_smoothed`` (when ``output.smoothing_time_constant`` > 0) and, always, the noise
of T_hat: a robust RMS (1.4826 median |d|) over the last :data:`NOISE_WINDOW` samples of
d = T_hat - T_hat low-passed at ``output.noise_time_constant``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from thrust_estimator.core.validation import build_section, check_fields, param, param_mapping

__all__ = ["NOISE_WINDOW", "LowPass", "OutputFilter", "OutputParams", "clipped_mean_square", "robust_rms"]

NOISE_WINDOW = 1024
"""Samples over which the noise of T_hat is measured (about 1 s at 1 kHz)."""
_MAD_TO_SIGMA = 1.482602218505602  # 1 / Phi^-1(3/4): median |d| of a normal d times this is its sigma
_NS = 1e-9


@dataclass(frozen=True, slots=True)
class OutputParams:
    """Settings of the outputs beside ``thrust/estimate`` (YAML ``output.*``)."""

    smoothing_time_constant: float = param(
        0.0,
        doc="time constant tau of the first-order low-pass published on thrust/estimate_smoothed "
        "(its lag at low frequency is tau; 0: off, no such topic)",
        unit="s",
        low=0.0,
        high=1.0e4,
    )
    noise_time_constant: float = param(
        0.1,
        doc="time constant of the low-pass against which the diagnostics measure the noise of T_hat "
        "(thrust_noise_n)",
        unit="s",
        low=0.0,
        low_open=True,
        high=1.0e4,
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def smoothing(self) -> bool:
        """True when the smoothed estimate is published."""
        return self.smoothing_time_constant > 0.0

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "output") -> OutputParams:
        """Build from the YAML ``output`` section (ParameterError names ``output.<key>``)."""
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        return param_mapping(self)


class LowPass:
    """First-order low-pass of time constant ``tau`` [s] (> 0) on integer-ns stamps (module docstring)."""

    __slots__ = ("_last_ns", "tau", "value")

    def __init__(self, tau: float) -> None:
        if not tau > 0.0:
            raise ValueError(f"tau = {tau!r}: must be > 0")
        self.tau = float(tau)
        self._last_ns: int | None = None
        self.value = math.nan

    def reset(self) -> None:
        """Restart: the next sample is the output."""
        self._last_ns = None
        self.value = math.nan

    def update(self, stamp_ns: int, x: float, restart: bool = False) -> float:
        """The filtered value at ``stamp_ns`` after input ``x``; ``restart``: start again from ``x``."""
        last, self._last_ns = self._last_ns, stamp_ns
        if restart or last is None or stamp_ns <= last:
            self.value = x
            return x
        return self.step((stamp_ns - last) * _NS, x)

    def step(self, dt: float, x: float) -> float:
        """The filtered value ``dt`` [s] (> 0) after the last one, after input ``x`` (the first: ``x``)."""
        y = self.value
        self.value = x if not math.isfinite(y) else y - math.expm1(-dt / self.tau) * (x - y)
        return self.value


def clipped_mean_square(ms: float, x2: float, a: float) -> float:
    """One step of a robust running mean square: ``ms`` + ``a`` (min(``x2``, 9 ``ms``) - ``ms``), so a
    glitch or a step counts as a 3-sigma sample; ``ms`` NaN (nothing yet) starts at ``x2``, and
    ``ms`` = 0 (a steady quantised signal) takes ``x2`` unclipped with its weight ``a``, or it would
    stay 0 for good.  ``a`` in [0, 1] is the step's weight (dt / tau)."""
    if ms != ms:
        return x2
    return ms + a * ((x2 if x2 < 9.0 * ms else 9.0 * ms) - ms) if ms > 0.0 else a * x2


def robust_rms(values: list[float]) -> float:
    """1.4826 median |v| (the RMS of a normal zero-mean v, robust to a minority of outliers); NaN if empty."""
    if not values:
        return math.nan
    a = sorted(abs(v) for v in values)
    n = len(a)
    mid = a[n // 2] if n % 2 else 0.5 * (a[n // 2 - 1] + a[n // 2])
    return _MAD_TO_SIGMA * mid


class OutputFilter:
    """The smoothed estimate and the noise of T_hat, one :meth:`update` per published estimate."""

    __slots__ = ("_dev", "_i", "_noise", "_params", "_thrust", "_torque", "thrust", "torque")

    def __init__(self, params: OutputParams | None = None) -> None:
        self._params = OutputParams() if params is None else params
        self._noise = LowPass(self._params.noise_time_constant)
        tau = self._params.smoothing_time_constant
        self._thrust = LowPass(tau) if tau > 0.0 else None
        self._torque = LowPass(tau) if tau > 0.0 else None
        self._dev: list[float] = []
        self._i = 0
        self.thrust = math.nan
        """The smoothed T_hat [N] after the last :meth:`note` (NaN when not smoothing)."""
        self.torque = math.nan
        """The smoothed Qp_hat [N m] after the last :meth:`note` (NaN when not smoothing)."""

    @property
    def params(self) -> OutputParams:
        """The settings in use."""
        return self._params

    @property
    def smoothing(self) -> bool:
        """True when :meth:`update` gives a smoothed estimate."""
        return self._thrust is not None

    def reconfigure(self, params: OutputParams) -> None:
        """New settings; a changed time constant applies from the next sample (state kept)."""
        old, self._params = self._params, params
        self._noise.tau = params.noise_time_constant
        tau = params.smoothing_time_constant
        if tau <= 0.0:
            self._thrust = self._torque = None
            self.thrust = self.torque = math.nan
        elif self._thrust is None or self._torque is None:
            self._thrust, self._torque = LowPass(tau), LowPass(tau)
        elif tau != old.smoothing_time_constant:
            self._thrust.tau = self._torque.tau = tau

    def reset(self) -> None:
        """Forget the filters' state and the noise window."""
        self._noise.reset()
        if self._thrust is not None and self._torque is not None:
            self._thrust.reset()
            self._torque.reset()
        self._dev.clear()
        self._i = 0
        self.thrust = self.torque = math.nan

    def note(self, stamp_ns: int, thrust: float, torque: float, restart: bool) -> bool:
        """Note one estimate (T_hat [N], Qp_hat [N m] at ``stamp_ns``; ``restart``: the observer
        restarted at it); True when smoothing, the smoothed values then in :attr:`thrust`,
        :attr:`torque` (no object is built: the per-sample form)."""
        d = thrust - self._noise.update(stamp_ns, thrust, restart)
        dev = self._dev
        if restart:
            dev.clear()
            self._i = 0
        elif d == d:  # not NaN
            if len(dev) < NOISE_WINDOW:
                dev.append(d)
            else:
                i = self._i
                dev[i] = d
                self._i = i + 1 if i + 1 < NOISE_WINDOW else 0
        lp_thrust, lp_torque = self._thrust, self._torque
        if lp_thrust is None or lp_torque is None:
            return False
        self.thrust = lp_thrust.update(stamp_ns, thrust, restart)
        self.torque = lp_torque.update(stamp_ns, torque, restart)
        return True

    def update(
        self, stamp_ns: int, thrust: float, torque: float, restart: bool
    ) -> tuple[float, float] | None:
        """:meth:`note`, giving the smoothed (T_hat, Qp_hat) when smoothing, else None."""
        return (self.thrust, self.torque) if self.note(stamp_ns, thrust, torque, restart) else None

    @property
    def noise(self) -> float:
        """Robust RMS [N] of T_hat - T_hat low-passed at ``noise_time_constant`` over the last
        :data:`NOISE_WINDOW` samples since the last restart (NaN before the first)."""
        return robust_rms(self._dev)

    def diagnostics(self) -> dict[str, object]:
        """Diagnostic key/values: ``thrust_noise_n``, ``smoothing_time_constant_s`` (0: off)."""
        return {
            "thrust_noise_n": float(self.noise),
            "smoothing_time_constant_s": float(self._params.smoothing_time_constant),
        }
