"""ROS 2 node ``plant_simulator``: the simulated plant, live (INTERFACE.md).

Publishes, every plant step (``rate_hz``, default 200 Hz, stamped in simulated
time, see below): ``shaft/state`` (JointState: measured omega, Q_m),
``vessel/velocity`` (measured U), ``truth/thrust`` (T_p, Q_p), ``truth/inflow``
(u_a); ``/diagnostics`` at every whole simulated second; ``/clock`` when
``publish_clock`` is true; ``thrust/setpoint`` (the scenario's T_d) when
``publish_setpoint`` is true (an extension, default false).  Subscribes
``motor/torque_command`` (Float64 [N m]): in torque mode the last command is
held (zero-order hold); until one arrives the scenario's own ``motor_torque``
profile drives the shaft (0 N m when it has none).  In speed mode commands
are ignored.

Time: step ``k`` is stamped ``round(k * 1e9 / rate_hz)`` ns of simulated time
since the start (epoch 0, as the batch ``simulate`` does), so with
``publish_clock: true`` and ``use_sim_time: true`` on the other nodes the
whole system runs at ``real_time_factor`` times real time (paced by the
steady wall clock; a backlog of more than 0.5 s is dropped and counted as an
overrun in the diagnostics).

Parameters: those of ``config/plant_simulator.yaml`` (node key
``plant_simulator``: propeller, shaft, drive, vessel, inflow, losses, noise,
scenario, seed, rate_hz, publish_clock, real_time_factor, max_substep) plus
``publish_setpoint``.  A change at run time is validated as a whole (the
plant is rebuilt from the candidate set); a bad one is refused with the
one-line ParameterError text and the node keeps running unchanged.  An
accepted change of the plant, scenario or seed restarts the scenario at its
t = 0 (stamps keep increasing); rate and pace changes apply at once.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.core.errors import ThrustEstimatorError
from thrust_estimator.core.plant import Plant
from thrust_estimator.nodes.common import (
    QOS_PUBLISHER,
    QOS_SUBSCRIBER,
    ParameterBinder,
    joint_state,
    make_diagnostic_array,
    ns_to_stamp,
    run_node,
    twist_stamped,
    wrench_stamped,
)
from thrust_estimator.nodes.parameters import SimulatorConfig, node_parameters, plant_part
from thrust_estimator.nodes.parameters import build_simulator_config as build_config

__all__ = ["NODE_NAME", "PlantSimulatorNode", "SimulatorConfig", "build_config", "main"]

NODE_NAME = "plant_simulator"
_MAX_BURST = 200  # plant steps per timer tick at most
_NS = 1_000_000_000


class PlantSimulatorNode(Node):
    """The ``plant_simulator`` node; ``node_kwargs`` go to rclpy's Node (context, parameter_overrides...)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **{**ParameterBinder.NODE_OPTIONS, **node_kwargs})
        self._binder = ParameterBinder(
            self, node_parameters(NODE_NAME), build_config, on_change=self._on_change
        )
        self._pub_shaft = self.create_publisher(JointState, "shaft/state", QOS_PUBLISHER)
        self._pub_velocity = self.create_publisher(TwistStamped, "vessel/velocity", QOS_PUBLISHER)
        self._pub_thrust = self.create_publisher(WrenchStamped, "truth/thrust", QOS_PUBLISHER)
        self._pub_inflow = self.create_publisher(TwistStamped, "truth/inflow", QOS_PUBLISHER)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", QOS_PUBLISHER)
        self._pub_clock = self.create_publisher(ClockMsg, "/clock", QOS_PUBLISHER)
        self._pub_setpoint = self.create_publisher(Float64, "thrust/setpoint", QOS_PUBLISHER)
        self.create_subscription(Float64, "motor/torque_command", self._on_command, QOS_SUBSCRIBER)
        self._command: float | None = None
        self._commands = 0
        self._command_ns = -1
        self._overruns = 0
        self._failure = ""
        self._failure_wall = 0.0
        self._stamp_ns = 0  # stamp of the last published step
        self._timer: Any = None
        self._source = self._binder.value.source
        self._start(self._binder.value, restart_plant=True)

    # ------------------------------------------------------------------ setup
    @property
    def config(self) -> SimulatorConfig:
        """The configuration in use."""
        return self._binder.value

    def _start(self, cfg: SimulatorConfig, *, restart_plant: bool) -> None:
        if restart_plant:
            self._plant = Plant(cfg.plant, cfg.scenario, seed=cfg.plant.seed)
            self._failure = ""
        self._rate = cfg.plant.rate_hz
        self._base_ns, self._k = self._stamp_ns, 0
        self._next_diag_s = self._stamp_ns // _NS + 1
        step_wall = 1.0 / (cfg.plant.rate_hz * cfg.settings.real_time_factor)
        self._step_wall = step_wall
        self._next_wall = time.monotonic() + step_wall
        self._wall0, self._sim0 = time.monotonic(), self._stamp_ns
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._timer = self.create_timer(
            max(step_wall, 0.002), self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )

    def _on_change(self, new: SimulatorConfig) -> None:
        restart = plant_part(new.source) != plant_part(self._source)
        self._source = new.source
        self.get_logger().info("parameters changed" + ("; scenario restarted" if restart else ""))
        self._start(new, restart_plant=restart)

    def _on_command(self, msg: Float64) -> None:
        value = float(msg.data)
        if not math.isfinite(value):
            self.get_logger().warning(f"motor/torque_command = {value!r}: must be finite; ignored")
            return
        self._command = value
        self._commands += 1
        self._command_ns = self._stamp_ns

    # ---------------------------------------------------------------- running
    def _tick(self) -> None:
        now = time.monotonic()
        if self._failure:  # stopped: keep reporting it once a (wall) second
            if now - self._failure_wall >= 1.0:
                self._failure_wall = now
                self._publish_diagnostics(None)
            return
        steps = 0
        while now >= self._next_wall and steps < _MAX_BURST and not self._failure:
            self._step()
            self._next_wall += self._step_wall
            steps += 1
        if now - self._next_wall > 0.5:  # too far behind: drop the backlog
            self._overruns += 1
            self._next_wall = now + self._step_wall

    def _step(self) -> None:
        cfg = self._binder.value
        torque = self._command if getattr(self._plant, "mode", "torque") == "torque" else None
        try:
            s = self._plant.step(1.0 / self._rate, torque)
        except ThrustEstimatorError as exc:
            self._failure = str(exc)
            self._failure_wall = time.monotonic()
            self.get_logger().error(f"plant stopped: {exc} (change a parameter to restart)")
            self._publish_diagnostics(None)
            return
        self._k += 1
        ts = self._base_ns + round(self._k * _NS / self._rate)
        self._stamp_ns = ts
        stamp = ns_to_stamp(ts)
        self._pub_shaft.publish(joint_state(stamp, "propeller_shaft", s.omega_meas, s.motor_torque_meas))
        self._pub_velocity.publish(twist_stamped(stamp, s.surge_speed_meas))
        self._pub_thrust.publish(wrench_stamped(stamp, s.thrust, s.torque))
        self._pub_inflow.publish(twist_stamped(stamp, s.u_a))
        if cfg.settings.publish_setpoint and math.isfinite(s.thrust_setpoint):
            self._pub_setpoint.publish(Float64(data=float(s.thrust_setpoint)))
        if cfg.settings.publish_clock:
            self._pub_clock.publish(ClockMsg(clock=stamp))
        if ts >= self._next_diag_s * _NS:
            self._next_diag_s = ts // _NS + 1
            self._publish_diagnostics(s)

    def _publish_diagnostics(self, s: Any) -> None:
        cfg = self._binder.value
        wall = time.monotonic() - self._wall0
        values: dict[str, object] = {
            "scenario": cfg.scenario.name,
            "sim_time_s": self._stamp_ns / _NS,
            "rate_hz": self._rate,
            "real_time_factor": cfg.settings.real_time_factor,
            "measured_real_time_factor": (self._stamp_ns - self._sim0) / _NS / wall if wall > 0 else 0.0,
            "torque_commands": self._commands,
            "command_age_s": (self._stamp_ns - self._command_ns) / _NS if self._command_ns >= 0 else "none",
            "overruns": self._overruns,
        }
        level, message = 0, "running"
        if s is not None:
            values.update(
                omega_rad_s=s.omega,
                thrust_n=s.thrust,
                quadrant=s.quadrant,
                submergence_ratio=s.submergence_ratio,
            )
            if not all(math.isfinite(v) for v in (s.omega, s.thrust, s.torque)):
                level, message = 2, "plant state is not finite"
            elif self._overruns:
                level, message = 1, "falling behind real_time_factor"
        if self._failure:
            level, message = 2, f"stopped: {self._failure}"
        stamp = ns_to_stamp(self._stamp_ns)
        self._pub_diag.publish(
            make_diagnostic_array(stamp, f"{self.get_name()}: plant", level, message, values)
        )


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``plant_simulator``: spin the node until Ctrl-C."""
    return run_node(PlantSimulatorNode, args, node_name=NODE_NAME)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
