"""The thrust estimator of 001: observer (M17–M18) + thrust map (M19–M23) + baselines.

:class:`ThrustEstimator` takes one ``shaft/state`` sample at a time (stamp [s], omega [rad/s],
motor torque Q_m [N m]) and returns an :class:`Estimate` computed from its stamp only (a replay at
any speed gives the same estimates); the input policy (non-finite, duplicate, out-of-order, time
backwards, gap; each counted in :attr:`ThrustEstimator.counters`, keys :data:`COUNTER_KEYS`) is
:class:`~thrust_estimator.core.input_policy.StampPolicy`; physically impossible samples
(``spike_omega``, ``spike_torque``: :class:`~thrust_estimator.core.input_policy.SpikeFilter`,
docs/estimator.md "Input faults") are dropped, T_hat and Qp_hat are clamped to the range the shaft
and the thrust map allow at ``input.max_speed`` (``clamped``), and a frozen speed reading is
diagnosed (``stuck``, :attr:`ThrustEstimator.stuck`); a re-initialisation sets omega_hat = omega
and Qp_hat = R_gb Q_m - Q_f(omega) (M11 at rest).  The baselines of 001 §VI: ``thrust_static``
(K_T(0), measured omega) and ``thrust_ct`` (001's T_pCT from u_a = (1 - w) U, M5, through C_T:
M6–M10, interpolated across the uncovered beta arcs, :mod:`~thrust_estimator.core.beta_arcs`).
Parameters: :class:`EstimatorParams` (config/estimator.yaml layout).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from statistics import median
from typing import Any, NamedTuple

from thrust_estimator.core.beta_arcs import arc_ct, uncovered_arcs
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.input_policy import DROPPED, SpeedBounds, SpikeFilter, StampPolicy
from thrust_estimator.core.observer import (
    MAX_SUBSTEPS,
    GainReport,
    Observer,
    ShaftObserverGains,
    check_gains,
)
from thrust_estimator.core.plausibility import MAD_TO_SIGMA, ShaftSampleTest, extrapolated_speed
from thrust_estimator.core.propeller import OpenWaterPropeller, advance_ratio_of
from thrust_estimator.core.series import expand_propeller
from thrust_estimator.core.shaft import Shaft
from thrust_estimator.core.smoothing import OutputParams
from thrust_estimator.core.speed_aid_params import SpeedAidParams
from thrust_estimator.core.surge import SurgeSpeed, wake_advance_speed
from thrust_estimator.core.thrust_map import CurveMap, ThrustMap, ThrustMapParams
from thrust_estimator.core.validation import build_section, check_fields, param, param_mapping, section

__all__ = [
    "COUNTER_KEYS",
    "DROP_KEYS",
    "BaselineParams",
    "Estimate",
    "EstimatorParams",
    "InputParams",
    "ThrustEstimator",
    "output_limits",
]

COUNTER_KEYS: tuple[str, ...] = (
    "accepted",
    "nonfinite",
    "duplicate",
    "out_of_order",
    "time_backwards",
    "gap",
    "spike_omega",
    "spike_torque",
    "spike_restart",
    "stuck",
    "clamped",
    "velocity_accepted",
    "velocity_rejected",
)
"""Keys of :attr:`ThrustEstimator.counters`."""

DROP_KEYS: tuple[str, ...] = ("nonfinite", "duplicate", "out_of_order", "spike_omega", "spike_torque")
"""The keys of :data:`COUNTER_KEYS` that count a dropped sample (:meth:`ThrustEstimator.update`
returned None); a test holds this against the estimator's behaviour."""


@dataclass(frozen=True, slots=True)
class InputParams(SpeedBounds):
    """Input-stream rules (YAML ``input.*``; :class:`~thrust_estimator.core.input_policy.StampPolicy`,
    the speed bounds of :class:`~thrust_estimator.core.input_policy.SpeedBounds`)."""

    max_gap: float = param(
        0.1, doc="longest stamp step before the observer re-initialises", unit="s", low=0.0, low_open=True
    )
    max_backstep: float = param(
        1.0,
        doc="stamp step back up to which a sample is out of order (dropped); further: re-initialise",
        unit="s",
        low=0.0,
        low_open=True,
    )
    max_motor_torque: float = param(
        math.inf,
        doc="largest possible |Q_m|; beyond: spike_torque (.inf: off)",
        unit="N m",
        low=0.0,
        low_open=True,
        high=math.inf,
    )
    stuck_samples: int = param(
        0,
        doc="bit-identical omega readings in a row diagnosed (not rejected) as a stuck sensor (0: off)",
        kind="int",
        low=0.0,
    )
    spike_torque_floor: float = param(
        0.5, doc="floor of the dynamic test's motor-torque jump bound", unit="N m", low=0.0, low_open=True
    )

    def __post_init__(self) -> None:
        check_fields(self)


@dataclass(frozen=True, slots=True)
class BaselineParams:
    """The CT baseline (YAML ``baseline.*``, 001 §VI-C): u_a = (1 - w) U (M5) through C_T (M6–M10)."""

    enabled: bool = param(True, doc="compute the C_T baseline thrust_ct from vessel/velocity", kind="bool")
    wake_fraction: float = param(
        0.0,
        doc="C_T baseline wake fraction w for U >= 0, u_a = (1 - w) U (M5)",
        unit="-",
        low=0.0,
        high=1.0,
        high_open=True,
    )
    wake_fraction_reverse: float = param(
        0.0, doc="wake fraction of the C_T baseline for U < 0", unit="-", low=0.0, high=1.0, high_open=True
    )
    max_age: float = param(
        0.5, doc="oldest surge speed (by stamp) the C_T baseline uses", unit="s", low=0.0, low_open=True
    )

    def __post_init__(self) -> None:
        check_fields(self)


_REQUIRED = ("propeller", "shaft", "observer")


@dataclass(frozen=True, slots=True)
class EstimatorParams:
    """Everything the estimator needs, validated (a bad value raises ParameterError naming its YAML path).

    The sections follow the ``ros__parameters`` layout of config/estimator.yaml; the observer
    gains are checked against the shaft (:func:`~thrust_estimator.core.observer.check_gains`) and
    explicit zones against the tables.  ``four_quadrant`` (YAML ``propeller.four_quadrant.{a_t,
    b_t, a_q, b_q}``, optional) gives the CT baseline C_T from the Fourier series (M9) instead of
    the tables (M10).
    """

    propeller: OpenWaterPropeller = section(OpenWaterPropeller, doc="open-water tables (M2-M3)")
    shaft: Shaft = section(Shaft, doc="shaft inertia, gear and friction (M11-M12)")
    observer: ShaftObserverGains = section(ShaftObserverGains, doc="observer gains (M17-M18)")
    input: InputParams = section(InputParams, doc="input-stream rules", default_factory=InputParams)
    thrust_map: ThrustMapParams = section(
        ThrustMapParams, doc="thrust map settings (M19-M23)", default_factory=ThrustMapParams
    )
    baseline: BaselineParams = section(BaselineParams, doc="C_T baseline", default_factory=BaselineParams)
    speed_aid: SpeedAidParams = section(
        SpeedAidParams, doc="speed-aided thrust map (S1-S14, extension)", default_factory=SpeedAidParams
    )
    output: OutputParams = section(
        OutputParams, doc="smoothed estimate and noise of T_hat (extension)", default_factory=OutputParams
    )
    four_quadrant: FourQuadrantPropeller | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.four_quadrant is not None and not isinstance(self.four_quadrant, FourQuadrantPropeller):
            raise ParameterError(
                "propeller.four_quadrant", self.four_quadrant, "must be a FourQuadrantPropeller"
            )
        check_gains(self.shaft, self.observer)
        longest = MAX_SUBSTEPS * self.observer.max_substep  # a sample's cost is bounded
        if self.input.max_gap > longest:
            rule = f"must be <= {MAX_SUBSTEPS} observer.max_substep = {longest:g}"
            raise ParameterError("input.max_gap", self.input.max_gap, rule)
        ThrustMap(self.propeller, self.thrust_map)  # validates explicit zones

    @property
    def max_substep(self) -> float:
        """The observer's longest integration sub-step [s] (``observer.max_substep``)."""
        return self.observer.max_substep

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> EstimatorParams:
        """Build from the nested ``ros__parameters`` mapping (INTERFACE.md layout + extensions).

        Required: ``propeller``, ``shaft``, ``observer``; optional:
        ``observer.max_substep``, ``input``, ``thrust_map``, ``baseline``,
        ``speed_aid``, ``output``, ``propeller.four_quadrant``.  Other top-level keys (e.g. ROS node
        settings) are ignored; unknown keys inside the estimator's sections are refused.
        """
        if not isinstance(data, Mapping):
            raise ParameterError("thrust_estimator.ros__parameters", data, "must be a mapping")
        for key in _REQUIRED:
            if key not in data:
                raise ParameterError(key, None, "is required")
        own = {f.name for f in fields(cls)} - {"four_quadrant"}
        sections = {k: v for k, v in data.items() if k in own}
        prop = sections["propeller"] = expand_propeller(data["propeller"], "propeller", "tables")
        if isinstance(prop, Mapping) and "four_quadrant" in prop:
            sections["propeller"] = {k: v for k, v in prop.items() if k != "four_quadrant"}
            if prop["four_quadrant"] is not None:
                sections["four_quadrant"] = FourQuadrantPropeller.from_mapping(prop, "propeller")
        return build_section(cls, sections, "", {"shaft": Shaft.from_mapping})

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping` (plain lists and floats)."""
        out = param_mapping(self)
        if self.four_quadrant is not None:  # not a section: its series sits under propeller
            out["propeller"]["four_quadrant"] = self.four_quadrant.to_mapping()["four_quadrant"]
        return out


class Estimate(NamedTuple):
    """One estimate, for the ``shaft/state`` sample of the same ``stamp`` [s].

    ``thrust`` T_hat [N] (M22), ``torque`` Qp_hat [N m] (M18), ``omega_hat``
    [rad/s] (M17), ``j_hat`` [-] (M20), ``u_a_hat`` [m/s] (M23), ``zone`` 1/2/3
    of the thrust map, ``thrust_ct`` [N] (001's T_pCT, NaN when off / no fresh
    surge speed), ``thrust_static`` [N] (static map), ``residual`` omega -
    omega_hat [rad/s], ``reinitialised`` True when the observer was (re)started
    at this sample.  A NamedTuple (immutable, built once a sample at a fraction of the cost of a
    frozen dataclass).
    """

    stamp: float
    thrust: float
    torque: float
    omega_hat: float
    j_hat: float
    u_a_hat: float
    zone: int
    thrust_ct: float
    thrust_static: float
    residual: float
    reinitialised: bool


_new_tuple = tuple.__new__
"""Builds an :class:`Estimate` from its fields in order without the Python-level ``__new__``."""


def output_limits(propeller: OpenWaterPropeller, max_speed: float) -> tuple[float, float]:
    """(T_max [N], Qp_max [N m]) at |omega| <= ``max_speed`` [rad/s]: the largest |K_T|, |K_Q| of the
    tables (M2-M3), T_max = max|K_T| rho D^4 omega_max^2 / (4 pi^2), Qp_max likewise with K_Q, D^5."""
    if not math.isfinite(max_speed):
        return math.inf, math.inf
    kt = max(float(abs(x)) for table in (propeller.forward, propeller.reverse) for x in table.kt)
    kq = max(float(abs(x)) for table in (propeller.forward, propeller.reverse) for x in table.kq)
    # max_speed * max_speed, not ** 2: a bound beyond sqrt(max float) gives inf (no bound), not OverflowError
    c = propeller.water_density * propeller.diameter**4 * (max_speed * max_speed) / (4.0 * math.pi**2)
    return kt * c, kq * c * propeller.diameter


class _Baselines:
    """Static map and CT baseline (001 §VI; M2, M5–M10 and the uncovered-arc interpolation)."""

    __slots__ = (
        "_a0",
        "_arcs",
        "_d",
        "_fq",
        "_fwd",
        "_kt0_f",
        "_kt0_r",
        "_range_f",
        "_range_r",
        "_rev",
        "_rho",
        "_static_c",
        "static_fwd",
        "static_rev",
    )

    def __init__(self, params: EstimatorParams, tmap: ThrustMap) -> None:
        prop = params.propeller
        self._d = prop.diameter
        self._rho = prop.water_density
        self._a0 = math.pi * self._d**2 / 4.0
        self._fwd: CurveMap = tmap.forward
        self._rev: CurveMap = tmap.reverse
        self._kt0_f = tmap.forward.kt_at(0.0)
        self._kt0_r = tmap.reverse.kt_at(0.0)
        self._static_c = self._rho * self._d**4 / (4.0 * math.pi**2)
        # K_T(0) rho D^4 / (4 pi^2) per direction: static(omega) = static_* |omega| omega, bit for bit
        self.static_fwd = self._kt0_f * self._static_c
        self.static_rev = self._kt0_r * self._static_c
        self._fq = params.four_quadrant
        self._arcs = uncovered_arcs(prop)
        # (J range of the table, J nodes, K_T nodes) per direction, as plain floats for ct_fast
        self._range_f = (self._fwd.table.j_min, self._fwd.table.j_max, self._fwd._j, self._fwd._kt)
        self._range_r = (self._rev.table.j_min, self._rev.table.j_max, self._rev._j, self._rev._kt)

    def static(self, omega: float) -> float:
        kt0 = self._kt0_f if omega >= 0.0 else self._kt0_r
        return kt0 * self._static_c * abs(omega) * omega

    def ct(self, u_a: float, omega: float) -> float:
        d = self._d
        tip = 0.35 * d * omega  # 0.7 R omega
        vr2 = u_a * u_a + tip * tip
        if vr2 == 0.0:
            return 0.0
        if self._fq is not None:
            ct = self._fq.ct(math.atan2(u_a, tip))
            return ct * 0.5 * self._rho * vr2 * self._a0
        if omega != 0.0:
            cm = self._fwd if omega > 0.0 else self._rev
            j = advance_ratio_of(u_a, omega, d)
            if cm.table.j_min <= j <= cm.table.j_max:
                # inside the table: exactly K_T(J) rho D^4 |omega| omega / (4 pi^2)
                return cm.kt_at(j) * self._static_c * abs(omega) * omega
        ct = arc_ct(self._arcs, math.atan2(u_a, tip))
        return ct * 0.5 * self._rho * vr2 * self._a0

    def ct_fast(self, u_a: float, omega: float) -> float:
        """:meth:`ct` bit for bit, its usual case (tables, J inside them) inlined: M4, K_T(J) of
        :meth:`CurveMap.kt_at` and M2 (test/core/test_estimator_fast.py holds the two equal)."""
        if self._fq is not None or omega == 0.0:
            return self.ct(u_a, omega)
        tip = 0.35 * self._d * omega
        if u_a * u_a + tip * tip == 0.0:
            return 0.0
        j_lo, j_hi, js, kts = self._range_f if omega > 0.0 else self._range_r
        j = 2.0 * math.pi * u_a / (omega * self._d)  # advance_ratio_of
        if not j_lo <= j <= j_hi:
            return self.ct(u_a, omega)
        if j <= js[0]:
            kt = kts[0]
        elif j >= js[-1]:
            kt = kts[-1]
        else:
            i = bisect.bisect_right(js, j) - 1
            x0 = js[i]
            kt = kts[i] + (j - x0) / (js[i + 1] - x0) * (kts[i + 1] - kts[i])
        return kt * self._static_c * abs(omega) * omega


class ThrustEstimator:
    """Observer + thrust map + baselines over a stream of samples (see the module docstring).

    ``ThrustEstimator(params)``; :meth:`update` per ``shaft/state`` sample,
    :meth:`update_velocity` per surge-speed sample.  Not thread-safe.
    """

    __slots__ = (
        "_baselines",
        "_counters",
        "_dyn",
        "_fast",
        "_held",
        "_limits",
        "_map",
        "_observer",
        "_params",
        "_same",
        "_spikes",
        "_stamps",
        "_surge",
        "last_estimate",
    )

    def __init__(self, params: EstimatorParams) -> None:
        if not isinstance(params, EstimatorParams):
            raise ParameterError("params", params, "must be EstimatorParams")
        self._params = params
        self._observer = Observer(params.shaft, params.observer, params.max_substep)
        self._map = ThrustMap(params.propeller, params.thrust_map)
        self._baselines = _Baselines(params, self._map)
        self._counters = dict.fromkeys(COUNTER_KEYS, 0)
        self._stamps = StampPolicy(params.input.max_gap, params.input.max_backstep)
        self._spikes = SpikeFilter()
        inp = params.input
        self._dyn = ShaftSampleTest(
            inp.spike_sigmas,
            inp.spike_omega_floor,
            inp.spike_torque_floor,
            inp.spike_max_time,
            params.shaft.gear_ratio,
            params.shaft.inertia,
        )
        # the observer state before a sample whose torque is held:
        # (omega_in, qm_in, omega_hat, torque_hat, residual, dt, omega, slope, Q_bar) before it
        self._held: tuple[float, float, float, float, float, float, float, float, float] | None = None
        self._limits = (math.inf, math.inf)
        self._configure_input(params)
        self._same = 0
        self._surge = SurgeSpeed()
        self.last_estimate: Estimate | None = None

    # -- configuration -----------------------------------------------------
    @property
    def params(self) -> EstimatorParams:
        """The parameters in use."""
        return self._params

    @property
    def gain_report(self) -> GainReport:
        """Stability / Proposition 1 report of the observer gains."""
        return self._observer.report

    @property
    def thrust_map(self) -> ThrustMap:
        """The thrust map in use (zones: ``.forward.zone2``, ``.reverse.zone2``)."""
        return self._map

    @property
    def observer(self) -> Observer:
        """The observer (state ``omega_hat``, ``torque_hat``)."""
        return self._observer

    def reconfigure(self, params: EstimatorParams) -> None:
        """Use new parameters, keeping the observer state, the last stamp, surge speed and counters.

        ``params`` is already validated (it is an EstimatorParams); nothing
        changes if building the new parts fails.
        """
        if not isinstance(params, EstimatorParams):
            raise ParameterError("params", params, "must be EstimatorParams")
        new_map = ThrustMap(params.propeller, params.thrust_map)
        new_base = _Baselines(params, new_map)
        self._observer.reconfigure(params.shaft, params.observer, params.max_substep)
        self._stamps.max_gap = params.input.max_gap
        self._stamps.max_backstep = params.input.max_backstep
        self._map = new_map
        self._baselines = new_base
        self._params = params
        self._configure_input(params)

    def _configure_input(self, params: EstimatorParams) -> None:
        inp = params.input
        inp.apply(self._spikes)
        self._dyn.configure(
            inp.spike_sigmas, inp.spike_omega_floor, inp.spike_torque_floor, inp.spike_max_time
        )
        self._limits = output_limits(params.propeller, params.input.max_speed)
        # the constants of update's fast form
        self._fast = (
            inp.max_motor_torque,
            inp.max_gap,
            inp.stuck_samples,
            params.propeller.water_density,
            *self._limits,
        )

    @property
    def output_limits(self) -> tuple[float, float]:
        """(T_max [N], Qp_max [N m]): |T_hat| and |Qp_hat| are clamped to these (:func:`output_limits`)."""
        return self._limits

    @property
    def stuck(self) -> bool:
        """True while omega has read bit-identical for ``input.stuck_samples`` samples or more."""
        n = self._params.input.stuck_samples
        return n > 0 and self._same >= n

    def reset(self) -> None:
        """Forget the state (observer, last stamp, surge speed); counters are kept."""
        self._observer.reset()
        self._stamps.reset()
        self._spikes.reset()
        self._held = None
        self._same = 0
        self._surge.reset()
        self.last_estimate = None

    # -- state -------------------------------------------------------------
    @property
    def counters(self) -> dict[str, int]:
        """A copy of the counters (keys :data:`COUNTER_KEYS`)."""
        return dict(self._counters)

    @property
    def residual(self) -> float:
        """omega - omega_hat at the last accepted sample [rad/s] (0 right after a (re)start)."""
        return self._observer.residual

    @property
    def last_stamp(self) -> float:
        """Stamp of the last accepted sample [s] (NaN before the first)."""
        last = self._stamps.last_stamp
        return math.nan if last is None else float(last)

    # -- inputs ------------------------------------------------------------
    def update_velocity(self, stamp_s: float, surge_speed: float) -> bool:
        """Store the surge speed U [m/s] at ``stamp_s`` [s] for the CT baseline; False if refused."""
        try:
            t = float(stamp_s)
            u = float(surge_speed)
        except (TypeError, ValueError):
            self._counters["velocity_rejected"] += 1
            return False
        if not (math.isfinite(t) and math.isfinite(u)):
            self._counters["velocity_rejected"] += 1
            return False
        self._surge.set(t, u)
        self._counters["velocity_accepted"] += 1
        return True

    def update(self, stamp_s: float, omega: float, motor_torque: float) -> Estimate | None:
        """Process one sample: stamp [s], omega [rad/s], motor torque Q_m [N m].

        Returns the Estimate for this stamp, or None when the sample was dropped
        (the reason is counted, see the module docstring).

        The per-sample form: the usual sample (float inputs, a step within ``input.max_gap``, a
        plausible omega, no torque jump held or starting, a residual inside the bound) runs with
        the stamp classification, the spike and dynamic tests and the estimate inlined; every
        other sample goes to :meth:`update_reference`, the plain form, before any state changes.
        Both give the same estimates, counters and state bit for bit
        (test/core/test_estimator_fast.py holds them on random streams).
        """
        if type(stamp_s) is not float or type(omega) is not float or type(motor_torque) is not float:
            return self.update_reference(stamp_s, omega, motor_torque)
        obs = self._observer
        stamps = self._stamps
        last = stamps._last
        t, w, qm = stamp_s, omega, motor_torque
        max_qm, max_gap, stuck_n, rho, t_max, q_max = self._fast
        # finite (x - x is NaN for inf and NaN), |Q_m| in range, a step of the observer
        if (
            last is None
            or not obs._init
            or t - t != 0.0
            or w - w != 0.0
            or qm - qm != 0.0
            or abs(qm) > max_qm
        ):
            return self.update_reference(t, w, qm)
        dt = t - last  # StampPolicy.peek, scale 1
        if not 0.0 < dt <= max_gap:
            return self.update_reference(t, w, qm)
        spikes = self._spikes
        w_last = spikes._last
        if abs(w) > spikes.max_abs or (
            w_last == w_last and not abs(w - w_last) <= spikes.max_rate * dt + 2.0 * spikes.noise
        ):
            return self.update_reference(t, w, qm)
        dyn = self._dyn
        if dyn.sigmas - dyn.sigmas == 0.0:  # the dynamic test is on (finite sigmas)
            if self._held is not None:
                return self.update_reference(t, w, qm)
            q_last = dyn.q_last
            sigmas = dyn.sigmas
            ts = dyn.torque_scale
            q_med = median(dyn._torques)  # ShaftSampleTest.q_median (never empty here)
            d_q = qm - q_med
            if abs(d_q) > sigmas * (MAD_TO_SIGMA * ts.median) + dyn.torque_floor:  # a jump: held
                return self.update_reference(t, w, qm)
            os_ = dyn.omega_scale
            thr = sigmas * (MAD_TO_SIGMA * os_.median) + dyn.omega_floor
            slope = dyn.slope
            if slope != slope:  # no slope yet: residuals 0
                r = r_scale = 0.0
            else:
                # (D1) at the Q_bar of the last accepted torque and of the recent median
                w_b, qbar_b = dyn.omega_last, dyn.q_bar
                rgb, jm = dyn.gear_ratio, dyn.inertia
                q_a = 0.5 * (q_last + qm)
                q_b = 0.5 * (q_med + qm)
                r_scale = w - (w_b + dt * (slope + rgb * (q_a - qbar_b) / jm))
                if q_a == q_b:
                    r = r_scale
                else:
                    lo, hi = (q_a, q_b) if q_a <= q_b else (q_b, q_a)
                    r1 = r_scale if lo == q_a else w - (w_b + dt * (slope + rgb * (lo - qbar_b) / jm))
                    r2 = r_scale if hi == q_a else w - (w_b + dt * (slope + rgb * (hi - qbar_b) / jm))
                    r = 0.0 if r1 * r2 <= 0.0 else r1 if abs(r1) <= abs(r2) else r2
            if abs(r) > thr:  # rejected: the reference counts it and decides on a restart
                return self.update_reference(t, w, qm)
            # RobustScale.update(d_q) of the torque scale and (r_scale) of the speed scale, inlined
            a = abs(d_q)
            k = ts._n
            eta = 2.0 / (k + 10)
            if not eta > ts.rate:
                eta = ts.rate
            ts._n = k + 1
            m = ts.median
            if a > m:
                m *= math.exp(eta)
            elif a < m:
                m *= math.exp(-eta)
            lim = 1e-3 * ts.floor
            ts.median = lim if lim > m else m
            a = abs(r_scale)
            k = os_._n
            eta = 2.0 / (k + 10)
            if not eta > os_.rate:
                eta = os_.rate
            os_._n = k + 1
            m = os_.median
            if a > m:
                m *= math.exp(eta)
            elif a < m:
                m *= math.exp(-eta)
            lim = 1e-3 * os_.floor
            os_.median = lim if lim > m else m
            dyn.held_time = 0.0
            # ShaftSampleTest.accept(w, qm, dt), inlined
            rgb, jm = dyn.gear_ratio, dyn.inertia
            q_bar = 0.5 * (q_last + qm)
            loads = dyn._loads
            loads.append(rgb * q_bar - jm * (w - dyn.omega_last) / dt)
            load = median(loads)
            dyn.slope = (rgb * q_bar - load) / jm
            dyn.q_bar = q_bar
            dyn._torques.append(qm)
            dyn.omega_last = w
            dyn.q_last = qm
            dyn.last_rejected = math.nan
        stamps._last = t
        stamps.dt = dt
        c = self._counters
        same = self._same = self._same + 1 if w == w_last else 0
        spikes._last = w
        if stuck_n > 0 and same >= stuck_n:
            c["stuck"] += 1
        w_hat, q_hat = obs.step_ns(round(dt * 1e9) or 1, w, qm)  # Observer.step: to the ns, >= 1
        c["accepted"] += 1
        # the estimate (M19-M23, clamp, baselines): _estimate inlined
        tmap = self._map
        thrust, j_hat, u_a, zone = (tmap.forward if w_hat >= 0.0 else tmap.reverse).evaluate_fast(
            w_hat, q_hat, rho
        )
        if not (abs(thrust) <= t_max and abs(q_hat) <= q_max):
            c["clamped"] += 1
            thrust = max(-t_max, min(t_max, thrust))
            q_hat = max(-q_max, min(q_max, q_hat))
        base = self._baselines
        ct = math.nan
        bp = self._params.baseline
        if bp.enabled:
            surge = self._surge
            u = surge.speed
            if u - u == 0.0 and abs(t - surge.time) <= bp.max_age:  # fresh: u_a = (1 - w) U (M5)
                ct = base.ct_fast((1.0 - (bp.wake_fraction_reverse if u < 0.0 else bp.wake_fraction)) * u, w)
        static = (base.static_fwd if w >= 0.0 else base.static_rev) * abs(w) * w
        est = _new_tuple(
            Estimate, (t, thrust, q_hat, w_hat, j_hat, u_a, zone, ct, static, obs.residual, False)
        )
        self.last_estimate = est
        return est

    def update_reference(self, stamp_s: float, omega: float, motor_torque: float) -> Estimate | None:
        """The plain form of :meth:`update`: each step through its own object and method."""
        c = self._counters
        try:
            t = float(stamp_s)
            w = float(omega)
            qm = float(motor_torque)
        except (TypeError, ValueError):
            c["nonfinite"] += 1
            return None
        if not (math.isfinite(t) and math.isfinite(w) and math.isfinite(qm)):
            c["nonfinite"] += 1
            return None
        if abs(qm) > self._params.input.max_motor_torque:
            c["spike_torque"] += 1
            return None
        obs = self._observer
        stamps = self._stamps
        spikes = self._spikes
        if not obs.initialised:
            stamps.reset()
        kind, dt = stamps.peek(t)
        if kind in DROPPED:
            stamps.admit(t)
            c[kind] += 1
            return None
        if not spikes.plausible(w, dt if kind == "step" else math.nan):
            c["spike_omega"] += 1
            return None
        q_use = qm
        if kind == "step" and self._dyn.enabled:
            verdict = self._dynamic(dt, w, qm)
            if verdict is None:
                c["spike_omega"] += 1
                return None
            if math.isnan(verdict):
                c["spike_restart"] += 1
                kind = "restart"
            else:
                q_use = verdict
        stamps.admit(t)
        self._same = self._same + 1 if w == spikes.last else 0
        spikes.accept(w)
        if self.stuck:
            c["stuck"] += 1
        if kind == "step":
            obs.step(dt, w, q_use)
        else:  # first sample, time jumped back, a gap or a run of rejections: (re)start from this sample
            if kind in c:
                c[kind] += 1
            obs.initialise(w, qm)
            self._dyn.restart(w, qm)
            self._held = None
        c["accepted"] += 1
        return self._estimate(t, w, kind != "step")

    def _residual(
        self, w: float, dt: float, q_lo: float, q_hi: float, base: tuple[float, float, float]
    ) -> float:
        """omega - prediction (D1) from ``base`` = (omega_last, slope, Q_bar_last) for a mean motor
        torque Q_bar in [q_lo, q_hi] (0 inside the band; 0 while there is no slope yet)."""
        w_b, slope, qbar_b = base
        if slope != slope:
            return 0.0
        sh = self._params.shaft
        rgb, jm = sh.gear_ratio, sh.inertia
        r1 = w - extrapolated_speed(w_b, slope, qbar_b, q_lo, dt, rgb, jm)
        r2 = r1 if q_hi == q_lo else w - extrapolated_speed(w_b, slope, qbar_b, q_hi, dt, rgb, jm)
        if r1 * r2 <= 0.0 and q_hi != q_lo:
            return 0.0
        return r1 if abs(r1) <= abs(r2) else r2

    def _dynamic(self, dt: float, w: float, qm: float) -> float | None:
        """The dynamic test of a step sample (:mod:`~thrust_estimator.core.plausibility`).

        Returns the motor torque to step the observer with (the median of the recent accepted ones
        while a jump is held), None to reject the sample, NaN to restart from it (rejections for
        longer than ``input.spike_max_time`` that agree with each other: a new level).
        A torque jump held at the previous sample is decided first, by this omega against the
        acceleration before the jump: a real step (the step explains omega, and the torque stayed
        at the new level or omega tells the step from a glitch, their predictions more than the
        bound apart, and the step explains it better; or the held torque is older than
        ``input.spike_max_time``) redoes that sample with its torque, a glitch (the shaft did not
        follow, or cannot tell: a glitch pair of opposite signs) is counted.
        """
        dyn = self._dyn
        obs = self._observer
        thr = dyn.omega_threshold()
        held = self._held
        base = (dyn.omega_last, dyn.slope, dyn.q_bar)
        if held is not None:
            w_in, q_in, w_hat, q_hat, res, dt0, w0, slope0, qbar0 = held
            pend = dyn.pending
            q_last = dyn.q_last
            before = (w0, slope0, qbar0)
            r_real = self._residual(w, dt, 0.5 * (pend + qm), 0.5 * (pend + qm), before)
            # a glitch: the torque is the held one or the recent median (a held one that passed as
            # noise), and this reading is true (the mean with it) or a glitch too
            q_med = dyn.q_median
            r_glitch = [
                self._residual(w, dt, q, q, before)
                for q in (0.5 * (q_last + qm), q_last, 0.5 * (q_med + qm), q_med)
            ]
            persists = abs(qm - pend) <= dyn.torque_threshold()
            ra, rg = abs(r_real), min(abs(r) for r in r_glitch)
            # omega tells a step from a glitch only when their predictions differ by more than the
            # bound (a glitch pair of opposite signs has a mean torque close to the held one)
            distinct = min(abs(r_real - r) for r in r_glitch) > thr
            stale = dyn.held_time > dyn.max_time  # the last accepted torque is too old to hold
            if stale or (ra <= thr and (persists or (distinct and ra <= rg))):
                dyn.held_time = 0.0
                obs.initialise(w_in, q_in, q_hat)
                obs.omega_hat = w_hat
                obs.residual = res
                obs.step(dt0, w0, pend)
                dyn.step_taken(pend)
                base = before  # the slope of the held interval mixes both torques
            elif rg <= thr or ra <= thr:  # the shaft did not follow, or cannot tell: a glitch
                self._counters["spike_torque"] += 1
                dyn.held_time += dt0
            else:  # this omega fits neither: reject it, decide on the torque later
                dyn.omega_scale.update(min(ra, rg))
                return self._rejected(dt, w)
            self._held = None
            dyn.pending = math.nan
        q_last = dyn.q_last
        jump = dyn.torque_jump(qm)
        if jump:
            r = self._residual(w, dt, min(q_last, qm), max(q_last, qm), base)
        else:  # Q_bar between the last accepted torque's and the recent median's (a noisy last one)
            q_a = 0.5 * (q_last + qm)
            q_b = 0.5 * (dyn.q_median + qm)
            r = self._residual(w, dt, min(q_a, q_b), max(q_a, q_b), base)
            r_scale = self._residual(w, dt, q_a, q_a, base)  # the scale learns the point residual
        if jump:
            r_scale = r
        dyn.omega_scale.update(r_scale)
        if abs(r) > thr:
            return self._rejected(dt, w)
        q_use = dyn.q_median if jump else qm  # held: the recent median (q_last may be noise)
        if not jump:
            dyn.held_time = 0.0
        if jump:
            self._held = (
                dyn.omega_last,
                q_last,
                obs.omega_hat,
                obs.torque_hat,
                obs.residual,
                dt,
                w,
                *base[1:],
            )
            dyn.pending = qm
        dyn.accept(w, q_use, dt)
        return q_use

    def _rejected(self, dt: float, w: float) -> float | None:
        return math.nan if self._dyn.reject(w, dt) else None

    def _estimate(self, t: float, w: float, reinit: bool) -> Estimate:
        obs = self._observer
        w_hat, q_hat = obs.omega_hat, obs.torque_hat
        res = self._map.evaluate(w_hat, q_hat)
        thrust = res.thrust
        t_max, q_max = self._limits
        if not (abs(thrust) <= t_max and abs(q_hat) <= q_max):
            self._counters["clamped"] += 1
            thrust = max(-t_max, min(t_max, thrust))
            q_hat = max(-q_max, min(q_max, q_hat))
        base = self._baselines
        ct = math.nan
        bp = self._params.baseline
        if bp.enabled and self._surge.fresh(t, bp.max_age):
            ct = base.ct(wake_advance_speed(self._surge.speed, bp.wake_fraction, bp.wake_fraction_reverse), w)
        est = Estimate(
            stamp=t,
            thrust=thrust,
            torque=q_hat,
            omega_hat=w_hat,
            j_hat=res.j_hat,
            u_a_hat=res.u_a_hat,
            zone=res.zone,
            thrust_ct=ct,
            thrust_static=base.static(w),
            residual=obs.residual,
            reinitialised=reinit,
        )
        self.last_estimate = est
        return est
