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
:data:`DIAGNOSED_KEYS` (estimate out, the condition counted).
"""

from __future__ import annotations

from typing import Final

from thrust_estimator.core.estimator import DROP_KEYS, Estimate
from thrust_estimator.core.smoothing import OutputFilter
from thrust_estimator.core.speed_aid import AnyEstimator
from thrust_estimator.core.timestamps import StampSeconds

__all__ = ["DIAGNOSED_KEYS", "NEGATIVE_STAMP", "REINIT_KEYS", "SAMPLE_DROP_KEYS", "SamplePipeline"]

NEGATIVE_STAMP: Final = "negative_stamp"
"""Counter of the samples whose header stamp is negative (rejected before the estimator)."""

SAMPLE_DROP_KEYS: Final = (*DROP_KEYS, NEGATIVE_STAMP)
"""Counters of a sample that gives no estimate: the estimator's drops and ``negative_stamp``."""

REINIT_KEYS: Final = ("gap", "time_backwards", "spike_restart")
"""Counters of a sample that restarts the observer (its estimate is given)."""

DIAGNOSED_KEYS: Final = ("stuck", "clamped")
"""Counters of a condition of a sample whose estimate is given."""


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
