"""Node ``thrust_estimator`` (executable ``estimator``): propeller thrust from shaft speed and motor torque.

Subscribes (BEST_EFFORT, depth 5):
- ``shaft/state`` (sensor_msgs/JointState): velocity = omega [rad/s], effort = Q_m [N m] of the
  joint ``joint_name`` (default ``propeller_shaft``; index 0 when ``name`` is empty);
- ``vessel/velocity`` (geometry_msgs/TwistStamped, linear.x = U [m/s]), only while the CT
  baseline or the speed aid is enabled (``baseline.enabled``, ``speed_aid.enabled``).

Publishes (RELIABLE, depth 10), one message per accepted ``shaft/state`` sample, each with
``header.stamp`` = the input sample's stamp (``frame_id`` empty):
- ``thrust/estimate`` (WrenchStamped): force.x = T_hat [N] (M22), torque.x = Qp_hat [N m] (M17-M18);
- ``inflow/estimate`` (TwistStamped, extension): linear.x = u_a_hat [m/s] (M23), while subscribed;
- ``thrust/estimate_ct`` (WrenchStamped, extension): force.x = the C_T baseline thrust [N] (001),
  torque.x = NaN, while the baseline is enabled and a surge speed has been received;
- ``/diagnostics`` (DiagnosticArray) at 1 Hz: input rate, staleness, rejected and malformed
  samples by reason, observer residual, thrust-map zone, gain-condition check, speed aid in use and
  the weight of the measured ratio (``speed_aid.*``, MODEL.md S7-S9).

Every key of ``config/estimator.yaml`` is a parameter (dynamically typed, so a YAML ``7`` is
accepted for a double), described by ``describe(EstimatorParams)``; a change at run time is
validated as a whole by ``EstimatorParams.from_mapping`` and refused with the ParameterError
text, keeping the running configuration.  The estimator computes from ``header.stamp`` only,
never the arrival time.

For 1 kHz input the node takes and publishes serialized messages (the small CDR codec of
``thrust_estimator.bag.codec``), skipping rclpy's per-message conversion to Python objects.
"""

from __future__ import annotations

import math
import struct
from collections import Counter
from collections.abc import Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from thrust_estimator.bag.codec import (
    pack_twist_stamped,
    pack_wrench_stamped,
    parse_joint_state,
    parse_vector_stamped,
)
from thrust_estimator.core.estimator import EstimatorParams
from thrust_estimator.core.speed_aid import aid_diagnostics, build_estimator, reconfigure_estimator
from thrust_estimator.nodes.common import (
    QOS_PUBLISHER,
    QOS_SUBSCRIBER,
    ParameterBinder,
    diagnostic_level,
    make_diagnostic_array,
    run_node,
)
from thrust_estimator.nodes.health import OutputHealth, template_literal
from thrust_estimator.nodes.parameters import JointSettings, node_parameters

__all__ = ["NODE_NAME", "EstimatorNode", "main"]

NODE_NAME = "thrust_estimator"
DROP_REASONS = ("nonfinite", "duplicate", "out_of_order")  # counted and dropped: no estimate
REINIT_REASONS = ("gap", "time_backwards")  # observer re-initialised, estimate published
DIAGNOSTIC_PERIOD_S = 1.0
STALE_AFTER_S = 1.0
REJECTION_TEXT = {"nonfinite": "{n} non-finite samples", "duplicate": "{n} duplicate stamps",
                  "out_of_order": "{n} out-of-order stamps"}  # fmt: skip
"""How the diagnostics name a dominant rejection (templates; others '{n} samples rejected (key)')."""


class EstimatorNode(Node):
    """The ``thrust_estimator`` node; ``node_kwargs`` go to ``rclpy.node.Node`` (context, overrides, ...)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(NODE_NAME, **{**ParameterBinder.NODE_OPTIONS, **node_kwargs})
        self._binder: ParameterBinder[EstimatorParams] = ParameterBinder(
            self, node_parameters(NODE_NAME), EstimatorParams.from_mapping, on_change=self._on_params
        )
        self._joint = JointSettings(**self._binder.fixed).joint_name
        self._estimator = build_estimator(self._binder.value)
        self._t0: int | None = None
        self._arrivals = 0
        self._arrivals_at_diag = 0
        self._last_arrival: float | None = None
        self._accepted = 0
        self._malformed: Counter[str] = Counter()
        self._last_zone: object = "-"
        self._health = OutputHealth("thrust/estimate")
        self._seen_counters = self._estimator.counters
        self._diag_time = self._clock_s()
        self._pub_est = self.create_publisher(WrenchStamped, "thrust/estimate", QOS_PUBLISHER)
        self._pub_ct = self.create_publisher(WrenchStamped, "thrust/estimate_ct", QOS_PUBLISHER)
        self._pub_inflow = self.create_publisher(TwistStamped, "inflow/estimate", QOS_PUBLISHER)
        self._pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", QOS_PUBLISHER)
        self._sub_state = self.create_subscription(
            JointState, "shaft/state", self._on_state, QOS_SUBSCRIBER, raw=True
        )
        self._sub_velocity: Any = None
        self._sync_velocity_subscription()
        self._timer = self.create_timer(DIAGNOSTIC_PERIOD_S, self._publish_diagnostics)

    # -- configuration -------------------------------------------------------------------------
    @property
    def params(self) -> EstimatorParams:
        """The running (validated) estimator configuration."""
        return self._binder.value

    def _on_params(self, params: EstimatorParams) -> None:
        self._estimator = reconfigure_estimator(self._estimator, params)
        self._sync_velocity_subscription()

    def _sync_velocity_subscription(self) -> None:
        enabled = bool(self.params.baseline.enabled) or bool(self.params.speed_aid.enabled)
        if enabled and self._sub_velocity is None:
            self._sub_velocity = self.create_subscription(
                TwistStamped, "vessel/velocity", self._on_velocity, QOS_SUBSCRIBER, raw=True
            )
        elif not enabled and self._sub_velocity is not None:
            self.destroy_subscription(self._sub_velocity)
            self._sub_velocity = None

    def _clock_s(self) -> float:
        return float(self.get_clock().now().nanoseconds) * 1e-9

    # -- input ---------------------------------------------------------------------------------
    def _seconds(self, stamp: int) -> float:
        """Stamp [ns] as seconds since the first stamp seen (keeps float64 resolution)."""
        if self._t0 is None:
            self._t0 = stamp
        return (stamp - self._t0) * 1e-9

    def _on_state(self, raw: bytes) -> None:
        """One serialized JointState: decode (CDR), estimate, publish serialized estimates."""
        self._arrivals += 1
        self._last_arrival = self._clock_s()
        try:
            stamp, omega, torque = parse_joint_state(raw, self._joint)
        except ValueError as err:
            self._malformed[str(err)] += 1
            self._health.reject(self._malformed_text(str(err)), self._last_arrival)
            return
        except struct.error:
            self._malformed["truncated message"] += 1
            self._health.reject("{n} truncated messages", self._last_arrival)
            return
        est = self._estimator.update(self._seconds(stamp), omega, torque)
        if est is None:
            self._health.reject(self._rejection_text(), self._last_arrival)
            return
        self._accepted += 1
        self._health.output(self._last_arrival)
        self._last_zone = est.zone
        self._pub_est.publish(pack_wrench_stamped(stamp, est.thrust, est.torque))
        if self._pub_inflow.get_subscription_count():
            self._pub_inflow.publish(pack_twist_stamped(stamp, est.u_a_hat))
        if self._sub_velocity is not None and math.isfinite(est.thrust_ct):
            self._pub_ct.publish(pack_wrench_stamped(stamp, est.thrust_ct, math.nan))

    def _malformed_text(self, error: str) -> str:
        if error == f"joint {self._joint!r} not in name":
            return "no sample for joint " + template_literal(repr(self._joint)) + " in {n} messages"
        return "{n} malformed messages (" + template_literal(error) + ")"

    def _rejection_text(self) -> str:
        """The template of the counter the last refused sample raised (OutputHealth)."""
        now = self._estimator.counters
        seen, self._seen_counters = self._seen_counters, now
        for key, count in now.items():
            if count > seen.get(key, 0) and key not in REINIT_REASONS and not key.startswith("velocity"):
                return REJECTION_TEXT.get(key, f"{{n}} samples rejected ({key})")
        return "{n} samples rejected"

    def _on_velocity(self, raw: bytes) -> None:
        try:
            stamp, values = parse_vector_stamped(raw)
        except (ValueError, struct.error):
            self._malformed["vessel/velocity: malformed"] += 1
            return
        self._estimator.update_velocity(self._seconds(stamp), values[0])

    # -- diagnostics ---------------------------------------------------------------------------
    def diagnostic_values(self) -> dict[str, object]:
        """The key/value pairs of the diagnostic status (also used by tests)."""
        now = self._clock_s()  # the node's clock: /clock under use_sim_time
        period = now - self._diag_time  # <= 0 once the clock jumped back: no rate this time
        rate = (self._arrivals - self._arrivals_at_diag) / period if period > 0 else 0.0
        self._diag_time, self._arrivals_at_diag = now, self._arrivals
        stale = math.inf if self._last_arrival is None else max(now - self._last_arrival, 0.0)
        report = self._estimator.gain_report
        values: dict[str, object] = {
            "input_rate_hz": rate,
            "staleness_s": stale,
            "samples": self._arrivals,
            "estimates": self._accepted,
            "residual_rad_s": float(self._estimator.residual),
            "zone": self._last_zone,
            "gain_check": "ok" if report.stable and report.prop1_holds else "stable only",
            "gain_check_detail": report.summary(),
            "baseline_ct": "on" if self.params.baseline.enabled else "off",
            **aid_diagnostics(self._estimator),
        }
        counters = self._estimator.counters
        for reason in DROP_REASONS:
            values[f"rejected.{reason}"] = int(counters.get(reason, 0))
        for reason in REINIT_REASONS:
            values[f"reinitialised.{reason}"] = int(counters.get(reason, 0))
        values["velocity_rejected"] = int(counters.get("velocity_rejected", 0))
        for reason, count in sorted(self._malformed.items()):
            values[f"malformed.{reason}"] = int(count)
        return values

    def _publish_diagnostics(self) -> None:
        values = self.diagnostic_values()
        stale = float(str(values["staleness_s"]))
        rejected = sum(int(str(v)) for k, v in values.items() if k.startswith(("rejected.", "malformed.")))
        if self._last_arrival is None:
            level, text = DiagnosticStatus.STALE, "no shaft/state received yet"
        elif stale > STALE_AFTER_S:
            level, text = DiagnosticStatus.WARN, f"shaft/state stale for {stale:.1f} s"
        else:
            level, text = DiagnosticStatus.OK, f"ok ({rejected} samples rejected or malformed so far)"
        health = self._health.status(self._clock_s())
        if self._last_arrival is not None and health.level > diagnostic_level(level):
            level, text = health.level, health.message  # the output stopped for a known reason
        stamp = self.get_clock().now().to_msg()
        name = f"{self.get_name()}: thrust estimator"
        self._pub_diag.publish(make_diagnostic_array(stamp, name, level, text, values))


def main(args: Sequence[str] | None = None) -> int:
    """Console entry point: ``ros2 run thrust_estimator estimator --ros-args --params-file FILE``."""
    return run_node(EstimatorNode, args, node_name=NODE_NAME)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
