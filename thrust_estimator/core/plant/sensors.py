"""A sensor model: what a real encoder, torque signal and speed log make of the plant's clean values.

:class:`ChannelParams` describes one channel (shaft speed [rad/s], motor torque [N m], vessel
speed [m/s]; every key in the channel's unit or relative): white noise (absolute and relative to
the value), a constant bias, a slow drift (an Ornstein-Uhlenbeck process of given standard
deviation and time constant, absolute and relative), quantisation, latency (the reading stamped
t is the value at t - latency), dropouts (a sample not delivered), stuck values (the reading
freezes, at a rate and for a time) and glitches inside the physical limits (the reading times
1 + glitch_size u, u uniform in +-[0.5, 1], at a rate, in bursts of ``glitch_burst`` samples).
:class:`SensorParams` holds the three channels and the stamp jitter of the shaft message
(uniform in +-``stamp_jitter``).  :class:`Sensor` applies one channel sample by sample, seeded
(:func:`~thrust_estimator.core.losses.spawn_streams`); :func:`measure_series` applies a whole
:class:`SensorParams` to arrays (the batch form, for simulations and benchmarks).  All off (the
clean plant) by default; docs/plant.md "Sensors" lists the keys.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from thrust_estimator.core.losses import NormalStream, OrnsteinUhlenbeck, spawn_streams
from thrust_estimator.core.validation import build_section, check_fields, param, section

__all__ = ["ChannelParams", "Sensor", "SensorParams", "SensorSeries", "measure_series"]

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class ChannelParams:
    """One measured channel (units: the channel's own, e.g. rad/s for the shaft speed)."""

    noise: float = param(0.0, doc="standard deviation of white noise (channel unit)", low=0.0)
    relative_noise: float = param(
        0.0, doc="standard deviation of white noise relative to |value|", unit="-", low=0.0
    )
    bias: float = param(0.0, doc="constant offset (channel unit)")
    drift: float = param(0.0, doc="standard deviation of the slow drift (channel unit)", low=0.0)
    relative_drift: float = param(
        0.0, doc="standard deviation of the slow drift relative to |value|", unit="-", low=0.0
    )
    drift_time: float = param(
        20.0, doc="correlation time of the drift (Ornstein-Uhlenbeck)", unit="s", low=0.0, low_open=True
    )
    quantum: float = param(0.0, doc="quantisation step (0: none; channel unit)", low=0.0)
    latency: float = param(0.0, doc="the reading stamped t is the value at t - latency", unit="s", low=0.0)
    dropout: float = param(
        0.0, doc="probability that a sample is lost", unit="-", low=0.0, high=1.0, high_open=True
    )
    stuck_rate: float = param(0.0, doc="rate of stuck episodes (the reading freezes)", unit="1/s", low=0.0)
    stuck_time: float = param(0.5, doc="length of a stuck episode", unit="s", low=0.0)
    glitch_rate: float = param(0.0, doc="rate of glitches inside the limits", unit="1/s", low=0.0)
    glitch_size: float = param(
        4.0, doc="a glitch reads value (1 + glitch_size u), u uniform in +-[0.5, 1]", unit="-", low=0.0
    )
    glitch_burst: int = param(1, doc="samples in a row a glitch lasts", kind="int", low=1.0)

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def clean(self) -> bool:
        """True when the channel passes values through unchanged."""
        return self == ChannelParams()


@dataclass(frozen=True, slots=True)
class SensorParams:
    """The plant's sensors (section ``sensors``): one :class:`ChannelParams` per channel."""

    shaft_speed: ChannelParams = section(
        ChannelParams, doc="the shaft-speed encoder [rad/s]", default_factory=ChannelParams
    )
    motor_torque: ChannelParams = section(
        ChannelParams, doc="the drive's torque signal [N m]", default_factory=ChannelParams
    )
    vessel_speed: ChannelParams = section(
        ChannelParams, doc="the vessel speed log [m/s]", default_factory=ChannelParams
    )
    stamp_jitter: float = param(
        0.0, doc="bound of the uniform jitter of the shaft message's stamp", unit="s", low=0.0
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "sensors") -> SensorParams:
        """Build from the ``sensors`` section (missing keys take their defaults)."""
        nested = {name: _channel for name in ("shaft_speed", "motor_torque", "vessel_speed")}
        return build_section(cls, data, prefix, nested)


def _channel(data: Any, prefix: str) -> ChannelParams:
    return build_section(ChannelParams, data, prefix)


class Sensor:
    """One channel applied sample by sample: :meth:`read` (stamp [s], clean value) -> reading or None.

    Seeded by ``seed`` (its own streams); the same seed and samples give the same readings.
    """

    __slots__ = (
        "_drift",
        "_glitch_left",
        "_hist",
        "_last_t",
        "_normal",
        "_p",
        "_stuck_until",
        "_stuck_value",
        "_u",
        "glitched",
    )

    def __init__(self, params: ChannelParams, seed: int) -> None:
        self._p = params
        normal, drift, uni = spawn_streams(seed, 3)
        self._normal: NormalStream = normal
        self._drift = OrnsteinUhlenbeck(params.drift_time, drift)
        self._u = np.random.default_rng(np.random.SeedSequence(seed).spawn(4)[3])
        del uni
        self._hist: deque[tuple[float, float]] = deque()
        self._last_t = math.nan
        self._stuck_until = -math.inf
        self._stuck_value = math.nan
        self._glitch_left = 0
        self.glitched = False
        """True when the last reading was a glitch."""

    def _delayed(self, t: float, value: float) -> float:
        lat = self._p.latency
        if lat <= 0.0:
            return value
        hist = self._hist
        hist.append((t, value))
        target = t - lat
        while len(hist) > 2 and hist[1][0] <= target:
            hist.popleft()
        t0, v0 = hist[0]
        if target <= t0 or len(hist) == 1:
            return v0
        t1, v1 = hist[1]
        return v0 + (v1 - v0) * (target - t0) / (t1 - t0)

    def read(self, t: float, value: float) -> float | None:
        """The reading of the clean ``value`` at stamp ``t`` [s], or None when the sample is lost."""
        p = self._p
        dt = 0.0 if self._last_t != self._last_t else max(0.0, t - self._last_t)
        self._last_t = t
        x = self._delayed(t, value)
        drift_on = p.drift > 0.0 or p.relative_drift > 0.0
        d = self._drift.step(dt) if drift_on and dt > 0.0 else self._drift.value
        y = x + p.bias
        if drift_on:
            y += d * (p.drift + p.relative_drift * abs(x))
        if p.noise > 0.0 or p.relative_noise > 0.0:
            y += self._normal() * (p.noise + p.relative_noise * abs(x))
        if p.quantum > 0.0:
            y = p.quantum * round(y / p.quantum)
        rng = self._u
        if p.stuck_rate > 0.0:
            if t < self._stuck_until:
                y = self._stuck_value
            elif rng.random() < p.stuck_rate * dt:
                self._stuck_until = t + p.stuck_time
                self._stuck_value = y
        self.glitched = False
        if p.glitch_rate > 0.0:
            if self._glitch_left == 0 and rng.random() < p.glitch_rate * dt:
                self._glitch_left = p.glitch_burst
            if self._glitch_left > 0:
                self._glitch_left -= 1
                u = rng.uniform(0.5, 1.0) * (1.0 if rng.random() < 0.5 else -1.0)
                y *= 1.0 + p.glitch_size * u
                self.glitched = True
        if p.dropout > 0.0 and rng.random() < p.dropout:
            return None
        return y


@dataclass(frozen=True, slots=True)
class SensorSeries:
    """:func:`measure_series`' result: the shaft message's ``stamp`` [s] (jittered), ``omega``,
    ``motor_torque`` (valid where ``shaft_ok``), ``surge_speed`` (where ``speed_ok``); ``glitched``:
    the shaft samples with a glitch in omega or Q_m."""

    stamp: FloatArray
    omega: FloatArray
    motor_torque: FloatArray
    shaft_ok: BoolArray
    surge_speed: FloatArray
    speed_ok: BoolArray
    glitched: BoolArray


def measure_series(
    params: SensorParams,
    t: FloatArray,
    omega: FloatArray,
    motor_torque: FloatArray,
    surge_speed: FloatArray,
    seed: int,
) -> SensorSeries:
    """Apply ``params`` to clean samples at times ``t`` [s] (seeded; the batch form of :class:`Sensor`).

    A shaft sample is lost when either of its channels drops it; the stamp jitter is uniform in
    +-``stamp_jitter`` (kept below half the smallest step, so the stamps stay in order).
    """
    seeds = np.random.SeedSequence(seed).generate_state(4)
    s_w = Sensor(params.shaft_speed, int(seeds[0]))
    s_q = Sensor(params.motor_torque, int(seeds[1]))
    s_u = Sensor(params.vessel_speed, int(seeds[2]))
    n = len(t)
    w_out = np.zeros(n)
    q_out = np.zeros(n)
    u_out = np.zeros(n)
    ok_shaft = np.ones(n, dtype=bool)
    ok_speed = np.ones(n, dtype=bool)
    glitched = np.zeros(n, dtype=bool)
    for i in range(n):
        ti = float(t[i])
        a = s_w.read(ti, float(omega[i]))
        b = s_q.read(ti, float(motor_torque[i]))
        c = s_u.read(ti, float(surge_speed[i]))
        glitched[i] = s_w.glitched or s_q.glitched
        if a is None or b is None:
            ok_shaft[i] = False
        else:
            w_out[i], q_out[i] = a, b
        if c is None:
            ok_speed[i] = False
        else:
            u_out[i] = c
    stamps = np.asarray(t, dtype=np.float64).copy()
    if params.stamp_jitter > 0.0 and n > 1:
        bound = min(params.stamp_jitter, 0.45 * float(np.min(np.diff(t))))
        rng = np.random.default_rng(int(seeds[3]))
        stamps = stamps + rng.uniform(-bound, bound, n)
    return SensorSeries(stamps, w_out, q_out, ok_shaft, u_out, ok_speed, glitched)
