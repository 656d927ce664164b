"""The plant's integrators: the two-stage L-stable Rosenbrock method and implicit Euler (no I/O).

The state is ``(omega, speed-loop integral, delivered torque, surge speed, axial flow u_p,
ventilation factor vent_T, lagged disc inflow u_d)`` (:data:`State`); ``rhs(t, *state, command)`` returns a
:class:`~thrust_estimator.core.plant.rhs.RhsOutput` whose ``d_*`` slots are the derivatives and
whose ``j_*`` slots are the diagonal W of the Jacobian (a stabilising approximation: the
Rosenbrock method keeps order 2 for any W).

:func:`rosenbrock_step` is the method of Verwer et al. (1999) with gamma = 1 - 1/sqrt 2 (the
L-stable root with the smaller error constant).  Near omega = 0, where the Coulomb term of M12
switches within a few epsilon, the plant redoes a substep as :data:`REFINE` steps of
:func:`implicit_euler_step` (solved by Newton), which has exactly the true equilibria (sticking
included).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from thrust_estimator.core.plant.rhs import RhsOutput

__all__ = [
    "GAMMA",
    "NEWTON_ITERATIONS",
    "REFINE",
    "ZERO_ZONE",
    "Rhs",
    "State",
    "implicit_euler_step",
    "rosenbrock_shaft_step",
    "rosenbrock_step",
]

State = tuple[float, float, float, float, float, float, float]
"""(omega [rad/s], speed-loop integral [rad], delivered Q_m [N m], U [m/s], u_p [m/s], vent_T [-],
u_d [m/s])."""

Rhs = Callable[[float, float, float, float, float, float, float, float, "float | None"], RhsOutput]
"""rhs(t, omega, integral, torque, surge, u_p, vent_factor, u_disc, torque_command) -> RhsOutput."""

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
"""gamma of the Rosenbrock method: the accurate L-stable root (1 + 1/sqrt 2 is ~15x less accurate)."""
REFINE = 16
"""Substeps a substep is split into where omega crosses zero (the Coulomb kink of M12)."""
NEWTON_ITERATIONS = 12
ZERO_ZONE = 300.0
"""Refine where |omega| < ZERO_ZONE * epsilon: sticking, break-away and the Coulomb switch (M12)."""


def rosenbrock_step(rhs: Rhs, t: float, h: float, y: State, cmd: float | None, f: RhsOutput | None) -> State:
    """One step of the two-stage Rosenbrock method (Verwer et al. 1999) with the diagonal W of ``rhs``.

    (I - gamma h W) k1 = f(t, y);  (I - gamma h W) k2 = f(t + h, y + h k1) - 2 k1;
    y+ = y + h (3/2 k1 + 1/2 k2).  Second order for any W, L-stable in the stiff
    diagonal.  ``f`` is f(t, y) when already known (first-same-as-last), else None.
    """
    w, integ, q, u_s, u_p, vent, u_d = y
    gh = GAMMA * h
    if f is None:
        f = rhs(t, w, integ, q, u_s, u_p, vent, u_d, cmd)
    mw = 1.0 / (1.0 - gh * f.j_omega)
    mq = 1.0 / (1.0 - gh * f.j_torque)
    mu = 1.0 / (1.0 - gh * f.j_surge)
    mp = 1.0 / (1.0 - gh * f.j_axial)
    mv = 1.0 / (1.0 - gh * f.j_vent)
    md = 1.0 / (1.0 - gh * f.j_disc)
    k1w = f.d_omega * mw
    k1i = f.d_integral
    k1q = f.d_torque * mq
    k1u = f.d_surge * mu
    k1p = f.d_axial * mp
    k1v = f.d_vent * mv
    k1d = f.d_disc * md
    g = rhs(
        t + h,
        w + h * k1w,
        integ + h * k1i,
        q + h * k1q,
        u_s + h * k1u,
        u_p + h * k1p,
        vent + h * k1v,
        u_d + h * k1d,
        cmd,
    )
    return (
        w + h * (1.5 * k1w + 0.5 * (g.d_omega - 2.0 * k1w) * mw),
        integ + h * (1.5 * k1i + 0.5 * (g.d_integral - 2.0 * k1i)),
        q + h * (1.5 * k1q + 0.5 * (g.d_torque - 2.0 * k1q) * mq),
        u_s + h * (1.5 * k1u + 0.5 * (g.d_surge - 2.0 * k1u) * mu),
        u_p + h * (1.5 * k1p + 0.5 * (g.d_axial - 2.0 * k1p) * mp),
        vent + h * (1.5 * k1v + 0.5 * (g.d_vent - 2.0 * k1v) * mv),
        u_d + h * (1.5 * k1d + 0.5 * (g.d_disc - 2.0 * k1d) * md),
    )


def rosenbrock_shaft_step(
    rhs: Rhs, t: float, h: float, y: State, cmd: float | None, f: RhsOutput | None
) -> State:
    """:func:`rosenbrock_step` when only omega and the speed-loop integral move (the common, fast case)."""
    w, integ, q, u_s, u_p, vent, u_d = y
    if f is None:
        f = rhs(t, w, integ, q, u_s, u_p, vent, u_d, cmd)
    mw = 1.0 / (1.0 - GAMMA * h * f.j_omega)
    k1w = f.d_omega * mw
    k1i = f.d_integral
    g = rhs(t + h, w + h * k1w, integ + h * k1i, q, u_s, u_p, vent, u_d, cmd)
    return (
        w + h * (1.5 * k1w + 0.5 * (g.d_omega - 2.0 * k1w) * mw),
        integ + h * (1.5 * k1i + 0.5 * (g.d_integral - 2.0 * k1i)),
        q,
        u_s,
        u_p,
        vent,
        u_d,
    )


def implicit_euler_step(rhs: Rhs, t: float, h: float, y: State, cmd: float | None) -> State:
    """One implicit-Euler step, y+ = y + h f(t + h, y+), solved by Newton with the diagonal W of ``rhs``.

    Used near omega = 0, where the Coulomb term of M12 switches within a few eps:
    a linearly implicit method there can settle on a spurious fixed point (its
    second stage overshoots onto the flat part of the atan), while implicit
    Euler has exactly the true equilibria (sticking at Q_m < kf1 included).
    """
    w0, i0, q0, u0, p0, v0, d0 = y
    w, integ, q, u_s, u_p, vent, u_d = y
    for _ in range(NEWTON_ITERATIONS):
        f = rhs(t + h, w, integ, q, u_s, u_p, vent, u_d, cmd)
        dw = (w0 + h * f.d_omega - w) / (1.0 - h * f.j_omega)
        w += dw
        integ = i0 + h * f.d_integral
        q += (q0 + h * f.d_torque - q) / (1.0 - h * f.j_torque)
        u_s += (u0 + h * f.d_surge - u_s) / (1.0 - h * f.j_surge)
        u_p += (p0 + h * f.d_axial - u_p) / (1.0 - h * f.j_axial)
        vent += (v0 + h * f.d_vent - vent) / (1.0 - h * f.j_vent)
        u_d += (d0 + h * f.d_disc - u_d) / (1.0 - h * f.j_disc)
        if abs(dw) < 1e-9 + 1e-9 * abs(w):
            break
    return (w, integ, q, u_s, u_p, vent, u_d)
