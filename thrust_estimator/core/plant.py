"""The simulated plant: propeller + shaft + drive + vessel/inflow + losses (no I/O).

It stands in for the rig of 001 (an electrically driven fixed-pitch propeller,
D = 0.25 m, on a towing carriage, sampled at 200 Hz) and for the single-
propeller vehicle of 000.  Equations (MODEL.md numbers, paper numbers):

- propeller: four-quadrant C_T(beta), C_Q(beta) Fourier series, M6-M9 (001 eq. 10-13),
  of a :class:`~thrust_estimator.core.four_quadrant.FourQuadrantPropeller`;
- shaft: M11 J_m domega/dt = R_gb Q_m - Q_p - s(t) Q_f(omega), friction M12 (001 eq. 1-2),
  s(t) the optional friction drift;
- drive (section ``drive``): ``mode: torque`` Q_m = clip(command, +-max_torque),
  optionally through a first-order lag ``torque_time_constant``; ``mode: speed`` the
  drive's own PI speed loop (001 §III: "built-in shaft speed controller"),
  Q_m = clip(kp (omega_ref - omega) + ki int(omega_ref - omega)), with anti-windup;
- vessel: towed (U from the scenario's profile) or free-running M14 (000 eq. 25);
- inflow: M5 u_a = (1 - w) U, times the wake screen's (1 - w_s), plus the
  waves' orbital velocity; optionally the axial-flow dynamics M15 (corrected,
  see :mod:`~thrust_estimator.core.vessel`);
- losses (:mod:`~thrust_estimator.core.losses`): ventilation factors on T and Q,
  ring-vortex load fluctuation, measurement noise.

API (kept stable for the batch runner, the bag writer and the ROS node)::

    params = PlantParams.from_mapping(nested_ros_parameters)    # node 'plant_simulator'
    plant = Plant(params, scenario, seed=0)                      # scenario: ScenarioSpec
    sample = plant.step(dt, torque_command=None)                 # -> PlantSample at plant.t
    plant.t                                                      # simulated time [s]
    plant.sample                                                 # the last PlantSample (t = 0 at start)

``torque_command`` [N m] (torque mode only) overrides the scenario's
``motor_torque`` profile for this step (zero-order hold over ``dt``); in speed
mode the reference is the scenario's ``shaft_speed`` profile.
``Plant`` deep-merges ``scenario.plant_overrides`` over ``params`` (an
idempotent operation, so params already merged by the loader are unchanged).

The scenario's settings win: a value set there cannot be overridden by params.
``PlantSample`` is an immutable NamedTuple (see its docstring for why).

Integration: each ``step(dt)`` is split into ``ceil(dt / max_substep)`` equal
substeps (default max_substep 5 ms: one substep per step at 200 Hz) of the
two-stage L-stable Rosenbrock method ROS2 (Verwer et al. 1999) with gamma =
1 - 1/sqrt 2 (the L-stable root with the smaller error constant; the paper's
1 + 1/sqrt 2 is ~15x less accurate at h lambda = -0.3) and a diagonal
approximation W of the Jacobian, which keeps order 2 for any W; the last
output evaluation is reused as the next first stage (FSAL) when the inputs
did not change.  W holds the analytic slope of the friction, of the speed
loop, of the torque lag and of the other states.  The Coulomb term
kf1 (2/pi) atan(omega/eps) has slope 2 kf1/(pi eps) ~ 250 N m s/rad (a pole
near -4e4 1/s with J_m = 6.07e-3): where omega crosses zero or moves within
300 eps of it, the substep is redone as 16 implicit-Euler steps solved by
Newton, which has exactly the true equilibria (sticking below the Coulomb
torque included) where a linearly implicit method can stall on a spurious
fixed point.  Halving the substep changes omega and thrust by < 0.1 % (max
over a four-quadrant run, relative to the range) at 50 Hz..1 kHz.  The
random inputs (load fluctuation) are drawn once per ``step`` and held.
Inside ``step`` everything is plain Python floats and :mod:`math`; the
21-harmonic series is one unrolled complex Horner polynomial:
C(beta) = Re sum_k (A_k - i B_k) z^k, z = e^{i beta} = (0.7 R omega + i u_a)/V_r.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, is_dataclass
from types import MappingProxyType
from typing import Any, NamedTuple

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.losses import (
    LossParams,
    NoiseParams,
    OrnsteinUhlenbeck,
    spawn_streams,
    unsteady_weight,
)
from thrust_estimator.core.motor import SpeedLoopDrive, TorqueDrive
from thrust_estimator.core.profiles import Profile
from thrust_estimator.core.shaft import Shaft
from thrust_estimator.core.validation import deep_merge, finite, nonnegative, one_of, plain_mapping, positive
from thrust_estimator.core.vessel import (
    InflowParams,
    VesselParams,
    axial_flow_rate,
    axial_flow_steady,
)

__all__ = [
    "DEFAULT_SHAFT",
    "DRIVE_MODES",
    "DriveParams",
    "Plant",
    "PlantParams",
    "PlantSample",
    "ScenarioSpec",
]

DRIVE_MODES = ("torque", "speed")

DEFAULT_SHAFT: Mapping[str, Any] = MappingProxyType(
    {
        "inertia": 6.07e-3,
        "gear_ratio": 1.0,
        "friction": MappingProxyType(
            {"kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2, "epsilon": 1.0e-3}
        ),
    }
)
"""The shaft of the 001 rig, Table II: J_m [kg m^2], kf1 [N m], kf2 [N m s/rad], kf3 [N m], kf4 [s/rad]."""

_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)  # ROS2, the accurate L-stable root
_TOP_KEYS = {
    "propeller",
    "shaft",
    "drive",
    "vessel",
    "inflow",
    "losses",
    "noise",
    "rate_hz",
    "scenario",
    "seed",
    "publish_clock",
    "real_time_factor",
    "max_substep",
}
_IGNORED_KEYS = {"use_sim_time"}


def _fields_mapping(obj: Any) -> dict[str, Any]:
    """A flat-or-nested parameter dataclass as a nested mapping of its fields."""
    out: dict[str, Any] = {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        out[f.name] = _fields_mapping(value) if is_dataclass(value) else value
    return out


def _section(data: Mapping[str, Any], key: str) -> Any:
    value = data.get(key)
    if value is not None and not isinstance(value, Mapping):
        raise ParameterError(key, value, "must be a mapping")
    return value


@dataclass(frozen=True, slots=True)
class DriveParams:
    """The motor drive (section ``drive``).

    ``mode`` 'torque' or 'speed'; ``max_torque`` [N m] > 0 (20.0): the drive's
    limit in both modes; ``torque_time_constant`` [s] >= 0 (0.0 = none): first-order lag
    of the delivered torque behind the (clipped) demand; ``speed_loop`` the PI
    speed controller of the drive (section ``drive.speed_loop``: ``kp`` [N m s/rad]
    (0.5), ``ki`` [N m/rad] (5.0)), a :class:`~thrust_estimator.core.motor.SpeedLoopDrive`.
    """

    mode: str = "torque"
    max_torque: float = 20.0
    torque_time_constant: float = 0.0
    speed_loop: SpeedLoopDrive = field(
        default_factory=lambda: SpeedLoopDrive(kp=0.5, ki=5.0, max_torque=20.0)
    )

    def __post_init__(self) -> None:
        one_of("mode", self.mode, DRIVE_MODES)
        object.__setattr__(self, "max_torque", positive("max_torque", self.max_torque))
        object.__setattr__(
            self, "torque_time_constant", nonnegative("torque_time_constant", self.torque_time_constant)
        )
        if not isinstance(self.speed_loop, SpeedLoopDrive):
            raise ParameterError("speed_loop", self.speed_loop, "must be a SpeedLoopDrive")

    @property
    def torque_drive(self) -> TorqueDrive:
        """The drive as a :class:`~thrust_estimator.core.motor.TorqueDrive` (torque mode)."""
        return TorqueDrive(max_torque=self.max_torque)

    @classmethod
    def from_mapping(cls, data: Any, prefix: str = "drive") -> DriveParams:
        """Build from the ``drive`` section; missing keys take their defaults."""
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ParameterError(prefix, data, "must be a mapping")
        known = {"mode", "max_torque", "torque_time_constant", "speed_loop"}
        for key in data:
            if key not in known:
                raise ParameterError(f"{prefix}.{key}", data[key], "is not a known parameter")
        loop = data.get("speed_loop") or {}
        if not isinstance(loop, Mapping):
            raise ParameterError(f"{prefix}.speed_loop", loop, "must be a mapping")
        for key in loop:
            if key not in ("kp", "ki"):
                raise ParameterError(
                    f"{prefix}.speed_loop.{key}", loop[key], "is not a known parameter (kp, ki)"
                )
        try:
            max_torque = positive("max_torque", data.get("max_torque", 20.0))
        except ParameterError as err:
            raise ParameterError(f"{prefix}.{err.name}", err.value, err.rule) from None
        try:
            kp = nonnegative("kp", loop.get("kp", 0.5))
            ki = nonnegative("ki", loop.get("ki", 5.0))
            speed_loop = SpeedLoopDrive(kp=kp, ki=ki, max_torque=max_torque)
        except ParameterError as err:
            raise ParameterError(f"{prefix}.speed_loop.{err.name}", err.value, err.rule) from None
        try:
            return cls(
                mode=data.get("mode", "torque"),
                max_torque=max_torque,
                torque_time_constant=data.get("torque_time_constant", 0.0),
                speed_loop=speed_loop,
            )
        except ParameterError as err:
            raise ParameterError(f"{prefix}.{err.name}", err.value, err.rule) from None


@dataclass(frozen=True, slots=True)
class PlantParams:
    """Every parameter of the plant (node ``plant_simulator``), validated.

    Sections: ``propeller`` (FourQuadrantPropeller: diameter, water_density,
    four_quadrant{a_t, b_t, a_q, b_q}), ``shaft`` (Shaft: inertia, gear_ratio,
    friction{kf1..kf4, epsilon}; default 001 Table II), ``drive``
    (:class:`DriveParams`), ``vessel`` (:class:`~thrust_estimator.core.vessel.VesselParams`),
    ``inflow`` (:class:`~thrust_estimator.core.vessel.InflowParams`), ``losses``
    (:class:`~thrust_estimator.core.losses.LossParams`), ``noise``
    (:class:`~thrust_estimator.core.losses.NoiseParams`); node-level:
    ``rate_hz`` [Hz] (200.0) output rate, ``scenario`` (name), ``seed`` (int >= 0),
    ``publish_clock`` (bool), ``real_time_factor`` (> 0; the node's pace, 1.0),
    ``max_substep`` [s] (0.005) the longest integration substep.
    ``source`` is the nested mapping it was built from (for :meth:`with_overrides`).
    """

    propeller: FourQuadrantPropeller
    shaft: Shaft
    drive: DriveParams = field(default_factory=DriveParams)
    vessel: VesselParams = field(default_factory=VesselParams)
    inflow: InflowParams = field(default_factory=InflowParams)
    losses: LossParams = field(default_factory=LossParams)
    noise: NoiseParams = field(default_factory=NoiseParams)
    rate_hz: float = 200.0
    scenario: str = "thrust_step"
    seed: int = 0
    publish_clock: bool = False
    real_time_factor: float = 1.0
    max_substep: float = 5.0e-3
    source: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.propeller, FourQuadrantPropeller):
            raise ParameterError("propeller", self.propeller, "must be a FourQuadrantPropeller")
        if not isinstance(self.shaft, Shaft):
            raise ParameterError("shaft", self.shaft, "must be a Shaft")
        object.__setattr__(self, "rate_hz", positive("rate_hz", self.rate_hz))
        if not isinstance(self.scenario, str) or not self.scenario:
            raise ParameterError("scenario", self.scenario, "must be a non-empty string")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "must be an integer >= 0")
        if not isinstance(self.publish_clock, bool):
            raise ParameterError("publish_clock", self.publish_clock, "must be true or false")
        object.__setattr__(self, "real_time_factor", positive("real_time_factor", self.real_time_factor))
        ms = positive("max_substep", self.max_substep)
        if ms > 0.1:
            raise ParameterError("max_substep", self.max_substep, "must be <= 0.1 s")
        object.__setattr__(self, "max_substep", ms)
        object.__setattr__(self, "source", MappingProxyType(plain_mapping(self.source)))

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], *, strict: bool = True) -> PlantParams:
        """Build from the nested ``ros__parameters`` of node ``plant_simulator``.

        Errors name the dotted parameter (``shaft.friction.kf1``, ``drive.mode``...),
        the value and the rule.  ``strict`` refuses unknown top-level keys
        (``use_sim_time`` is always accepted and ignored).
        """
        if not isinstance(data, Mapping):
            raise ParameterError("ros__parameters", data, "must be a mapping")
        if strict:
            for key in data:
                if key not in _TOP_KEYS and key not in _IGNORED_KEYS:
                    raise ParameterError(str(key), data[key], "is not a known parameter of plant_simulator")
        prop = _section(data, "propeller")
        if prop is None:
            raise ParameterError("propeller", None, "is required (diameter, water_density, four_quadrant)")
        propeller = FourQuadrantPropeller.from_mapping(prop, "propeller")
        shaft_data = deep_merge(DEFAULT_SHAFT, _section(data, "shaft") or {})
        shaft = Shaft.from_mapping(shaft_data, "shaft")
        kwargs: dict[str, Any] = {
            "drive": DriveParams.from_mapping(_section(data, "drive")),
            "vessel": VesselParams.from_mapping(_section(data, "vessel")),
            "inflow": InflowParams.from_mapping(_section(data, "inflow")),
            "losses": LossParams.from_mapping(_section(data, "losses")),
            "noise": NoiseParams.from_mapping(_section(data, "noise")),
        }
        for key in ("rate_hz", "scenario", "seed", "publish_clock", "real_time_factor", "max_substep"):
            if key in data:
                kwargs[key] = data[key]
        return cls(propeller=propeller, shaft=shaft, source=dict(data), **kwargs)

    def with_overrides(self, overrides: Mapping[str, Any]) -> PlantParams:
        """A new PlantParams with ``overrides`` (nested) deep-merged over :attr:`source`
        (or over :meth:`to_mapping` for a PlantParams built directly, without a source)."""
        if not overrides:
            return self
        base = self.source if self.source else self.to_mapping()
        return PlantParams.from_mapping(deep_merge(base, overrides))

    def to_mapping(self) -> dict[str, Any]:
        """The nested parameters (the layout of :meth:`from_mapping`) of this PlantParams."""
        drive = self.drive
        return {
            "propeller": self.propeller.to_mapping(),
            "shaft": self.shaft.to_mapping(),
            "drive": {
                "mode": drive.mode,
                "max_torque": drive.max_torque,
                "torque_time_constant": drive.torque_time_constant,
                "speed_loop": {"kp": drive.speed_loop.kp, "ki": drive.speed_loop.ki},
            },
            "vessel": _fields_mapping(self.vessel),
            "inflow": _fields_mapping(self.inflow),
            "losses": _fields_mapping(self.losses),
            "noise": _fields_mapping(self.noise),
            "rate_hz": self.rate_hz,
            "scenario": self.scenario,
            "seed": self.seed,
            "publish_clock": self.publish_clock,
            "real_time_factor": self.real_time_factor,
            "max_substep": self.max_substep,
        }


@dataclass(frozen=True, slots=True)
class ScenarioSpec:
    """One simulated experiment (core; :mod:`thrust_estimator.scenario` loads them from YAML).

    ``name``; ``duration`` [s] > 0; ``description``; profiles of time t [s]:
    ``surge_speed`` U [m/s] (the towing carriage; None with ``free_running``
    True: M14 moves the vessel, starting at ``initial_surge_speed``),
    ``shaft_speed`` omega_ref [rad/s] (speed mode), ``motor_torque`` Q_m
    command [N m] (torque mode; may be None when the commands come from
    ``Plant.step(torque_command=...)``, e.g. a controller), ``thrust_setpoint``
    T_d [N] (optional, for a controller); ``initial_shaft_speed`` [rad/s]
    (torque mode; in speed mode omega starts at omega_ref(0)); ``losses`` and
    ``noise``: the scenario's loss/disturbance settings as written (already
    folded into ``plant_overrides``); ``plant_overrides``: a nested mapping
    deep-merged over the plant parameters (e.g. ``{drive: {mode: speed}}``).
    """

    name: str
    duration: float
    description: str = ""
    surge_speed: Profile | None = None
    free_running: bool = False
    shaft_speed: Profile | None = None
    motor_torque: Profile | None = None
    thrust_setpoint: Profile | None = None
    initial_shaft_speed: float = 0.0
    initial_surge_speed: float = 0.0
    losses: Mapping[str, Any] = field(default_factory=dict)
    noise: Mapping[str, Any] = field(default_factory=dict)
    plant_overrides: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError("name", self.name, "must be a non-empty string")
        object.__setattr__(self, "duration", positive("duration", self.duration))
        if not isinstance(self.description, str):
            raise ParameterError("description", self.description, "must be a string")
        if not isinstance(self.free_running, bool):
            raise ParameterError("free_running", self.free_running, "must be true or false")
        for key in ("surge_speed", "shaft_speed", "motor_torque", "thrust_setpoint"):
            value = getattr(self, key)
            if value is not None and not callable(value):
                raise ParameterError(key, value, "must be a profile")
        if self.free_running and self.surge_speed is not None:
            raise ParameterError("surge_speed", "<profile>", "must be absent when free_running is true")
        object.__setattr__(
            self, "initial_shaft_speed", finite("initial_shaft_speed", self.initial_shaft_speed)
        )
        object.__setattr__(
            self, "initial_surge_speed", finite("initial_surge_speed", self.initial_surge_speed)
        )
        for key in ("losses", "noise", "plant_overrides"):
            value = getattr(self, key)
            if not isinstance(value, Mapping):
                raise ParameterError(key, value, "must be a mapping")
            object.__setattr__(self, key, MappingProxyType(plain_mapping(value)))


class PlantSample(NamedTuple):
    """One output sample of the plant at time ``t`` [s]; immutable (a NamedTuple: no ``__dict__``, slots).

    A NamedTuple rather than a frozen dataclass because it is built at every
    output step: a frozen dataclass's ``__init__`` (object.__setattr__ per
    field) costs ~9 us for these 18 fields, a NamedTuple ~1 us.  Read it by
    attribute (``sample.thrust``); ``sample._replace(...)`` and ``sample._asdict()`` work.

    Measurements (with noise when enabled): ``omega_meas`` [rad/s],
    ``motor_torque_meas`` Q_m [N m], ``surge_speed_meas`` U [m/s].
    Truth: ``omega``, ``motor_torque`` (what the drive delivers), ``surge_speed``,
    ``thrust`` T_p [N], ``torque`` Q_p [N m] (propeller, after losses),
    ``u_a`` [m/s] (the advance speed that enters the propeller map),
    ``friction_torque`` Q_f [N m] (M12, with drift), ``submergence_ratio`` h/R [-],
    ``quadrant`` 1..4 (MODEL.md: 1 u_a >= 0, omega >= 0; 2 u_a >= 0, omega < 0;
    3 u_a < 0, omega < 0; 4 u_a < 0, omega >= 0), ``thrust_setpoint`` T_d [N]
    (nan when the scenario has none), ``torque_command`` [N m] (the demand
    before the drive's limit and lag; the PI output in speed mode),
    ``shaft_speed_reference`` [rad/s] (nan in torque mode), ``axial_flow_speed``
    u_p [m/s] (nan without axial-flow dynamics), ``ventilation_factor`` beta_T [-].
    """

    t: float
    omega_meas: float
    motor_torque_meas: float
    surge_speed_meas: float
    omega: float
    motor_torque: float
    surge_speed: float
    thrust: float
    torque: float
    u_a: float
    friction_torque: float
    submergence_ratio: float
    quadrant: int
    thrust_setpoint: float
    torque_command: float
    shaft_speed_reference: float
    axial_flow_speed: float
    ventilation_factor: float


_Rhs = Callable[..., tuple[float, ...]]


def _horner(coeffs: list[complex]) -> str:
    """Source of Horner's rule for sum_k c_k z^k (coefficients lowest power first)."""
    expr = repr(coeffs[-1])
    for c in reversed(coeffs[:-1]):
        expr = f"({expr}) * z + {c!r}"
    return expr


def _compile_series(
    a_t: list[float],
    b_t: list[float],
    a_q: list[float],
    b_q: list[float],
    x07: float,
    t_scale: float,
    q_scale: float,
) -> Callable[[float, float], tuple[float, float]]:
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
    series: Callable[[float, float], tuple[float, float]] = namespace["series"]
    return series


_State = tuple[float, float, float, float, float, float]
_REFINE = 16
"""Substeps a substep is split into where omega crosses zero (the Coulomb kink of M12)."""
_NEWTON_ITERATIONS = 12
_ZERO_ZONE = 300.0
"""Refine where |omega| < _ZERO_ZONE * epsilon: sticking, break-away and the Coulomb switch (M12)."""


def _ros2(rhs: _Rhs, t: float, h: float, y: _State, cmd: float | None, f: tuple[float, ...] | None) -> _State:
    """One ROS2 step (Verwer et al. 1999; here gamma = 1 - 1/sqrt 2) with the diagonal W of ``rhs``.

    (I - gamma h W) k1 = f(t, y);  (I - gamma h W) k2 = f(t + h, y + h k1) - 2 k1;
    y+ = y + h (3/2 k1 + 1/2 k2).  Second order for any W, L-stable in the stiff
    diagonal.  ``f`` is f(t, y) when already known (first-same-as-last), else None.
    """
    w, integ, q, u_s, u_p, beta = y
    gh = _GAMMA * h
    if f is None:
        f = rhs(t, w, integ, q, u_s, u_p, beta, cmd)
    mw = 1.0 / (1.0 - gh * f[6])
    mq = 1.0 / (1.0 - gh * f[7])
    mu = 1.0 / (1.0 - gh * f[8])
    mp = 1.0 / (1.0 - gh * f[9])
    mb = 1.0 / (1.0 - gh * f[10])
    k1w = f[0] * mw
    k1i = f[1]
    k1q = f[2] * mq
    k1u = f[3] * mu
    k1p = f[4] * mp
    k1b = f[5] * mb
    g = rhs(
        t + h, w + h * k1w, integ + h * k1i, q + h * k1q, u_s + h * k1u, u_p + h * k1p, beta + h * k1b, cmd
    )
    return (
        w + h * (1.5 * k1w + 0.5 * (g[0] - 2.0 * k1w) * mw),
        integ + h * (1.5 * k1i + 0.5 * (g[1] - 2.0 * k1i)),
        q + h * (1.5 * k1q + 0.5 * (g[2] - 2.0 * k1q) * mq),
        u_s + h * (1.5 * k1u + 0.5 * (g[3] - 2.0 * k1u) * mu),
        u_p + h * (1.5 * k1p + 0.5 * (g[4] - 2.0 * k1p) * mp),
        beta + h * (1.5 * k1b + 0.5 * (g[5] - 2.0 * k1b) * mb),
    )


def _ros2_shaft(
    rhs: _Rhs, t: float, h: float, y: _State, cmd: float | None, f: tuple[float, ...] | None
) -> _State:
    """:func:`_ros2` when only omega and the speed-loop integral move (the common, fast case)."""
    w, integ, q, u_s, u_p, beta = y
    if f is None:
        f = rhs(t, w, integ, q, u_s, u_p, beta, cmd)
    mw = 1.0 / (1.0 - _GAMMA * h * f[6])
    k1w = f[0] * mw
    k1i = f[1]
    g = rhs(t + h, w + h * k1w, integ + h * k1i, q, u_s, u_p, beta, cmd)
    return (
        w + h * (1.5 * k1w + 0.5 * (g[0] - 2.0 * k1w) * mw),
        integ + h * (1.5 * k1i + 0.5 * (g[1] - 2.0 * k1i)),
        q,
        u_s,
        u_p,
        beta,
    )


def _implicit_euler(rhs: _Rhs, t: float, h: float, y: _State, cmd: float | None) -> _State:
    """One implicit-Euler step, y+ = y + h f(t + h, y+), solved by Newton with the diagonal W of ``rhs``.

    Used near omega = 0, where the Coulomb term of M12 switches within a few eps:
    a linearly implicit method there can settle on a spurious fixed point (its
    second stage overshoots onto the flat part of the atan), while implicit
    Euler has exactly the true equilibria (sticking at Q_m < kf1 included).
    """
    w0, i0, q0, u0, p0, b0 = y
    w, integ, q, u_s, u_p, beta = y
    for _ in range(_NEWTON_ITERATIONS):
        f = rhs(t + h, w, integ, q, u_s, u_p, beta, cmd)
        dw = (w0 + h * f[0] - w) / (1.0 - h * f[6])
        w += dw
        integ = i0 + h * f[1]
        q += (q0 + h * f[2] - q) / (1.0 - h * f[7])
        u_s += (u0 + h * f[3] - u_s) / (1.0 - h * f[8])
        u_p += (p0 + h * f[4] - u_p) / (1.0 - h * f[9])
        beta += (b0 + h * f[5] - beta) / (1.0 - h * f[10])
        if abs(dw) < 1e-9 + 1e-9 * abs(w):
            break
    return (w, integ, q, u_s, u_p, beta)


class Plant:
    """The plant of a scenario; advance it with :meth:`step` (see the module docstring)."""

    def __init__(self, params: PlantParams, scenario: ScenarioSpec, seed: int = 0) -> None:
        if not isinstance(scenario, ScenarioSpec):
            raise InputError(f"scenario must be a ScenarioSpec, not {type(scenario).__name__}")
        params = params.with_overrides(scenario.plant_overrides)
        self.params = params
        self.scenario = scenario
        self.t = 0.0
        # time as anchor + k dt while dt repeats (no drift from summing dt 12 000 times)
        self._t_anchor = 0.0
        self._dt_run = math.nan
        self._k_run = 0
        drive = params.drive
        self.mode = drive.mode
        if self.mode == "speed" and scenario.shaft_speed is None:
            raise ParameterError(
                f"scenario {scenario.name}: shaft_speed",
                None,
                "is required in speed mode (drive.mode: speed)",
            )
        self.free_running = scenario.free_running or (
            params.vessel.mode == "free_running" and scenario.surge_speed is None
        )
        streams = spawn_streams(seed, 5)
        self._n_omega, self._n_torque, self._n_speed = streams[0], streams[1], streams[2]
        ul = params.losses.unsteady_load
        self._ou_t = OrnsteinUhlenbeck(ul.correlation_time, streams[3])
        self._ou_q = OrnsteinUhlenbeck(ul.correlation_time, streams[4])
        self._rho_tq = ul.thrust_torque_correlation
        self._fluct = ul.intensity if ul.enabled else 0.0
        self._fT = 0.0
        self._fQ = 0.0
        self._command = 0.0
        self._rhs = self._build_rhs()
        self._zero_zone = _ZERO_ZONE * params.shaft.friction.epsilon
        self._max_substep = params.max_substep
        self._noise_on = params.noise.enabled
        self._setpoint = scenario.thrust_setpoint
        self._af_on = params.inflow.axial_flow.enabled
        self._vent_on = params.losses.ventilation.enabled
        self._still = 1e-2 * params.shaft.friction.epsilon
        self._y: _State = self._initial_state()
        shaft_only = not (
            self.free_running
            or params.drive.torque_time_constant > 0.0
            or params.inflow.axial_flow.enabled
            or params.losses.ventilation.enabled
        )
        self._method: Callable[..., _State] = _ros2_shaft if shaft_only else _ros2
        out = self._evaluate(self.t, list(self._y))
        self._last_eval: tuple[float | None, tuple[float, ...]] | None = (None, out)
        self.sample = self._output(out, self.t)

    # ----------------------------------------------------------------- model
    def _build_rhs(self) -> _Rhs:
        p = self.params
        prop = p.propeller
        d = prop.diameter
        radius = 0.5 * d
        x07 = 0.35 * d  # 0.7 R
        a0 = math.pi * d * d / 4.0
        kt_scale = 0.5 * prop.water_density * a0
        kq_scale = kt_scale * d
        four_quadrant = _compile_series(
            prop.a_t.tolist(),
            prop.b_t.tolist(),
            prop.a_q.tolist(),
            prop.b_q.tolist(),
            x07,
            kt_scale,
            kq_scale,
        )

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
        sc = self.scenario
        ref_profile = sc.shaft_speed
        torque_profile = sc.motor_torque
        towed = not self.free_running
        surge_profile = sc.surge_speed
        ves = p.vessel
        inv_m = 1.0 / ves.total_mass
        xu, xuu, one_t = ves.linear_damping, ves.quadratic_damping, 1.0 - ves.thrust_deduction
        inflow = p.inflow
        wf, wr = inflow.wake_forward, inflow.wake_reverse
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
        fluct = self._fluct
        inv_r = 1.0 / radius

        def rhs(
            t: float,
            w: float,
            integ: float,
            q: float,
            u_s: float,
            u_p: float,
            beta: float,
            cmd_in: float | None,
        ) -> tuple[float, ...]:
            # --- vessel speed and inflow (M5, wake screen, waves)
            surge = surge_profile(t) if (towed and surge_profile is not None) else (0.0 if towed else u_s)
            ua = (1.0 - wf) * ws_f * surge if surge >= 0.0 else (1.0 - wr) * ws_r * surge
            if waves_on:
                u_wave, h = waves.state(t, depth)
                ua += u_wave
            else:
                h = depth
            h_ratio = h * inv_r
            # --- loss factors
            if vent_on:
                beta_t = beta if beta > 0.0 else 0.0
                beta_q = beta_t**vent_m
                dbeta, jbeta = vent.rate(beta, h_ratio)
            else:
                beta_t = beta_q = 1.0
                dbeta = jbeta = 0.0
            if fluct > 0.0:
                g = unsteady_weight(ua, x07 * w) * fluct
                gt = beta_t * (1.0 + g * self._fT)
                gq = beta_q * (1.0 + g * self._fQ)
            else:
                gt, gq = beta_t, beta_q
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
            return (
                dw,
                dinteg,
                dq,
                du,
                dup,
                dbeta,
                jw,
                jq,
                ju,
                jup,
                jbeta,
                thrust,
                torque,
                qm,
                u_map,
                qf,
                h_ratio,
                surge,
                demand,
                ref,
            )

        return rhs

    def _initial_state(self) -> _State:
        p = self.params
        sc = self.scenario
        if self.mode == "speed" and sc.shaft_speed is not None:
            w0 = sc.shaft_speed(0.0)
        else:
            w0 = sc.initial_shaft_speed
        u0 = sc.initial_surge_speed
        beta0 = 1.0
        y = [w0, 0.0, 0.0, u0, 0.0, beta0]
        # ventilation starts at its static value; axial flow at its steady solution
        first = self._evaluate(0.0, y)
        if p.losses.ventilation.enabled:
            y[5] = p.losses.ventilation.static_factor(first[16])
        if p.inflow.axial_flow.enabled:
            ua = first[14]
            y[4] = ua
            for _ in range(3):  # converge u_p to the steady solution
                out = self._evaluate(0.0, y)
                y[4] = axial_flow_steady(p.inflow.axial_flow, ua, out[11], y[4])
        out = self._evaluate(0.0, y)
        # speed loop and torque lag start in equilibrium with the load at t = 0
        load = out[12] + out[15]
        if self.mode == "speed":
            sl = p.drive.speed_loop
            if sl.ki > 0.0:
                y[1] = max(-p.drive.max_torque, min(p.drive.max_torque, load)) / sl.ki
        out = self._evaluate(0.0, y)
        y[2] = out[18] if p.drive.torque_time_constant > 0.0 else 0.0
        return (y[0], y[1], y[2], y[3], y[4], y[5])

    def _evaluate(self, t: float, y: list[float] | _State) -> tuple[float, ...]:
        return self._rhs(t, y[0], y[1], y[2], y[3], y[4], y[5], self._command_for_step)

    _command_for_step: float | None = None

    # ------------------------------------------------------------- stepping
    def step(self, dt: float, torque_command: float | None = None) -> PlantSample:
        """Advance by ``dt`` [s] (> 0) and return the sample at the new time.

        ``torque_command`` [N m]: torque mode only, held over ``dt``; when None
        the scenario's ``motor_torque`` profile is used (or 0 N m without one).
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise InputError(f"dt = {dt!r}: must be a finite number > 0")
        if torque_command is not None:
            if self.mode != "torque":
                raise InputError("torque_command given, but the drive is in speed mode (drive.mode: speed)")
            if not math.isfinite(torque_command):
                raise InputError(f"torque_command = {torque_command!r}: must be finite")
            self._command_for_step = float(torque_command)
        else:
            self._command_for_step = None
        if self._fluct > 0.0:
            a = self._ou_t.step(dt)
            b = self._ou_q.step(dt)
            rho = self._rho_tq
            self._fT = a
            self._fQ = rho * a + math.sqrt(max(0.0, 1.0 - rho * rho)) * b
        ms = self._max_substep
        n = 1 if dt <= ms * (1.0 + 1e-9) else math.ceil(dt / ms - 1e-9)
        h = dt / n
        rhs = self._rhs
        cmd = self._command_for_step
        t0 = self.t
        y = self._y
        method = self._method
        eps_zone = self._zero_zone
        still = self._still
        # first-same-as-last: the last output evaluation is f(t0, y) unless the inputs changed
        cached = self._last_eval
        f0 = cached[1] if (cached is not None and cached[0] == cmd and self._fluct == 0.0) else None
        for i in range(n):
            t = t0 + i * h
            y_new = method(rhs, t, h, y, cmd, f0)
            w_old, w_new = y[0], y_new[0]
            if (w_old > 0.0) != (w_new > 0.0) or (
                (abs(w_new) < eps_zone or abs(w_old) < eps_zone) and abs(w_new - w_old) > still
            ):
                # omega crosses 0, or moves near it (sticking, break-away): the Coulomb term
                # switches within a few eps; refine this substep so that the kink costs an
                # error of h/_REFINE, not h.  A shaft at rest (omega not moving) is not refined.
                hs = h / _REFINE
                y_new = y
                for j in range(_REFINE):
                    y_new = _implicit_euler(rhs, t + j * hs, hs, y_new, cmd)
            y = y_new
            f0 = None
        if dt == self._dt_run:
            self._k_run += 1
        else:
            self._t_anchor, self._dt_run, self._k_run = t0, dt, 1
        self.t = t1 = self._t_anchor + self._k_run * dt
        self._y = y
        out = rhs(t1, y[0], y[1], y[2], y[3], y[4], y[5], cmd)
        self._last_eval = (cmd, out)
        self.sample = self._output(out, t1)
        return self.sample

    def _output(self, out: tuple[float, ...], t: float) -> PlantSample:
        y = self._y
        w = y[0]
        surge = out[17]
        qm = out[13]
        ua = out[14]
        if self._noise_on:
            noise = self.params.noise
            w_meas = w + noise.omega_std * self._n_omega()
            qm_meas = qm + noise.motor_torque_std * self._n_torque()
            u_meas = surge + noise.surge_speed_std * self._n_speed()
        else:
            w_meas, qm_meas, u_meas = w, qm, surge
        ts = self._setpoint
        quadrant = (1 if ua >= 0.0 else 4) if w >= 0.0 else (2 if ua >= 0.0 else 3)  # MODEL.md quadrants
        return PlantSample(
            t,
            w_meas,
            qm_meas,
            u_meas,
            w,
            qm,
            surge,
            out[11],
            out[12],
            ua,
            out[15],
            out[16],
            quadrant,
            ts(t) if ts is not None else math.nan,
            out[18],
            out[19],
            y[4] if self._af_on else math.nan,
            y[5] if self._vent_on else 1.0,
        )
