"""Batch runner: the plant [+ estimator] [+ controller], as fast as the CPU allows, streamed to a bag.

:func:`run_simulation` steps :class:`thrust_estimator.core.plant.Plant` at a
fixed output rate and writes every output sample to a :class:`BagWriter`
(when given), topic names as the nodes publish them in the root namespace:

=========================  ==================================  =========================================
topic                      type                                content
=========================  ==================================  =========================================
``/shaft/state``           sensor_msgs/JointState              measured omega [rad/s], Q_m [N m]
``/vessel/velocity``       geometry_msgs/TwistStamped          measured surge speed U [m/s]
``/truth/thrust``          geometry_msgs/WrenchStamped         true T_p [N] (force.x), Q_p [N m] (torque.x)
``/truth/inflow``          geometry_msgs/TwistStamped          true advance speed u_a [m/s]
``/thrust/setpoint``       std_msgs/Float64                    T_d [N], when the scenario has one
``/thrust/estimate``       geometry_msgs/WrenchStamped         T^_p, Q^_p, when an estimator runs
``/motor/torque_command``  std_msgs/Float64                    Q_md [N m], when a controller runs
``/diagnostics``           diagnostic_msgs/DiagnosticArray     1 Hz (every whole simulated second)
``/clock``                 rosgraph_msgs/Clock                 every sample, with ``clock=True``
=========================  ==================================  =========================================

Time.  Sample ``k = 1 .. N`` (``N = round(duration * rate_hz)``) is the plant
state after ``k`` steps of ``dt = 1 / rate_hz``; it is stamped
``round(k * 1e9 / rate_hz)`` ns, i.e. simulated time since the scenario start
on the epoch 0 (1970-01-01T00:00:00), so the first sample is at ``dt`` and
none at 0.  Every message of sample ``k`` (measurement, truth, estimate,
command) carries that stamp, as header stamp and as bag log time.

Closed loop.  With a ``controller``, the command computed from sample ``k``
is applied to the plant as a zero-order hold over the next step
``(t_k, t_k+1]``; the command over the first step is
computed from the plant's initial state (``plant.sample`` at t = 0; 0 N m
for a plant without one), which is not written to the bag.  The controller
is fed the *measured* omega and U, the scenario's thrust set-point and, when
an estimator runs, its thrust estimate of the same sample.

Memory does not grow with the run's length: nothing per sample is kept
(the summary holds running minima, maxima and counters).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Final, Protocol

from thrust_estimator.bag import (
    FLOAT64,
    JOINT_STATE,
    TWIST_STAMPED,
    WRENCH_STAMPED,
    BagWriter,
    DiagnosticEntry,
)
from thrust_estimator.config import PLANT_NODE
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.validation import in_range, positive

__all__ = [
    "MAX_RATE_HZ",
    "MIN_RATE_HZ",
    "ControllerLike",
    "EstimatorLike",
    "PlantLike",
    "SimulationStep",
    "SimulationSummary",
    "run_simulation",
    "stamp_ns",
]

MIN_RATE_HZ: Final = 50.0
MAX_RATE_HZ: Final = 1000.0
_NS: Final = 1_000_000_000
DIAGNOSTIC_NAME: Final = "plant_simulator: plant"

# Topic names (absolute, as the nodes publish them in the root namespace).
T_SHAFT: Final = "/shaft/state"
T_VELOCITY: Final = "/vessel/velocity"
T_TRUTH_THRUST: Final = "/truth/thrust"
T_TRUTH_INFLOW: Final = "/truth/inflow"
T_SETPOINT: Final = "/thrust/setpoint"
T_ESTIMATE: Final = "/thrust/estimate"
T_COMMAND: Final = "/motor/torque_command"
# The messages of every sample, in the order BagWriter.group packs them.
_SAMPLE_TOPICS: Final = (
    (T_SHAFT, JOINT_STATE),
    (T_VELOCITY, TWIST_STAMPED),
    (T_TRUTH_THRUST, WRENCH_STAMPED),
    (T_TRUTH_INFLOW, TWIST_STAMPED),
)


class PlantLike(Protocol):
    """What the runner needs of :class:`thrust_estimator.core.plant.Plant`."""

    @property
    def t(self) -> float: ...

    def step(self, dt: float, torque_command: float | None = None) -> Any: ...


class EstimatorLike(Protocol):
    """``update(stamp_s, omega, motor_torque) -> estimate | None`` (``.thrust`` [N], ``.torque`` [N m])."""

    def update(self, stamp_s: float, omega: float, motor_torque: float) -> Any: ...


class ControllerLike(Protocol):
    """``update(dt, thrust_setpoint, omega, surge_speed, thrust_estimate=None) -> out``.

    ``out.torque_command`` [N m] is held over the next step.
    """

    def update(
        self,
        dt: float,
        thrust_setpoint: float,
        omega: float,
        surge_speed: float,
        thrust_estimate: float | None = None,
    ) -> Any: ...


@dataclass(slots=True)
class SimulationStep:
    """One output step, as handed to ``on_sample``.

    ``sample`` is the plant's PlantSample; ``estimate`` the estimator's answer
    (or None); ``control`` the controller's output (or None); ``torque_command``
    [N m] the command that will be held over the next step (None in open loop).
    """

    index: int
    stamp_ns: int
    sample: Any
    estimate: Any = None
    control: Any = None
    torque_command: float | None = None


@dataclass(frozen=True, slots=True)
class SimulationSummary:
    """What a run did (no per-sample data).

    ``quadrants`` maps quadrant 1..4 (MODEL.md, after M10) to the fraction of
    samples spent in it (visited quadrants only).  Ranges are over the true
    omega [rad/s] and true thrust T_p [N].  ``estimates`` counts accepted
    estimator answers and ``thrust_error_rms`` [N] is the RMS of
    T^_p - T_p over them (nan without an estimator).  ``wall_time`` [s] is
    informative only.
    """

    scenario: str
    samples: int
    rate_hz: float
    duration: float
    omega_min: float
    omega_max: float
    thrust_min: float
    thrust_max: float
    quadrants: Mapping[int, float]
    min_submergence: float
    estimates: int = 0
    thrust_error_rms: float = math.nan
    controller: bool = False
    messages: Mapping[str, int] = field(default_factory=dict)
    wall_time: float = 0.0

    @property
    def quadrants_visited(self) -> tuple[int, ...]:
        """The quadrants with at least one sample, ascending."""
        return tuple(sorted(q for q, f in self.quadrants.items() if f > 0.0))

    def table(self) -> str:
        """A small fixed-width text table of the summary."""
        rows: list[tuple[str, str]] = [
            ("scenario", self.scenario),
            ("samples", f"{self.samples} at {self.rate_hz:g} Hz ({self.duration:g} s simulated)"),
            ("omega range [rad/s]", f"{self.omega_min:.4g} .. {self.omega_max:.4g}"),
            ("thrust range [N]", f"{self.thrust_min:.4g} .. {self.thrust_max:.4g}"),
            (
                "quadrants visited",
                ", ".join(f"{q} ({_percent(self.quadrants[q])})" for q in self.quadrants_visited) or "-",
            ),
            ("min submergence h/R", f"{self.min_submergence:.3g}"),
        ]
        if self.estimates:
            rows.append(("estimates", f"{self.estimates} (thrust RMS error {self.thrust_error_rms:.4g} N)"))
        if self.controller:
            rows.append(("controller", "closed loop"))
        if self.messages:
            rows.append(("bag messages", ", ".join(f"{t} {n}" for t, n in sorted(self.messages.items()))))
        if self.wall_time > 0.0:
            rows.append(
                ("wall time [s]", f"{self.wall_time:.3f} ({self.duration / self.wall_time:.0f}x real time)")
            )
        width = max(len(k) for k, _ in rows)
        return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)


def _percent(fraction: float) -> str:
    return "< 0.1 %" if fraction < 0.0005 else f"{100.0 * fraction:.1f} %"


def stamp_ns(index: int, rate_hz: float) -> int:
    """Stamp [ns] of output sample ``index`` (1-based) at ``rate_hz``: ``round(index * 1e9 / rate_hz)``."""
    return round(index * _NS / rate_hz)


def _default_plant(params: Any, scenario: Any, seed: int) -> PlantLike:
    from thrust_estimator.core.plant import Plant  # the plant issue's module, imported on use

    plant: PlantLike = Plant(params, scenario, seed=seed)
    return plant


def _diagnostics(
    scenario: str, k: int, stamp: int, s: Any, rate_hz: float, extra: Mapping[str, str]
) -> DiagnosticEntry:
    finite = all(math.isfinite(v) for v in (s.omega, s.thrust, s.torque, s.motor_torque))
    values = {
        "scenario": scenario,
        "sim_time_s": f"{stamp / _NS:.3f}",
        "samples": str(k),
        "rate_hz": f"{rate_hz:g}",
        "omega_rad_s": f"{s.omega:.6g}",
        "motor_torque_nm": f"{s.motor_torque:.6g}",
        "thrust_n": f"{s.thrust:.6g}",
        "torque_nm": f"{s.torque:.6g}",
        "advance_speed_m_s": f"{s.u_a:.6g}",
        "quadrant": str(s.quadrant),
        "submergence_ratio": f"{s.submergence_ratio:.4g}",
        **extra,
    }
    if not finite:
        return DiagnosticEntry(DIAGNOSTIC_NAME, "plant state is not finite", 2, PLANT_NODE, values)
    return DiagnosticEntry(DIAGNOSTIC_NAME, "running", 0, PLANT_NODE, values)


def _control(
    controller: ControllerLike, dt: float, s: Any, thrust_estimate: float | None, name: str, ts: int
) -> tuple[Any, float]:
    """One controller update from sample ``s``: (its output, the finite torque command [N m])."""
    setpoint = s.thrust_setpoint
    if setpoint != setpoint:
        raise InputError(f"scenario {name!r} has no thrust set-point; a controller needs one")
    control = controller.update(dt, setpoint, s.omega_meas, s.surge_speed_meas, thrust_estimate)
    command = float(control.torque_command)
    if not math.isfinite(command):
        raise InputError(f"controller torque_command = {command!r} at t = {ts / _NS:g} s: must be finite")
    return control, command


def _estimate(estimator: EstimatorLike, ts: int, s: Any, tally: _Tally, channels: _Channels | None) -> Any:
    """The estimator's answer to sample ``s`` (or None), counted and written to the bag.

    An estimator with ``update_velocity`` is given the sample's logged surge speed first (as the node
    and replay give it ``vessel/velocity``): the C_T baseline and the speed aid (``speed_aid.*``) use it.
    """
    feed_speed = getattr(estimator, "update_velocity", None)
    if feed_speed is not None:
        feed_speed(ts / _NS, s.surge_speed_meas)
    estimate = estimator.update(ts / _NS, s.omega_meas, s.motor_torque_meas)
    if estimate is not None:
        tally.n_est += 1
        tally.err_sq += (estimate.thrust - s.thrust) ** 2
        if channels is not None:
            channels.writer.write_wrench(T_ESTIMATE, ts, estimate.thrust, estimate.torque)
    return estimate


def _steps(rate_hz: float, duration: float, seed: int) -> tuple[float, int]:
    """The checked rate [Hz] and the number of output steps of a run (ParameterError if out of range)."""
    rate = in_range("rate_hz", rate_hz, MIN_RATE_HZ, MAX_RATE_HZ)
    dur = positive("duration", duration)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError("seed", seed, "must be an integer >= 0")
    n_steps = round(dur * rate)
    if n_steps < 1:
        raise ParameterError("duration", dur, f"must be at least one step (1/{rate:g} s)")
    if n_steps > 100_000_000:
        raise ParameterError("duration", dur, "must be at most 1e8 steps")
    return rate, n_steps


class _Channels:
    """The bag side of a run: the messages of each sample, the estimate, the command, 1 Hz diagnostics.

    The :meth:`BagWriter.group` packers are made on first use (a scenario
    with a set-point writes it with every sample).
    """

    __slots__ = ("_plain", "_with_setpoint", "clock", "next_diag_s", "writer")

    def __init__(self, writer: BagWriter, clock: bool) -> None:
        self.writer = writer
        self.clock = clock
        self.next_diag_s = 1  # diagnostics at every whole simulated second
        self._plain: Callable[..., None] | None = None
        self._with_setpoint: Callable[..., None] | None = None

    def sample(self, ts: int, s: Any) -> None:
        """Measurements, truth and (when the scenario has one) the set-point of sample ``s``; /clock."""
        setpoint = s.thrust_setpoint
        if setpoint == setpoint:  # not nan: the scenario has a set-point
            if self._with_setpoint is None:
                self._with_setpoint = self.writer.group([*_SAMPLE_TOPICS, (T_SETPOINT, FLOAT64)])
            self._with_setpoint(
                ts, s.omega_meas, s.motor_torque_meas, s.surge_speed_meas, s.thrust, s.torque, s.u_a, setpoint
            )
        else:
            if self._plain is None:
                self._plain = self.writer.group(_SAMPLE_TOPICS)
            self._plain(ts, s.omega_meas, s.motor_torque_meas, s.surge_speed_meas, s.thrust, s.torque, s.u_a)
        if self.clock:
            self.writer.write_clock(ts)

    def diagnostics(self, name: str, k: int, ts: int, s: Any, rate: float, estimates: int | None) -> None:
        """The 1 Hz diagnostics, at the first sample of each whole simulated second."""
        if ts >= self.next_diag_s * _NS:
            self.next_diag_s = ts // _NS + 1
            extra = {"estimates": str(estimates)} if estimates is not None else {}
            self.writer.write_diagnostics(ts, [_diagnostics(name, k, ts, s, rate, extra)])


class _Tally:
    """The running figures of :class:`SimulationSummary`: ranges, quadrant counts, estimate errors."""

    __slots__ = (
        "err_sq",
        "n_est",
        "omega_max",
        "omega_min",
        "quadrants",
        "sub_min",
        "thrust_max",
        "thrust_min",
    )

    def __init__(self) -> None:
        self.omega_min = self.thrust_min = self.sub_min = math.inf
        self.omega_max = self.thrust_max = -math.inf
        self.quadrants = [0, 0, 0, 0, 0]
        self.n_est = 0
        self.err_sq = 0.0

    def add(self, s: Any) -> None:
        """Count the true omega, thrust, submergence and quadrant of sample ``s``."""
        omega = s.omega
        thrust = s.thrust
        if omega < self.omega_min:
            self.omega_min = omega
        if omega > self.omega_max:
            self.omega_max = omega
        if thrust < self.thrust_min:
            self.thrust_min = thrust
        if thrust > self.thrust_max:
            self.thrust_max = thrust
        if s.submergence_ratio < self.sub_min:
            self.sub_min = s.submergence_ratio
        self.quadrants[s.quadrant] += 1

    def summary(
        self, name: str, n_steps: int, rate: float, controller: bool, messages: Mapping[str, int], wall: float
    ) -> SimulationSummary:
        total = float(n_steps)
        return SimulationSummary(
            scenario=name,
            samples=n_steps,
            rate_hz=rate,
            duration=n_steps / rate,
            omega_min=self.omega_min,
            omega_max=self.omega_max,
            thrust_min=self.thrust_min,
            thrust_max=self.thrust_max,
            quadrants={q: self.quadrants[q] / total for q in range(1, 5) if self.quadrants[q]},
            min_submergence=self.sub_min,
            estimates=self.n_est,
            thrust_error_rms=math.sqrt(self.err_sq / self.n_est) if self.n_est else math.nan,
            controller=controller,
            messages=messages,
            wall_time=wall,
        )


def run_simulation(
    params: Any,
    scenario: Any,
    *,
    rate_hz: float = 200.0,
    duration: float | None = None,
    seed: int = 0,
    writer: BagWriter | None = None,
    controller: ControllerLike | None = None,
    estimator: EstimatorLike | None = None,
    on_sample: Callable[[SimulationStep], None] | None = None,
    clock: bool = False,
    plant_factory: Callable[[Any, Any, int], PlantLike] | None = None,
) -> SimulationSummary:
    """Run ``scenario`` on a plant of ``params`` and stream every output sample to ``writer``.

    Parameters
    ----------
    params, scenario:
        A ``PlantParams`` and a ``ScenarioSpec`` (``thrust_estimator.config.scenario``).
    rate_hz:
        Output (and plant step) rate [Hz], 50 .. 1000.
    duration:
        Simulated time [s]; default ``scenario.duration``.
    seed:
        Seed of the plant's measurement noise and disturbances (int >= 0).
    writer:
        An open :class:`BagWriter` (``with BagWriter(...) as bag``), or None.
    controller, estimator:
        Optional closed-loop pieces (see the module docstring).
    on_sample:
        Called with a :class:`SimulationStep` after each output step.
    clock:
        Also write ``/clock`` (rosgraph_msgs/Clock) at every sample.
    plant_factory:
        ``(params, scenario, seed) -> plant``; default ``core.plant.Plant``
        (tests pass a fake plant).

    Raises
    ------
    ParameterError
        ``rate_hz``, ``duration`` or ``seed`` out of range.
    InputError
        A controller without a thrust set-point in the scenario, or a
        controller command that is not finite.
    """
    rate, n_steps = _steps(rate_hz, scenario.duration if duration is None else duration, seed)
    name = str(getattr(scenario, "name", "scenario"))
    plant = (plant_factory or _default_plant)(params, scenario, seed)
    dt = 1.0 / rate
    wall0 = time.perf_counter()
    tally = _Tally()
    channels = _Channels(writer, clock) if writer is not None else None
    command: float | None = None
    if controller is not None:  # the command over the first step, from the initial state
        s0 = getattr(plant, "sample", None)
        command = 0.0 if s0 is None else _control(controller, dt, s0, None, name, 0)[1]

    for k in range(1, n_steps + 1):
        s = plant.step(dt, command)
        ts = round(k * _NS / rate)
        tally.add(s)
        if channels is not None:
            channels.sample(ts, s)
        estimate = control = None
        if estimator is not None:
            estimate = _estimate(estimator, ts, s, tally, channels)
        if controller is not None:
            control, command = _control(
                controller, dt, s, estimate.thrust if estimate is not None else None, name, ts
            )
            if channels is not None:
                channels.writer.write_float64(T_COMMAND, ts, command)
        if channels is not None:
            channels.diagnostics(name, k, ts, s, rate, tally.n_est if estimator is not None else None)
        if on_sample is not None:
            on_sample(SimulationStep(k, ts, s, estimate, control, command))

    messages = writer.message_counts if writer is not None else {}
    return tally.summary(name, n_steps, rate, controller is not None, messages, time.perf_counter() - wall0)
