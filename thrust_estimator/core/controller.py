"""Shaft-speed control with axial-flow compensation (000 eq. 74-75, 87-102) and thrust feedback.

Each :meth:`Controller.update` runs the phases of the control law: the reference n_d from the
thrust demand through the inverse of M16 with the axial-flow observer's inflow estimate (000 eq.
74-75, :func:`thrust_to_speed`), shaped by the speed and rate limits; the feed-forward
J_n dn_d/dt + Q(n, v_hat) + Q_f(omega) (M16, M12) and the feedback -(K_p + kappa n^2) n~ of 000
Theorem 2 (eq. 95-96; ``pi``: -K_p n~, eq. 102); the torque limit with the integral and its
anti-windup; the outer thrust loop of mode ``thrust_feedback``; and the mapping of the torque to
the drive command by the unified DC motor (000 App. A).  Gains are per rev/s (n = omega / 2 pi);
the parameters are :mod:`~thrust_estimator.core.controller_params`; the derivation (why K_p > 0
and kappa > 0) is in docs/MODEL.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from thrust_estimator.core.axial_flow import AxialFlowEstimate, AxialFlowObserver
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.input_policy import SpikeFilter

__all__ = [
    "ControlOutput",
    "Controller",
    "build_controller",
    "conventional_speed",
    "thrust_to_speed",
]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class _Reference:
    """The reference phase's result: n_d [rev/s], the unlimited n_d, and which limits were hit."""

    n_ref: float
    n_unlimited: float
    at_max: bool
    limited: bool


# ---------------------------------------------------------------------------
# Reference: 000 eq. 74-75
# ---------------------------------------------------------------------------


def _exact_speed(thrust: float, v: float, t_nn: float, t_nu: float) -> tuple[float, float]:
    """(n, dn/dT) on the branch sign(n) = sign(T) of T = t_nn |n| n - t_nu |n| v."""
    b = t_nu * v
    root = math.sqrt(b * b + 4.0 * t_nn * abs(thrust))
    if thrust == 0.0:
        return 0.0, (1.0 / root if root > 0.0 else math.inf)
    n = (b + math.copysign(root, thrust)) / (2.0 * t_nn)
    return n, 1.0 / root


def thrust_to_speed(thrust: float, v: float, t_nn: float, t_nu: float, band: float = 0.0) -> float:
    """n_d [rev/s] with T_nn |n_d| n_d - T_nu |n_d| v = ``thrust`` [N] (000 eq. 74-75, M16).

    ``v`` [m/s] is the inflow estimate (v = 0 gives the conventional mapping).
    Outside the band |T| < ``band`` [N] this is the exact root on the branch
    sign(n_d) = sign(T) (the one continuous with v = 0, every sign of T and v):

        n_d = (T_nu v + sign(T) sqrt((T_nu v)^2 + 4 T_nn |T|)) / (2 T_nn),
        dn_d/dT = 1 / sqrt((T_nu v)^2 + 4 T_nn |T|).

    At T = 0 the exact map jumps between the two zero-thrust speeds n = 0 and
    n = T_nu v / T_nn (the thrust of M16 is not monotonic in n when v != 0, so
    no continuous exact inverse exists), and for v = 0 its slope is infinite.
    Inside the band a cubic Hermite bridge joins the values and slopes at
    +-band (slopes clipped to 3x the secant, Fritsch-Carlson, so it is
    monotonic): n_d is C^1, increasing in T, with slope at most
    max(1.5 secant, endpoint slopes); the thrust error there is bounded by
    band + T_nu |v| |n_d|.  ``band`` = 0 gives the exact map with n_d(0) = 0.
    """
    if band <= 0.0 or abs(thrust) >= band:
        return _exact_speed(thrust, v, t_nn, t_nu)[0]
    y0, s0 = _exact_speed(-band, v, t_nn, t_nu)
    y1, s1 = _exact_speed(band, v, t_nn, t_nu)
    h = 2.0 * band
    delta = y1 - y0
    m0 = min(s0 * h, 3.0 * delta)
    m1 = min(s1 * h, 3.0 * delta)
    t = (thrust + band) / h
    t2 = t * t
    t3 = t2 * t
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * y0
        + (t3 - 2.0 * t2 + t) * m0
        + (-2.0 * t3 + 3.0 * t2) * y1
        + (t3 - t2) * m1
    )


def conventional_speed(thrust: float, t_nn: float, band: float = 0.0) -> float:
    """n_d = sign(T) sqrt(|T| / T_nn) [rev/s] (000, conventional), bridged in |T| < ``band`` [N]."""
    return thrust_to_speed(thrust, 0.0, t_nn, 1.0, band)


@dataclass(frozen=True, slots=True)
class ControlOutput:
    """One controller step.

    ``torque_command`` motor torque to command [N m] (after the limit);
    ``drive_command`` the same as the drive's input (N m, A or V by motor.mode);
    ``n_ref`` n_d [rev/s]; ``n_ref_dot`` filtered dn_d/dt [rev/s^2]; ``n`` measured
    [rev/s]; ``u_p_hat``, ``U_hat``, ``v_hat`` [m/s]; ``thrust_demand`` T_d (+ dT) [N]
    fed to the reference; ``thrust_correction`` dT [N]; ``thrust_model`` M16 thrust
    at the measured n [N]; ``saturated`` torque limit hit; ``anti_windup_active``
    integration held or pulled back; ``rate_limited`` n_d rate or speed limit hit.
    """

    torque_command: float
    drive_command: float
    n_ref: float
    n_ref_dot: float
    n: float
    u_p_hat: float
    U_hat: float
    v_hat: float
    thrust_demand: float
    thrust_correction: float
    thrust_model: float
    saturated: bool
    anti_windup_active: bool
    rate_limited: bool
    mode: str


class Controller:
    """Shaft-speed controller (module docstring); call :meth:`update` at a fixed or varying rate."""

    __slots__ = (
        "_bumpless",
        "_cfg",
        "_counters",
        "_integral",
        "_last_u",
        "_n_ref",
        "_n_ref_dot",
        "_observer",
        "_residual",
        "_since",
        "_spikes",
        "_started",
        "_thrust_corr",
    )

    def __init__(self, config: ControllerConfig) -> None:
        if not isinstance(config, ControllerConfig):
            raise ParameterError("config", config, "must be a ControllerConfig")
        self._cfg = config
        self._counters = {"spike_omega": 0}
        self._spikes = SpikeFilter()
        self._residual = config.input.residual_test()
        self._limits(config)
        self.reset()

    def _limits(self, cfg: ControllerConfig) -> None:
        inp = cfg.input
        inp.apply(self._spikes)
        self._residual.configure(inp.spike_sigmas, inp.spike_omega_floor, inp.spike_max_time)

    @property
    def counters(self) -> dict[str, int]:
        """A copy of the input counters: ``spike_omega`` (impossible speed readings, held)."""
        return dict(self._counters)

    @property
    def config(self) -> ControllerConfig:
        """The configuration in use."""
        return self._cfg

    @property
    def mode(self) -> str:
        """'nonlinear', 'pi' or 'thrust_feedback'."""
        return self._cfg.mode

    @property
    def integral(self) -> float:
        """int n~ dt [rev]."""
        return self._integral

    @property
    def thrust_correction(self) -> float:
        """dT [N] of the thrust-feedback loop."""
        return self._thrust_corr

    @property
    def observer(self) -> AxialFlowObserver:
        """The axial-flow observer."""
        return self._observer

    def reset(self) -> None:
        """Forget all state; the next :meth:`update` starts from its measurements."""
        self._observer = AxialFlowObserver(self._cfg.observer_params)
        self._integral = 0.0
        self._thrust_corr = 0.0
        self._n_ref = 0.0
        self._n_ref_dot = 0.0
        self._last_u = 0.0
        self._started = False
        self._bumpless = False
        self._spikes.reset()
        self._residual.reset()
        self._since = 0.0

    def resume(self) -> None:
        """Go on after lost samples (the drive held the last command): the state is kept and the
        plausibility tests forget the last reading, so the next :meth:`update` (stepped by a
        short ``dt``) continues from the last command instead of restarting the integral at zero."""
        self._spikes.reset()
        self._residual.reset()
        self._since = 0.0

    def reconfigure(self, config: ControllerConfig | Mapping[str, Any]) -> None:
        """Switch to ``config``, keeping the reference, observer states and (bumpless) the torque."""
        cfg = config if isinstance(config, ControllerConfig) else ControllerConfig.from_mapping(config)
        old = self._cfg
        obs = self._observer
        self._cfg = cfg
        self._limits(cfg)
        self._observer = AxialFlowObserver(cfg.observer_params, obs.u_hat, obs.u_p_hat)
        if cfg.mode != old.mode or self._gains(cfg) != self._gains(old):
            self._bumpless = self._started
        if cfg.mode != "thrust_feedback":
            self._thrust_corr = 0.0

    @staticmethod
    def _gains(cfg: ControllerConfig) -> tuple[float, float]:
        return (cfg.pi.kp, cfg.pi.ki) if cfg.mode == "pi" else (cfg.nonlinear.kp, cfg.nonlinear.ki)

    def update(
        self,
        dt: float,
        thrust_setpoint: float,
        omega: float,
        surge_speed: float,
        thrust_estimate: float | None = None,
    ) -> ControlOutput:
        """One step: ``dt`` [s] > 0, T_d [N], measured ``omega`` [rad/s] and ``surge_speed`` U [m/s].

        ``thrust_estimate`` T_hat_p [N] is used in mode thrust_feedback (None: hold dT).  A
        physically impossible ``omega`` (``input.*``, :class:`SpikeFilter`), or one the
        extrapolation of the last readings cannot explain
        (:class:`~thrust_estimator.core.plausibility.SpeedResidualTest`), is counted
        (``spike_omega``) and replaced by the last plausible one (0 before any), so a spike in
        the speed reading gives no torque spike.
        """
        thrust_estimate = _checked_inputs(dt, thrust_setpoint, omega, surge_speed, thrust_estimate)
        omega = self._plausible_speed(dt, omega)
        cfg = self._cfg
        n = omega / TWO_PI
        if not self._started:
            self._observer.reset(surge_speed)
            self._n_ref = n
            self._n_ref_dot = 0.0
            self._started = True
        est = self._observer.update(dt, surge_speed, n)
        demand = thrust_setpoint + (self._thrust_corr if cfg.mode == "thrust_feedback" else 0.0)
        ref = self._reference(dt, demand, est.v_hat)
        n_err = n - ref.n_ref
        u_rest, ki = self._control_law(n, ref.n_ref, n_err, est.v_hat)
        u, u_sat, u_lim = self._limited(u_rest, ki)
        saturated = u_sat != u
        aw = self._integrate(dt, n_err, ki, u, u_sat, u_lim)
        self._last_u = u_sat
        if cfg.mode == "thrust_feedback" and thrust_estimate is not None:
            aw = self._thrust_loop(dt, thrust_setpoint - thrust_estimate, saturated, ref) or aw
        return self._output(u_sat / cfg.shaft.gear_ratio, omega, n, ref, est, demand, saturated, aw)

    def _plausible_speed(self, dt: float, omega: float) -> float:
        spikes = self._spikes
        self._since += dt
        since = self._since if self._started else math.nan
        if spikes.plausible(omega, since) and self._residual.plausible(omega, self._since):
            spikes.accept(omega)
            self._since = 0.0
            return omega
        self._counters["spike_omega"] += 1
        last = spikes.last
        return last if math.isfinite(last) else 0.0

    # -- the phases of update -------------------------------------------------------------------
    def _reference(self, dt: float, demand: float, v_hat: float) -> _Reference:
        """n_d from the thrust demand (000 eq. 74-75), speed- and rate-limited; filtered dn_d/dt."""
        cfg = self._cfg
        prop = cfg.propeller
        ref = cfg.reference
        if cfg.mode == "pi":
            n_raw = conventional_speed(demand, prop.t_nn, ref.smoothing_band)
        else:
            n_raw = thrust_to_speed(demand, v_hat, prop.t_nn, prop.t_nu, ref.smoothing_band)
        n_unlimited = n_raw
        at_max = abs(n_raw) > ref.max_speed
        limited = at_max
        n_raw = max(-ref.max_speed, min(ref.max_speed, n_raw))
        step = n_raw - self._n_ref
        max_step = ref.rate_limit * dt
        if abs(step) > max_step:
            step = math.copysign(max_step, step)
            limited = True
        n_ref = self._n_ref + step
        raw_dot = step / dt
        tau = ref.derivative_time_constant
        self._n_ref_dot += (raw_dot - self._n_ref_dot) * (dt / (tau + dt))
        self._n_ref = n_ref
        return _Reference(n_ref, n_unlimited, at_max, limited)

    def _control_law(self, n: float, n_ref: float, n_err: float, v_hat: float) -> tuple[float, float]:
        """(u without the integral term [N m], K_i): feed-forward plus feedback (000 eq. 95, 102)."""
        cfg = self._cfg
        if cfg.mode == "pi":
            return -cfg.pi.kp * n_err, cfg.pi.ki
        g = cfg.nonlinear
        n_ff = n if g.feedforward_speed == "measured" else n_ref
        u = TWO_PI * cfg.shaft.inertia * self._n_ref_dot + cfg.propeller.torque(n_ff, v_hat)
        if g.friction_feedforward and cfg.shaft.friction is not None:
            u += cfg.shaft.friction.torque(TWO_PI * n_ff)
        u -= (g.kp + g.kappa * n * n) * n_err
        return u, g.ki

    def _limited(self, u_rest: float, ki: float) -> tuple[float, float, float]:
        """(u, u limited, the limit R_gb max_torque) with the integral term (bumpless after a switch)."""
        u_lim = self._cfg.shaft.gear_ratio * self._cfg.motor.max_torque
        if self._bumpless and ki > 0.0:
            self._integral = (u_rest - self._last_u) / ki
        self._bumpless = False
        if ki > 0.0 and math.isfinite(u_lim):
            self._integral = max(-u_lim / ki, min(u_lim / ki, self._integral))
        u = u_rest - ki * self._integral
        return u, max(-u_lim, min(u_lim, u)), u_lim

    def _integrate(self, dt: float, n_err: float, ki: float, u: float, u_sat: float, u_lim: float) -> bool:
        """Advance int n~ dt with the anti-windup; True when it held or pulled the integral back."""
        if not ki > 0.0:
            return False
        aw = False
        if self._cfg.anti_windup.method == "conditional":
            pushes_out = (u > u_lim and n_err < 0.0) or (u < -u_lim and n_err > 0.0)
            if pushes_out:
                aw = True
            else:
                self._integral += n_err * dt
        else:
            excess = u - u_sat
            self._integral += (n_err + self._cfg.anti_windup.tracking_gain * excess / ki) * dt
            aw = u_sat != u
        if math.isfinite(u_lim):
            bound = u_lim / ki
            if abs(self._integral) > bound:
                self._integral = math.copysign(bound, self._integral)
                aw = True
        return aw

    def _thrust_loop(self, dt: float, err_t: float, saturated: bool, ref: _Reference) -> bool:
        """Advance dT by k_T (T_d - T_hat_p) dt, limited; True when it was limited or held."""
        tf = self._cfg.thrust_feedback
        # frozen while the shaft cannot follow: torque limit, speed limit, or a reference
        # still ramping (further than freeze_speed_error from the unlimited one)
        frozen = saturated or ref.at_max or abs(ref.n_unlimited - ref.n_ref) > tf.freeze_speed_error
        new = self._thrust_corr + tf.ki * err_t * dt
        aw = False
        if abs(new) > tf.max_correction:
            new = math.copysign(tf.max_correction, new)
            aw = True
        if frozen and abs(new) > abs(self._thrust_corr):
            return True
        self._thrust_corr = new
        return aw

    def _output(
        self,
        motor_torque: float,
        omega: float,
        n: float,
        ref: _Reference,
        est: AxialFlowEstimate,
        demand: float,
        saturated: bool,
        aw: bool,
    ) -> ControlOutput:
        cfg = self._cfg
        return ControlOutput(
            torque_command=motor_torque,
            drive_command=cfg.motor.command_for(motor_torque, omega),
            n_ref=ref.n_ref,
            n_ref_dot=self._n_ref_dot,
            n=n,
            u_p_hat=est.u_p_hat,
            U_hat=est.u_hat,
            v_hat=est.v_hat,
            thrust_demand=demand,
            thrust_correction=self._thrust_corr,
            thrust_model=est.thrust_hat,
            saturated=saturated,
            anti_windup_active=aw,
            rate_limited=ref.limited,
            mode=cfg.mode,
        )


def _checked_inputs(
    dt: float, thrust_setpoint: float, omega: float, surge_speed: float, thrust_estimate: float | None
) -> float | None:
    """Refuse a non-finite or non-positive ``dt`` and non-finite inputs; a non-finite estimate is None."""
    if not (math.isfinite(dt) and dt > 0.0):
        raise InputError(f"dt = {dt!r}: must be finite and > 0")
    for name, value in (
        ("thrust_setpoint", thrust_setpoint),
        ("omega", omega),
        ("surge_speed", surge_speed),
    ):
        if not math.isfinite(value):
            raise InputError(f"{name} = {value!r}: must be finite")
    if thrust_estimate is not None and not math.isfinite(thrust_estimate):
        return None
    return thrust_estimate


def build_controller(config: Mapping[str, Any] | ControllerConfig) -> Controller:
    """A :class:`Controller` from a :class:`ControllerConfig` or the nested ros__parameters mapping."""
    cfg = config if isinstance(config, ControllerConfig) else ControllerConfig.from_mapping(config)
    return Controller(cfg)
