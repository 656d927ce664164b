"""The simulated plant: propeller + shaft + drive + vessel/inflow + losses (no I/O).

It stands in for the rig of 001 (an electrically driven fixed-pitch propeller, D = 0.25 m, on a
towing carriage, sampled at 200 Hz) and for the single-propeller vehicle of 000: the four-quadrant
propeller M6-M9, the shaft M11 with friction M12 (and its drift), the drive (torque or speed mode),
the vessel (towed or free-running M14), the inflow M5 with the corrected M15 (and, optionally, a
time-varying wake, a lag of the disc inflow and turbulence, docs/plant.md), and the losses of
:mod:`~thrust_estimator.core.losses` (docs/MODEL.md).  API::

    params = PlantParams.from_mapping(nested_ros_parameters)    # node 'plant_simulator'
    plant = Plant(params, scenario, seed=0)                      # scenario: ScenarioSpec
    sample = plant.step(dt, torque_command=None)                 # -> PlantSample at plant.t

Each ``step(dt)`` is split into ``ceil(dt / max_substep)`` equal substeps of the L-stable
Rosenbrock method (:mod:`~thrust_estimator.core.plant.integrator`), redone by implicit Euler where
omega crosses or nears zero; the right-hand side is :mod:`~thrust_estimator.core.plant.rhs`.  The
random inputs (load fluctuation, inflow turbulence) are drawn once per ``step`` and held.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.losses import OrnsteinUhlenbeck, spawn_streams
from thrust_estimator.core.plant.integrator import (
    REFINE,
    ZERO_ZONE,
    State,
    implicit_euler_step,
    rosenbrock_shaft_step,
    rosenbrock_step,
)
from thrust_estimator.core.plant.params import PlantParams, ScenarioSpec
from thrust_estimator.core.plant.rhs import LoadFluctuation, RhsOutput, build_rhs
from thrust_estimator.core.plant.sensors import Sensor
from thrust_estimator.core.vessel import axial_flow_steady

__all__ = ["Plant", "PlantSample"]


class PlantSample(NamedTuple):
    """One output sample of the plant at time ``t`` [s]; immutable (a NamedTuple: no ``__dict__``, slots).

    A NamedTuple rather than a frozen dataclass because it is built at every
    output step: a frozen dataclass's ``__init__`` (object.__setattr__ per
    field) costs ~9 us for these 18 fields, a NamedTuple ~1 us.  Read it by
    attribute (``sample.thrust``); ``sample._replace(...)`` and ``sample._asdict()`` work.

    Measurements (with noise when enabled): ``omega_meas`` [rad/s],
    ``motor_torque_meas`` Q_m [N m], ``surge_speed_meas`` U [m/s].
    Truth: ``omega``, ``motor_torque`` (what the drive delivers), ``surge_speed``,
    ``thrust`` T_p [N], ``torque`` Q_p [N m] (propeller, after losses),
    ``u_a`` [m/s] (the disc inflow that enters the propeller map: after the wake, the disc lag,
    the waves, the turbulence and M15; ``truth/inflow``),
    ``friction_torque`` Q_f [N m] (M12, with drift), ``submergence_ratio`` h/R [-],
    ``quadrant`` 1..4 (MODEL.md: 1 u_a >= 0, omega >= 0; 2 u_a >= 0, omega < 0;
    3 u_a < 0, omega < 0; 4 u_a < 0, omega >= 0), ``thrust_setpoint`` T_d [N]
    (nan when the scenario has none), ``torque_command`` [N m] (the demand
    before the drive's limit and lag; the PI output in speed mode),
    ``shaft_speed_reference`` [rad/s] (nan in torque mode), ``axial_flow_speed``
    u_p [m/s] (nan without axial-flow dynamics), ``ventilation_factor`` vent_T [-].
    """

    t: float
    omega_meas: float
    motor_torque_meas: float
    surge_speed_meas: float
    omega: float
    motor_torque: float
    surge_speed: float
    thrust: float
    torque: float
    u_a: float
    friction_torque: float
    submergence_ratio: float
    quadrant: int
    thrust_setpoint: float
    torque_command: float
    shaft_speed_reference: float
    axial_flow_speed: float
    ventilation_factor: float


class Plant:
    """The plant of a scenario; advance it with :meth:`step` (see the module docstring)."""

    def __init__(self, params: PlantParams, scenario: ScenarioSpec, seed: int = 0) -> None:
        if not isinstance(scenario, ScenarioSpec):
            raise InputError(f"scenario must be a ScenarioSpec, not {type(scenario).__name__}")
        params = params.with_overrides(scenario.plant_overrides)
        self.params = params
        self.scenario = scenario
        self.t = 0.0
        # time as anchor + k dt while dt repeats (no drift from summing dt 12 000 times)
        self._t_anchor = 0.0
        self._dt_run = math.nan
        self._k_run = 0
        drive = params.drive
        self.mode = drive.mode
        if self.mode == "speed" and scenario.shaft_speed is None:
            raise ParameterError(
                f"scenario {scenario.name}: shaft_speed",
                None,
                "is required in speed mode (drive.mode: speed)",
            )
        self.free_running = scenario.free_running or (
            params.vessel.mode == "free_running" and scenario.surge_speed is None
        )
        streams = spawn_streams(seed, 6)
        self._n_omega, self._n_torque, self._n_speed = streams[0], streams[1], streams[2]
        ul = params.losses.unsteady_load
        self._ou_t = OrnsteinUhlenbeck(ul.correlation_time, streams[3])
        self._ou_q = OrnsteinUhlenbeck(ul.correlation_time, streams[4])
        self._rho_tq = ul.thrust_torque_correlation
        self._fluct = ul.intensity if ul.enabled else 0.0
        self._load = LoadFluctuation()
        turb = params.inflow.turbulence
        self._turb_on = turb.enabled
        self._turb_std = turb.std
        self._ou_inflow = OrnsteinUhlenbeck(turb.correlation_time, streams[5]) if turb.enabled else None
        if self._ou_inflow is not None:
            self._load.turbulence = turb.std * self._ou_inflow.value
        self._disc_on = params.inflow.disc_lag > 0.0
        self._command = 0.0
        self._rhs = build_rhs(params, scenario, self.free_running, self._load)
        self._zero_zone = ZERO_ZONE * params.shaft.friction.epsilon
        self._max_substep = params.max_substep
        self._noise_on = params.noise.enabled
        sens = params.sensors
        self._sensors: tuple[Sensor, Sensor, Sensor] | None = None
        if not (sens.shaft_speed.clean and sens.motor_torque.clean and sens.vessel_speed.clean):
            seeds = np.random.SeedSequence([seed, 17]).generate_state(3)
            self._sensors = (
                Sensor(sens.shaft_speed, int(seeds[0])),
                Sensor(sens.motor_torque, int(seeds[1])),
                Sensor(sens.vessel_speed, int(seeds[2])),
            )
        self._setpoint = scenario.thrust_setpoint
        self._af_on = params.inflow.axial_flow.enabled
        self._vent_on = params.losses.ventilation.enabled
        self._still = 1e-2 * params.shaft.friction.epsilon
        self._y: State = self._initial_state()
        shaft_only = not (
            self.free_running
            or params.drive.torque_time_constant > 0.0
            or params.inflow.axial_flow.enabled
            or params.losses.ventilation.enabled
            or self._disc_on
        )
        self._method = rosenbrock_shaft_step if shaft_only else rosenbrock_step
        out = self._evaluate(self.t, list(self._y))
        self._last_eval: tuple[float | None, RhsOutput] | None = (None, out)
        self.sample = self._output(out, self.t)

    # ----------------------------------------------------------------- model
    def _initial_state(self) -> State:
        p = self.params
        sc = self.scenario
        if self.mode == "speed" and sc.shaft_speed is not None:
            w0 = sc.shaft_speed(0.0)
        else:
            w0 = sc.initial_shaft_speed
        u0 = sc.initial_surge_speed
        y = [w0, 0.0, 0.0, u0, 0.0, 1.0, 0.0]  # vent_T = 1: no ventilation loss
        # the disc inflow starts at its quasi-steady value; ventilation at its static value;
        # axial flow at its steady solution
        first = self._evaluate(0.0, y)
        if self._disc_on:
            y[6] = first.u_target
            first = self._evaluate(0.0, y)
        if p.losses.ventilation.enabled:
            y[5] = p.losses.ventilation.static_factor(first.submergence_ratio)
        if p.inflow.axial_flow.enabled:
            ua = first.u_map
            y[4] = ua
            for _ in range(3):  # converge u_p to the steady solution
                out = self._evaluate(0.0, y)
                y[4] = axial_flow_steady(p.inflow.axial_flow, ua, out.thrust, y[4])
        out = self._evaluate(0.0, y)
        # speed loop and torque lag start in equilibrium with the load at t = 0
        load = out.torque + out.friction_torque
        if self.mode == "speed":
            sl = p.drive.speed_loop
            if sl.ki > 0.0:
                y[1] = max(-p.drive.max_torque, min(p.drive.max_torque, load)) / sl.ki
        out = self._evaluate(0.0, y)
        y[2] = out.torque_command if p.drive.torque_time_constant > 0.0 else 0.0
        return (y[0], y[1], y[2], y[3], y[4], y[5], y[6])

    def _evaluate(self, t: float, y: list[float] | State) -> RhsOutput:
        return self._rhs(t, y[0], y[1], y[2], y[3], y[4], y[5], y[6], self._command_for_step)

    _command_for_step: float | None = None

    # ------------------------------------------------------------- stepping
    def step(self, dt: float, torque_command: float | None = None) -> PlantSample:
        """Advance by ``dt`` [s] (> 0) and return the sample at the new time.

        ``torque_command`` [N m]: torque mode only, held over ``dt``; when None
        the scenario's ``motor_torque`` profile is used (or 0 N m without one).
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise InputError(f"dt = {dt!r}: must be a finite number > 0")
        if torque_command is not None:
            if self.mode != "torque":
                raise InputError("torque_command given, but the drive is in speed mode (drive.mode: speed)")
            if not math.isfinite(torque_command):
                raise InputError(f"torque_command = {torque_command!r}: must be finite")
            self._command_for_step = float(torque_command)
        else:
            self._command_for_step = None
        if self._fluct > 0.0:
            a = self._ou_t.step(dt)
            b = self._ou_q.step(dt)
            rho = self._rho_tq
            self._load.thrust = a
            self._load.torque = rho * a + math.sqrt(max(0.0, 1.0 - rho * rho)) * b
        if self._ou_inflow is not None:
            self._load.turbulence = self._turb_std * self._ou_inflow.step(dt)
        ms = self._max_substep
        n = 1 if dt <= ms * (1.0 + 1e-9) else math.ceil(dt / ms - 1e-9)
        h = dt / n
        rhs = self._rhs
        cmd = self._command_for_step
        t0 = self.t
        y = self._y
        method = self._method
        eps_zone = self._zero_zone
        still = self._still
        # first-same-as-last: the last output evaluation is f(t0, y) unless the inputs changed
        cached = self._last_eval
        held = self._fluct == 0.0 and not self._turb_on  # the random inputs did not change
        f0 = cached[1] if (cached is not None and cached[0] == cmd and held) else None
        for i in range(n):
            t = t0 + i * h
            y_new = method(rhs, t, h, y, cmd, f0)
            w_old, w_new = y[0], y_new[0]
            if (w_old > 0.0) != (w_new > 0.0) or (
                (abs(w_new) < eps_zone or abs(w_old) < eps_zone) and abs(w_new - w_old) > still
            ):
                # omega crosses 0, or moves near it (sticking, break-away): the Coulomb term
                # switches within a few eps; refine this substep so that the kink costs an
                # error of h/REFINE, not h.  A shaft at rest (omega not moving) is not refined.
                hs = h / REFINE
                y_new = y
                for j in range(REFINE):
                    y_new = implicit_euler_step(rhs, t + j * hs, hs, y_new, cmd)
            y = y_new
            f0 = None
        if dt == self._dt_run:
            self._k_run += 1
        else:
            self._t_anchor, self._dt_run, self._k_run = t0, dt, 1
        self.t = t1 = self._t_anchor + self._k_run * dt
        self._y = y
        out = rhs(t1, y[0], y[1], y[2], y[3], y[4], y[5], y[6], cmd)
        self._last_eval = (cmd, out)
        self.sample = self._output(out, t1)
        return self.sample

    def _output(self, out: RhsOutput, t: float) -> PlantSample:
        y = self._y
        w = y[0]
        surge = out.surge_speed
        qm = out.motor_torque
        ua = out.u_map
        if self._noise_on:
            noise = self.params.noise
            w_meas = w + noise.omega_std * self._n_omega()
            qm_meas = qm + noise.motor_torque_std * self._n_torque()
            u_meas = surge + noise.surge_speed_std * self._n_speed()
        else:
            w_meas, qm_meas, u_meas = w, qm, surge
        if self._sensors is not None:  # a lost sample reads NaN (the estimator drops it, nonfinite)
            sw, sq, su = self._sensors
            a, b, c = sw.read(t, w_meas), sq.read(t, qm_meas), su.read(t, u_meas)
            w_meas = math.nan if a is None else a
            qm_meas = math.nan if b is None else b
            u_meas = math.nan if c is None else c
        ts = self._setpoint
        quadrant = (1 if ua >= 0.0 else 4) if w >= 0.0 else (2 if ua >= 0.0 else 3)  # MODEL.md quadrants
        return PlantSample(
            t,
            w_meas,
            qm_meas,
            u_meas,
            w,
            qm,
            surge,
            out.thrust,
            out.torque,
            ua,
            out.friction_torque,
            out.submergence_ratio,
            quadrant,
            ts(t) if ts is not None else math.nan,
            out.torque_command,
            out.shaft_speed_reference,
            y[4] if self._af_on else math.nan,
            y[5] if self._vent_on else 1.0,
        )
