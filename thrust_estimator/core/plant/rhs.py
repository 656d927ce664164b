"""The plant's right-hand side: one compiled closure over plain floats (no I/O).

:func:`build_rhs` binds the parameters and the scenario's profiles into ``rhs(t, *state,
command)``, which returns an :class:`RhsOutput`: the state derivatives, the diagonal W of the
Jacobian and the outputs of the step.  For speed the closure inlines M5 (advance speed, with the
time-varying wake and the disc-inflow lag), M12 (friction, with the drift s(t)), M14 (surge) and
the ventilation torque factor; it calls
:func:`~thrust_estimator.core.losses.unsteady_weight`, the M15 functions of
:mod:`~thrust_estimator.core.vessel` and :meth:`VentilationParams.rate
<thrust_estimator.core.losses.VentilationParams.rate>`.  The 21-harmonic C_T/C_Q series (M7-M9)
is one unrolled complex Horner polynomial (:func:`compile_series`).  test/core/plant/test_rhs.py
holds each inline form against its reference function.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NamedTuple

from thrust_estimator.core.losses import unsteady_weight
from thrust_estimator.core.vessel import WAKE_MAX, axial_flow_rate, axial_flow_steady

if TYPE_CHECKING:
    from thrust_estimator.core.plant.params import PlantParams, ScenarioSpec

__all__ = ["LoadFluctuation", "RhsOutput", "Series", "build_rhs", "compile_series", "propeller_series"]

Series = Callable[[float, float], tuple[float, float]]
"""(T [N], Q [N m]) = series(u_a [m/s], omega [rad/s]) after M6-M9."""


class RhsOutput(NamedTuple):
    """What one evaluation of the right-hand side returns (a NamedTuple: built ~24 000 times per minute).

    ``d_*``: the derivatives of the state (omega, speed-loop integral, delivered torque, surge
    speed, axial flow u_p, ventilation factor vent_T, lagged disc inflow u_d); ``j_*``: the
    diagonal W of the Jacobian (the integral's own slope is 0); then the outputs: ``thrust`` T_p
    [N] and ``torque`` Q_p [N m] after the losses, ``motor_torque`` Q_m delivered [N m],
    ``u_map`` [m/s] the speed that enters the propeller map, ``friction_torque`` Q_f [N m] (M12
    with drift), ``submergence_ratio`` h/R [-], ``surge_speed`` U [m/s], ``torque_command``
    [N m] (the demand before the lag), ``shaft_speed_reference`` [rad/s] (nan in torque mode),
    ``u_target`` [m/s] the quasi-steady (1 - w(t))(1 - w_s) U that the disc inflow u_d lags.
    """

    d_omega: float
    d_integral: float
    d_torque: float
    d_surge: float
    d_axial: float
    d_vent: float
    d_disc: float
    j_omega: float
    j_torque: float
    j_surge: float
    j_axial: float
    j_vent: float
    j_disc: float
    thrust: float
    torque: float
    motor_torque: float
    u_map: float
    friction_torque: float
    submergence_ratio: float
    surge_speed: float
    torque_command: float
    shaft_speed_reference: float
    u_target: float


_new = tuple.__new__  # RhsOutput without the Python-level NamedTuple.__new__ (~0.3 us per call)


class LoadFluctuation:
    """The random inputs held over one ``Plant.step`` (read by the rhs): the unsteady-load factors
    x_T, x_Q [-] and the turbulent disc inflow ``turbulence`` std x(t) [m/s]."""

    __slots__ = ("thrust", "torque", "turbulence")

    def __init__(self) -> None:
        self.thrust = 0.0
        self.torque = 0.0
        self.turbulence = 0.0


def _horner(coeffs: list[complex]) -> str:
    """Source of Horner's rule for sum_k c_k z^k (coefficients lowest power first)."""
    expr = repr(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        expr = f"({expr}) * z + {c!r}"
    return expr


def compile_series(
    a_t: list[float],
    b_t: list[float],
    a_q: list[float],
    b_q: list[float],
    x07: float,
    t_scale: float,
    q_scale: float,
) -> Series:
    """A fast (T, Q) = f(u_a, omega) after M6-M9 for one set of Fourier coefficients.

    C(beta) = sum_k A_k cos k beta + B_k sin k beta = Re sum_k (A_k - i B_k) z^k with
    z = e^{i beta} = (0.7 R omega + i u_a) / V_r (no trig call).  Horner's rule is
    unrolled into straight-line Python source with the coefficients as literals
    (``repr`` of a float round-trips exactly), which is ~25 % faster than a loop.
    T = C_T 1/2 rho V_r^2 A_0 = ``t_scale`` V_r^2 C_T, Q = ``q_scale`` V_r^2 C_Q; 0 at the origin.
    """
    ct = [complex(a, -b) for a, b in zip(a_t, b_t, strict=True)]
    cq = [complex(a, -b) for a, b in zip(a_q, b_q, strict=True)]
    source = (
        "def series(u, w):\n"
        f"    x = {x07!r} * w\n"
        "    r2 = u * u + x * x\n"
        "    if r2 <= 0.0:\n"
        "        return 0.0, 0.0\n"
        "    r = sqrt(r2)\n"
        "    z = complex(x / r, u / r)\n"
        f"    return {t_scale!r} * r2 * ({_horner(ct)}).real, {q_scale!r} * r2 * ({_horner(cq)}).real\n"
    )
    namespace: dict[str, Any] = {"sqrt": math.sqrt, "complex": complex}
    exec(compile(source, "<plant four-quadrant series>", "exec"), namespace)
    series: Series = namespace["series"]
    return series


def propeller_series(params: PlantParams) -> Series:
    """:func:`compile_series` for the plant's propeller (T, Q of M6-M9 at D, rho of ``params``)."""
    prop = params.propeller
    d = prop.diameter
    kt_scale = 0.5 * prop.water_density * math.pi * d * d / 4.0
    return compile_series(
        prop.a_t.tolist(),
        prop.b_t.tolist(),
        prop.a_q.tolist(),
        prop.b_q.tolist(),
        0.35 * d,  # 0.7 R
        kt_scale,
        kt_scale * d,
    )


def build_rhs(
    p: PlantParams, sc: ScenarioSpec, free_running: bool, load: LoadFluctuation
) -> Callable[..., RhsOutput]:
    """The right-hand side of the plant ``p`` in scenario ``sc``; ``load`` holds the unsteady-load factors."""
    prop = p.propeller
    d = prop.diameter
    radius = 0.5 * d
    x07 = 0.35 * d  # 0.7 R
    four_quadrant = propeller_series(p)

    sh = p.shaft
    fr = sh.friction
    inv_j = 1.0 / sh.inertia
    r_gb = sh.gear_ratio
    kf1c = fr.kf1 * 2.0 / math.pi
    inv_eps = 1.0 / fr.epsilon
    kf2, kf3, kf4 = fr.kf2, fr.kf3, fr.kf4
    drift = p.losses.friction_drift
    drift_on = drift.enabled
    drive = p.drive
    speed_mode = drive.mode == "speed"
    qmax = drive.max_torque
    kp, ki = drive.speed_loop.kp, drive.speed_loop.ki
    lag_tau = drive.torque_time_constant
    lag_on = lag_tau > 0.0
    inv_lag = 1.0 / lag_tau if lag_on else 0.0
    ref_profile = sc.shaft_speed
    torque_profile = sc.motor_torque
    towed = not free_running
    surge_profile = sc.surge_speed
    ves = p.vessel
    inv_m = 1.0 / ves.total_mass
    xu, xuu, one_t = ves.linear_damping, ves.quadratic_damping, 1.0 - ves.thrust_deduction
    inflow = p.inflow
    wf, wr = inflow.wake_forward, inflow.wake_reverse
    wake_on = inflow.wake_varies
    wake_profile = inflow.wake_profile
    wake_max = WAKE_MAX
    disc_on = inflow.disc_lag > 0.0
    inv_disc = 1.0 / inflow.disc_lag if disc_on else 0.0
    turb_on = inflow.turbulence.enabled
    depth = inflow.propeller_depth
    ws = p.losses.wake_screen
    ws_f = 1.0 - ws.wake_forward if ws.enabled else 1.0
    ws_r = 1.0 - ws.wake_reverse if ws.enabled else 1.0
    waves = p.losses.waves
    waves_on = waves.enabled
    vent = p.losses.ventilation
    vent_on = vent.enabled
    vent_m = vent.torque_exponent
    af = inflow.axial_flow
    af_on = af.enabled
    ul = p.losses.unsteady_load
    fluct = ul.intensity if ul.enabled else 0.0
    inv_r = 1.0 / radius

    def rhs(
        t: float,
        w: float,
        integ: float,
        q: float,
        u_s: float,
        u_p: float,
        vent_t: float,
        u_d: float,
        cmd_in: float | None,
    ) -> RhsOutput:
        # --- vessel speed and inflow (M5 with w(t), wake screen, disc lag, waves, turbulence)
        surge = surge_profile(t) if (towed and surge_profile is not None) else (0.0 if towed else u_s)
        if wake_on:
            wt = (wf if surge >= 0.0 else wr) + wake_profile(t)
            wt = 0.0 if wt < 0.0 else (wake_max if wt > wake_max else wt)
            ua = (1.0 - wt) * (ws_f if surge >= 0.0 else ws_r) * surge
        else:
            ua = (1.0 - wf) * ws_f * surge if surge >= 0.0 else (1.0 - wr) * ws_r * surge
        u_target = ua
        if disc_on:
            ddisc = (u_target - u_d) * inv_disc
            jdisc = -inv_disc
            ua = u_d
        else:
            ddisc = jdisc = 0.0
        if turb_on:
            ua += load.turbulence
        if waves_on:
            u_wave, h = waves.state(t, depth)
            ua += u_wave
        else:
            h = depth
        h_ratio = h * inv_r
        # --- loss factors: ventilation vent_T (the state), vent_Q = vent_T ** m
        if vent_on:
            vent_t = vent_t if vent_t > 0.0 else 0.0
            vent_q = vent_t**vent_m
            dvent, jvent = vent.rate(vent_t, h_ratio)
        else:
            vent_t = vent_q = 1.0
            dvent = jvent = 0.0
        if fluct > 0.0:
            g = unsteady_weight(ua, x07 * w) * fluct
            gt = vent_t * (1.0 + g * load.thrust)
            gq = vent_q * (1.0 + g * load.torque)
        else:
            gt, gq = vent_t, vent_q
        # --- propeller (M6-M9), with the axial-flow lag (corrected M15)
        if af_on:
            t_ow, _ = four_quadrant(ua, w)
            u_ss = axial_flow_steady(af, ua, gt * t_ow, u_p)
            u_map = ua + (u_p - u_ss)
        else:
            u_map = ua
        thrust0, torque0 = four_quadrant(u_map, w)
        thrust = gt * thrust0
        torque = gq * torque0
        if af_on:
            dup, jup = axial_flow_rate(af, u_p, ua, thrust)
        else:
            dup = jup = 0.0
        # --- drive
        if speed_mode:
            ref = ref_profile(t) if ref_profile is not None else 0.0
            err = ref - w
            demand = kp * err + ki * integ
            dq_dw = -kp
            if demand > qmax:
                demand = qmax
                dq_dw = 0.0
                dinteg = 0.0 if err > 0.0 else err
            elif demand < -qmax:
                demand = -qmax
                dq_dw = 0.0
                dinteg = 0.0 if err < 0.0 else err
            else:
                dinteg = err
        else:
            ref = math.nan
            if cmd_in is not None:
                demand = cmd_in
            elif torque_profile is not None:
                demand = torque_profile(t)
            else:
                demand = 0.0
            dinteg = 0.0
            dq_dw = 0.0
            if demand > qmax:
                demand = qmax
            elif demand < -qmax:
                demand = -qmax
        if lag_on:
            qm = q
            dq = (demand - q) * inv_lag
            jq = -inv_lag
            dq_dw_eff = 0.0
        else:
            qm = demand
            dq = jq = 0.0
            dq_dw_eff = dq_dw
        # --- shaft (M11-M12)
        s = drift.scale(t) if drift_on else 1.0
        we = w * inv_eps
        qf = s * (kf1c * math.atan(we) + kf2 * w + kf3 * math.atan(kf4 * w))
        dqf = s * (kf1c * inv_eps / (1.0 + we * we) + kf2 + kf3 * kf4 / (1.0 + (kf4 * w) ** 2))
        dw = (r_gb * qm - torque - qf) * inv_j
        # approximate d torque / d omega (W only needs to be a stabilising approximation)
        dqp = 2.0 * torque * w / (w * w + (u_map / x07) ** 2 + 1e-12)
        if dqp < 0.0:
            dqp = 0.0
        jw = (r_gb * dq_dw_eff - dqf - dqp) * inv_j
        # --- vessel (M14)
        if towed:
            du = ju = 0.0
        else:
            du = (xu * u_s + xuu * abs(u_s) * u_s + one_t * thrust) * inv_m
            ju = (xu + 2.0 * xuu * abs(u_s)) * inv_m
        return _new(
            RhsOutput,
            (
                dw,
                dinteg,
                dq,
                du,
                dup,
                dvent,
                ddisc,
                jw,
                jq,
                ju,
                jup,
                jvent,
                jdisc,
                thrust,
                torque,
                qm,
                u_map,
                qf,
                h_ratio,
                surge,
                demand,
                ref,
                u_target,
            ),
        )

    return rhs
