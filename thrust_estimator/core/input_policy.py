"""What a node does with each input sample, by its stamp: step, drop, or restart (no rclpy).

One rule set for the estimator (:class:`~thrust_estimator.core.estimator.ThrustEstimator`) and
the controller node: :class:`StampPolicy` classifies each stamp against the last accepted one —

=================  ==============================================  ==========
kind               condition                                       action
=================  ==============================================  ==========
``first``          no sample accepted yet (or after :meth:`reset`)  start
``duplicate``      stamp equal to the last accepted one             drop
``out_of_order``   stamp earlier by at most ``max_backstep``        drop
``time_backwards`` stamp earlier by more than ``max_backstep``      restart
``gap``            more than ``max_gap`` after the last accepted    restart
``step``           otherwise: ``dt`` = stamp - last accepted        step
=================  ==============================================  ==========

(the estimator: ``input.max_gap``, ``input.max_backstep``; the controller: its silence timeout
:attr:`ControllerInput.silence_timeout` and ``max_backstep = 0``, so any stamp going back
restarts it).  :class:`ControllerInput` adds the controller node's rules: a duplicate repeats
the last command, a restart steps by :data:`RESTART_DT`, a stamp gap longer than the silence
timeout while the input is not stale (samples lost, the drive holding the last command) resumes
bumplessly from that command, a thrust estimate is used only while
fresh, with no sample for the silence timeout (``input_timeout``, or ``input_timeout_periods``
periods of the stream when longer) the input is stale (one zero command, restart from the next
sample; the node's timer asks :meth:`ControllerInput.tick`, which defers the verdict when the
timer itself ran late, so that samples queued while the node was starved are taken first), and a
thrust set-point that is not finite or beyond ``max_thrust`` is refused and counted
(:attr:`ControllerInput.counters`).  :class:`SpikeFilter` is the one physical-plausibility test of a
measured shaft speed (range and rate of change between accepted samples, docs/estimator.md "Input
faults"), used by the estimator and the controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

from thrust_estimator.core.plausibility import SpeedResidualTest
from thrust_estimator.core.staleness import LastSeen
from thrust_estimator.core.validation import check_fields, param

__all__ = [
    "DROPPED",
    "RESTARTS",
    "RESTART_DT",
    "SETPOINT_COUNTER_KEYS",
    "STAMP_KINDS",
    "ControllerInput",
    "SpeedBounds",
    "SpikeFilter",
    "StampPolicy",
]

STAMP_KINDS: Final = ("first", "step", "duplicate", "out_of_order", "time_backwards", "gap")
"""Every kind :meth:`StampPolicy.admit` returns."""

DROPPED: Final = frozenset({"duplicate", "out_of_order"})
"""Kinds whose sample is dropped (the last accepted stamp stays)."""

RESTARTS: Final = frozenset({"first", "time_backwards", "gap"})
"""Kinds whose sample (re)starts the consumer's state."""

RESTART_DT: Final = 1.0e-3
"""Step [s] the controller takes when it restarts from a sample."""

SETPOINT_COUNTER_KEYS: Final = ("setpoint_accepted", "setpoint_nonfinite", "setpoint_out_of_range")
"""Keys of :attr:`ControllerInput.counters`."""


@dataclass(frozen=True, slots=True)
class SpeedBounds:
    """The bounds of a plausible shaft-speed reading (YAML ``input.*`` of the estimator and the
    controller; :class:`SpikeFilter`, docs/estimator.md "Input faults"); ``.inf`` switches a test off."""

    max_speed: float = param(
        math.inf,
        doc="largest possible |omega|; beyond: spike_omega; the estimator bounds T_hat, Qp_hat by it",
        unit="rad/s",
        low=0.0,
        low_open=True,
        high=math.inf,
    )
    max_acceleration: float = param(
        math.inf,
        doc="largest possible |domega/dt| = (R_gb Q_m,max + Q_p,max + Q_f(omega_max)) / J_m; "
        "|omega - omega_last| > max_acceleration dt + 2 omega_noise: spike_omega (.inf: off)",
        unit="rad/s^2",
        low=0.0,
        low_open=True,
        high=math.inf,
    )
    omega_noise: float = param(
        0.0, doc="bound of the omega measurement noise (allowance of the rate test)", unit="rad/s", low=0.0
    )
    spike_sigmas: float = param(
        8.0,
        doc="k of the dynamic test: a sample whose residual against the shaft's one-step prediction "
        "exceeds k robust sigmas + the floor is rejected (.inf: off)",
        unit="-",
        low=0.0,
        low_open=True,
        high=math.inf,
    )
    spike_omega_floor: float = param(
        1.0, doc="floor of the dynamic test's omega bound", unit="rad/s", low=0.0, low_open=True
    )
    spike_max_time: float = param(
        0.02,
        doc="longest time the dynamic test rejects samples in a row; a sample it would reject "
        "later than this after the last accepted one, close to the reading rejected before it "
        "(a new level), restarts the consumer from it",
        unit="s",
        low=0.0,
        low_open=True,
    )

    def __post_init__(self) -> None:
        check_fields(self)

    def apply(self, spikes: SpikeFilter) -> None:
        """Set ``spikes``' bounds to these."""
        spikes.max_abs, spikes.max_rate, spikes.noise = (
            self.max_speed,
            self.max_acceleration,
            self.omega_noise,
        )

    def residual_test(self) -> SpeedResidualTest:
        """The dynamic test of the speed readings with these settings (the controller's form)."""
        return SpeedResidualTest(self.spike_sigmas, self.spike_omega_floor, self.spike_max_time)


class SpikeFilter:
    """Is a measured shaft speed physically possible? (docs/estimator.md "Input faults").

    A sample omega is a spike when |omega| > ``max_abs`` or, ``dt`` [s] after the last accepted
    sample omega_last, |omega - omega_last| > ``max_rate`` dt + 2 ``noise``: the shaft cannot
    accelerate faster than max_rate = (R_gb Q_m,max + Q_p,max + Q_f(omega_max)) / J_m (M11) and
    each of the two samples may be off by the measurement noise bound ``noise``.  Infinite
    bounds switch the tests off.  After :meth:`reset` (a restart) only the range test applies.
    """

    __slots__ = ("_last", "max_abs", "max_rate", "noise")

    def __init__(self, max_abs: float = math.inf, max_rate: float = math.inf, noise: float = 0.0) -> None:
        self.max_abs = max_abs
        self.max_rate = max_rate
        self.noise = noise
        self._last = math.nan

    @property
    def last(self) -> float:
        """The last accepted value (NaN after :meth:`reset`)."""
        return self._last

    def reset(self) -> None:
        """Forget the last accepted value: the next one is tested against the range only."""
        self._last = math.nan

    def plausible(self, value: float, dt: float) -> bool:
        """True when ``value`` can be real ``dt`` [s] after the last accepted one (NaN dt: range only)."""
        if abs(value) > self.max_abs:
            return False
        last = self._last
        if last != last or dt != dt:  # NaN: no last value, or a restart
            return True
        return abs(value - last) <= self.max_rate * dt + 2.0 * self.noise

    def accept(self, value: float) -> None:
        """Record ``value`` as the last accepted one."""
        self._last = value


class StampPolicy:
    """Classify input stamps against the last accepted one (the table of the module docstring).

    ``max_gap`` and ``max_backstep`` are in seconds; ``scale`` converts a stamp difference to
    seconds (1.0 for float seconds, 1e-9 for integer nanoseconds).  After :meth:`admit`,
    :attr:`dt` holds the stamp step in seconds (NaN for ``first``).
    """

    __slots__ = ("_last", "dt", "max_backstep", "max_gap", "scale")

    def __init__(self, max_gap: float, max_backstep: float = 0.0, scale: float = 1.0) -> None:
        self.max_gap = max_gap
        self.max_backstep = max_backstep
        self.scale = scale
        self._last: float | int | None = None
        self.dt = math.nan

    @property
    def last_stamp(self) -> float | int | None:
        """The last accepted stamp (None before the first)."""
        return self._last

    def reset(self) -> None:
        """Forget the last stamp: the next one is ``first``."""
        self._last = None
        self.dt = math.nan

    def peek(self, stamp: float | int) -> tuple[str, float]:
        """``(kind, dt)`` of ``stamp`` without accepting it (dt [s], NaN for ``first``)."""
        last = self._last
        if last is None:
            return "first", math.nan
        dt = (stamp - last) * self.scale
        if dt == 0.0:
            return "duplicate", dt
        if dt < 0.0:
            return ("out_of_order" if -dt <= self.max_backstep else "time_backwards"), dt
        return ("gap" if dt > self.max_gap else "step"), dt

    def admit(self, stamp: float | int) -> str:
        """The kind of ``stamp`` (one of :data:`STAMP_KINDS`); accepted unless in :data:`DROPPED`."""
        kind, self.dt = self.peek(stamp)
        if kind not in DROPPED:
            self._last = stamp
        return kind


class ControllerInput:
    """The controller node's input policy over integer-nanosecond stamps and arrival times.

    The silence timeout (:attr:`silence_timeout`) is ``max(input_timeout, timeout_periods *
    period)``: ``input_timeout`` [s] is its floor, and for a slow stream it is ``timeout_periods``
    of the stream's period (:attr:`period_ns`, learnt from the stamps by the node's
    :class:`~thrust_estimator.core.input_monitor.InputMonitor`; 0 while unknown: the floor alone),
    so that a burst of lost samples shorter than that never reads as silence.  A longer stamp step
    restarts, and no sample for this long (by arrival: the node clock when the sample is taken) is
    stale.  ``estimate_timeout`` [s]: the oldest thrust estimate (by stamp, against the shaft
    sample) that is used; ``max_thrust`` [N]: the largest |T_d| accepted (:meth:`setpoint`).
    ``now_ns`` is the arrival time of the start (the input is stale ``input_timeout`` after it
    with no sample).
    """

    __slots__ = (
        "_arrival",
        "_counters",
        "_deferred",
        "_estimate",
        "_setpoint",
        "_stamps",
        "_ticked",
        "estimate_timeout",
        "input_timeout",
        "kind",
        "max_thrust",
        "period_ns",
        "stale",
        "timeout_periods",
    )

    def __init__(
        self,
        input_timeout: float,
        estimate_timeout: float,
        now_ns: int,
        max_thrust: float = math.inf,
        timeout_periods: float = 0.0,
    ) -> None:
        self.input_timeout = input_timeout
        self.estimate_timeout = estimate_timeout
        self.max_thrust = max_thrust
        self.timeout_periods = timeout_periods
        self.period_ns = 0
        """The stream's period [ns] (0: unknown); the node sets it from its InputMonitor."""
        self._stamps = StampPolicy(input_timeout, 0.0, 1e-9)
        self._arrival = LastSeen(now_ns)
        self._estimate: tuple[int, float] | None = None
        self._setpoint = 0.0
        self._counters = dict.fromkeys(SETPOINT_COUNTER_KEYS, 0)
        self._ticked: int | None = None
        self._deferred = False
        self.stale = False
        self.kind = "first"
        """The :data:`STAMP_KINDS` kind of the last shaft sample's stamp (:meth:`state`)."""

    def configure(
        self,
        input_timeout: float,
        estimate_timeout: float,
        max_thrust: float | None = None,
        timeout_periods: float | None = None,
    ) -> None:
        """New timeouts [s] (and set-point bound [N], silence in periods); the state is kept."""
        self.input_timeout = input_timeout
        self.estimate_timeout = estimate_timeout
        if max_thrust is not None:
            self.max_thrust = max_thrust
        if timeout_periods is not None:
            self.timeout_periods = timeout_periods

    @property
    def silence_timeout(self) -> float:
        """``max(input_timeout, timeout_periods * period)`` [s]: the silence that is stale."""
        return max(self.input_timeout, self.timeout_periods * self.period_ns * 1e-9)

    @property
    def counters(self) -> dict[str, int]:
        """A copy of the set-point counters (keys :data:`SETPOINT_COUNTER_KEYS`), for diagnostics."""
        return dict(self._counters)

    @property
    def thrust_setpoint(self) -> float:
        """The last accepted thrust set-point T_d [N] (0 before the first)."""
        return self._setpoint

    def setpoint(self, value: float) -> bool:
        """A thrust set-point T_d [N] arrived: accept it (True) or refuse and count it (False).

        Refused: not finite (``setpoint_nonfinite``), |T_d| > ``max_thrust``
        (``setpoint_out_of_range``); the last accepted set-point stays in force.
        """
        try:
            t_d = float(value)
        except (TypeError, ValueError):
            t_d = math.nan
        if not math.isfinite(t_d):
            self._counters["setpoint_nonfinite"] += 1
            return False
        if abs(t_d) > self.max_thrust:
            self._counters["setpoint_out_of_range"] += 1
            return False
        self._counters["setpoint_accepted"] += 1
        self._setpoint = t_d
        return True

    @property
    def last_stamp(self) -> int | None:
        """Stamp [ns] of the last shaft sample the controller stepped on (None: restart next)."""
        last = self._stamps.last_stamp
        return None if last is None else int(last)

    def state(self, stamp_ns: int, arrival_ns: int, have_output: bool) -> tuple[str, float]:
        """A shaft sample arrived at ``arrival_ns``: ``(action, dt)`` for the controller.

        ``("repeat", nan)``: a duplicate stamp while there is a last command (send it again);
        ``("restart", RESTART_DT)``: the first sample (also the first after a stale input), a
        stamp going back (or a duplicate with no command to repeat): reset the controller and step
        it by :data:`RESTART_DT`; ``("resume", RESTART_DT)``: a step longer than
        :attr:`silence_timeout` with a last command and the input not found stale (samples were
        lost but the drive kept the last command): restart the controller's states from this
        sample bumplessly, from that command (``Controller.resume``); ``("step", dt)``: step by
        the stamp difference dt [s].
        """
        self._arrival.see(arrival_ns)
        self.stale = False
        stamps = self._stamps
        stamps.max_gap = self.silence_timeout
        if have_output and stamps.last_stamp is not None and stamp_ns == stamps.last_stamp:
            self.kind = "duplicate"
            return "repeat", math.nan
        kind = self.kind = stamps.admit(stamp_ns)
        if kind in DROPPED:  # a duplicate with no command to repeat: restart from it
            stamps.reset()
            stamps.admit(stamp_ns)
        elif kind == "step":
            return "step", stamps.dt
        elif kind == "gap" and have_output:
            return "resume", RESTART_DT
        return "restart", RESTART_DT

    def estimate(self, stamp_ns: int, thrust: float) -> None:
        """A thrust estimate with header stamp ``stamp_ns`` arrived (non-finite ones are ignored)."""
        if math.isfinite(thrust):
            self._estimate = (stamp_ns, float(thrust))

    def fresh_estimate(self, stamp_ns: int | None) -> float | None:
        """The thrust estimate [N] if at most ``estimate_timeout`` older than ``stamp_ns``, else None."""
        est = self._estimate
        if est is None or stamp_ns is None or (stamp_ns - est[0]) * 1e-9 > self.estimate_timeout:
            return None
        return est[1]

    def check_stale(self, now_ns: int) -> bool:
        """True when the input is stale at ``now_ns``; the first call that finds it so also restarts.

        :attr:`stale` turns True on that first call (the caller commands zero torque once).
        """
        if not self._arrival.older_than(now_ns, self.silence_timeout * 1e9):
            return False
        if not self.stale:
            self.stale = True
            self._stamps.reset()
        return True

    def tick(self, now_ns: int, period_ns: int) -> bool:
        """The check of a timer of period ``period_ns`` [ns] at ``now_ns``: :meth:`check_stale`,
        unless this tick comes more than two periods after the last one.

        A late tick means the node itself did not run (a starved process): the samples that
        arrived meanwhile may still wait in its queue, and an executor runs a ready timer before
        them, so the silence it would see is its own.  Such a tick decides nothing (False unless
        already stale) and the next one, after the queue was taken, judges the input; it judges
        even when late itself (one deferral in a row at most), so that a node late at every tick
        still finds a silent input stale.
        """
        last, self._ticked = self._ticked, now_ns
        late = last is not None and now_ns - last > 2 * period_ns
        if late and not self.stale and not self._deferred:
            self._deferred = True
            return False
        self._deferred = False
        return self.check_stale(now_ns)

    def arrived_since(self, arrival_ns: int | None, now_ns: int) -> bool:
        """True when ``arrival_ns`` is at most ``input_timeout`` before ``now_ns``."""
        return not LastSeen(arrival_ns).older_than(now_ns, self.input_timeout * 1e9)
