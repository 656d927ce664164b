"""Node ``shaft_speed_controller`` (executable ``controller``): shaft-speed control, axial-flow compensation.

Subscribes (BEST_EFFORT, depth ``input_depth``, default 20): ``thrust/setpoint`` (std_msgs/Float64,
T_d [N]; 0 until the first one), ``shaft/state`` (sensor_msgs/JointState, velocity = omega [rad/s]
of ``joint_name``, index 0 when ``name`` is empty), ``vessel/velocity`` (geometry_msgs/TwistStamped,
linear.x = U [m/s]) and ``thrust/estimate`` (geometry_msgs/WrenchStamped, force.x = T_hat_p [N]; used
in mode thrust_feedback when its stamp is at most ``estimate_timeout`` older than the shaft sample).

Publishes (RELIABLE, depth 10): ``motor/torque_command`` (std_msgs/Float64, Q_md [N m]) once per
``shaft/state`` sample, the controller stepped by the difference of the header stamps (the first
sample, a stamp going back or the first sample after a stale input restarts the controller from
that sample's measurements; a stamp gap longer than the silence timeout while the input was not
found stale, samples lost while the drive held the last command, goes on from that command);
``motor/drive_command`` (Float64, extension: I_d [A] or V_a [V]) when
``motor.mode`` is current or voltage; ``/diagnostics`` every ``diagnostics_period`` (mode, n_d,
u_p_hat, saturation, anti-windup, stale inputs, observer damping margin, enabled, resets).

Services: ``~/reset`` (std_srvs/Trigger) restarts the controller from the next sample (as after a
stamp gap); ``~/enable`` (std_srvs/SetBool): false commands zero torque at once and for every
sample until true (the diagnostics say "disabled", WARN), true restarts from the next sample.

A timer checks every ``input_timeout / 4``: with no shaft/state for the silence timeout
``max(input_timeout, input_timeout_periods * period)`` (the period learnt from the stamps; node clock,
``/clock`` under ``use_sim_time``: a paused clock never times out; also right after start; a tick
more than two periods late, the node itself starved, defers the verdict once to the next tick,
after the samples queued meanwhile) the node publishes one zero torque command, says so in the
diagnostics (ERROR) and in a warning throttled to one per 5 s, and restarts from the next
sample. Every key of config/controller.yaml is a parameter (dynamic typing: a YAML ``7`` is
accepted for a double); a change is validated as a whole by ``ControllerConfig.from_mapping``
and a refused change keeps the running configuration; an accepted one reconfigures the
controller bumplessly. A node clock that goes back (a simulation restarted) restarts the
controller and its input timing from that moment (``clock_jumps_back`` in the diagnostics). A
JointState that holds other joints only (another driver's, on a shared ``/joint_states``) is
ignored and counted (``other_joints``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

from thrust_estimator.config import CONTROLLER_NODE
from thrust_estimator.config.parameters import JointSettings, gain_condition_text, node_parameters
from thrust_estimator.core.controller import ControlOutput, build_controller
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.health import OutputHealth, template_literal
from thrust_estimator.core.input_monitor import InputMonitor, InputReport
from thrust_estimator.core.input_policy import ControllerInput
from thrust_estimator.core.pipeline import (
    CONTROLLER_DROP_KEYS,
    CONTROLLER_REINIT_KEYS,
    ControllerPipeline,
    rejection_text,
)
from thrust_estimator.core.surge import SurgeSpeed
from thrust_estimator.core.timestamps import seconds
from thrust_estimator.nodes.binder import ParameterBinder
from thrust_estimator.nodes.clock import NodeClock
from thrust_estimator.nodes.diagnostics import diagnostic_level, make_diagnostic_array
from thrust_estimator.nodes.endpoints import publisher_names
from thrust_estimator.nodes.messages import joint_velocity
from thrust_estimator.nodes.qos import QOS_PUBLISHER, subscriber_qos
from thrust_estimator.nodes.run import run_node
from thrust_estimator.nodes.stamps import stamp_to_ns

__all__ = ["NODE_NAME", "ControllerNode", "main"]

NODE_NAME = CONTROLLER_NODE
WARN_PERIOD_S = 5.0
DIAGNOSED_OUTPUTS = ("n_ref", "n", "u_p_hat", "U_hat", "thrust_demand", "thrust_correction", "torque_command",
                     "saturated", "anti_windup_active", "rate_limited")  # fmt: skip
"""Fields of the last ControlOutput reported in the diagnostics, in this order."""


def _controller_input(cfg: ControllerConfig, now_ns: int) -> ControllerInput:
    """The input rules of ``cfg``, the start (an arrival) at ``now_ns``."""
    return ControllerInput(
        cfg.input_timeout,
        cfg.estimate_timeout,
        now_ns,
        max_thrust=cfg.input.max_thrust,
        timeout_periods=cfg.input_timeout_periods,
    )


class ControllerNode(Node):
    """The ``shaft_speed_controller`` node; ``node_kwargs`` go to ``rclpy.node.Node``."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **{**ParameterBinder.NODE_OPTIONS, **node_kwargs})
        self._binder: ParameterBinder[ControllerConfig] = ParameterBinder(
            self, node_parameters(NODE_NAME), ControllerConfig.from_mapping, on_change=self._on_params
        )
        settings = JointSettings(**self._binder.fixed)
        self._joint = settings.joint_name
        qos_in = subscriber_qos(settings.input_depth)
        self._controller = build_controller(self._binder.value)
        self._setpoint = 0.0
        cfg = self._binder.value
        # the start counts as an arrival: stale after input_timeout
        self._node_clock = NodeClock(self, self._on_clock_back)
        # the shaft samples' path in the core: refusals, stamp rules, silence (one counter taxonomy)
        self._pipeline = ControllerPipeline(_controller_input(cfg, self._now()))
        self._last_out: ControlOutput | None = None
        self._samples = 0
        self._malformed = 0
        self._other_joints = 0
        self._internal_errors = 0  # samples whose computation raised (the node keeps running)
        self._internal_errors_seen = 0
        self._last_internal_error = ""
        self._stale_warnings = 0
        self._last_warn: int | None = None
        self._health = OutputHealth("motor/torque_command")
        self._input_monitor = InputMonitor("shaft/state")  # rate, losses, two sources: from the stamps
        self._input_report = InputReport(0, "", {})
        self._pub_cmd = self.create_publisher(Float64, "motor/torque_command", QOS_PUBLISHER)
        self._pub_drive = self.create_publisher(Float64, "motor/drive_command", QOS_PUBLISHER)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", QOS_PUBLISHER)
        self.create_subscription(Float64, "thrust/setpoint", self._on_setpoint, qos_in)
        self._sub_state = self.create_subscription(JointState, "shaft/state", self._on_state, qos_in)
        self.create_subscription(TwistStamped, "vessel/velocity", self._on_velocity, qos_in)
        self.create_subscription(WrenchStamped, "thrust/estimate", self._on_estimate, qos_in)
        self._timers: list[Any] = []
        self._make_timers()
        self._enabled = True
        self._resets = 0
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/enable", self._on_enable)

    @property
    def params(self) -> ControllerConfig:
        """The running (validated) configuration."""
        return self._binder.value

    @property
    def _input(self) -> ControllerInput:
        """The input rules of the shaft-sample path (replaced when the node clock goes back)."""
        return self._pipeline.input

    @property
    def _surge(self) -> SurgeSpeed:
        """The last surge speed U [m/s] at its arrival [ns] (the shaft-sample path's)."""
        return self._pipeline.surge

    @property
    def stale(self) -> bool:
        """True while no shaft/state came within ``input_timeout`` (zero torque commanded)."""
        return self._input.stale

    def _make_timers(self) -> None:
        for timer in self._timers:
            self.destroy_timer(timer)
        cfg = self.params
        self._timers = [
            self.create_timer(cfg.input_timeout / 4.0, self._check_stale),
            self.create_timer(cfg.diagnostics_period, self._publish_diagnostics),
        ]

    def _on_params(self, cfg: ControllerConfig) -> None:
        old = self._controller.config
        self._controller.reconfigure(cfg)
        self._input.configure(
            cfg.input_timeout, cfg.estimate_timeout, cfg.input.max_thrust, cfg.input_timeout_periods
        )
        if (old.input_timeout, old.diagnostics_period) != (cfg.input_timeout, cfg.diagnostics_period):
            self._make_timers()
        self.get_logger().info(f"configuration changed: mode {cfg.mode}")

    def _now(self) -> int:
        """The node clock [ns]; a clock gone back (sim time restarted) restarts the inputs first."""
        return self._node_clock.now_ns()

    def _on_clock_back(self, now: int) -> None:
        """The node clock jumped back: forget arrivals, the estimate and the warning time; restart."""
        cfg = self.params
        self._pipeline.input = _controller_input(cfg, now)
        self._input.period_ns = self._input_monitor.period_ns
        self._controller.reset()
        self._last_out = None
        self._surge.forget_time()
        self._last_warn = None
        self.get_logger().info("node clock jumped back: controller restarted")

    # -- services ------------------------------------------------------------------------------
    @property
    def enabled(self) -> bool:
        """False after ``~/enable`` false: every shaft/state sample gives a zero torque command."""
        return self._enabled

    def _restart(self) -> None:
        """Forget the controller's state; the next sample starts it from its measurements."""
        self._controller.reset()
        self._last_out = None

    def _on_reset(self, _request: Any, response: Any) -> Any:
        """``~/reset`` (std_srvs/Trigger): restart the controller from the next sample."""
        self._restart()
        self._resets += 1
        response.success = True
        response.message = "controller reset: it restarts from the next shaft/state sample"
        self.get_logger().info(response.message)
        return response

    def _on_enable(self, request: Any, response: Any) -> Any:
        """``~/enable`` (std_srvs/SetBool): false commands zero torque until true; true restarts."""
        enable = bool(request.data)
        if enable != self._enabled:
            self._restart()
            if not enable:
                self._publish_zero()
        self._enabled = enable
        response.success = True
        response.message = (
            "controller enabled: it restarts from the next shaft/state sample"
            if enable
            else "controller disabled: commanding zero torque"
        )
        self.get_logger().info(response.message)
        return response

    def _publish_zero(self) -> None:
        """One zero torque command (and the drive's zero)."""
        self._pub_cmd.publish(Float64(data=0.0))
        if self.params.motor.mode != "torque":
            self._pub_drive.publish(Float64(data=self.params.motor.command_for(0.0, 0.0)))

    # -- inputs --------------------------------------------------------------------------------
    def _on_setpoint(self, msg: Float64) -> None:
        # refused (non-finite, |T_d| > input.max_thrust) set-points are counted; the last good one holds
        if self._input.setpoint(msg.data):
            self._setpoint = self._input.thrust_setpoint

    def _on_velocity(self, msg: TwistStamped) -> None:
        self._pipeline.velocity(self._now(), float(msg.twist.linear.x))

    def _on_estimate(self, msg: WrenchStamped) -> None:
        self._now()  # a clock gone back replaces self._input
        self._input.estimate(stamp_to_ns(msg.header.stamp), float(msg.wrench.force.x))

    def _on_state(self, msg: JointState) -> None:
        if msg.name and self._joint not in msg.name:
            self._other_joints += 1  # another driver's joints on a shared topic: not malformed
            joint = template_literal(repr(self._joint))
            self._health.reject(f"no sample for joint {joint} in {{n}} messages", seconds(self._now()))
            return
        omega = joint_velocity(msg, self._joint)
        if omega is None:
            self._malformed += 1
            self._health.reject("{n} malformed messages (no shaft speed)", seconds(self._now()))
            return
        stamp = stamp_to_ns(msg.header.stamp)
        self._samples += 1
        self._input_monitor.stamp(stamp)
        now = self._now()  # first: a clock gone back replaces the pipeline's input
        step = self._pipeline.state(stamp, omega, now, self._last_out is not None)
        if step is None:  # refused and counted (negative stamp, non-finite omega)
            self._health.reject(rejection_text(self._pipeline.refusal), seconds(now))
            return
        action, dt = step
        if not self._enabled:  # disarmed: zero torque for every sample, restart when enabled
            self._health.output(seconds(now))
            self._publish_zero()
            return
        if action == "repeat" and self._last_out is not None:
            self._publish(self._last_out)  # a duplicate: the same command again
            return
        if action == "restart":
            self._controller.reset()
        elif action == "resume":  # samples lost, the drive held the last command: go on from it
            self._controller.resume()
        estimate = self._input.fresh_estimate(stamp)
        try:
            surge = self._surge.speed if math.isfinite(self._surge.speed) else 0.0
            out = self._controller.update(dt, self._setpoint, omega, surge or 0.0, estimate)
        except Exception as exc:  # never the end of the node: counted, diagnosed (ERROR), logged
            self._internal_errors += 1
            self._last_internal_error = f"{type(exc).__name__}: {exc}".splitlines()[0]
            self._health.reject("{n} samples failed in the controller", seconds(now))
            self.get_logger().error(
                f"no command for a sample ({self._last_internal_error})", throttle_duration_sec=5.0
            )
            return
        self._last_out = out
        self._publish(out)

    def _publish(self, out: ControlOutput) -> None:
        self._health.output(seconds(self._now()))
        self._pub_cmd.publish(Float64(data=float(out.torque_command)))
        if self.params.motor.mode != "torque":
            self._pub_drive.publish(Float64(data=float(out.drive_command)))

    # -- staleness and diagnostics -------------------------------------------------------------
    def _check_stale(self) -> None:
        now = self._now()
        was_stale = self._input.stale
        period = round(self.params.input_timeout / 4.0 * 1e9)  # the timer's (a late tick defers)
        if not self._input.tick(now, period):  # going stale restarts from the next sample
            return
        if not was_stale:  # going stale: one zero command (and the drive's zero), then silence
            self._last_out = None
            self._publish_zero()
        if self._last_warn is None or not 0 <= now - self._last_warn < WARN_PERIOD_S * 1e9:
            self._last_warn = now
            self._stale_warnings += 1
            self.get_logger().warning(
                f"no shaft/state for {self._input.silence_timeout:g} s: commanding zero torque"
            )

    def stale_inputs(self) -> list[str]:
        """Names of the inputs that are stale now."""
        cfg = self.params
        now = self._now()
        inp = self._input
        stale = ["shaft/state"] if inp.stale else []
        if not self._surge.fresh(now, inp.input_timeout * 1e9):
            stale.append("vessel/velocity")
        if cfg.mode == "thrust_feedback" and inp.fresh_estimate(inp.last_stamp) is None:
            stale.append("thrust/estimate")
        return stale

    def diagnostic_values(self) -> dict[str, object]:
        """Key/values of the diagnostic status."""
        out = self._last_out
        stale = self.stale_inputs()
        values: dict[str, object] = {
            "mode": self.params.mode,
            "enabled": self._enabled,
            "resets": self._resets,
            "samples": self._samples,
            "malformed": self._malformed,
            "other_joints": self._other_joints,
            "internal_errors": self._internal_errors,
            "clock_jumps_back": self._node_clock.jumps_back,
            "stale_warnings": self._stale_warnings,
            "silence_timeout_s": self._input.silence_timeout,
            "stale_inputs": ",".join(stale) or "none",
            "thrust_setpoint": self._setpoint,
            "gain_condition": gain_condition_text(self.params),
            **self._input.counters,
            **self._controller.counters,
            **self._sample_counters(),
            **self._input_report.values,
        }
        if out is not None and not self._input.stale and self._enabled:
            obs = self._controller.observer
            values.update({key: getattr(out, key) for key in DIAGNOSED_OUTPUTS})
            values["observer_damping_margin"] = obs.damping_margin(out.n, out.U_hat)
        return values

    def _sample_counters(self) -> dict[str, int]:
        """The shaft-sample path's counters, named as the estimator's: ``rejected.*``,
        ``reinitialised.*`` and ``count.duplicate`` (the last command repeated)."""
        counters = self._pipeline.counters
        values = {f"rejected.{k}": counters[k] for k in CONTROLLER_DROP_KEYS}
        values.update({f"reinitialised.{k}": counters[k] for k in CONTROLLER_REINIT_KEYS})
        values["count.duplicate"] = counters["duplicate"]
        values["velocity_rejected"] = counters["velocity_rejected"]
        return values

    def _publish_diagnostics(self) -> None:
        self._input_report = self._input_monitor.report(
            seconds(self._now()),
            publisher_names(self, self._sub_state.topic_name),
            shared=self._other_joints > 0,
        )
        self._input.period_ns = self._input_monitor.period_ns  # the silence timeout in periods
        values = self.diagnostic_values()
        stale = values["stale_inputs"]
        health = self._health.status(seconds(self._now()))
        if not self._enabled:
            level, message = DiagnosticStatus.WARN, "disabled (~/enable false): commanding zero torque"
        elif self._input.stale:
            cause = health.message if health.level else "no shaft/state"
            level, message = DiagnosticStatus.ERROR, f"{cause}: commanding zero torque"
        elif stale != "none" or values.get("saturated"):
            level, message = DiagnosticStatus.WARN, f"stale: {stale}; saturated: {values.get('saturated')}"
        else:
            level, message = DiagnosticStatus.OK, f"{self.params.mode} control"
        if self._enabled and not self._input.stale and health.level > diagnostic_level(level):
            level, message = health.level, health.message  # shaft/state arrives, every sample refused
        report = self._input_report
        if not self._input.stale and report.level > diagnostic_level(level):  # rate, losses, two sources
            level, message = report.level, report.message
        if self._internal_errors > self._internal_errors_seen:  # the computation failed since the last status
            n, self._internal_errors_seen = (
                self._internal_errors - self._internal_errors_seen,
                self._internal_errors,
            )
            level = DiagnosticStatus.ERROR
            message = f"{n} samples failed in the controller ({self._last_internal_error})"
        stamp = self.get_clock().now().to_msg()
        self._pub_diag.publish(make_diagnostic_array(stamp, f"{NODE_NAME}: control", level, message, values))


def main(args: Sequence[str] | None = None) -> int:
    """Console entry point: ``ros2 run thrust_estimator controller --ros-args --params-file FILE``."""
    return run_node(ControllerNode, args, node_name=NODE_NAME)


if __name__ == "__main__":  # pragma: no cover
    main()
