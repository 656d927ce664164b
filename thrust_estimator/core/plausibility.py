"""Can the shaft's dynamics explain a sample? Rejection by the present state, not the worst case.

A measured shaft speed omega_k is held against what M11 lets the shaft do from its present state:
the load torque measured over the last intervals and the motor torque of this one,

    omega_pred = omega_last + dt (R_gb Q_bar - L) / J_m,  Q_bar = (Q_m,last + Q_m) / 2,
    L = median over the last 5 intervals of R_gb Q_bar_i - J_m (omega_i - omega_i-1) / dt_i  (D1)

(:func:`extrapolated_speed`, with ``slope`` the acceleration that L gives; M11 with the propeller
and friction torques L = Q_p + Q_f taken from the data, as they change slowly against a sample: the
lag of the observer's Qp_hat does not enter, and the median keeps a torque glitch that passed
as noise out of it).  The residual r = omega_k - omega_pred has a scale learnt from the data
(:class:`RobustScale`: a running median of |r|, robust to the outliers it is there to find); a
sample with

    |r| > k * 1.4826 * median|r| + floor                                             (D2)

is one the model cannot explain.  A motor-torque sample is tested against the median of the last
accepted ones the same way (|Q_m - median Q_m| against its own running median, with a floor: (D3);
the median, so that one noisy reading accepted as noise does not move the reference of the next
one); a jump beyond it may
be a real step of the drive or a glitch, and the shaft tells them apart one sample later: a torque
that was really applied moves omega by about R_gb dQ dt / J_m, a glitch does not
(:class:`ShaftSampleTest` holds the torque for that sample and decides on the next).  docs/MODEL.md
"Rejection by the dynamics" derives it; docs/estimator.md "Samples the dynamics cannot explain"
says what is counted.
"""

from __future__ import annotations

import math
from collections import deque
from statistics import median
from typing import Final

__all__ = [
    "LOAD_WINDOW",
    "MAD_TO_SIGMA",
    "RobustScale",
    "ShaftSampleTest",
    "SpeedResidualTest",
    "extrapolated_speed",
]

MAD_TO_SIGMA: Final = 1.4826
"""sigma / median|r| of a normal distribution."""

LOAD_WINDOW: Final = 5
"""Intervals whose median load torque (D1) the prediction uses (and accepted torques whose median
bounds the motor torque of an interval and is the reference of the torque-jump test, D3)."""

TORQUE_START: Final = 20.0
"""The torque scale's starting value, in units of ``torque_floor``."""


def extrapolated_speed(
    omega_last: float,
    slope: float,
    q_bar_last: float,
    q_bar: float,
    dt: float,
    gear_ratio: float,
    inertia: float,
) -> float:
    """(D1): omega_last + dt (slope + R_gb (Q_bar - Q_bar_last) / J_m) [rad/s].

    ``slope`` [rad/s^2] is the measured acceleration over the last interval, whose mean motor
    torque was ``q_bar_last``; the propeller and friction torques are taken to be those of that
    interval (they change slowly against a sample), so only the change of the motor torque is
    added (M11 differenced)."""
    return omega_last + dt * (slope + gear_ratio * (q_bar - q_bar_last) / inertia)


class RobustScale:
    """A running median of |r|, learnt by a multiplicative quantile tracker.

    Each :meth:`update` moves the estimate m by the factor exp(+eta) when |r| > m and exp(-eta)
    when |r| < m, so m settles where half the |r| lie above it; an outlier moves it by one step
    only, however large.  eta = max(``rate``, 2 / (n + 10)) (faster at the start); m starts at
    ``start`` and never goes below ``floor`` / 1e3.
    """

    __slots__ = ("_n", "floor", "median", "rate", "start")

    def __init__(self, start: float, rate: float = 0.02, floor: float = 1e-12) -> None:
        self.start = start
        self.rate = rate
        self.floor = floor
        self.median = start
        self._n = 0

    def reset(self) -> None:
        """Back to the starting value."""
        self.median = self.start
        self._n = 0

    @property
    def sigma(self) -> float:
        """The scale as a normal sigma: 1.4826 median|r|."""
        return MAD_TO_SIGMA * self.median

    def update(self, r: float) -> None:
        """Learn from one residual ``r``."""
        a = abs(r)
        eta = max(self.rate, 2.0 / (self._n + 10))
        self._n += 1
        m = self.median
        if a > m:
            m *= math.exp(eta)
        elif a < m:
            m *= math.exp(-eta)
        self.median = max(m, 1e-3 * self.floor)


class ShaftSampleTest:
    """The estimator's test of each (omega, Q_m) sample against the shaft's dynamics (module docstring).

    ``sigmas`` k of (D2) (``inf``: off), ``omega_floor`` [rad/s] and ``torque_floor`` [N m] the
    floors, ``max_time`` [s] the longest time samples are rejected in a row before the model is
    taken to be the one that is wrong (the caller restarts, :meth:`reject`).  State: :attr:`omega_last`,
    :attr:`q_last` (the last accepted sample), :attr:`slope`, :attr:`q_bar` (its interval),
    :attr:`pending` (a torque jump held for one sample, NaN when none), :attr:`held_time` (how
    long [s] the last accepted torque has been held against jumps judged glitches).
    """

    __slots__ = (
        "_loads",
        "_torques",
        "gear_ratio",
        "held_time",
        "inertia",
        "last_rejected",
        "max_time",
        "omega_floor",
        "omega_last",
        "omega_scale",
        "pending",
        "q_bar",
        "q_last",
        "sigmas",
        "slope",
        "torque_floor",
        "torque_scale",
    )

    def __init__(
        self,
        sigmas: float,
        omega_floor: float,
        torque_floor: float,
        max_time: float,
        gear_ratio: float = 1.0,
        inertia: float = 1.0,
    ) -> None:
        self.gear_ratio = gear_ratio
        self.inertia = inertia
        self._loads: deque[float] = deque(maxlen=LOAD_WINDOW)
        self._torques: deque[float] = deque(maxlen=LOAD_WINDOW)
        self.sigmas = sigmas
        self.omega_floor = omega_floor
        self.torque_floor = torque_floor
        self.max_time = max_time
        self.omega_scale = RobustScale(omega_floor, floor=omega_floor)
        # the torque's scale starts wide (a noisy torque signal is not a string of glitches while
        # the scale is learnt); the speed's at its floor (k floor on top is wide already)
        self.torque_scale = RobustScale(TORQUE_START * torque_floor, floor=torque_floor)
        self.q_last = math.nan
        self.omega_last = math.nan
        self.slope = math.nan
        self.q_bar = math.nan
        self.pending = math.nan
        self.last_rejected = math.nan
        self.held_time = 0.0

    @property
    def enabled(self) -> bool:
        """False when ``sigmas`` is infinite (the test is off)."""
        return math.isfinite(self.sigmas)

    def configure(self, sigmas: float, omega_floor: float, torque_floor: float, max_time: float) -> None:
        """New settings; the learnt scales are kept."""
        self.sigmas = sigmas
        self.omega_floor = omega_floor
        self.torque_floor = torque_floor
        self.max_time = max_time
        self.omega_scale.floor = omega_floor
        self.torque_scale.floor = torque_floor

    def restart(self, omega: float, motor_torque: float) -> None:
        """The consumer (re)started from a sample (``omega``, ``motor_torque``): no slope yet, no
        pending jump."""
        self.omega_last = omega
        self.q_last = motor_torque
        self._loads.clear()
        self._torques.clear()
        self._torques.append(motor_torque)
        self.slope = math.nan
        self.q_bar = math.nan
        self.pending = math.nan
        self.last_rejected = math.nan
        self.held_time = 0.0

    def accept(self, omega: float, motor_torque: float, dt: float) -> None:
        """``omega`` accepted ``dt`` [s] after the last one; the consumer stepped with ``motor_torque``.

        The interval's load Q_p + Q_f = R_gb Q_bar - J_m slope joins the last :data:`LOAD_WINDOW`;
        :attr:`slope` becomes the one their median load gives at this interval's Q_bar (so one or two
        wrong intervals, a torque glitch that passed as noise, do not move the prediction)."""
        q_bar = 0.5 * (self.q_last + motor_torque)
        rgb, jm = self.gear_ratio, self.inertia
        loads = self._loads
        loads.append(rgb * q_bar - jm * (omega - self.omega_last) / dt)
        load = median(loads)
        self.slope = (rgb * q_bar - load) / jm
        self.q_bar = q_bar
        self._torques.append(motor_torque)
        self.omega_last = omega
        self.q_last = motor_torque
        self.last_rejected = math.nan

    def step_taken(self, motor_torque: float) -> None:
        """A held jump to ``motor_torque`` was a real step: it is the last accepted torque and the
        recent torques whose median the next jump test is against start from it."""
        self.q_last = motor_torque
        self._torques.clear()
        self._torques.append(motor_torque)

    @property
    def q_median(self) -> float:
        """The median of the last accepted motor torques (NaN before the first)."""
        return median(self._torques) if self._torques else math.nan

    def reject(self, omega: float, dt: float) -> bool:
        """``omega`` failed the test ``dt`` [s] after the last accepted sample: True when the consumer
        should restart from it instead (rejections for longer than ``max_time``, and ``omega``
        within the bound of the last rejected reading: a new level, not scattered glitches)."""
        last = self.last_rejected
        self.last_rejected = omega
        return dt > self.max_time and abs(omega - last) <= self.omega_threshold()

    def omega_threshold(self) -> float:
        """The bound of |r| (D2) [rad/s]."""
        return self.sigmas * self.omega_scale.sigma + self.omega_floor

    def torque_threshold(self) -> float:
        """The bound of |Q_m - median of the recent accepted Q_m| (D3) [N m]."""
        return self.sigmas * self.torque_scale.sigma + self.torque_floor

    def torque_jump(self, motor_torque: float) -> bool:
        """True when ``motor_torque`` is farther from the median of the recent accepted ones
        (:attr:`q_median`) than the scale allows (D3; learns from the difference)."""
        d = motor_torque - self.q_median
        jump = abs(d) > self.torque_threshold()
        self.torque_scale.update(d)
        return jump


class SpeedResidualTest:
    """The controller's form of the test: omega against the linear extrapolation of the last two
    accepted readings, |r| > k 1.4826 median|r| + floor is rejected (the controller has no
    propeller-torque estimate; the residual scale learns the rest).  A reading it would reject
    more than ``max_time`` [s] after the last accepted one, close to the reading rejected before it,
    is accepted and starts afresh.
    ``sigmas`` ``inf``: off."""

    __slots__ = ("_last", "_prev", "_rejected", "floor", "max_time", "scale", "sigmas")

    def __init__(self, sigmas: float, floor: float, max_time: float) -> None:
        self.sigmas = sigmas
        self.floor = floor
        self.max_time = max_time
        self.scale = RobustScale(floor, floor=floor)
        self._last: tuple[float, float] | None = None  # (time since the one before, omega)
        self._prev: float = math.nan
        self._rejected = math.nan

    def configure(self, sigmas: float, floor: float, max_time: float) -> None:
        """New settings; the learnt scale is kept."""
        self.sigmas, self.floor, self.max_time = sigmas, floor, max_time
        self.scale.floor = floor

    def reset(self) -> None:
        """Forget the readings (the scale is kept)."""
        self._last = None
        self._prev = math.nan
        self._rejected = math.nan

    def plausible(self, omega: float, dt: float) -> bool:
        """True when ``omega`` fits ``dt`` [s] after the last accepted reading (it is then accepted)."""
        if not math.isfinite(self.sigmas) or self._last is None:
            self._accept(omega, dt)
            return True
        h, last = self._last
        slope = 0.0 if self._prev != self._prev or h <= 0.0 else (last - self._prev) / h
        r = omega - (last + slope * dt)
        bound = self.sigmas * self.scale.sigma + self.floor
        ok = abs(r) <= bound
        self.scale.update(r)
        if ok:
            self._accept(omega, dt)
            return True
        last, self._rejected = self._rejected, omega
        if dt > self.max_time and abs(omega - last) <= bound:  # a new level, not scattered glitches
            self.reset()
            self._accept(omega, dt)
            return True
        return False

    def _accept(self, omega: float, dt: float) -> None:
        self._prev = math.nan if self._last is None else self._last[1]
        self._last = (dt, omega)
        self._rejected = math.nan
