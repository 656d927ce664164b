"""ROS 2 node ``plant_simulator``: the simulated plant, live (INTERFACE.md).

Publishes, every plant step (``rate_hz``, default 200 Hz, stamped in simulated
time, see below): ``shaft/state`` (JointState of ``joint_name``: measured omega,
Q_m), ``vessel/velocity`` (measured U), ``truth/thrust`` (T_p, Q_p),
``truth/inflow`` (u_a); ``/diagnostics`` at every whole simulated second;
``/clock`` when ``publish_clock`` is true; ``thrust/setpoint`` (the scenario's
T_d) when ``publish_setpoint`` is true (an extension, default false).
Subscribes ``motor/torque_command`` (Float64 [N m]): in torque mode the last
command is held (zero-order hold); until one arrives the scenario's own
``motor_torque`` profile drives the shaft (0 N m when it has none).  In speed
mode commands are ignored.

Several thrusters (``joint_names: [port, stbd]``): one plant per joint, each
with the top-level parameters deep-merged with its own ``joints.<joint>.*``
(for example ``joints.stbd.scenario``); every step publishes one
``shaft/state`` JointState holding all joints (in ``joint_names`` order) and
per joint ``<joint>/truth/thrust``, ``<joint>/truth/inflow``,
``<joint>/thrust/setpoint``; it subscribes ``<joint>/motor/torque_command``.
``vessel/velocity`` is the first joint's.

Time: step ``k`` is stamped ``round(k * 1e9 / rate_hz)`` ns of simulated time
since the start (epoch 0, as the batch ``simulate`` does), so with
``publish_clock: true`` and ``use_sim_time: true`` on the other nodes the
whole system runs at ``real_time_factor`` times real time (paced by the
steady wall clock; a backlog of more than 0.5 s is dropped and counted as an
overrun in the diagnostics).  With ``lockstep: true`` (torque mode, once a
first command has arrived) step k+1 waits until a ``motor/torque_command``
arrived after step k was published, so a slow controller slows the
simulation down instead of missing samples; after ``lockstep_timeout`` wall
seconds the step goes on and counts a ``lockstep_timeouts``.

Parameters: those of ``config/plant_simulator.yaml`` (propeller, shaft,
drive, vessel, inflow, losses, noise, scenario, seed, rate_hz, publish_clock,
real_time_factor, max_substep) plus the node-only ``publish_setpoint``,
``joint_name``, ``joint_names``, ``lockstep``, ``lockstep_timeout``.  The
propeller is four-quadrant coefficients (the shipped ones), open-water tables
``propeller.forward.*``/``propeller.reverse.*`` or a ``propeller.series``; a
params file giving tables or a series replaces the shipped coefficients, which
are then declared ``[]`` (:func:`~thrust_estimator.config.parameters.with_own_propeller`,
docs/plant.md).  A change
at run time is validated as a whole (the plant is rebuilt from the candidate
set); a bad one is refused with the one-line ParameterError text and the node
keeps running unchanged.  An accepted change of the plant, scenario or seed
restarts the scenario at its t = 0 (stamps keep increasing); rate and pace
changes apply at once.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from thrust_estimator.config import PLANT_NODE
from thrust_estimator.config.parameters import (
    SIMULATOR_NODE_WIDE,
    SimulatorConfig,
    build_per_joint,
    check_joint_names,
    joint_overrides,
    node_parameters,
    plant_part,
    with_own_propeller,
)
from thrust_estimator.config.parameters import build_simulator_config as build_config
from thrust_estimator.core.errors import ThrustEstimatorError
from thrust_estimator.core.plant import Plant
from thrust_estimator.nodes.binder import ParameterBinder, parameter_overrides
from thrust_estimator.nodes.diagnostics import make_diagnostic_status
from thrust_estimator.nodes.messages import twist_stamped, wrench_stamped
from thrust_estimator.nodes.qos import QOS_PUBLISHER, QOS_SUBSCRIBER
from thrust_estimator.nodes.run import run_node
from thrust_estimator.nodes.stamps import ns_to_stamp

__all__ = ["NODE_NAME", "PlantSimulatorNode", "SimulatorConfig", "build_config", "main"]

NODE_NAME = PLANT_NODE
_MAX_BURST = 200  # plant steps per timer tick at most
_NS = 1_000_000_000


class _Thruster:
    """One simulated thruster: its plant, topics and last torque command."""

    def __init__(self, node: Node, joint: str, prefix: str, on_command: Any) -> None:
        self.joint = joint
        self.plant: Plant | None = None
        self.failure = ""
        self.command: float | None = None
        self.commands = 0
        self.command_ns = -1
        self.last: Any = None  # the last PlantSample
        self.pub_thrust = node.create_publisher(WrenchStamped, f"{prefix}truth/thrust", QOS_PUBLISHER)
        self.pub_inflow = node.create_publisher(TwistStamped, f"{prefix}truth/inflow", QOS_PUBLISHER)
        self.pub_setpoint = node.create_publisher(Float64, f"{prefix}thrust/setpoint", QOS_PUBLISHER)
        node.create_subscription(
            Float64, f"{prefix}motor/torque_command", lambda m: on_command(self, m), QOS_SUBSCRIBER
        )

    @property
    def torque_mode(self) -> bool:
        return self.plant is not None and getattr(self.plant, "mode", "torque") == "torque"


class PlantSimulatorNode(Node):
    """The ``plant_simulator`` node; ``node_kwargs`` go to rclpy's Node (context, parameter_overrides...)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **{**ParameterBinder.NODE_OPTIONS, **node_kwargs})
        overrides = parameter_overrides(self)
        joints = check_joint_names("joint_names", list(overrides.get("joint_names") or []))
        self._multi = bool(joints)
        exclude = (*SIMULATOR_NODE_WIDE, "joint_name")
        params = with_own_propeller(node_parameters(NODE_NAME), overrides)
        params += joint_overrides(NODE_NAME, joints, overrides, exclude=exclude)
        build: Any = (
            (lambda nested: build_per_joint(build_config, nested, joints)) if joints else build_config
        )
        self._binder: ParameterBinder[Any] = ParameterBinder(self, params, build, on_change=self._on_change)
        self._pub_shaft = self.create_publisher(JointState, "shaft/state", QOS_PUBLISHER)
        self._pub_velocity = self.create_publisher(TwistStamped, "vessel/velocity", QOS_PUBLISHER)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", QOS_PUBLISHER)
        self._pub_clock = self.create_publisher(ClockMsg, "/clock", QOS_PUBLISHER)
        names = joints or (self.config.settings.joint_name,)
        self._thrusters = [
            _Thruster(self, name, f"{name}/" if self._multi else "", self._on_command) for name in names
        ]
        self._overruns = 0
        self._lockstep_timeouts = 0
        self._waiting_since: float | None = None
        self._failure_wall = 0.0
        self._stamp_ns = 0  # stamp of the last published step
        self._timer: Any = None
        self._sources = {t.joint: c.source for t, c in zip(self._thrusters, self._configs(), strict=True)}
        self._start(restart=[t.joint for t in self._thrusters])

    # ------------------------------------------------------------------ setup
    @property
    def config(self) -> SimulatorConfig:
        """The configuration in use (of the first joint when the node serves several)."""
        return self._configs()[0]

    def _configs(self) -> list[SimulatorConfig]:
        value = self._binder.value
        return list(value.values()) if isinstance(value, Mapping) else [value]

    @property
    def stamp_ns(self) -> int:
        """Stamp [ns] of the last step published (simulated time)."""
        return self._stamp_ns

    @property
    def torque_commands(self) -> int:
        """Torque commands received so far (all joints)."""
        return sum(t.commands for t in self._thrusters)

    @property
    def joint_names(self) -> list[str]:
        """The joints this node simulates, in the order of its JointState."""
        return [t.joint for t in self._thrusters]

    @property
    def _failure(self) -> str:
        return next((t.failure for t in self._thrusters if t.failure), "")

    def _start(self, *, restart: Sequence[str]) -> None:
        for thruster, cfg in zip(self._thrusters, self._configs(), strict=True):
            if thruster.joint in restart:
                thruster.plant = Plant(cfg.plant, cfg.scenario, seed=cfg.plant.seed)
                thruster.failure = ""
        cfg = self.config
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

    def _on_change(self, _new: object) -> None:
        restart = []
        for thruster, cfg in zip(self._thrusters, self._configs(), strict=True):
            if plant_part(cfg.source) != plant_part(self._sources[thruster.joint]):
                restart.append(thruster.joint)
            self._sources[thruster.joint] = cfg.source
        self.get_logger().info("parameters changed" + ("; scenario restarted" if restart else ""))
        self._start(restart=restart)

    def _on_command(self, thruster: _Thruster, msg: Float64) -> None:
        value = float(msg.data)
        if not math.isfinite(value):
            self.get_logger().warning(f"motor/torque_command = {value!r}: must be finite; ignored")
            return
        thruster.command = value
        thruster.commands += 1
        thruster.command_ns = self._stamp_ns
        if self._waiting_since is not None and not self._awaiting_command():
            self._tick()  # lockstep: the step waited for this command; take it now (if due)

    # ---------------------------------------------------------------- running
    def _awaiting_command(self) -> bool:
        """Lockstep: a thruster that has commanded before has no command for the last step yet."""
        if not self.config.settings.lockstep:
            return False
        return any(
            t.torque_mode and t.commands > 0 and t.command_ns < self._stamp_ns for t in self._thrusters
        )

    def _tick(self) -> None:
        try:
            self._run_due_steps()
        except Exception:
            if self.context.ok():
                raise
            # shut down (SIGINT) in the middle of a burst: a publish on the closed context fails

    def _run_due_steps(self) -> None:
        now = time.monotonic()
        if self._failure:  # stopped: keep reporting it once a (wall) second
            if now - self._failure_wall >= 1.0:
                self._failure_wall = now
                self._publish_diagnostics()
            return
        steps = 0
        while now >= self._next_wall and steps < _MAX_BURST and not self._failure:
            if self._awaiting_command():
                if self._waiting_since is None:
                    self._waiting_since = now
                if now - self._waiting_since < self.config.settings.lockstep_timeout:
                    return  # the command's arrival (or the next tick) goes on
                self._lockstep_timeouts += 1
            self._waiting_since = None
            self._step()
            self._next_wall += self._step_wall
            steps += 1
        if now - self._next_wall > 0.5:  # too far behind: drop the backlog
            self._overruns += 1
            self._next_wall = now + self._step_wall

    def _step(self) -> None:
        samples = []
        for thruster in self._thrusters:
            assert thruster.plant is not None
            torque = thruster.command if thruster.torque_mode else None
            try:
                samples.append(thruster.plant.step(1.0 / self._rate, torque))
            except ThrustEstimatorError as exc:
                thruster.failure = str(exc)
                self._failure_wall = time.monotonic()
                self.get_logger().error(
                    f"plant {thruster.joint} stopped: {exc} (change a parameter to restart)"
                )
                self._publish_diagnostics()
                return
        self._k += 1
        ts = self._base_ns + round(self._k * _NS / self._rate)
        self._stamp_ns = ts
        stamp = ns_to_stamp(ts)
        state = JointState()
        state.header.stamp = stamp
        state.name = [t.joint for t in self._thrusters]
        state.velocity = [float(s.omega_meas) for s in samples]
        state.effort = [float(s.motor_torque_meas) for s in samples]
        self._pub_shaft.publish(state)
        self._pub_velocity.publish(twist_stamped(stamp, samples[0].surge_speed_meas))
        for thruster, s, cfg in zip(self._thrusters, samples, self._configs(), strict=True):
            thruster.last = s
            thruster.pub_thrust.publish(wrench_stamped(stamp, s.thrust, s.torque))
            thruster.pub_inflow.publish(twist_stamped(stamp, s.u_a))
            if cfg.settings.publish_setpoint and math.isfinite(s.thrust_setpoint):
                thruster.pub_setpoint.publish(Float64(data=float(s.thrust_setpoint)))
        if self.config.settings.publish_clock:
            self._pub_clock.publish(ClockMsg(clock=stamp))
        if ts >= self._next_diag_s * _NS:
            self._next_diag_s = ts // _NS + 1
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        array = DiagnosticArray()
        array.header.stamp = ns_to_stamp(self._stamp_ns)
        array.status = [self._status(t, cfg) for t, cfg in zip(self._thrusters, self._configs(), strict=True)]
        self._pub_diag.publish(array)

    def _status(self, thruster: _Thruster, cfg: SimulatorConfig) -> Any:
        wall = time.monotonic() - self._wall0
        values: dict[str, object] = {
            "scenario": cfg.scenario.name,
            "sim_time_s": self._stamp_ns / _NS,
            "rate_hz": self._rate,
            "real_time_factor": cfg.settings.real_time_factor,
            "measured_real_time_factor": (self._stamp_ns - self._sim0) / _NS / wall if wall > 0 else 0.0,
            "torque_commands": thruster.commands,
            "command_age_s": (self._stamp_ns - thruster.command_ns) / _NS
            if thruster.command_ns >= 0
            else "none",
            "overruns": self._overruns,
            "lockstep": cfg.settings.lockstep,
            "lockstep_timeouts": self._lockstep_timeouts,
        }
        level, message = 0, "running"
        s = thruster.last
        if s is not None and not thruster.failure:
            values.update(
                omega_rad_s=s.omega,
                thrust_n=s.thrust,
                quadrant=s.quadrant,
                submergence_ratio=s.submergence_ratio,
            )
            if not all(math.isfinite(v) for v in (s.omega, s.thrust, s.torque)):
                level, message = 2, "plant state is not finite"
            elif self._overruns or self._lockstep_timeouts:
                level, message = 1, "falling behind real_time_factor"
        if thruster.failure:
            level, message = 2, f"stopped: {thruster.failure}"
        name = f"{self.get_name()}: plant" + (f" {thruster.joint}" if self._multi else "")
        return make_diagnostic_status(name, level, message, values)


def main(args: Sequence[str] | None = None) -> int:
    """Console script ``plant_simulator``: spin the node until Ctrl-C."""
    return run_node(PlantSimulatorNode, args, node_name=NODE_NAME)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
