"""The speed-aided thrust map (docs/speed_aid.md S1–S8; an extension beyond the papers).

With a fresh surge speed U the advance ratio measured from it, J_m = 2 pi (1 - w) U / (omega_hat D)
(S1, MODEL.md M1, M5), informs the 001 map (M19–M22): the thrust read at J_m from the observer's
torque (S3, the M21 form T = Q_p_hat G_QT(J_m) without G_QT's pole) is blended with the 001 map's
thrust by a weight (S5–S7) that is high where the torque predicted at J_m agrees with Q_p_hat (S4)
and falls where they disagree (ventilation, a wrong wake, a lying speed log).  Without a fresh speed
the weight fades to 0 over ``speed_aid.fade_time`` (S6), so the estimate returns to the 001 map with
no jump.  :class:`SpeedAidedEstimator` composes a :class:`~thrust_estimator.core.estimator.ThrustEstimator`
and leaves it unchanged; with ``speed_aid.enabled: false`` its estimates are the 001 scheme's.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import Estimate, EstimatorParams, ThrustEstimator
from thrust_estimator.core.thrust_map import CurveMap, ThrustMap
from thrust_estimator.core.validation import build_section, check_fields, param

__all__ = [
    "AidState",
    "SpeedAidParams",
    "SpeedAidedEstimator",
    "aided_thrust",
    "consistency",
    "cq_reference",
    "fade",
    "measured_advance_ratio",
    "weight_filter",
]


@dataclass(frozen=True, slots=True)
class SpeedAidParams:
    """Settings of the speed aid (YAML ``speed_aid.*``); it also uses ``baseline.wake_fraction``,
    ``baseline.wake_fraction_reverse`` and ``baseline.max_age`` (docs/speed_aid.md)."""

    enabled: bool = param(False, kind="bool", doc="use the surge speed in the thrust map (S1-S8)")
    sigma: float = param(
        0.06,
        doc="width of the consistency weight: torque residual in units of max|C_Q| (S4-S5)",
        unit="-",
        low=0.0,
        low_open=True,
    )
    fall_time: float = param(
        0.05, doc="time constant of the weight when consistency drops (S7)", unit="s", low=0.0
    )
    rise_time: float = param(
        0.5, doc="time constant of the weight when consistency returns (S7)", unit="s", low=0.0
    )
    fade_time: float = param(
        0.5,
        doc="time over which the weight fades in/out when the surge speed turns fresh/stale (S6)",
        unit="s",
        low=0.0,
        low_open=True,
    )
    speed_filter: float = param(
        0.05, doc="time constant of the low-pass on (1 - w) U (S2)", unit="s", low=0.0
    )
    torque_gain: float = param(
        1.0,
        doc="share of the torque residual carried into thrust through G_QT (S3; 1 = M21 form)",
        unit="-",
        low=0.0,
        high=1.0,
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, prefix: str = "speed_aid") -> SpeedAidParams:
        """Build from the optional section ``speed_aid``; unknown keys are refused."""
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping`."""
        return {
            "enabled": self.enabled,
            "sigma": self.sigma,
            "fall_time": self.fall_time,
            "rise_time": self.rise_time,
            "fade_time": self.fade_time,
            "speed_filter": self.speed_filter,
            "torque_gain": self.torque_gain,
        }


# -- the pure functions (S1-S7) ------------------------------------------------------------------


def measured_advance_ratio(cm: CurveMap, u_a: float, omega_hat: float) -> float:
    """J_m = 2 pi u_a / (omega_hat D) (S1, M1), clamped to the J range of ``cm``'s (extended) curve.

    ``omega_hat = 0`` (or a ratio beyond the range) gives the range end of the sign of the ratio,
    where the extended curve sits within 0.5 deg of beta = +-90 deg; u_a = 0 there gives J = 0.
    """
    j_min, j_max = cm.curve.j_min, cm.curve.j_max
    den = omega_hat * cm.diameter
    if den == 0.0:
        if u_a == 0.0:
            return 0.0
        return j_max if u_a > 0.0 else j_min
    j = 2.0 * math.pi * u_a / den
    if j >= j_max:
        return j_max
    if j <= j_min:
        return j_min
    return j


def _c_factor(j: float, sgn: float) -> float:
    """C / K at J by M10: sign(omega) 8 / (pi (J^2 + 0.49 pi^2))."""
    return sgn * 8.0 / (math.pi * (j * j + 0.49 * math.pi**2))


def cq_reference(tmap: ThrustMap) -> float:
    """max |C_Q| over the nodes of both (unextended) tables (M10): the scale of the residual (S4)."""
    out = 0.0
    for cm, sgn in ((tmap.forward, 1.0), (tmap.reverse, -1.0)):
        tab = cm.table
        for j, kq in zip(tab.j.tolist(), tab.kq.tolist(), strict=True):
            out = max(out, abs(_c_factor(j, sgn) * kq))
    return out


def aided_thrust(
    cm: CurveMap,
    j_m: float,
    omega_hat: float,
    u_a: float,
    torque_hat: float,
    density: float,
    torque_gain: float = 1.0,
) -> tuple[float, float]:
    """(T_m [N], Q_m [N m]) at the measured advance ratio (S3): thrust and torque of the table at J_m,
    T_m = C_T(J_m) q + kappa G_b(J_m) (Q_p_hat - Q_m), Q_m = C_Q(J_m) q D, q = rho V_r^2 A_0 / 2 (M6–M8, M10).

    With ``torque_gain`` kappa = 1 and G_b = G_QT this is exactly Q_p_hat G_QT(J_m) (M21–M22).
    V_r^2 = u_a^2 + (0.7 R omega_hat)^2 (M7), so T_m is finite and continuous through omega_hat = 0.
    """
    d = cm.diameter
    tip = 0.35 * d * omega_hat
    q = 0.5 * density * (u_a * u_a + tip * tip) * (0.25 * math.pi * d * d)
    f = _c_factor(j_m, 1.0 if omega_hat >= 0.0 else -1.0)
    q_m = f * cm.kq_at(j_m) * q * d
    t_m = f * cm.kt_at(j_m) * q
    if torque_gain != 0.0:
        t_m += torque_gain * cm.gqt_bounded(j_m) * (torque_hat - q_m)
    return t_m, q_m


def consistency(torque_hat: float, torque_m: float, q_ref: float, sigma: float) -> tuple[float, float]:
    """(r, c): the normalised residual r = (Q_p_hat - Q_m) / q_ref (S4) and c = exp(-r^2 / (2 sigma^2)) (S5).

    ``q_ref`` = max|C_Q| q D [N m]; ``q_ref <= 0`` (no flow and no shaft speed) gives (0, 0).
    """
    if not q_ref > 0.0:
        return 0.0, 0.0
    r = (torque_hat - torque_m) / q_ref
    x = r / sigma
    return r, math.exp(-0.5 * x * x)


def weight_filter(weight: float, target: float, dt: float, fall_time: float, rise_time: float) -> float:
    """The weight's first-order lag towards ``target`` (S7): ``fall_time`` when it drops, ``rise_time``
    when it rises (0: follow at once); exact discretisation, so it stays in [0, 1]."""
    tau = fall_time if target < weight else rise_time
    if tau <= 0.0 or dt <= 0.0:
        return target if tau <= 0.0 else weight
    return target + (weight - target) * math.exp(-dt / tau)


def fade(level: float, fresh: bool, dt: float, fade_time: float) -> float:
    """The availability a in [0, 1] (S6): towards 1 while the speed is fresh, towards 0 when stale,
    linearly at the rate 1 / ``fade_time``."""
    step = dt / fade_time if dt > 0.0 else 0.0
    return min(1.0, level + step) if fresh else max(0.0, level - step)


# -- the estimator --------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class AidState:
    """Diagnostics of the last sample: whether the aid is in use and how much the measured ratio weighs.

    ``thrust_001`` [N] the 001 map's T_hat; ``thrust_m`` [N] the thrust at J_m (S3, NaN when not computed);
    ``j_m``, ``j_torque``, ``j_used`` [-] (S1, M20, S8); ``residual`` r (S4); ``consistency`` c (S5);
    ``availability`` a (S6); ``weight`` w = a c_filtered (S7); ``fresh`` whether U is fresh.
    """

    thrust_001: float
    thrust_m: float
    j_m: float
    j_torque: float
    j_used: float
    residual: float
    consistency: float
    availability: float
    weight: float
    fresh: bool

    @property
    def in_use(self) -> bool:
        """True when the measured advance ratio has any weight."""
        return self.weight > 0.0


_IDLE = AidState(math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, 0.0, 0.0, 0.0, False)


class SpeedAidedEstimator:
    """The 001 estimator with the speed-aided map (S1–S8) on top; the same calls as ThrustEstimator.

    ``SpeedAidedEstimator(params, aid)``; :meth:`update` returns the base
    :class:`~thrust_estimator.core.estimator.Estimate` with ``thrust``, ``j_hat`` and
    ``u_a_hat`` taken from the aided map (``thrust_ct`` etc. unchanged); :attr:`aid` holds the
    diagnostics of the last sample.  With ``aid.enabled`` false the estimates are the base ones.
    """

    __slots__ = (
        "_aid",
        "_avail",
        "_base",
        "_density",
        "_last_t",
        "_q_ref_c",
        "_u",
        "_u_stamp",
        "_ua_f",
        "_weight",
        "aid",
    )

    def __init__(self, params: EstimatorParams, aid: SpeedAidParams | None = None) -> None:
        a = SpeedAidParams() if aid is None else aid
        if not isinstance(a, SpeedAidParams):
            raise ParameterError("speed_aid", a, "must be a SpeedAidParams")
        self._base = ThrustEstimator(params)
        self._aid = a
        self._density = params.propeller.water_density
        self._q_ref_c = cq_reference(self._base.thrust_map)
        self._u = math.nan
        self._u_stamp = math.nan
        self._ua_f = math.nan
        self._avail = 0.0
        self._weight = 0.0
        self._last_t = math.nan
        self.aid: AidState = _IDLE

    @property
    def base(self) -> ThrustEstimator:
        """The composed 001 estimator (observer, map, baselines, counters)."""
        return self._base

    @property
    def params(self) -> SpeedAidParams:
        """The speed-aid settings in use."""
        return self._aid

    def reset(self) -> None:
        """Forget the state of the base estimator and of the aid."""
        self._base.reset()
        self._u = self._u_stamp = self._ua_f = self._last_t = math.nan
        self._avail = self._weight = 0.0
        self.aid = _IDLE

    def update_velocity(self, stamp_s: float, surge_speed: float) -> bool:
        """Surge speed U [m/s] at ``stamp_s`` [s], for the CT baseline and the aid; False if refused."""
        ok = self._base.update_velocity(stamp_s, surge_speed)
        if ok:
            self._u = float(surge_speed)
            self._u_stamp = float(stamp_s)
        return ok

    def update(self, stamp_s: float, omega: float, motor_torque: float) -> Estimate | None:
        """One ``shaft/state`` sample (as :meth:`ThrustEstimator.update`); None when dropped."""
        e = self._base.update(stamp_s, omega, motor_torque)
        if e is None or not self._aid.enabled:
            return e
        return self._aided(e)

    def _aided(self, e: Estimate) -> Estimate:
        p = self._aid
        bp = self._base.params.baseline
        t = e.stamp
        dt = t - self._last_t if math.isfinite(self._last_t) else 0.0
        if dt < 0.0 or e.reinitialised:
            dt = 0.0
        self._last_t = t
        u = self._u
        fresh = math.isfinite(u) and abs(t - self._u_stamp) <= bp.max_age
        if fresh:
            ua = (1.0 - (bp.wake_fraction if u >= 0.0 else bp.wake_fraction_reverse)) * u
            if not math.isfinite(self._ua_f) or p.speed_filter <= 0.0 or self._avail == 0.0:
                self._ua_f = ua
            else:
                self._ua_f = ua + (self._ua_f - ua) * math.exp(-dt / p.speed_filter)
        self._avail = fade(self._avail, fresh, dt, p.fade_time)
        if self._avail == 0.0:
            self._weight = 0.0
            self.aid = AidState(
                e.thrust, math.nan, math.nan, e.j_hat, e.j_hat, math.nan, 0.0, 0.0, 0.0, fresh
            )
            return e
        # the speed is fresh or fading out: the last filtered inflow is used until the fade ends
        w_hat, q_hat, ua = e.omega_hat, e.torque, self._ua_f
        cm = self._base.thrust_map.curve_map(w_hat)
        j_m = measured_advance_ratio(cm, ua, w_hat)
        t_m, q_m = aided_thrust(cm, j_m, w_hat, ua, q_hat, self._density, p.torque_gain)
        d = cm.diameter
        tip = 0.35 * d * w_hat
        q_ref = self._q_ref_c * 0.5 * self._density * (ua * ua + tip * tip) * (0.25 * math.pi * d * d) * d
        r, c = consistency(q_hat, q_m, q_ref, p.sigma)
        self._weight = weight_filter(self._weight, c, dt, p.fall_time, p.rise_time)
        w = self._avail * self._weight
        thrust = e.thrust + w * (t_m - e.thrust)
        j_used = e.j_hat + w * (j_m - e.j_hat)
        self.aid = AidState(e.thrust, t_m, j_m, e.j_hat, j_used, r, c, self._avail, w, fresh)
        return replace(e, thrust=thrust, j_hat=j_used, u_a_hat=j_used * w_hat * d / (2.0 * math.pi))
