"""Propeller-torque / shaft-speed observer of 001: M17–M18 (001 eq. 15–18) and Proposition 1.

:class:`Observer` integrates M17–M18 with the friction Q_f of M12 split as kf2 omega + N(omega):
the linear part exactly over each sub-step for inputs linear between samples (first-order hold,
:mod:`~thrust_estimator.core.step_matrices`), the stiff nonlinear friction N implicitly at the end of the step
(safeguarded Newton), so no chatter when omega_hat crosses zero.  :func:`check_gains` refuses
gains whose linearised error dynamics are not stable ((S1) l1 > -kf2 - J_m/tau1, (S2) l2 >
-(kf2 + l1)/tau1, l2 > 0) and reports the poles and the Proposition 1 (A4–A5) certificate.  Units
SI: omega [rad/s], torques [N m], J_m [kg m^2], time [s].  The discretisation, the stability
conditions and the reconstruction of Proposition 1 are derived in docs/MODEL.md (M17–M18).
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.shaft import Shaft
from thrust_estimator.core.step_matrices import Mat2, StepMatrixFunction, linear_step_matrices
from thrust_estimator.core.validation import build_section, check_fields, param, param_mapping, positive

__all__ = [
    "CACHE_SIZE",
    "DEFAULT_MAX_SUBSTEP",
    "MAX_SUBSTEPS",
    "SUBSTEP_SLACK",
    "GainReport",
    "Observer",
    "ShaftObserverGains",
    "check_gains",
    "linear_step_matrices",
]

DEFAULT_MAX_SUBSTEP = 5.0e-3
"""Default longest integration sub-step of :class:`Observer` [s]."""

CACHE_SIZE = 64
"""Steps whose matrices an :class:`Observer` keeps (the oldest goes first; a miss costs a few us)."""

MAX_SUBSTEPS = 10_000
"""Most sub-steps one sample may take (the longest step over ``max_substep``): bounds a sample's cost."""

SUBSTEP_SLACK = 1.02
"""A sub-step may be this much longer than ``max_substep``: a jittered nominal step stays one."""

_Mat = Mat2


@dataclass(frozen=True, slots=True)
class ShaftObserverGains:
    """Gains of the shaft observer M17–M18 (001 eq. 15–16; paper values l1 3, l2 80, tau1 10).

    ``tau1`` is the time constant of the torque model dQ_p/dt = -Q_p/tau1 + w1 (001 eq. 14);
    ``max_substep`` the longest integration sub-step of :class:`Observer`.  Whether the gains
    make the error dynamics stable for a given shaft is :func:`check_gains`.
    """

    l1: float = param(
        doc="observer gain l1 (M17)",
        unit="kg m^2/s",
        low=-1.0e12,
        high=1.0e12,
        rule="in [-1e12, 1e12], l1 > -(kf2 + J_m/tau1) (S1)",
    )
    l2: float = param(
        doc="observer gain l2 (M18); stable for l2 > -(kf2 + l1)/tau1 (S2)",
        unit="kg m^2/s^2",
        low=0.0,
        low_open=True,
        high=1.0e15,
    )
    tau1: float = param(doc="propeller-torque time constant tau1 (M18)", unit="s", low=1.0e-6, high=1.0e6)
    max_substep: float = param(
        DEFAULT_MAX_SUBSTEP, doc="longest observer integration sub-step", unit="s", low=1.0e-6, high=1.0
    )

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], prefix: str = "observer") -> ShaftObserverGains:
        """Build from keys ``l1``, ``l2``, ``tau1`` and the optional ``max_substep``."""
        return build_section(cls, data, prefix)

    def to_mapping(self) -> dict[str, float]:
        """The inverse of :meth:`from_mapping`."""
        return param_mapping(self)


@dataclass(frozen=True, slots=True)
class GainReport:
    """Result of :func:`check_gains` (only returned for stable gains).

    - ``poles`` [1/s]: eigenvalues of the linearised error dynamics with the
      friction slope kf2 only (the slowest case); ``poles_stiff`` with the
      largest slope kf2 + alpha (at omega_hat = 0).
    - ``conditions``: the stability conditions (S1), (S2) with their bounds.
    - ``torque_bias``: relative steady-state error of Qp_hat for a constant Q_p
      and an exact friction model, (kf2 + l1) / (kf2 + l1 + l2 tau1) [-]
      (the price of the leaky torque model 001 eq. 14; cf. 001 Fig. 12).
    - Proposition 1 (A4–A5) certificate: ``prop1_holds``, ``alpha``
      [N m s/rad] (friction sector bound), ``kappa``, ``mu`` [1/(kg m^2)],
      ``p11``, ``p12``, ``p22``, ``q1``, ``q2`` (001 eq. 29, 36, 43–44, with
      p12 = 1), ``a4_bound`` (upper bound of l2 in A4), ``a5_bound`` (lower
      bound of l1 in A5), ``prop1_reason`` (why not, when it fails).
    """

    stable: bool
    poles: tuple[complex, complex]
    poles_stiff: tuple[complex, complex]
    conditions: tuple[str, ...]
    torque_bias: float
    prop1_holds: bool
    alpha: float
    kappa: float
    mu: float
    p11: float
    p12: float
    p22: float
    q1: float
    q2: float
    a4_bound: float
    a5_bound: float
    prop1_reason: str

    def summary(self) -> str:
        """One line for logs and diagnostics."""
        p = ", ".join(_fmt_pole(z) for z in self.poles)
        prop = "holds" if self.prop1_holds else f"not shown ({self.prop1_reason})"
        return f"stable, poles [{p}] 1/s, torque bias {self.torque_bias:.2%}, Proposition 1 (A4-A5) {prop}"


def _fmt_pole(z: complex) -> str:
    if abs(z.imag) < 1e-12 * max(1.0, abs(z.real)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


def _eig2(m00: float, m01: float, m10: float, m11: float) -> tuple[complex, complex]:
    s = 0.5 * (m00 + m11)
    disc = 0.25 * (m00 - m11) ** 2 + m01 * m10
    r = cmath.sqrt(disc)
    return (s + r, s - r)


def check_gains(
    shaft: Shaft,
    gains: ShaftObserverGains,
    *,
    kappa: float | None = None,
    mu: float | None = None,
    prefix: str = "observer",
) -> GainReport:
    """Check the observer gains against ``shaft`` (see the module docstring).

    Raises ParameterError naming ``<prefix>.l1`` / ``<prefix>.l2`` and the
    violated condition (S1) / (S2) when the linearised error dynamics are not
    stable.  Otherwise returns a :class:`GainReport` with the poles and the
    Proposition 1 (A4–A5) check; ``kappa`` > 0 and 0 < ``mu`` < 2/J_m may be
    given, else a certificate is searched (mu = 1/J_m, kappa = twice the
    smallest value that satisfies A5, raised if A4 needs it).
    """
    jm = shaft.inertia
    fr = shaft.friction
    kf2 = fr.kf2
    l1, l2, tau1 = gains.l1, gains.l2, gains.tau1
    s1 = -kf2 - jm / tau1
    if not l1 > s1:
        raise ParameterError(
            f"{prefix}.l1",
            l1,
            f"must be > -(kf2 + J_m/tau1) = {s1:.6g} (S1: trace of the error dynamics < 0)",
        )
    s2 = -(kf2 + l1) / tau1
    if not l2 > s2:
        raise ParameterError(
            f"{prefix}.l2",
            l2,
            f"must be > -(kf2 + l1)/tau1 = {s2:.6g} (S2: determinant of the error dynamics > 0)",
        )
    alpha = fr.sector_bound()
    poles = _eig2(-(kf2 + l1) / jm, -1.0 / jm, l2, -1.0 / tau1)
    poles_stiff = _eig2(-(kf2 + alpha + l1) / jm, -1.0 / jm, l2, -1.0 / tau1)
    conditions = (f"S1: l1 = {l1:.6g} > {s1:.6g}", f"S2: l2 = {l2:.6g} > {s2:.6g}")
    bias = (kf2 + l1) / (kf2 + l1 + l2 * tau1)

    # Proposition 1 (A4-A5), in the Appendix's scaling: a = alpha / J_m.
    a = alpha / jm
    reason = ""
    mu_v = 1.0 / jm if mu is None else positive("mu", mu)
    if not mu_v < 2.0 / jm:
        raise ParameterError("mu", mu_v, f"must be < 2/J_m = {2.0 / jm:.6g} (001 eq. 40)")
    margin = kf2 + l1
    if kappa is not None:
        kappa_v = positive("kappa", kappa)
    elif margin > 0.0:
        kappa_min = (l2 / a**2 + 1.0 / (2.0 * mu_v)) / margin
        kappa_v = max(2.0 * kappa_min, math.sqrt(2.0 * l2 / (a**4 * jm)))
    else:
        kappa_v = float("nan")
    p11 = p12 = p22 = q1 = q2 = a4 = a5 = float("nan")
    holds = False
    if not margin > 0.0:
        reason = f"A5 needs l1 > -kf2 = {-kf2:.6g}"
    else:
        a4 = a**4 * kappa_v**2 * jm
        a5 = -kf2 + l2 / (a**2 * kappa_v) + 1.0 / (2.0 * mu_v * kappa_v)
        p12 = 1.0
        p11 = p12 * a**2 * kappa_v * jm
        p22 = (p12 * (kf2 + l1) / jm + p12 / tau1 + p11 / jm + p12 * a) / l2  # eq. (36)
        q1 = p11 * (kf2 + l1) / jm - p12 * l2 - p12 * a**2 / (2.0 * mu_v)  # eq. (43)
        q2 = p22 / tau1 + p12 / jm - mu_v * p12 / 2.0  # eq. (44)
        det_p1 = p11 * p22 - p12 * p12
        if not l2 < a4:
            reason = f"A4: l2 = {l2:.6g} >= a^4 kappa^2 J_m = {a4:.6g}"
        elif not l1 > a5:
            reason = f"A5: l1 = {l1:.6g} <= {a5:.6g}"
        elif not (p11 > 0.0 and det_p1 > 0.0):
            reason = "P1 is not positive definite"
        elif not (q1 > 0.0 and q2 > 0.0):
            reason = f"q1 = {q1:.3g}, q2 = {q2:.3g} not both > 0"
        else:
            holds = True
    return GainReport(
        stable=True,
        poles=poles,
        poles_stiff=poles_stiff,
        conditions=conditions,
        torque_bias=bias,
        prop1_holds=holds,
        alpha=alpha,
        kappa=kappa_v,
        mu=mu_v,
        p11=p11,
        p12=p12,
        p22=p22,
        q1=q1,
        q2=q2,
        a4_bound=a4,
        a5_bound=a5,
        prop1_reason=reason,
    )


# ---------------------------------------------------------------------------
# the observer
# ---------------------------------------------------------------------------


class Observer:
    """The observer M17–M18 (001 eq. 15–16) for one shaft, advanced sample by sample.

    ``Observer(shaft, gains, max_substep=5e-3)`` checks the gains
    (:func:`check_gains`, a ParameterError for unstable ones; the report is
    :attr:`report`).  Call :meth:`initialise` with the first sample, then
    :meth:`step` with each new sample and the interval ``dt`` [s] since the
    previous one.  State: :attr:`omega_hat` [rad/s], :attr:`torque_hat`
    (Qp_hat) [N m]; :attr:`residual` = omega - omega_hat at the last sample.
    """

    __slots__ = (
        "_a",
        "_cache",
        "_eps",
        "_gains",
        "_init",
        "_jm",
        "_kf1c",
        "_kf2",
        "_kf3",
        "_kf4",
        "_l1",
        "_l2",
        "_max_substep",
        "_n_hat",
        "_nmax",
        "_omega_in",
        "_qm_in",
        "_rgb",
        "_ring",
        "_ring_at",
        "_shaft",
        "_step_fn",
        "_substep",
        "omega_hat",
        "report",
        "residual",
        "torque_hat",
    )

    def __init__(self, shaft: Shaft, gains: ShaftObserverGains, max_substep: float | None = None) -> None:
        self.omega_hat = 0.0
        self.torque_hat = 0.0
        self.residual = 0.0
        self._omega_in = 0.0
        self._qm_in = 0.0
        self._n_hat = 0.0
        self._init = False
        self._configure(shaft, gains, max_substep)

    def _configure(self, shaft: Shaft, gains: ShaftObserverGains, max_substep: float | None) -> None:
        if not isinstance(shaft, Shaft):
            raise ParameterError("shaft", shaft, "must be a Shaft")
        if not isinstance(gains, ShaftObserverGains):
            raise ParameterError("observer", gains, "must be ShaftObserverGains")
        self.report = check_gains(shaft, gains)
        step = gains.max_substep if max_substep is None else max_substep
        self._max_substep = positive("observer.max_substep", step)
        self._substep = SUBSTEP_SLACK * self._max_substep  # the longest sub-step with its slack [s]
        self._shaft = shaft
        self._gains = gains
        fr = shaft.friction
        self._jm = shaft.inertia
        self._rgb = shaft.gear_ratio
        self._kf1c = fr.kf1 * 2.0 / math.pi
        self._kf2 = fr.kf2
        self._kf3 = fr.kf3
        self._kf4 = fr.kf4
        self._eps = fr.epsilon
        self._nmax = fr.kf1 + fr.kf3 * math.pi / 2.0
        self._l1 = gains.l1
        self._l2 = gains.l2
        self._a: _Mat = (-(fr.kf2 + gains.l1) / self._jm, -1.0 / self._jm, gains.l2, -1.0 / gains.tau1)
        self._cache: dict[int, tuple[int, _Mat, _Mat, _Mat]] = {}
        self._step_fn = StepMatrixFunction(self._a)
        self._ring = [-1] * CACHE_SIZE  # the cached steps in the order they came; -1 free
        self._ring_at = 0
        if self._init:
            self._n_hat = self.nonlinear_friction(self.omega_hat)

    @property
    def shaft(self) -> Shaft:
        """The configured shaft."""
        return self._shaft

    @property
    def gains(self) -> ShaftObserverGains:
        """The configured gains."""
        return self._gains

    @property
    def max_substep(self) -> float:
        """Longest integration sub-step [s]."""
        return self._max_substep

    @property
    def initialised(self) -> bool:
        """True once :meth:`initialise` has been called (and until :meth:`reset`)."""
        return self._init

    def reconfigure(self, shaft: Shaft, gains: ShaftObserverGains, max_substep: float | None = None) -> None:
        """Swap shaft and gains, keeping the state (omega_hat, Qp_hat, last input).

        Validated first: on a ParameterError nothing changes.
        """
        old = (self._shaft, self._gains, self._max_substep)
        try:
            self._configure(shaft, gains, max_substep)
        except ParameterError:
            self._configure(*old)
            raise

    def reset(self) -> None:
        """Forget the state; the next sample must go to :meth:`initialise`."""
        self._init = False
        self.omega_hat = 0.0
        self.torque_hat = 0.0
        self.residual = 0.0

    def friction(self, omega: float) -> float:
        """Q_f(omega) [N m] (M12, 001 eq. 2) of the configured shaft (:meth:`Friction.torque`)."""
        return float(self._shaft.friction.torque(float(omega)))

    def nonlinear_friction(self, omega: float) -> float:
        """N(omega) = Q_f(omega) - kf2 omega [N m] (M12), the part :meth:`step` takes implicitly."""
        w = float(omega)
        return self.friction(w) - self._kf2 * w

    def initialise(self, omega: float, motor_torque: float, torque_hat: float | None = None) -> None:
        """Start from a sample: omega_hat = omega, Qp_hat = R_gb Q_m - Q_f(omega) unless given.

        The default is the propeller torque of M11 with the acceleration
        neglected. ``omega`` [rad/s], ``motor_torque`` Q_m [N m].
        """
        self.omega_hat = float(omega)
        if torque_hat is None:
            torque_hat = self._rgb * motor_torque - self.friction(omega)
        self.torque_hat = float(torque_hat)
        self.residual = 0.0
        self._omega_in = float(omega)
        self._qm_in = float(motor_torque)
        self._n_hat = self.nonlinear_friction(self.omega_hat)
        self._init = True

    def step_matrices(self, dt_ns: int) -> tuple[int, _Mat, _Mat, _Mat]:
        """(n, E, P, K) of a step of ``dt_ns`` [ns] > 0 taken as n equal sub-steps h = dt/n.

        E, P, K are the exact step matrices of the linear part at h
        (:class:`~thrust_estimator.core.step_matrices.StepMatrixFunction`); n is the least number of
        sub-steps no longer than :data:`SUBSTEP_SLACK` ``max_substep`` (doubled until
        P[0][0] > 0).  Kept for the last :data:`CACHE_SIZE` distinct steps, keyed by the integer
        nanoseconds, so periodic stamps always hit and a jittered step costs one closed-form
        evaluation.
        """
        entry = self._cache.get(dt_ns)
        if entry is None:
            entry = self._new_step(dt_ns)
        return entry

    def _new_step(self, dt_ns: int) -> tuple[int, _Mat, _Mat, _Mat]:
        """The entry of :meth:`step_matrices` for a step not in the cache, put into it."""
        dt = dt_ns * 1e-9
        x = dt / self._substep - 1e-9
        n = 1 if x <= 1.0 else math.ceil(x)  # max(1, ceil(x))
        while True:
            e, p, k = self._step_fn(dt / n)
            if p[0] > 0.0 or n > 1 << 20:
                break
            n *= 2
        entry = (n, e, p, k)
        ring, i = self._ring, self._ring_at
        old = ring[i]
        if old >= 0:
            del self._cache[old]
        ring[i] = dt_ns
        i += 1
        self._ring_at = 0 if i == CACHE_SIZE else i
        self._cache[dt_ns] = entry
        return entry

    def _solve_friction(self, a0: float, c: float, guess: float) -> tuple[float, float]:
        """Root w of w + c N(w) = a0 (strictly increasing in w) by safeguarded Newton, and N(w).

        The one form of N(omega) (M12 less kf2 omega) and its slope that :meth:`step` evaluates;
        test/core/test_observer.py holds it against :meth:`Friction.torque`.
        """
        kf1c, kf3, kf4, eps = self._kf1c, self._kf3, self._kf4, self._eps
        lo = a0 - c * self._nmax
        hi = a0 + c * self._nmax
        w = min(max(guess, lo), hi)
        tol = 1e-9 * eps + 1e-14 * abs(a0)
        for _ in range(100):
            x = w / eps
            nw = kf1c * math.atan(x) + kf3 * math.atan(kf4 * w)
            g = w + c * nw - a0
            if g > 0.0:
                hi = w
            elif g < 0.0:
                lo = w
            else:
                return w, nw
            dg = 1.0 + c * (kf1c / (eps * (1.0 + x * x)) + kf3 * kf4 / (1.0 + (kf4 * w) ** 2))
            w_new = w - g / dg
            if not lo < w_new < hi:
                w_new = 0.5 * (lo + hi)
            if abs(w_new - w) <= tol or hi - lo <= tol:
                w = w_new
                break
            w = w_new
        return w, kf1c * math.atan(w / eps) + kf3 * math.atan(kf4 * w)

    def step(self, dt: float, omega: float, motor_torque: float) -> tuple[float, float]:
        """Advance by ``dt`` [s] > 0 to a new sample (``omega`` [rad/s], ``motor_torque`` [N m]).

        ``dt`` is taken to the nanosecond (stamps are integer nanoseconds; at least 1 ns), see
        :meth:`step_ns`.  Returns (omega_hat, Qp_hat).  Not initialised: initialises from this
        sample.
        """
        if not dt > 0.0:
            if not self._init:
                self.initialise(omega, motor_torque)
                return self.omega_hat, self.torque_hat
            raise ValueError(f"dt = {dt!r}: must be > 0")
        return self.step_ns(max(1, round(dt * 1e9)), omega, motor_torque)

    def step_ns(self, dt_ns: int, omega: float, motor_torque: float) -> tuple[float, float]:
        """Advance by ``dt_ns`` [ns] > 0 to a new sample (``omega`` [rad/s], ``motor_torque`` [N m]).

        The inputs are interpolated linearly from the previous sample (first-order hold) over
        the sub-steps of :meth:`step_matrices`.  Returns (omega_hat, Qp_hat).  Not initialised:
        initialises from this sample.

        The per-sample form: a step of one sub-step (the usual one) runs with the cache look-up
        and :meth:`_solve_friction` inlined; longer steps go to :meth:`step_ns_reference`, the
        plain form.  Both give the same state bit for bit (test/core/test_observer.py).
        """
        if not self._init or not dt_ns > 0:
            return self.step_ns_reference(dt_ns, omega, motor_torque)
        entry = self._cache.get(dt_ns)
        if entry is None:
            entry = self._new_step(dt_ns)
        if entry[0] != 1:
            return self.step_ns_reference(dt_ns, omega, motor_torque)
        _, (e00, e01, e10, e11), (p00, p01, p10, p11), (k00, k01, k10, k11) = entry
        jm, rgb, l1, l2 = self._jm, self._rgb, self._l1, self._l2
        w0, q0, n0 = self.omega_hat, self.torque_hat, self._n_hat
        om_a, qm_a = self._omega_in, self._qm_in
        c = p00 / jm
        # the one sub-step of step_ns_reference (i = 0, n = 1; "+ 0 * d" keeps its signed zeros)
        d_om = omega - om_a
        d_qm = motor_torque - qm_a
        oa = om_a + 0 * d_om
        qa = qm_a + 0 * d_qm
        ob = oa + d_om
        qb = qa + d_qm
        v0a = (rgb * qa + l1 * oa) / jm
        v1a = -l2 * oa
        dv0 = (rgb * (qb - qa) + l1 * (ob - oa)) / jm
        dv1 = -l2 * (ob - oa)
        a0 = e00 * w0 + e01 * q0 + p00 * v0a + p01 * v1a + k00 * dv0 + k01 * dv1
        a1 = e10 * w0 + e11 * q0 + p10 * v0a + p11 * v1a + k10 * dv0 + k11 * dv1
        # _solve_friction(a0, c, a0 - c n0) inlined
        kf1c, kf3, kf4, eps = self._kf1c, self._kf3, self._kf4, self._eps
        atan = math.atan
        lo = a0 - c * self._nmax
        hi = a0 + c * self._nmax
        w = a0 - c * n0
        if lo > w:
            w = lo
        if hi < w:
            w = hi
        tol = 1e-9 * eps + 1e-14 * abs(a0)
        nw = math.nan
        for _ in range(100):
            x = w / eps
            nw = kf1c * atan(x) + kf3 * atan(kf4 * w)
            g = w + c * nw - a0
            if g > 0.0:
                hi = w
            elif g < 0.0:
                lo = w
            else:
                break
            dg = 1.0 + c * (kf1c / (eps * (1.0 + x * x)) + kf3 * kf4 / (1.0 + (kf4 * w) ** 2))
            w_new = w - g / dg
            if not lo < w_new < hi:
                w_new = 0.5 * (lo + hi)
            if abs(w_new - w) <= tol or hi - lo <= tol:
                w = w_new
                nw = kf1c * atan(w / eps) + kf3 * atan(kf4 * w)
                break
            w = w_new
        else:
            nw = kf1c * atan(w / eps) + kf3 * atan(kf4 * w)
        q0 = a1 - p10 / jm * nw
        self.omega_hat = w
        self.torque_hat = q0
        self._n_hat = nw
        self.residual = omega - w
        self._omega_in = float(omega)
        self._qm_in = float(motor_torque)
        return w, q0

    def step_ns_reference(self, dt_ns: int, omega: float, motor_torque: float) -> tuple[float, float]:
        """The plain form of :meth:`step_ns`: every sub-step through :meth:`_solve_friction`."""
        if not self._init:
            self.initialise(omega, motor_torque)
            return self.omega_hat, self.torque_hat
        if not dt_ns > 0:
            raise ValueError(f"dt_ns = {dt_ns!r}: must be > 0")
        n, (e00, e01, e10, e11), (p00, p01, p10, p11), (k00, k01, k10, k11) = self.step_matrices(dt_ns)
        jm, rgb, l1, l2 = self._jm, self._rgb, self._l1, self._l2
        w0, q0, n0 = self.omega_hat, self.torque_hat, self._n_hat
        om_a, qm_a = self._omega_in, self._qm_in
        c = p00 / jm
        p10j = p10 / jm
        d_om = (omega - om_a) / n
        d_qm = (motor_torque - qm_a) / n
        for i in range(n):
            oa = om_a + i * d_om
            ob = oa + d_om
            qa = qm_a + i * d_qm
            qb = qa + d_qm
            v0a = (rgb * qa + l1 * oa) / jm
            v1a = -l2 * oa
            dv0 = (rgb * (qb - qa) + l1 * (ob - oa)) / jm
            dv1 = -l2 * (ob - oa)
            a0 = e00 * w0 + e01 * q0 + p00 * v0a + p01 * v1a + k00 * dv0 + k01 * dv1
            a1 = e10 * w0 + e11 * q0 + p10 * v0a + p11 * v1a + k10 * dv0 + k11 * dv1
            w0, n0 = self._solve_friction(a0, c, a0 - c * n0)
            q0 = a1 - p10j * n0
        self.omega_hat = w0
        self.torque_hat = q0
        self._n_hat = n0
        self.residual = omega - w0
        self._omega_in = float(omega)
        self._qm_in = float(motor_torque)
        return w0, q0
