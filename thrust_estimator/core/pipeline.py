"""The estimator's per-sample path, shared by the node and replay (no rclpy): stamps [ns] in, estimates out.

:class:`SamplePipeline` takes each decoded ``shaft/state`` sample as an integer-nanosecond
stamp, omega [rad/s] and Q_m [N m]; a negative stamp is rejected and counted
(``negative_stamp``: a bag cannot hold it as a log time, so the node refuses it too); every
other sample goes to the estimator's ``update`` at its stamp in seconds since the first stamp
(:class:`~thrust_estimator.core.timestamps.StampSeconds`, shared with the ``vessel/velocity``
samples), which classifies the stamp once and returns the estimate or None.  Each estimate is
then noted by the pipeline's :class:`~thrust_estimator.core.smoothing.OutputFilter`
(:attr:`SamplePipeline.output`: the smoothed T_hat and Qp_hat of ``thrust/estimate_smoothed`` in
its ``thrust``/``torque`` when ``output.smoothing_time_constant`` > 0, and the noise of T_hat).
The node (``nodes/estimator.py``) and replay (``runs/replay.py``) both call it, so a bag played
into the node gives replay's estimates, smoothed estimates and counters by construction.

The counters (:attr:`SamplePipeline.counters`) are the estimator's
(:data:`~thrust_estimator.core.estimator.COUNTER_KEYS`) and ``negative_stamp``, grouped once:
:data:`SAMPLE_DROP_KEYS` (no estimate), :data:`REINIT_KEYS` (observer restarted, estimate out),
:data:`DIAGNOSED_KEYS` (estimate out, the condition counted).  :data:`REJECTION_TEXT` words a
dominant rejection in both nodes' diagnostics.

:class:`ControllerPipeline` is the controller node's shaft-sample path on the same terms: a
negative stamp (``negative_stamp``) or a non-finite omega (``nonfinite``) is rejected and
counted, every other sample goes to
:meth:`~thrust_estimator.core.input_policy.ControllerInput.state` (the stamp rules of
:class:`~thrust_estimator.core.input_policy.StampPolicy`), which gives the controller's action;
its counters (:data:`CONTROLLER_COUNTER_KEYS`) carry the estimator's names, grouped as
:data:`CONTROLLER_DROP_KEYS` (no command), :data:`CONTROLLER_REINIT_KEYS` (the controller
restarted or resumed from the sample) and ``duplicate`` (the last command repeated).  The
speed-reading plausibility test is the controller's own (``spike_omega``, the estimator's
:class:`~thrust_estimator.core.plausibility.SpeedResidualTest` and range/rate bounds).
"""

from __future__ import annotations

import math
from typing import Final

from thrust_estimator.core.estimator import DROP_KEYS, Estimate
from thrust_estimator.core.input_policy import ControllerInput
from thrust_estimator.core.smoothing import OutputFilter
from thrust_estimator.core.speed_aid import AnyEstimator
from thrust_estimator.core.surge import SurgeSpeed
from thrust_estimator.core.timestamps import StampSeconds

__all__ = [
    "CONTROLLER_COUNTER_KEYS",
    "CONTROLLER_DROP_KEYS",
    "CONTROLLER_REINIT_KEYS",
    "DIAGNOSED_KEYS",
    "NEGATIVE_STAMP",
    "NONFINITE",
    "REINIT_KEYS",
    "REJECTION_TEXT",
    "SAMPLE_DROP_KEYS",
    "ControllerPipeline",
    "SamplePipeline",
    "rejection_text",
]

NEGATIVE_STAMP: Final = "negative_stamp"
"""Counter of the samples whose header stamp is negative (rejected before the estimator)."""

SAMPLE_DROP_KEYS: Final = (*DROP_KEYS, NEGATIVE_STAMP)
"""Counters of a sample that gives no estimate: the estimator's drops and ``negative_stamp``."""

REINIT_KEYS: Final = ("gap", "time_backwards", "spike_restart")
"""Counters of a sample that restarts the observer (its estimate is given)."""

DIAGNOSED_KEYS: Final = ("stuck", "clamped")
"""Counters of a condition of a sample whose estimate is given."""

NONFINITE: Final = "nonfinite"
"""Counter of the samples with a non-finite reading (one of the estimator's drops)."""

CONTROLLER_DROP_KEYS: Final = (NONFINITE, NEGATIVE_STAMP)
"""Counters of a shaft sample the controller refuses (no command from it)."""

CONTROLLER_REINIT_KEYS: Final = ("time_backwards", "gap")
"""Counters of a shaft sample the controller restarts (stamp back) or resumes (stamp gap) from."""

CONTROLLER_COUNTER_KEYS: Final = (
    "accepted",
    *CONTROLLER_DROP_KEYS,
    *CONTROLLER_REINIT_KEYS,
    "duplicate",
    "velocity_accepted",
    "velocity_rejected",
)
"""Keys of :attr:`ControllerPipeline.counters` (``duplicate``: the last command repeated;
``velocity_*``: the surge speeds taken and refused, as the estimator's)."""

REJECTION_TEXT: Final = {
    NONFINITE: "{n} non-finite samples",
    "duplicate": "{n} duplicate stamps",
    "out_of_order": "{n} out-of-order stamps",
}
"""How the diagnostics name a dominant rejection (OutputHealth templates; any other key:
``'{n} samples rejected (<key>)'``, :func:`rejection_text`)."""


def rejection_text(key: str) -> str:
    """The OutputHealth template of a sample refused for ``key``."""
    return REJECTION_TEXT.get(key, f"{{n}} samples rejected ({key})")


class SamplePipeline:
    """One joint's per-sample path: ``state`` for each shaft sample, ``velocity`` for each surge speed.

    ``seconds`` converts stamps [ns] to seconds since the first one; give the same instance to
    the pipelines of one node (one time origin for every joint and the velocity input).
    ``output``: the smoothed estimate and the noise of T_hat (default: ``OutputFilter()``, off).
    """

    __slots__ = ("estimator", "negative_stamps", "output", "seconds")

    def __init__(
        self,
        estimator: AnyEstimator,
        seconds: StampSeconds | None = None,
        output: OutputFilter | None = None,
    ) -> None:
        self.estimator = estimator
        self.seconds = StampSeconds() if seconds is None else seconds
        self.output = OutputFilter() if output is None else output
        self.negative_stamps = 0

    def state(self, stamp_ns: int, omega: float, torque: float) -> Estimate | None:
        """The estimate of one shaft sample, or None when it is rejected (and counted).

        An estimate is noted by :attr:`output`: when ``output.smoothing`` its ``thrust`` and
        ``torque`` are then the smoothed T_hat [N] and Qp_hat [N m] at ``stamp_ns``.
        """
        if stamp_ns < 0:
            self.negative_stamps += 1
            return None
        est = self.estimator.update(self.seconds(stamp_ns), omega, torque)
        if est is not None:
            self.output.note(stamp_ns, est.thrust, est.torque, est.reinitialised)
        return est

    def reset(self) -> None:
        """The estimator and the output filter forget their state (counters stay)."""
        self.estimator.reset()
        self.output.reset()

    def velocity(self, stamp_ns: int, surge_speed: float) -> bool:
        """One ``vessel/velocity`` sample U [m/s]; True when the estimator took it."""
        return self.estimator.update_velocity(self.seconds(stamp_ns), surge_speed)

    @property
    def counters(self) -> dict[str, int]:
        """A copy of the counters: the estimator's and :data:`NEGATIVE_STAMP`."""
        counters = self.estimator.counters
        counters[NEGATIVE_STAMP] = self.negative_stamps
        return counters


class ControllerPipeline:
    """The controller node's per-sample path: ``state`` for each shaft sample, ``velocity`` for
    each surge speed (held in :attr:`surge` at its arrival)."""

    __slots__ = ("_counts", "input", "refusal", "surge")

    def __init__(self, controller_input: ControllerInput) -> None:
        self.input = controller_input
        """The stamp and silence rules; the node replaces it when its clock goes back."""
        self.surge = SurgeSpeed()
        """The last accepted surge speed U [m/s] at its arrival [ns]."""
        self._counts = dict.fromkeys(CONTROLLER_COUNTER_KEYS, 0)
        self.refusal = ""
        """The counter of the last refused sample ('' before the first)."""

    def state(
        self, stamp_ns: int, omega: float, arrival_ns: int, have_output: bool
    ) -> tuple[str, float] | None:
        """``(action, dt)`` of :meth:`ControllerInput.state` for a shaft sample (stamp [ns], omega
        [rad/s], taken at ``arrival_ns`` on the node clock), or None when it is refused (and counted)."""
        counts = self._counts
        if stamp_ns < 0:
            counts[NEGATIVE_STAMP] += 1
            self.refusal = NEGATIVE_STAMP
            return None
        if not math.isfinite(omega):
            counts[NONFINITE] += 1
            self.refusal = NONFINITE
            return None
        inp = self.input
        action = inp.state(stamp_ns, arrival_ns, have_output)
        kind = inp.kind
        if kind in counts:
            counts[kind] += 1
        if action[0] != "repeat":
            counts["accepted"] += 1
        return action

    def velocity(self, arrival_ns: int, surge_speed: float) -> bool:
        """One surge speed U [m/s] taken at ``arrival_ns``: held when finite (True), else counted."""
        if math.isfinite(surge_speed):
            self.surge.set(arrival_ns, surge_speed)
            self._counts["velocity_accepted"] += 1
            return True
        self._counts["velocity_rejected"] += 1
        return False

    @property
    def counters(self) -> dict[str, int]:
        """A copy of the counters (keys :data:`CONTROLLER_COUNTER_KEYS`)."""
        return dict(self._counts)

    @property
    def refused(self) -> int:
        """Samples refused so far (the sum of :data:`CONTROLLER_DROP_KEYS`)."""
        counts = self._counts
        return sum(counts[k] for k in CONTROLLER_DROP_KEYS)
