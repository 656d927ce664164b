"""The speed-aided thrust map (docs/MODEL.md S1–S14; an extension beyond the papers).

With a fresh surge speed U, the advance ratio measured from it, J_m (S1–S2, MODEL.md M1, M5, with an
inflow factor learnt where K_Q is steep, S10), and the observer's torque Q_p_hat (M17–M18) are fused
into one advance ratio J*: the weighted least squares of S5, with the speed's uncertainty (S3) and the
torque's (S4, including the observer's lag).  The thrust is read at J* (S6) with the share of the
unexplained torque that gives the least variance, and blended with the 001 map (M19–M22) by a weight
(S7–S9) that falls at once when the two measurements cannot be reconciled (ventilation, a wrong wake,
a lying speed log) and fades out without a jump when U goes stale; a torque above what the speed side
predicts, which no loss can cause, is tested against an inflow fault of finite size (S12).  The speed
side reads the least-variance blend of the measured and the observer's shaft speed (S14).
:class:`SpeedAidedEstimator` composes a :class:`~thrust_estimator.core.estimator.ThrustEstimator`
and leaves it unchanged; with ``speed_aid.enabled: false`` its estimates are the 001 scheme's.
:func:`build_estimator` is the one place that picks the plain or the aided estimator from
``EstimatorParams.speed_aid`` (node, replay, simulate, report); :func:`aid_diagnostics` gives the
diagnostic key/values of either.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeAlias

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import Estimate, EstimatorParams, ThrustEstimator
from thrust_estimator.core.four_quadrant import m10_c_per_k
from thrust_estimator.core.observer import GainReport
from thrust_estimator.core.propeller import advance_ratio_of
from thrust_estimator.core.smoothing import clipped_mean_square
from thrust_estimator.core.speed_aid_params import SpeedAidParams
from thrust_estimator.core.surge import SurgeSpeed, wake_advance_speed
from thrust_estimator.core.thrust_map import CurveMap, ThrustMap, advance_speed_estimate, interp_clamped
from thrust_estimator.core.torque_noise import TorqueNoise

__all__ = [
    "AidState",
    "AnyEstimator",
    "SpeedAidParams",
    "SpeedAidedEstimator",
    "SpeedBlend",
    "aid_diagnostics",
    "build_estimator",
    "cq_reference",
    "fade",
    "fault_consistency",
    "fuse_ratio",
    "measured_advance_ratio",
    "ratio_weight",
    "reconfigure_estimator",
    "rise_scale",
    "weight_filter",
]


# -- the pure functions (S1-S9) ------------------------------------------------------------------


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
    j = advance_ratio_of(u_a, omega_hat, cm.diameter)
    if j >= j_max:
        return j_max
    if j <= j_min:
        return j_min
    return j


def cq_reference(tmap: ThrustMap) -> float:
    """max |C_Q| over the nodes of both (unextended) tables (M10): the scale of sigma_Q (S4)."""
    out = 0.0
    for cm, sgn in ((tmap.forward, 1.0), (tmap.reverse, -1.0)):
        tab = cm.table
        for j, kq in zip(tab.j.tolist(), tab.kq.tolist(), strict=True):
            out = max(out, abs(m10_c_per_k(j, sgn) * kq))
    return out


def ratio_weight(omega_hat: float, diameter: float, sigma_u: float) -> float:
    """a = 1 / sigma_J^2 (S3): sigma_J = 2 pi sigma_u / (|omega_hat| D), written without a division
    by omega_hat, so a = 0 (the measured ratio carries no information) at omega_hat = 0."""
    x = abs(omega_hat) * diameter / (2.0 * math.pi * sigma_u)
    return x * x


def fuse_ratio(
    js: Sequence[float],
    kqs: Sequence[float],
    j_m: float,
    a: float,
    g: float,
    torque_hat: float,
    sigma_q: float,
    start: float,
) -> tuple[float, float]:
    """(J*, chi2): the local minimum, walking from ``start``, of the fused cost (S5)

        chi2(J) = a (J - J_m)^2 + ((g K_Q(J) - Q_p_hat) / sigma_q)^2,   g = c D [N m] (M19),

    on the piecewise-linear table (js, kqs).  On each segment the cost is a quadratic in J, minimised
    in closed form; the walk moves to the neighbour segment while the minimiser lies beyond the
    segment's end, and stops at a node when the two sides point at each other.  Clamped to the table.
    """
    n = len(js)
    i = bisect.bisect_right(js, start) - 1
    i = min(max(i, 0), n - 2)
    moved = 0
    j = start
    for _ in range(n):
        j0, j1 = js[i], js[i + 1]
        k0 = kqs[i]
        s = g * (kqs[i + 1] - k0) / ((j1 - j0) * sigma_q)
        e0 = (g * k0 - torque_hat) / sigma_q
        den = a + s * s
        j = (a * j_m - s * e0 + s * s * j0) / den if den > 0.0 else min(max(start, j0), j1)
        if j != j:  # s^2 overflowed (a segment far steeper than the torque's uncertainty): stay on it
            j = min(max(start, j0), j1)
        if j < j0:
            if i == 0 or moved > 0:
                j = j0
                break
            i -= 1
            moved = -1
        elif j > j1:
            if i == n - 2 or moved < 0:
                j = j1
                break
            i += 1
            moved = 1
        else:
            break
    kq = interp_clamped(j, js, kqs)
    e = (g * kq - torque_hat) / sigma_q
    return j, a * (j - j_m) ** 2 + e * e


def torque_share(beta: float, gamma: float, gb: float, a: float, s: float, sigma_q: float) -> float:
    """kappa in [0, 1] (S6): the share of the torque left unexplained at J* that goes into thrust.

    T_kappa = c K_T(J*) + kappa G_b (Q_p_hat - c D K_Q(J*)).  To first order its error is
    (beta - kappa gamma) dJ + kappa G_b n, with beta = c K_T'(J*) [N], gamma = c D G_b K_Q'(J*) [N],
    dJ the error of J* (variance v = 1 / (a + s^2), s = c D K_Q' / sigma_q: the curvature of S5)
    and n the torque noise (std ``sigma_q`` [N m]); the variance is least at
    kappa = beta gamma v / (gamma^2 v + G_b^2 sigma_q^2) (clamped to [0, 1]).
    """
    den_v = a + s * s
    if not den_v > 0.0:
        return 1.0  # J* unknown from both sides: the M21 form, which is exact for any J on zones 1/3
    v = 1.0 / den_v
    den = gamma * gamma * v + (gb * sigma_q) ** 2
    if not den > 0.0:
        return 1.0
    k = beta * gamma * v / den
    return 0.0 if k <= 0.0 else (1.0 if k >= 1.0 else k)


def fault_consistency(chi2: float, a: float, s: float, sigma_q: float, fault: float) -> float:
    """c in (0, 1] of S12: the likelihood ratio of "both sides see one J" against "an inflow fault of
    torque size ``fault`` [N m]", normalised to 1 at chi2 = 0.

    The disagreement of the two measurements in torque has the variance S = sigma_q^2 (a + s^2) / a
    (S3-S5: the torque's and the speed's share, s = c D K_Q' / sigma_q) when both are right, and
    S + F, F = fault^2, under the fault; the ratio of the two normal densities is
    exp(-1/2 chi2 F / (S + F)), written without a division by a (a = 0: the speed carries no J, c = 1).
    ``fault`` = inf gives exp(-chi2 / 2), the consistency of S8.
    """
    if math.isinf(fault):
        return math.exp(-0.5 * chi2)
    fa = fault * fault * a
    den = sigma_q * sigma_q * (a + s * s) + fa
    if not den > 0.0:
        return math.exp(-0.5 * chi2)
    return math.exp(-0.5 * chi2 * fa / den)


def _value_slope(xs: Sequence[float], ys: Sequence[float], x: float) -> tuple[float, float]:
    """(y, dy/dx) of the linear interpolation at x (the segment's slope; clamped at the ends)."""
    n = len(xs)
    i = min(max(bisect.bisect_right(xs, x) - 1, 0), n - 2)
    x0, x1 = xs[i], xs[i + 1]
    s = (ys[i + 1] - ys[i]) / (x1 - x0)
    if x <= x0:
        return (ys[0], s) if i == 0 else (ys[i], s)
    if x >= x1:
        return ys[i + 1], s
    return ys[i] + (x - x0) * s, s


def weight_filter(weight: float, target: float, dt: float, fall_time: float, rise_time: float) -> float:
    """The weight's first-order lag towards ``target`` (S8): ``fall_time`` when it drops, ``rise_time``
    when it rises (0: follow at once); exact discretisation, so it stays in [0, 1]."""
    tau = fall_time if target < weight else rise_time
    if tau <= 0.0 or dt <= 0.0:
        return target if tau <= 0.0 else weight
    return target + (weight - target) * math.exp(-dt / tau)


RISE_SCALE_RANGE = (0.3, 3.0)
"""The bounds of :func:`rise_scale` (S8)."""


def rise_scale(noise: float, noise_ref: float) -> float:
    """The factor on ``rise_time`` (S8): (r_0 / r)^2 for the torque channel's learnt noise r =
    ``noise`` and r_0 = ``noise_ref`` (both in units of max|C_Q| q D), within :data:`RISE_SCALE_RANGE`
    (r = 0: the upper bound). The fallback of S9 is the 001 estimate, whose error grows with r^2."""
    lo, hi = RISE_SCALE_RANGE
    if not noise > 0.0:
        return hi
    x = (noise_ref / noise) ** 2
    return lo if x < lo else (hi if x > hi else x)


def fade(level: float, fresh: bool, dt: float, fade_time: float) -> float:
    """The availability a in [0, 1] (S7): towards 1 while the speed is fresh, towards 0 when stale,
    linearly at the rate 1 / ``fade_time``."""
    step = dt / fade_time if dt > 0.0 else 0.0
    return min(1.0, level + step) if fresh else max(0.0, level - step)


class SpeedBlend:
    """The shaft speed the speed side reads (S14): omega_s = omega_hat + k (omega - omega_hat).

    The encoder's white noise sigma_e^2 is learnt from the second difference of the accepted
    omega (its variance is 6 sigma_e^2 for white noise, and the shaft's own omega changes too
    smoothly to add to it); the observer's error v = max(0, E[(omega - omega_hat)^2] - sigma_e^2).
    k = v / (v + sigma_e^2) is the least-variance blend of the two: a clean encoder and a poor
    torque signal (the observer's omega_hat carries the torque's error) give k -> 1, a noisy encoder
    and a good torque k -> 0.  Running mean squares of time constant :data:`BLEND_WINDOW_S`, each
    sample clipped at 9 times the mean (a glitch or a step of the drive counts as a 3 sigma sample:
    :func:`~thrust_estimator.core.smoothing.clipped_mean_square`).
    """

    __slots__ = ("_ms_e", "_ms_r", "_w1", "_w2")

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        """Forget what was learnt."""
        self._w1 = self._w2 = math.nan
        self._ms_e = self._ms_r = math.nan

    @property
    def gain(self) -> float:
        """k in [0, 1] (0 until both mean squares are known)."""
        me, mr = self._ms_e, self._ms_r
        if not (me == me and mr == mr):
            return 0.0
        v = mr - me
        if not v > 0.0:
            return 0.0
        return v / (v + me)

    def update(self, dt: float, omega: float, omega_hat: float) -> float:
        """One accepted sample ``dt`` [s] after the last (<= 0: a restart); omega_s [rad/s]."""
        if not dt > 0.0:
            self._w1 = self._w2 = math.nan
        w1, w2 = self._w1, self._w2
        self._w2, self._w1 = w1, omega
        a = min(dt / BLEND_WINDOW_S, 1.0) if dt > 0.0 else 0.0
        self._ms_r = clipped_mean_square(self._ms_r, (omega - omega_hat) ** 2, a)
        if w2 == w2:
            self._ms_e = clipped_mean_square(self._ms_e, (omega - 2.0 * w1 + w2) ** 2 / 6.0, a)
        return omega_hat + self.gain * (omega - omega_hat)


# -- the estimator --------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class AidState:
    """Diagnostics of the last sample: whether the aid is in use and how much the measured ratio weighs.

    ``thrust_001`` [N] the 001 map's T_hat; ``thrust_fused`` [N] the thrust at J* (S6, NaN when not
    computed); ``j_m``, ``j_torque``, ``j_fused``, ``j_used`` [-] (S1, M20, S5, S9); ``chi2`` the
    fused cost at J* (S5); ``consistency`` c (S8); ``availability`` a (S7); ``weight`` w = a c_filtered
    (S8); ``fresh`` whether U is fresh.
    """

    thrust_001: float
    thrust_fused: float
    j_m: float
    j_torque: float
    j_fused: float
    j_used: float
    chi2: float
    consistency: float
    availability: float
    weight: float
    fresh: bool

    @property
    def in_use(self) -> bool:
        """True when the measured advance ratio has any weight."""
        return self.weight > 0.0


BLEND_WINDOW_S = 2.0
"""Time constant [s] of the mean squares of :class:`SpeedBlend`."""
_NAN = math.nan
CHI2_MEDIAN = 0.4549364231195724
"""The median of a chi-square of one degree of freedom (S11)."""
INFLOW_PRIOR_S = 1.0
"""Weight [s] of the prior delta_u = 0 of S13, in samples where the speed carries all of S."""
_IDLE = AidState(_NAN, _NAN, _NAN, _NAN, _NAN, _NAN, _NAN, 0.0, 0.0, 0.0, False)


class SpeedAidedEstimator:
    """The 001 estimator with the speed-aided map (S1–S14) on top; the same calls as ThrustEstimator.

    ``SpeedAidedEstimator(params, aid)``; :meth:`update` returns the base
    :class:`~thrust_estimator.core.estimator.Estimate` with ``thrust``, ``j_hat`` and
    ``u_a_hat`` taken from the aided map (``thrust_ct`` etc. unchanged); :attr:`aid` holds the
    diagnostics of the last sample.  With ``aid.enabled`` false the estimates are the base ones.
    """

    __slots__ = (
        "_a0",
        "_aid",
        "_avail",
        "_base",
        "_blend",
        "_density",
        "_du2",
        "_eta",
        "_lam",
        "_last_t",
        "_mu_n",
        "_mu_s",
        "_q_pred",
        "_q_ref_c",
        "_sb",
        "_shaft_t",
        "_sq",
        "_su",
        "_surge",
        "_sxx",
        "_sxy",
        "_tables",
        "_tau_obs",
        "_tn",
        "_told_j",
        "_ua_f",
        "_weight",
        "aid",
    )

    def __init__(
        self,
        params: EstimatorParams,
        aid: SpeedAidParams | None = None,
        *,
        base: ThrustEstimator | None = None,
    ) -> None:
        """``aid`` defaults to ``params.speed_aid``; ``base``: a running 001 estimator to compose (its
        state kept; it must already use ``params``), else a new one."""
        self._base = ThrustEstimator(params) if base is None else base
        self._aid = self._check(params.speed_aid if aid is None else aid)
        self._configure(params)
        self._eta = [1.0, 1.0]
        self._sxx = [0.0, 0.0]
        self._sxy = [0.0, 0.0]
        self._sb = [0.0, 0.0]
        self._q_pred = math.nan
        self._surge = SurgeSpeed()
        self._ua_f = math.nan
        self._avail = 0.0
        self._weight = 0.0
        self._last_t = math.nan
        self._tn = TorqueNoise(params.shaft)
        self._shaft_t = math.nan  # stamp of the last accepted shaft sample (S4, S14)
        self._blend = SpeedBlend()
        self._sq = math.nan
        self._lam = 1.0
        self._du2 = 0.0
        self._mu_n = self._mu_s = 0.0
        self._su = math.nan
        self.aid: AidState = _IDLE

    @staticmethod
    def _check(aid: object) -> SpeedAidParams:
        if not isinstance(aid, SpeedAidParams):
            raise ParameterError("speed_aid", aid, "must be a SpeedAidParams")
        return aid

    def _configure(self, params: EstimatorParams) -> None:
        """The constants of S3–S6 and S12 taken from the base estimator's parameters and map."""
        self._density = params.propeller.water_density
        tmap = self._base.thrust_map
        self._q_ref_c = cq_reference(tmap)
        ob = params.observer
        k = params.shaft.friction.kf2 + ob.l1
        self._tau_obs = k / (ob.l2 + k / ob.tau1)  # (S4) ramp-following lag of Qp_hat (M17-M18)
        self._a0 = 0.25 * math.pi * params.propeller.diameter**2
        self._tables = tuple(
            (cm.curve.j.tolist(), cm.curve.kq.tolist(), cm.curve.kt.tolist())
            for cm in (tmap.forward, tmap.reverse)
        )
        # (S12) the J range of the told tables, within which the table's torque is known
        self._told_j = tuple(
            (float(cm.table.j[0]), float(cm.table.j[-1])) for cm in (tmap.forward, tmap.reverse)
        )

    @property
    def base(self) -> ThrustEstimator:
        """The composed 001 estimator (observer, map, baselines, counters)."""
        return self._base

    @property
    def params(self) -> SpeedAidParams:
        """The speed-aid settings in use."""
        return self._aid

    @property
    def torque_noise(self) -> float:
        """The learnt noise [N m, propeller side] of the motor-torque channel (S4; NaN: none yet)."""
        return self._tn.rms

    @property
    def calibration(self) -> float:
        """lambda of S11: the learnt scale of sigma_Q^2 (1: the disagreement is what S3-S4 expect)."""
        return self._lam

    @property
    def inflow_excess(self) -> float:
        """delta_u [m/s] of S13: the learnt error of the speed side beyond what S3 assumes (0: none)."""
        return math.sqrt(self._du2)

    @property
    def sigma_u(self) -> float:
        """sigma_u [m/s] of S3 and S13 at the last aided sample, learnt excess included (NaN: none)."""
        return self._su

    @property
    def inflow_factor(self) -> tuple[float, float]:
        """(eta for u_a >= 0, eta for u_a < 0) of S10: the learnt correction of the told wakes (1: none)."""
        return self._eta[0], self._eta[1]

    @property
    def speed_blend(self) -> float:
        """k of S14: the share of the measured omega in the speed side's shaft speed (0: omega_hat)."""
        return self._blend.gain

    @property
    def sigma_q(self) -> float:
        """sigma_Q [N m] of S4 at the last aided sample (NaN: none)."""
        return self._sq

    # -- the base estimator's read-outs (what the node, replay and simulation use) ----------
    @property
    def counters(self) -> dict[str, int]:
        """A copy of the base estimator's counters."""
        return self._base.counters

    @property
    def residual(self) -> float:
        """omega - omega_hat at the last accepted sample [rad/s] (the base estimator's)."""
        return self._base.residual

    @property
    def gain_report(self) -> GainReport:
        """The observer gains' report (the base estimator's)."""
        return self._base.gain_report

    @property
    def thrust_map(self) -> ThrustMap:
        """The 001 thrust map in use."""
        return self._base.thrust_map

    def reconfigure(self, params: EstimatorParams) -> None:
        """Use new parameters (base and ``params.speed_aid``), keeping the state; switching the aid
        on or off forgets the aid's state (S7: it fades in again from a = 0)."""
        aid = self._check(params.speed_aid)
        self._base.reconfigure(params)
        self._configure(params)
        self._tn.configure(params.shaft)
        if aid.enabled != self._aid.enabled:
            self._reset_aid()
        self._aid = aid

    def reset(self) -> None:
        """Forget the state of the base estimator and of the aid."""
        self._base.reset()
        self._reset_aid()

    def _reset_aid(self) -> None:
        self._surge.reset()
        self._ua_f = self._last_t = self._q_pred = math.nan
        self._avail = self._weight = 0.0
        self._tn.reset()
        self._blend.reset()
        self._shaft_t = self._sq = self._su = math.nan
        self._lam = 1.0
        self._du2 = self._mu_n = self._mu_s = 0.0
        self._eta, self._sxx, self._sxy, self._sb = [1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        self.aid = _IDLE

    def update_velocity(self, stamp_s: float, surge_speed: float) -> bool:
        """Surge speed U [m/s] at ``stamp_s`` [s], for the CT baseline and the aid; False if refused."""
        ok = self._base.update_velocity(stamp_s, surge_speed)
        if ok:
            self._surge.set(float(stamp_s), float(surge_speed))
        return ok

    def update(self, stamp_s: float, omega: float, motor_torque: float) -> Estimate | None:
        """One ``shaft/state`` sample (as :meth:`ThrustEstimator.update`); None when dropped."""
        e = self._base.update(stamp_s, omega, motor_torque)
        if e is None or not self._aid.enabled:
            return e
        dt = stamp_s - self._shaft_t if not e.reinitialised else 0.0
        self._shaft_t = stamp_s
        if dt != dt:
            dt = 0.0
        if self._aid.torque_noise_gain > 0.0:
            self._tn.update(dt, omega, motor_torque)
        return self._aided(e, self._blend.update(dt, omega, e.omega_hat))

    def _learn(
        self,
        side: int,
        js: list[float],
        kqs: list[float],
        j_f: float,
        ua: float,
        w_s: float,
        d: float,
        g: float,
        q_hat: float,
        sq: float,
        a_j: float,
        dt: float,
        slow2: float,
        sigma_eta: float,
    ) -> None:
        """(S10) the inflow factor eta: u_t = eta (1 - w) U, least squares over ``inflow_learning_time``,
        u_t = J_t omega_s D / 2 pi (omega_s of S14) from the torque-only inverse on the branch of J*
        (S5 with a = 0), weighted by the torque's share of the information where K_Q is steep; shrunk
        towards 1 by the variance that the torque's slow error (variance ``slow2`` [N^2 m^2]), shared
        by every sample of the window, gives it, against the told wake's ``sigma_eta``."""
        if w_s == 0.0:  # the torque says nothing of u_a at omega = 0
            return
        j_t, e2 = fuse_ratio(js, kqs, j_f, 0.0, g, q_hat, sq, j_f)
        if e2 > 1.0:  # no J on this branch explains the torque (a loss, the clamp): nothing to learn
            return
        dkq = _value_slope(js, kqs, j_t)[1]
        s = g * dkq / sq
        den = a_j + s * s
        phi = s * s / den if den > 0.0 else 0.0
        u_t = advance_speed_estimate(j_t, w_s, d)
        p = self._aid
        k = math.exp(-dt / p.inflow_learning_time)
        sxx = k * self._sxx[side] + phi * ua * ua * dt
        sxy = k * self._sxy[side] + phi * ua * u_t * dt
        # phi u_a / h: this sample's share of d S_xy / d Q_p, h = g K_Q' 2 pi / (|omega_s| D) (S13)
        db = ua * abs(w_s) * d * g * dkq / (2.0 * math.pi * sq * sq * den) if den > 0.0 else 0.0
        sb = k * self._sb[side] + db * dt
        self._sxx[side], self._sxy[side], self._sb[side] = sxx, sxy, sb
        prior = p.sigma_inflow**2 * p.inflow_learning_time
        eta = (sxy + prior) / (sxx + prior)
        vb = slow2 * (sb / (sxx + prior)) ** 2  # the variance of eta that the slow error gives
        if vb > 0.0:
            v0 = sigma_eta * sigma_eta
            eta = 1.0 + (eta - 1.0) * v0 / (v0 + vb)
        self._eta[side] = min(max(eta, 0.5), 2.0)

    def _calibrate(self, chi2: float, dt: float) -> None:
        """(S11) the scale lambda >= 1 of sigma_Q^2, adapted so that the median of chi2(J*) (S5) is
        that of a chi-square of one degree of freedom, 0.455: log lambda steps by +-dt / tau_lambda."""
        k = math.exp(dt / self._aid.calibration_time)
        lam = self._lam * k if chi2 > CHI2_MEDIAN else self._lam / k
        self._lam = lam if lam > 1.0 else 1.0

    def _calibrate_inflow(self, dq: float, sq: float, hs: float, su0: float, dt: float) -> None:
        """(S13) the speed side's excess variance delta_u^2 [m^2/s^2]: the weighted least squares of the
        torque innovation's excess D^2 - S0 on its sensitivity h^2 to the inflow, both normalised by the
        innovation's variance S, over ``inflow_calibration_time``, with a prior delta_u^2 = 0 worth
        :data:`INFLOW_PRIOR_S` seconds of samples where the speed carries all of S."""
        du2 = self._du2
        su2 = su0 * su0
        h2 = hs * hs
        s0 = sq * sq + h2 * su2  # S of S12 with the configured sigma_u of S3
        s = s0 + h2 * du2
        z = dq * dq / s
        z = (z if z < 9.0 else 9.0) - s0 / s  # (D^2 - S0) / S, each D^2 clipped at 9 S
        r = h2 / s
        tau = self._aid.inflow_calibration_time
        k = math.exp(-dt / tau)
        self._mu_n = k * self._mu_n + r * z * dt
        self._mu_s = k * self._mu_s + r * r * dt
        p0 = self._aid.sigma_inflow**2
        out = self._mu_n / (self._mu_s + INFLOW_PRIOR_S / (p0 * p0))
        self._du2 = out if out > 0.0 else 0.0

    def _aided(self, e: Estimate, omega_s: float) -> Estimate:
        p = self._aid
        bp = self._base.params.baseline
        t = e.stamp
        dt = t - self._last_t if math.isfinite(self._last_t) else 0.0
        if dt < 0.0 or e.reinitialised:
            dt = 0.0
        self._last_t = t
        fresh = self._surge.fresh(t, bp.max_age)
        if fresh:
            ua = wake_advance_speed(self._surge.speed, bp.wake_fraction, bp.wake_fraction_reverse)
            if not math.isfinite(self._ua_f) or p.speed_filter <= 0.0 or self._avail == 0.0:
                self._ua_f = ua
            else:
                self._ua_f = ua + (self._ua_f - ua) * math.exp(-dt / p.speed_filter)
        self._avail = fade(self._avail, fresh, dt, p.fade_time)
        if self._avail == 0.0:
            self._weight = 0.0
            self._q_pred = _NAN
            self.aid = AidState(e.thrust, _NAN, _NAN, e.j_hat, _NAN, e.j_hat, _NAN, 0.0, 0.0, 0.0, fresh)
            return e
        # the speed is fresh or fading out: the last filtered inflow is used until the fade ends
        # the speed side reads omega_s of SpeedBlend (S14): omega_hat carries the torque channel's error
        w_s, q_hat, ua = omega_s, e.torque, self._ua_f
        cm = self._base.thrust_map.curve_map(w_s)
        branch = 0 if w_s >= 0.0 else 1
        js, kqs, kts = self._tables[branch]
        d = cm.diameter
        side = 0 if ua >= 0.0 else 1
        wake = bp.wake_fraction if side == 0 else bp.wake_fraction_reverse
        su0 = math.hypot(p.sigma_wake * ua / (1.0 - wake), p.sigma_inflow)
        su = math.sqrt(su0 * su0 + self._du2) if self._du2 > 0.0 else su0  # S13: the learnt excess
        self._su = su
        a_j = ratio_weight(w_s, d, su)
        g = self._density * d**5 * abs(w_s) * w_s / (4.0 * math.pi**2)  # c D of M19 [N m]
        tip = 0.35 * d * w_s
        ua_raw = ua
        ua = ua * self._eta[side]
        j_m = measured_advance_ratio(cm, ua, w_s)
        q_scale = self._q_ref_c * 0.5 * self._density * (ua * ua + tip * tip) * self._a0 * d  # C_Q,ref q D
        sq0 = p.sigma_torque * q_scale
        q_pred = g * interp_clamped(j_m, js, kqs)  # the torque the speed side predicts (S4)
        rate = (q_pred - self._q_pred) / dt if dt > 0.0 and math.isfinite(self._q_pred) else 0.0
        self._q_pred = q_pred
        lag = self._tau_obs * rate  # (S4) the observer's lag behind the predicted torque's change
        sq2 = sq0 * sq0 + lag * lag
        sn = self._tn.rms  # sigma_n of S4 (NaN: none learnt), read once for S4, S8 and S10
        ext = 0.0  # (k_n sigma_n)^2 of S4, scaled by lambda of S11
        if p.torque_noise_gain > 0.0 and sn == sn:
            ext = (p.torque_noise_gain * sn) ** 2
        lam = self._lam if p.calibration_time > 0.0 else 1.0
        sq = math.sqrt(sq2 + lam * ext)
        self._sq = sq
        if sq > 0.0:
            j1, x1 = fuse_ratio(js, kqs, j_m, a_j, g, q_hat, sq, j_m)
            j_f, chi2 = j1, x1
            if bisect.bisect_right(js, e.j_hat) != bisect.bisect_right(js, j_m):
                # the 001 inverse lies on another segment: the other local minimum (S5)
                j2, x2 = fuse_ratio(js, kqs, j_m, a_j, g, q_hat, sq, e.j_hat)
                if x2 < x1:
                    j_f, chi2 = j2, x2
            off = (lam - 1.0) * ext / (sq * sq)  # (S11) the share of chi2 the calibration explains
            excess = chi2 - off if chi2 > off else 0.0
            c = math.exp(-0.5 * excess)
            if p.calibration_time > 0.0 and fresh and dt > 0.0 and ext > 0.0:
                self._calibrate(chi2, dt)
            if fresh and p.inflow_learning_time > 0.0 and dt > 0.0:
                slow2 = lam * (p.torque_drift * sn) ** 2 if sn == sn else 0.0  # (S10) k_d sigma_n
                sigma_eta = p.sigma_wake / (1.0 - wake)
                self._learn(side, js, kqs, j_f, ua_raw, w_s, d, g, q_hat, sq, a_j, dt, slow2, sigma_eta)
            if fresh and p.inflow_calibration_time > 0.0 and dt > 0.0 and w_s != 0.0:
                # (S13) h = dQ/du_a at J_m: c D K_Q'(J_m) 2 pi / (|omega_s| D)
                hs = g * _value_slope(js, kqs, j_m)[1] * 2.0 * math.pi / (abs(w_s) * d)
                self._calibrate_inflow(q_hat - q_pred, sq, hs, su0, dt)
        else:  # no flow and no shaft speed: nothing to weigh
            j_f, chi2, c, excess = e.j_hat, _NAN, 0.0, 0.0
        kt_f, dkt = _value_slope(js, kts, j_f)
        kq_f, dkq = _value_slope(js, kqs, j_f)
        if sq > 0.0 and excess > 0.0:
            lo, hi = self._told_j[branch]
            if lo < j_f < hi:
                # (S12) where the table is known: more torque than the speed side predicts is an inflow
                # fault of size fault_torque (no loss raises it), less a loss of size loss_torque
                size = p.fault_torque if abs(q_hat) > abs(g * kq_f) else p.loss_torque
                if not math.isinf(size):
                    c = fault_consistency(excess, a_j, g * dkq / sq, sq, size * q_scale)
        gb = cm.gqt_bounded(j_f)
        kappa = torque_share(g / d * dkt, g * gb * dkq, gb, a_j, g * dkq / sq, sq) if sq > 0.0 else 1.0
        t_f = g / d * kt_f + kappa * gb * (q_hat - g * kq_f)
        rise = p.rise_time
        if p.rise_noise > 0.0 and sn == sn and q_scale > 0.0:
            rise *= rise_scale(sn / q_scale, p.rise_noise)  # (S8) the torque channel's learnt noise
        self._weight = weight_filter(self._weight, c, dt, p.fall_time, rise)
        w = self._avail * self._weight
        thrust = e.thrust + w * (t_f - e.thrust)
        j_used = e.j_hat + w * (j_f - e.j_hat)
        self.aid = AidState(e.thrust, t_f, j_m, e.j_hat, j_f, j_used, chi2, c, self._avail, w, fresh)
        return Estimate(  # dataclasses.replace costs ~10 us a sample here
            stamp=e.stamp,
            thrust=thrust,
            torque=e.torque,
            omega_hat=e.omega_hat,
            j_hat=j_used,
            u_a_hat=advance_speed_estimate(j_used, e.omega_hat, d),
            zone=e.zone,
            thrust_ct=e.thrust_ct,
            thrust_static=e.thrust_static,
            residual=e.residual,
            reinitialised=e.reinitialised,
        )


AnyEstimator: TypeAlias = ThrustEstimator | SpeedAidedEstimator


def build_estimator(params: EstimatorParams) -> AnyEstimator:
    """The estimator ``params`` ask for: a :class:`SpeedAidedEstimator` when ``speed_aid.enabled``,
    else the plain :class:`~thrust_estimator.core.estimator.ThrustEstimator` (the 001 scheme)."""
    if params.speed_aid.enabled:
        return SpeedAidedEstimator(params)
    return ThrustEstimator(params)


def reconfigure_estimator(est: AnyEstimator, params: EstimatorParams) -> AnyEstimator:
    """``est`` with ``params`` in use, keeping its state (:meth:`ThrustEstimator.reconfigure`).

    A plain estimator whose new parameters switch the aid on comes back wrapped in a
    :class:`SpeedAidedEstimator` (its observer state kept); an aided one stays aided and with
    ``speed_aid.enabled: false`` gives the base estimates."""
    if isinstance(est, SpeedAidedEstimator):
        est.reconfigure(params)
        return est
    est.reconfigure(params)
    if not params.speed_aid.enabled:
        return est
    return SpeedAidedEstimator(params, base=est)


def aid_diagnostics(est: AnyEstimator) -> dict[str, object]:
    """The speed aid's diagnostic key/values (node diagnostics, replay summary).

    ``speed_aid``: ``off`` (disabled), ``in use`` (the measured ratio has weight) or ``idle``
    (enabled, but no fresh surge speed or no consistency); with the aid enabled also
    ``speed_aid.weight`` (w of S9), ``speed_aid.availability`` (S7), ``speed_aid.consistency`` (S8)
    ``speed_aid.speed_fresh``, the learnt noise of the motor-torque channel
    ``speed_aid.torque_noise_n_m``, the torque uncertainty sigma_Q of S4 in use,
    ``speed_aid.sigma_q_n_m``, the learnt scale lambda of S11, ``speed_aid.calibration``, the
    inflow's uncertainty sigma_u of S3 in use, ``speed_aid.sigma_u_m_s``, and its learnt excess
    delta_u of S13, ``speed_aid.inflow_excess_m_s``, and the share k of S14 of the measured shaft speed
    in the speed side's, ``speed_aid.speed_blend``, and the learnt inflow factors of S10,
    ``speed_aid.inflow_factor_ahead`` (u_a >= 0) and ``speed_aid.inflow_factor_astern`` (u_a < 0).
    """
    if not isinstance(est, SpeedAidedEstimator) or not est.params.enabled:
        return {"speed_aid": "off"}
    s = est.aid
    return {
        "speed_aid": "in use" if s.in_use else "idle",
        "speed_aid.weight": float(s.weight),
        "speed_aid.availability": float(s.availability),
        "speed_aid.consistency": float(s.consistency),
        "speed_aid.speed_fresh": bool(s.fresh),
        "speed_aid.torque_noise_n_m": float(est.torque_noise),
        "speed_aid.sigma_q_n_m": float(est.sigma_q),
        "speed_aid.calibration": float(est.calibration),
        "speed_aid.sigma_u_m_s": float(est.sigma_u),
        "speed_aid.inflow_excess_m_s": float(est.inflow_excess),
        "speed_aid.speed_blend": float(est.speed_blend),
        "speed_aid.inflow_factor_ahead": float(est.inflow_factor[0]),
        "speed_aid.inflow_factor_astern": float(est.inflow_factor[1]),
    }
