"""Node ``thrust_estimator`` (executable ``estimator``): propeller thrust from shaft speed and motor torque.

Subscribes (BEST_EFFORT, depth ``input_depth``, default 20):
- ``shaft/state`` (sensor_msgs/JointState): velocity = omega [rad/s], effort = Q_m [N m] of the
  joint ``joint_name`` (default ``propeller_shaft``; index 0 when ``name`` is empty); a message
  holding other joints only (another driver's, on a shared ``/joint_states``) is ignored and
  counted (``other_joints``);
- ``vessel/velocity`` (geometry_msgs/TwistStamped, linear.x = U [m/s]), only while the CT
  baseline or the speed aid is enabled (``baseline.enabled``, ``speed_aid.enabled``).

Publishes (RELIABLE, depth 10), one message per accepted ``shaft/state`` sample, each with
``header.stamp`` = the input sample's stamp (``frame_id`` empty):
- ``thrust/estimate`` (WrenchStamped): force.x = T_hat [N] (M22), torque.x = Qp_hat [N m] (M17-M18);
- ``inflow/estimate`` (TwistStamped, extension): linear.x = u_a_hat [m/s] (M23), while subscribed
  (counted at each 0.1 s mark);
- ``thrust/estimate_ct`` (WrenchStamped, extension): force.x = the C_T baseline thrust [N] (001),
  torque.x = NaN, while the baseline is enabled and a surge speed has been received;
- ``thrust/estimate_smoothed`` (WrenchStamped, extension): T_hat and Qp_hat through the first-order
  low-pass of ``output.smoothing_time_constant`` (:class:`~thrust_estimator.core.smoothing.OutputFilter`
  inside the per-sample pipeline),
  while that is > 0;
- ``/diagnostics`` (DiagnosticArray) at 1 Hz: input rate, staleness, rejected and malformed
  samples by reason, ``resets`` (calls of ``~/reset``), observer residual, the noise of T_hat
  (``thrust_noise_n``), thrust-map zone,
  gain-condition check, speed aid in use and the weight of the measured ratio (``speed_aid.*``,
  MODEL.md S7-S9), and the endpoints on the node's topics that cannot talk to it (``endpoints``:
  the graph checked once per period, so no QoS-event waitables slow the per-sample executor;
  :mod:`thrust_estimator.nodes.endpoints`).

Service ``~/reset`` (std_srvs/Trigger): every joint's estimator forgets its state (observer,
last stamp, surge speed; counters kept) and restarts from the next sample.

Several joints (``joint_names: [port, stbd]``): one estimator per joint, configured by the
top-level parameters deep-merged with its own ``joints.<joint>.*`` (e.g.
``joints.stbd.propeller.diameter``); the topics above become ``<joint>/thrust/estimate``,
``<joint>/inflow/estimate``, ``<joint>/thrust/estimate_ct``, and ``/diagnostics`` carries one
status per joint.  The JointState is decoded once for all joints.

Every key of ``config/estimator.yaml`` is a parameter (dynamically typed, so a YAML ``7`` is
accepted for a double), described by ``describe(EstimatorParams)``; a change at run time is
validated as a whole by ``EstimatorParams.from_mapping`` and refused with the ParameterError
text, keeping the running configuration.  The estimator computes from ``header.stamp`` only,
never the arrival time; input rate and staleness are measured on the node's clock (``/clock``
under ``use_sim_time``), staleness by a 0.1 s mark timer, so that no sample reads the clock.

For 1 kHz input the node takes and publishes serialized messages (the small CDR codec of
``thrust_estimator.bag.codec``), skipping rclpy's per-message conversion to Python objects.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from thrust_estimator.bag.codec import (
    pack_twist_stamped,
    pack_wrench_stamped,
    parse_joint_state,
    parse_joint_states,
    parse_vector_stamped,
)
from thrust_estimator.bag.errors import JointNotInMessageError, MalformedMessageError
from thrust_estimator.config import ESTIMATOR_NODE
from thrust_estimator.config.parameters import (
    JointSettings,
    build_per_joint,
    check_joint_names,
    joint_overrides,
    node_parameters,
)
from thrust_estimator.core.estimator import COUNTER_KEYS, EstimatorParams
from thrust_estimator.core.health import OK, OutputHealth, template_literal
from thrust_estimator.core.input_monitor import InputMonitor, InputReport
from thrust_estimator.core.pipeline import REINIT_KEYS, SAMPLE_DROP_KEYS, SamplePipeline, rejection_text
from thrust_estimator.core.smoothing import OutputFilter
from thrust_estimator.core.speed_aid import aid_diagnostics, build_estimator, reconfigure_estimator
from thrust_estimator.core.staleness import LastSeen
from thrust_estimator.core.timestamps import StampSeconds, seconds
from thrust_estimator.nodes.binder import ParameterBinder, parameter_overrides
from thrust_estimator.nodes.clock import NodeClock
from thrust_estimator.nodes.diagnostics import diagnostic_level, make_diagnostic_status
from thrust_estimator.nodes.endpoints import (
    NO_PUBLISHER_EVENTS,
    NO_SUBSCRIPTION_EVENTS,
    EndpointCheck,
    publisher_names,
)
from thrust_estimator.nodes.qos import QOS_PUBLISHER, subscriber_qos
from thrust_estimator.nodes.run import run_node

__all__ = ["NODE_NAME", "EstimatorNode", "main"]

NODE_NAME = ESTIMATOR_NODE
REINIT_REASONS = REINIT_KEYS  # observer re-initialised, estimate published
OTHER_COUNTERS = tuple(k for k in COUNTER_KEYS if k not in SAMPLE_DROP_KEYS and k not in REINIT_REASONS)
"""The estimator's counters that are neither a drop (``rejected.*``) nor a restart (``count.*``)."""
DIAGNOSTIC_PERIOD_S = 1.0
STALE_AFTER_S = 1.0
MARK_PERIOD_S = 0.1
"""Period [s, node clock] of the arrival mark: staleness to this resolution, no clock read per sample."""
_QUIET = (diagnostic_level(DiagnosticStatus.OK), diagnostic_level(DiagnosticStatus.STALE))


class _Channel:
    """One joint: its estimator, publishers and counters."""

    @property
    def estimator(self) -> Any:
        """The joint's estimator (that of its pipeline)."""
        return self.pipeline.estimator

    @estimator.setter
    def estimator(self, estimator: Any) -> None:
        self.pipeline.estimator = estimator

    def __init__(
        self,
        node: Node,
        endpoints: EndpointCheck,
        joint: str,
        prefix: str,
        params: EstimatorParams,
        now: float,
        seconds: StampSeconds,
    ) -> None:
        self.joint = joint
        # replay's per-sample path, with the smoothed estimate and the noise of T_hat
        self.pipeline = SamplePipeline(build_estimator(params), seconds, OutputFilter(params.output))
        self.health = OutputHealth(f"{prefix}thrust/estimate")
        self.seen_counters = self.pipeline.counters  # for the reason of the next refusal
        self.arrivals = 0
        self.arrivals_at_diag = 0
        self.arrivals_at_mark = 0
        self.last_arrival = LastSeen()  # node clock [s] at the first mark after an arrival
        self.inflow_wanted = False  # inflow/estimate has subscribers (counted at each mark)
        self.accepted = 0
        self.malformed: Counter[str] = Counter()
        self.last_zone: object = "-"
        self.internal_errors = 0  # samples whose computation raised (the node keeps running)
        self.internal_errors_seen = 0  # ... at the last status
        self.last_internal_error = ""
        self.diag_time = now
        # no QoS-event waitables (a faster executor): their peers are checked at 1 Hz (endpoints)
        self.pub_est, self.pub_ct, self.pub_inflow, self.pub_smoothed = (
            endpoints.watch(
                node.create_publisher(
                    kind, prefix + topic, QOS_PUBLISHER, event_callbacks=NO_PUBLISHER_EVENTS
                )
            )
            for kind, topic in (
                (WrenchStamped, "thrust/estimate"),
                (WrenchStamped, "thrust/estimate_ct"),
                (TwistStamped, "inflow/estimate"),
                (WrenchStamped, "thrust/estimate_smoothed"),
            )
        )


def _malformed_text(error: str) -> str:
    """The OutputHealth template of a malformed message."""
    return "{n} malformed messages (" + template_literal(error) + ")"


def _rejection_text(ch: _Channel) -> str:
    """The template of the counter the last refused sample of ``ch`` raised (OutputHealth)."""
    now = ch.pipeline.counters
    seen, ch.seen_counters = ch.seen_counters, now
    for key in SAMPLE_DROP_KEYS:
        if now.get(key, 0) > seen.get(key, 0):
            return rejection_text(key)
    return "{n} samples rejected"


class EstimatorNode(Node):
    """The ``thrust_estimator`` node; ``node_kwargs`` go to ``rclpy.node.Node`` (context, overrides, ...)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **{**ParameterBinder.NODE_OPTIONS, **node_kwargs})
        overrides = parameter_overrides(self)
        joints = check_joint_names("joint_names", list(overrides.get("joint_names") or []))
        params = node_parameters(NODE_NAME) + joint_overrides(NODE_NAME, joints, overrides)
        build: Any = (
            (lambda nested: build_per_joint(EstimatorParams.from_mapping, nested, joints))
            if joints
            else EstimatorParams.from_mapping
        )
        self._binder: ParameterBinder[Any] = ParameterBinder(self, params, build, on_change=self._on_params)
        self._multi = bool(joints)
        fixed = self._binder.fixed
        settings = JointSettings(joint_name=fixed["joint_name"], input_depth=fixed["input_depth"])
        names = joints or (settings.joint_name,)
        self._qos_in = subscriber_qos(settings.input_depth)
        self._joint = names[0]
        self._joint_bytes = [name.encode("utf-8") for name in names]
        self._seconds = StampSeconds()  # stamps [ns] as seconds since the first one
        self._other_joints = 0
        self._node_clock = NodeClock(self, self._on_clock_back)
        self._now_s = now = self._clock_s()  # the last clock read (marks): the time of OutputHealth
        self._endpoints = EndpointCheck(self)
        self._endpoint_problems: list[str] = []
        self._input_monitor = InputMonitor("shaft/state")  # rate, losses, two sources: from the stamps
        self._input_report = InputReport(OK, "", {})
        self._channels = [
            _Channel(self, self._endpoints, name, f"{name}/" if self._multi else "", cfg, now, self._seconds)
            for name, cfg in zip(names, self._configs(), strict=True)
        ]
        self._pub_diag = self.create_publisher(
            DiagnosticArray, "/diagnostics", QOS_PUBLISHER, event_callbacks=NO_PUBLISHER_EVENTS
        )
        self._sub_state = self._endpoints.watch(
            self.create_subscription(
                JointState,
                "shaft/state",
                self._on_states if self._multi else self._on_state,
                self._qos_in,
                raw=True,
                event_callbacks=NO_SUBSCRIPTION_EVENTS,
            )
        )
        self._sub_velocity: Any = None
        self._sync_velocity_subscription()
        self._diag_at = now  # node clock of the last diagnostics
        self._timer = self.create_timer(MARK_PERIOD_S, self._mark)  # one timer: marks and diagnostics
        self._resets = 0
        self.create_service(Trigger, "~/reset", self._on_reset)

    def _on_reset(self, _request: Any, response: Any) -> Any:
        """``~/reset`` (std_srvs/Trigger): every joint's estimator forgets its state; counters stay."""
        for ch in self._channels:
            ch.pipeline.reset()
        self._resets += 1
        response.success = True
        response.message = "estimator reset: the observer restarts from the next shaft/state sample"
        self.get_logger().info(response.message)
        return response

    # -- configuration -------------------------------------------------------------------------
    @property
    def params(self) -> EstimatorParams:
        """The running (validated) estimator configuration (of the first joint when several)."""
        return self._configs()[0]

    @property
    def joint_params(self) -> dict[str, EstimatorParams]:
        """The running configuration of every joint served."""
        return {ch.joint: cfg for ch, cfg in zip(self._channels, self._configs(), strict=True)}

    @property
    def joint_names(self) -> list[str]:
        """The joints served, in order."""
        return [ch.joint for ch in self._channels]

    def _configs(self) -> list[EstimatorParams]:
        value = self._binder.value
        return list(value.values()) if isinstance(value, Mapping) else [value]

    def _on_params(self, _value: object) -> None:
        for channel, cfg in zip(self._channels, self._configs(), strict=True):
            channel.estimator = reconfigure_estimator(channel.estimator, cfg)
            channel.pipeline.output.reconfigure(cfg.output)
        self._sync_velocity_subscription()

    def _sync_velocity_subscription(self) -> None:
        enabled = any(bool(cfg.baseline.enabled) or bool(cfg.speed_aid.enabled) for cfg in self._configs())
        if enabled and self._sub_velocity is None:
            self._sub_velocity = self._endpoints.watch(
                self.create_subscription(
                    TwistStamped,
                    "vessel/velocity",
                    self._on_velocity,
                    self._qos_in,
                    raw=True,
                    event_callbacks=NO_SUBSCRIPTION_EVENTS,
                )
            )
        elif not enabled and self._sub_velocity is not None:
            self._endpoints.unwatch(self._sub_velocity)
            self.destroy_subscription(self._sub_velocity)
            self._sub_velocity = None

    def _clock_s(self) -> float:
        """The node clock [s]; when it went back (sim time restarted) rate and staleness restart."""
        self._now_s = now = seconds(self._node_clock.now_ns())
        return now

    def _on_clock_back(self, now_ns: int) -> None:
        """The node clock went back: the rate window, staleness and diagnostics period restart."""
        now = seconds(now_ns)
        for ch in getattr(self, "_channels", ()):
            self._restart_rate_window(ch, now)
            if ch.last_arrival.seen:
                ch.last_arrival.see(now)
        if now < getattr(self, "_diag_at", now):
            self._diag_at = now

    # -- input ---------------------------------------------------------------------------------
    def _mark(self) -> None:
        """On the node clock: note whether samples arrived since the last mark (staleness), inflow wanted."""
        now = self._clock_s()
        for ch in self._channels:
            ch.inflow_wanted = ch.pub_inflow.get_subscription_count() > 0
            if ch.arrivals != ch.arrivals_at_mark:
                ch.arrivals_at_mark = ch.arrivals
                ch.last_arrival.see(now)
        if now - self._diag_at >= DIAGNOSTIC_PERIOD_S - 0.5 * MARK_PERIOD_S:  # 1 s of the node clock
            self._diag_at = now
            self._publish_diagnostics()

    def _on_state(self, raw: bytes) -> None:
        """One serialized JointState of the one joint: decode (CDR), estimate, publish."""
        ch = self._channels[0]
        try:
            stamp, omega, torque = parse_joint_state(raw, self._joint)
        except JointNotInMessageError:
            self._other_joints += 1  # another driver's joints on a shared topic
            ch.health.reject(self._no_sample_text(ch), self._now_s)
            return
        except MalformedMessageError as err:
            ch.arrivals += 1
            ch.malformed[str(err)] += 1
            ch.health.reject(_malformed_text(str(err)), self._now_s)
            return
        ch.arrivals += 1
        self._input_monitor.stamp(stamp)
        self._estimate(ch, stamp, omega, torque)

    def _on_states(self, raw: bytes) -> None:
        """One serialized JointState for several joints: decoded once, one estimate per joint in it."""
        try:
            stamp, values = parse_joint_states(raw, self._joint_bytes)
        except MalformedMessageError as err:
            for ch in self._channels:
                ch.malformed[str(err)] += 1
                ch.health.reject(_malformed_text(str(err)), self._now_s)
            return
        mine = False
        for ch, value in zip(self._channels, values, strict=True):
            if value is None:
                ch.health.reject(self._no_sample_text(ch), self._now_s)
                continue
            mine = True
            ch.arrivals += 1
            if isinstance(value, str):
                ch.malformed[value] += 1
                ch.health.reject(_malformed_text(value), self._now_s)
                continue
            self._estimate(ch, stamp, value[0], value[1])
        if mine:
            self._input_monitor.stamp(stamp)
        else:
            self._other_joints += 1

    def _estimate(self, ch: _Channel, stamp: int, omega: float, torque: float) -> None:
        try:
            est = ch.pipeline.state(stamp, omega, torque)
        except Exception as exc:  # never the end of the node: counted, diagnosed (ERROR), logged
            self._internal_error(ch, exc)
            return
        if est is None:
            ch.health.reject(_rejection_text(ch), self._now_s)
            return
        ch.pub_est.publish(pack_wrench_stamped(stamp, est.thrust, est.torque))  # first: the latency
        ch.accepted += 1
        ch.health.output(self._now_s)
        ch.last_zone = est.zone
        if ch.inflow_wanted:
            ch.pub_inflow.publish(pack_twist_stamped(stamp, est.u_a_hat))
        if self._sub_velocity is not None and math.isfinite(est.thrust_ct):
            ch.pub_ct.publish(pack_wrench_stamped(stamp, est.thrust_ct, math.nan))
        out = ch.pipeline.output
        if out.smoothing:
            ch.pub_smoothed.publish(pack_wrench_stamped(stamp, out.thrust, out.torque))

    def _internal_error(self, ch: _Channel, exc: Exception) -> None:
        ch.internal_errors += 1
        ch.last_internal_error = f"{type(exc).__name__}: {exc}".splitlines()[0]
        ch.health.reject("{n} samples failed in the estimator", self._now_s)
        self.get_logger().error(
            f"sample not estimated ({ch.last_internal_error}); the node keeps running",
            throttle_duration_sec=5.0,
        )

    @staticmethod
    def _no_sample_text(ch: _Channel) -> str:
        return "no sample for joint " + template_literal(repr(ch.joint)) + " in {n} messages"

    def _on_velocity(self, raw: bytes) -> None:
        try:
            stamp, values = parse_vector_stamped(raw)
        except MalformedMessageError:
            self._channels[0].malformed["vessel/velocity: malformed"] += 1
            return
        for ch in self._channels:
            ch.pipeline.velocity(stamp, values[0])

    # -- diagnostics ---------------------------------------------------------------------------
    def diagnostic_values(self, joint: str | None = None) -> dict[str, object]:
        """The key/value pairs of the diagnostic status of ``joint`` (default: the first; also for tests).

        A reading only: the input rate is over the window since the last published diagnostics.
        """
        ch = self._channel(joint)
        now = self._clock_s()  # the node's clock: /clock under use_sim_time
        period = now - ch.diag_time
        rate = (ch.arrivals - ch.arrivals_at_diag) / period if period > 0 else 0.0
        estimator = ch.estimator
        report = estimator.gain_report
        values: dict[str, object] = {
            "joint": ch.joint,
            "input_rate_hz": rate,
            "staleness_s": self._staleness(ch, now),
            "samples": ch.arrivals,
            "estimates": ch.accepted,
            "other_joints": self._other_joints,
            "internal_errors": ch.internal_errors,
            "clock_jumps_back": self._node_clock.jumps_back,
            "resets": self._resets,
            "residual_rad_s": float(estimator.residual),
            "zone": ch.last_zone,
            "gain_check": "ok" if report.stable and report.prop1_holds else "stable only",
            "gain_check_detail": report.summary(),
            "baseline_ct": "on" if self.params.baseline.enabled else "off",
            "endpoints": "; ".join(self._endpoint_problems) or "ok",
            **aid_diagnostics(estimator),
            **ch.pipeline.output.diagnostics(),
            **self._input_report.values,
        }
        counters = ch.pipeline.counters
        for reason in SAMPLE_DROP_KEYS:
            values[f"rejected.{reason}"] = int(counters.get(reason, 0))
        for reason in REINIT_REASONS:
            values[f"reinitialised.{reason}"] = int(counters.get(reason, 0))
        for key in OTHER_COUNTERS:
            values[f"count.{key}"] = int(counters.get(key, 0))
        values["velocity_rejected"] = int(counters.get("velocity_rejected", 0))
        for reason, count in sorted(ch.malformed.items()):
            values[f"malformed.{reason}"] = int(count)
        return values

    @staticmethod
    def _staleness(ch: _Channel, now: float) -> float:
        """Seconds of the node clock since ``ch``'s last sample, to the mark (inf before the first)."""
        if ch.arrivals != ch.arrivals_at_mark:  # arrived since the last mark
            return 0.0
        return max(ch.last_arrival.age(now), 0.0)

    @staticmethod
    def _refused(ch: _Channel) -> int:
        """Samples of ``ch`` rejected or malformed so far (the sum of ``rejected.*`` and ``malformed.*``)."""
        counters = ch.pipeline.counters
        return sum(int(counters.get(r, 0)) for r in SAMPLE_DROP_KEYS) + sum(ch.malformed.values())

    @staticmethod
    def _restart_rate_window(ch: _Channel, now: float) -> None:
        """The input rate of the next diagnostics counts from ``now``."""
        ch.diag_time, ch.arrivals_at_diag = now, ch.arrivals

    def _channel(self, joint: str | None) -> _Channel:
        if joint is None:
            return self._channels[0]
        for ch in self._channels:
            if ch.joint == joint:
                return ch
        raise KeyError(f"joint {joint!r} is not served (joints: {self.joint_names})")

    def _publish_diagnostics(self) -> None:
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        self._endpoint_problems = self._endpoints.check()
        self._input_report = self._input_monitor.report(
            self._clock_s(),
            publisher_names(self, self._sub_state.topic_name),
            shared=self._other_joints > 0,
        )
        array.status = [self._status(ch) for ch in self._channels]
        self._pub_diag.publish(array)

    def _status(self, ch: _Channel) -> DiagnosticStatus:
        values = self.diagnostic_values(ch.joint)
        self._restart_rate_window(ch, self._now_s)
        stale = self._staleness(ch, self._now_s)
        rejected = self._refused(ch)
        what = f"shaft/state ({ch.joint})" if self._multi else "shaft/state"
        if not ch.last_arrival.seen and ch.arrivals == 0:
            level, text = DiagnosticStatus.STALE, f"no {what} received yet"
        elif stale > STALE_AFTER_S:
            level, text = DiagnosticStatus.WARN, f"{what} stale for {stale:.1f} s"
        else:
            level, text = DiagnosticStatus.OK, f"ok ({rejected} samples rejected or malformed so far)"
        health = ch.health.status(self._clock_s())
        if ch.internal_errors > ch.internal_errors_seen:  # the computation failed since the last status
            n = ch.internal_errors - ch.internal_errors_seen
            ch.internal_errors_seen = ch.internal_errors
            level = DiagnosticStatus.ERROR
            text = f"{n} samples failed in the estimator ({ch.last_internal_error})"
        elif health.level != OK and (ch.arrivals == 0 or health.level > diagnostic_level(level)):
            level, text = health.level, health.message  # the output stopped for a known reason
        elif self._input_report.level > diagnostic_level(level):  # rate, losses, two sources (the stamps)
            level, text = self._input_report.level, self._input_report.message
        elif self._endpoint_problems and diagnostic_level(level) in _QUIET:  # what may explain no input
            more = len(self._endpoint_problems) - 1
            level = DiagnosticStatus.WARN
            text = self._endpoint_problems[0] + (f" (and {more} more)" if more else "")
        name = f"{self.get_name()}: thrust estimator" + (f" {ch.joint}" if self._multi else "")
        return make_diagnostic_status(name, diagnostic_level(level), text, values)


def main(args: Sequence[str] | None = None) -> int:
    """Console entry point: ``ros2 run thrust_estimator estimator --ros-args --params-file FILE``."""
    return run_node(EstimatorNode, args, node_name=NODE_NAME)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
