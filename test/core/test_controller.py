"""Tests of the shaft-speed controller (000 eq. 74-75, 95-96, 102) and the thrust-feedback mode.

The closed loops run against an exact model of shaft (M11-M12), propeller (M16),
surge (M14) and axial flow (M15) written in this file, not against the plant
of the package.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rov_model import ROV_MODEL

from thrust_estimator.core.axial_flow import steady_axial_flow
from thrust_estimator.core.controller import (
    build_controller,
    conventional_speed,
    thrust_to_speed,
)
from thrust_estimator.core.controller_params import ControllerConfig
from thrust_estimator.core.errors import InputError, ParameterError

CFG: dict[str, Any] = {
    "mode": "nonlinear",
    **copy.deepcopy(ROV_MODEL),
    "shaft": {
        "inertia": 6.07e-3,
        "gear_ratio": 1.0,
        "friction": {"enabled": True, "kf1": 0.397, "kf2": 9.28e-3, "kf3": 6.61e-3, "kf4": 8.94e-2},
    },
    "motor": {"mode": "torque", "max_torque": 10.0},
    "reference": {
        "max_speed": 25.0,
        "rate_limit": 10.0,
        "derivative_time_constant": 0.05,
        "smoothing_band": 1.0,
    },
    "nonlinear": {"kp": 0.5, "kappa": 0.002, "ki": 1.0},
    "pi": {"kp": 2.0, "ki": 10.0},
    "thrust_feedback": {"ki": 2.0, "max_correction": 20.0},
    "anti_windup": {"method": "conditional"},
}
CFG["propeller"]["inflow"] = "quasi_steady"

T_NN = 1000.0 * 0.25**4 * 0.4674
T_NU = 1000.0 * 0.25**3 * 0.4166


def config(**changes: Any) -> dict[str, Any]:
    data = copy.deepcopy(CFG)
    for dotted, value in changes.items():
        keys = dotted.split("__")
        target = data
        for key in keys[:-1]:
            target = target[key]
        target[keys[-1]] = value
    return data


class ExactPlant:
    """Shaft, propeller, surge and axial flow with the controller's own model (but its own code)."""

    def __init__(self, cfg: dict[str, Any], wake: float | None = None) -> None:
        c = ControllerConfig.from_mapping(cfg)
        self.c = c
        self.veh, self.af, self.prop = c.vehicle, c.axial_flow, c.propeller
        self.wake = self.veh.wake_fraction if wake is None else wake
        self.omega = 0.0
        self.u = 0.0
        self.up = 0.0

    def loads(self) -> tuple[float, float, float]:
        n = self.omega / (2.0 * math.pi)
        ua = (1.0 - self.wake) * self.u
        t_ow = self.prop.t_nn * abs(n) * n - self.prop.t_nu * abs(n) * ua
        v = ua + self.up - steady_axial_flow(self.af, ua, t_ow, self.up)
        thrust = self.prop.t_nn * abs(n) * n - self.prop.t_nu * abs(n) * v
        torque = self.prop.q_nn * abs(n) * n - self.prop.q_nu * abs(n) * v
        return thrust, torque, ua

    def step(self, dt: float, motor_torque: float, sub: int = 5) -> float:
        h = dt / sub
        friction = self.c.shaft.friction
        assert friction is not None
        for _ in range(sub):
            thrust, torque, ua = self.loads()
            self.omega += h * (motor_torque - torque - friction.torque(self.omega)) / self.c.shaft.inertia
            big_m = self.veh.mass - self.veh.added_mass
            self.u += (
                h
                * (
                    self.veh.linear_damping * self.u
                    + self.veh.quadratic_damping * abs(self.u) * self.u
                    + (1.0 - self.veh.thrust_deduction) * thrust
                )
                / big_m
            )
            self.up += h * (thrust - self.af.damping_force(self.up, ua)) / self.af.mass
        return self.loads()[0]


def closed_loop(
    cfg: dict[str, Any],
    thrust_d: float,
    duration: float,
    *,
    wake: float | None = None,
    seed: int = 3,
    noise: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Run from rest with the case-study noise (times ``noise``); return (time, true thrust).

    The drive turns the controller's drive command into motor torque by the unified
    DC-motor model of its mode (000 App. A): Q_m = g c - K_n omega.
    """
    rng = np.random.default_rng(seed)
    dt = 0.01
    ctl = build_controller(cfg)
    plant = ExactPlant(cfg, wake)
    steps = round(duration / dt)
    t = np.arange(1, steps + 1) * dt
    thrust = np.zeros(steps)
    motor = ctl.config.motor
    command = 0.0
    true_t = 0.0
    for k in range(steps):
        torque = motor.input_gain * command - motor.damping * plant.omega
        true_t = plant.step(dt, torque)
        out = ctl.update(
            dt,
            thrust_d,
            plant.omega + noise * 0.628 * rng.standard_normal(),
            plant.u + noise * 0.1 * rng.standard_normal(),
            true_t + noise * 0.5 * rng.standard_normal(),
        )
        command = out.drive_command
        thrust[k] = true_t
    return t, thrust


# ---------------------------------------------------------------------------
# Reference (000 eq. 74-75)
# ---------------------------------------------------------------------------


@given(
    thrust=st.floats(-300.0, 300.0).filter(lambda x: abs(x) >= 1.0),
    v=st.floats(-3.0, 3.0),
)
def test_reference_round_trip_every_sign(thrust: float, v: float) -> None:
    n = thrust_to_speed(thrust, v, T_NN, T_NU, band=1.0)
    assert math.copysign(1.0, n) == math.copysign(1.0, thrust)
    assert T_NN * abs(n) * n - T_NU * abs(n) * v == pytest.approx(thrust, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    ("thrust", "v"), [(40.0, 1.2), (40.0, -1.2), (-40.0, 1.2), (-40.0, -1.2), (5.0, 0.0)]
)
def test_reference_round_trip_fixed_quadrants(thrust: float, v: float) -> None:
    n = thrust_to_speed(thrust, v, T_NN, T_NU, band=2.0)
    assert n * thrust > 0.0
    assert T_NN * abs(n) * n - T_NU * abs(n) * v == pytest.approx(thrust)


def test_conventional_reference() -> None:
    for thrust in (-50.0, -2.0, 2.0, 50.0):
        assert conventional_speed(thrust, T_NN, band=1.0) == pytest.approx(
            math.copysign(math.sqrt(abs(thrust) / T_NN), thrust)
        )


@pytest.mark.parametrize("v", [-2.0, -0.5, 0.0, 0.7, 2.0])
def test_reference_smooth_and_bounded_through_zero(v: float) -> None:
    band = 2.0
    grid = np.linspace(-3 * band, 3 * band, 6001)
    n = np.array([thrust_to_speed(x, v, T_NN, T_NU, band) for x in grid])
    slope = np.diff(n) / np.diff(grid)
    assert np.all(slope >= -1e-12)  # monotonic
    # C^1 at the band edges: left and right slopes agree
    for edge in (-band, band):
        h = 1e-5
        left = (
            thrust_to_speed(edge, v, T_NN, T_NU, band) - thrust_to_speed(edge - h, v, T_NN, T_NU, band)
        ) / h
        right = (
            thrust_to_speed(edge + h, v, T_NN, T_NU, band) - thrust_to_speed(edge, v, T_NN, T_NU, band)
        ) / h
        assert left == pytest.approx(right, rel=1e-3, abs=1e-6)
    # bounded slope: at most 1.5x the secant across the band, or the exact slopes at its ends
    secant = (thrust_to_speed(band, v, T_NN, T_NU) - thrust_to_speed(-band, v, T_NN, T_NU)) / (2 * band)
    edge_slope = 1.0 / math.sqrt((T_NU * v) ** 2 + 4 * T_NN * band)
    assert slope.max() <= max(1.5 * secant, edge_slope) * 1.01  # hence continuous: no jump
    # the exact map (band 0) jumps at T = 0 when v != 0: that is what the bridge removes
    if v > 0:
        assert thrust_to_speed(1e-9, v, T_NN, T_NU) - thrust_to_speed(-1e-9, v, T_NN, T_NU) > 1.0


def test_rate_limit_and_derivative_filter() -> None:
    ctl = build_controller(config(reference__rate_limit=4.0))
    dt = 0.01
    prev = None
    n_refs = []
    for _ in range(200):
        out = ctl.update(dt, 60.0, 0.0, 0.0)
        if prev is not None:
            assert abs(out.n_ref - prev) <= 4.0 * dt + 1e-12
        prev = out.n_ref
        n_refs.append(out.n_ref)
        assert abs(out.n_ref_dot) <= 4.0 + 1e-9
    assert n_refs[50] == pytest.approx(0.51 * 4.0, rel=1e-6)  # ramp from the measured n = 0
    target = conventional_speed(60.0, ctl.config.propeller.t_nn, 1.0)  # U = 0: no inflow
    assert n_refs[-1] == pytest.approx(target, rel=1e-3)
    assert n_refs[int(target / 4.0 / dt) - 5] < target  # reached no sooner than the rate allows
    assert not out.rate_limited


def test_speed_limit() -> None:
    ctl = build_controller(config(reference__max_speed=5.0, reference__rate_limit=math.inf))
    out = ctl.update(0.01, 500.0, 0.0, 0.0)
    assert out.n_ref == pytest.approx(5.0)
    assert out.rate_limited


# ---------------------------------------------------------------------------
# Torque limit and anti-windup
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["conditional", "back_calculation"])
@pytest.mark.parametrize("mode", ["nonlinear", "pi"])
def test_anti_windup_keeps_integral_bounded(method: str, mode: str) -> None:
    cfg = config(mode=mode, motor__max_torque=1.0, anti_windup__method=method)
    ctl = build_controller(cfg)
    ki = ctl.config.pi.ki if mode == "pi" else ctl.config.nonlinear.ki
    dt = 0.01
    omega = 10.0  # stalled shaft, far below the reference of 60 N
    for _ in range(3000):
        out = ctl.update(dt, 60.0, omega, 0.5)
        assert abs(out.torque_command) <= 1.0 + 1e-12
        assert abs(ki * ctl.integral) <= 1.0 + 1e-9
    assert out.saturated
    assert out.anti_windup_active
    # once the shaft is above its reference, the command leaves the limit within a short time
    steps = 0
    while steps < 300:
        out = ctl.update(dt, 0.0, 40.0, 0.5)
        steps += 1
        if out.torque_command < 1.0 - 1e-9:
            break
    assert steps * dt < 0.5


# ---------------------------------------------------------------------------
# Closed loop against the exact model
# ---------------------------------------------------------------------------


def steady_error(mode: str, thrust_d: float = 40.0, cfg: dict[str, Any] | None = None, **kw: Any) -> float:
    t, thrust = closed_loop(cfg or config(mode=mode), thrust_d, 25.0, **kw)
    return float(np.mean(thrust[t > 20.0]) - thrust_d) / thrust_d


def test_reverse_thrust_closed_loop() -> None:
    # vehicle backing: n < 0, U < 0, u_p < 0 (A1 holds on the reverse side)
    assert abs(steady_error("nonlinear", thrust_d=-30.0)) < 0.01
    assert steady_error("pi", thrust_d=-30.0) < -0.10


@pytest.mark.parametrize("motor_mode", ["current", "voltage"])
def test_current_and_voltage_controlled_motor(motor_mode: str) -> None:
    cfg = config(
        motor__mode=motor_mode,
        motor__torque_constant=0.4,
        motor__back_emf_constant=0.4,
        motor__armature_resistance=1.5,
    )
    assert abs(steady_error("nonlinear", cfg=cfg)) < 0.01


def test_other_propeller_and_vehicle() -> None:
    # generality: a 0.4 m propeller on a 1000 kg vehicle with a heavier shaft, same gains
    cfg = config(
        propeller__diameter=0.4,
        propeller__alpha1=0.40,
        propeller__alpha2=-0.35,
        propeller__beta1=0.060,
        propeller__beta2=-0.045,
        vehicle__mass=1000.0,
        vehicle__added_mass=-50.0,
        vehicle__linear_damping=-60.0,
        vehicle__quadratic_damping=-40.0,
        vehicle__wake_fraction=0.3,
        axial_flow__mass=25.0,
        axial_flow__linear_damping=50.0,
        axial_flow__quadratic_damping=250.0,
        shaft__inertia=0.05,
        motor__max_torque=200.0,
    )
    assert abs(steady_error("nonlinear", thrust_d=150.0, cfg=cfg, noise=0.0)) < 0.01
    cfg["mode"] = "pi"
    assert steady_error("pi", thrust_d=150.0, cfg=cfg, noise=0.0) < -0.10


def test_nonlinear_reaches_thrust_without_offset_pi_with_offset() -> None:
    e_nl = steady_error("nonlinear")
    e_pi = steady_error("pi")
    assert abs(e_nl) < 0.01
    assert e_pi < -0.10  # tracks T_|n|n |n| n, not T: loses the inflow term
    assert abs(e_pi) > 5.0 * abs(e_nl)


def test_thrust_feedback_removes_wake_offset() -> None:
    # the plant's wake is 0.35, the controller's inflow model assumes 0.2
    e_nl = steady_error("nonlinear", wake=0.35)
    e_tf = steady_error("thrust_feedback", wake=0.35)
    assert abs(e_nl) > 0.05
    assert abs(e_tf) < 0.015


def test_thrust_feedback_correction_is_limited_and_held_without_estimate() -> None:
    ctl = build_controller(config(mode="thrust_feedback", thrust_feedback__max_correction=3.0))
    for _ in range(2000):
        out = ctl.update(0.01, 40.0, 50.0, 1.0, 0.0)  # estimate says no thrust at all
    assert out.thrust_correction == pytest.approx(3.0)
    assert out.thrust_demand == pytest.approx(43.0)
    held = ctl.thrust_correction
    ctl.update(0.01, 40.0, 50.0, 1.0, None)
    assert ctl.thrust_correction == held
    nl = build_controller(config(mode="nonlinear"))
    assert nl.update(0.01, 40.0, 50.0, 1.0, 0.0).thrust_correction == 0.0


# ---------------------------------------------------------------------------
# Motor modes, configuration, state handling
# ---------------------------------------------------------------------------


def test_drive_command_for_current_and_voltage_modes() -> None:
    base = build_controller(config()).update(0.01, 40.0, 45.0, 1.0)
    cur = build_controller(config(motor__mode="current", motor__torque_constant=0.5)).update(
        0.01, 40.0, 45.0, 1.0
    )
    assert cur.torque_command == pytest.approx(base.torque_command)
    assert cur.drive_command == pytest.approx(base.torque_command / 0.5)
    volt = build_controller(
        config(
            motor__mode="voltage",
            motor__torque_constant=0.5,
            motor__back_emf_constant=0.4,
            motor__armature_resistance=2.0,
        )
    ).update(0.01, 40.0, 45.0, 1.0)
    k_n = 0.5 * 0.4 / 2.0
    assert volt.drive_command == pytest.approx((base.torque_command + k_n * 45.0) * 2.0 / 0.5)


@pytest.mark.parametrize(
    ("changes", "name"),
    [
        ({"mode": "bang_bang"}, "mode"),
        ({"nonlinear__kp": -1.0}, "nonlinear.kp"),
        ({"nonlinear__kp": 0.0}, "nonlinear.kp"),
        ({"nonlinear__kappa": 0.0}, "nonlinear.kappa"),
        ({"pi__kp": 0.0}, "pi.kp"),
        ({"observer__k2": -1.0}, "observer.k2"),
        ({"motor__mode": "hydraulic"}, "motor.mode"),
        ({"motor__max_torque": 0.0}, "motor.max_torque"),
        ({"reference__rate_limit": -1.0}, "reference.rate_limit"),
        ({"shaft__friction__kf1": -0.1}, "shaft.friction.kf1"),
        ({"shaft__inertia": 0.0}, "shaft.inertia"),
        ({"anti_windup__method": "none"}, "anti_windup.method"),
        ({"thrust_feedback__ki": -0.1}, "thrust_feedback.ki"),
        ({"input_timeout": 0.0}, "input_timeout"),
        ({"nonlinear__typo": 1.0}, "nonlinear.typo"),
    ],
)
def test_config_refuses_bad_values(changes: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        ControllerConfig.from_mapping(config(**changes))
    assert info.value.name == name


def test_config_accepts_ints_and_disabled_friction() -> None:
    cfg = ControllerConfig.from_mapping(
        config(nonlinear__kp=1, motor__max_torque=7, shaft__friction={"enabled": False})
    )
    assert cfg.nonlinear.kp == 1.0
    assert isinstance(cfg.motor.max_torque, float)
    assert cfg.shaft.friction is None


def test_reconfigure_is_bumpless_and_keeps_old_config_on_error() -> None:
    ctl = build_controller(config())
    for _ in range(300):
        last = ctl.update(0.01, 40.0, 45.0, 1.0)
    ctl.reconfigure(config(mode="pi"))
    after = ctl.update(0.01, 40.0, 45.0, 1.0)
    assert after.mode == "pi"
    assert after.torque_command == pytest.approx(last.torque_command, abs=0.05)
    with pytest.raises(ParameterError):
        ctl.reconfigure(config(pi__kp=-3.0))
    assert ctl.mode == "pi"


def test_reset_and_bad_inputs() -> None:
    ctl = build_controller(config())
    for _ in range(50):
        ctl.update(0.01, 40.0, 45.0, 1.0)
    assert ctl.integral != 0.0
    ctl.reset()
    assert ctl.integral == 0.0
    out = ctl.update(0.01, 0.0, 0.0, 0.0)
    assert out.n_ref == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(InputError):
        ctl.update(0.0, 1.0, 0.0, 0.0)
    with pytest.raises(InputError):
        ctl.update(0.01, math.nan, 0.0, 0.0)
    out = ctl.update(0.01, 1.0, 0.0, 0.0, math.nan)  # a NaN estimate is ignored
    assert math.isfinite(out.torque_command)


def test_resume_keeps_the_integral_and_goes_on_from_the_last_command() -> None:
    """After lost samples the controller goes on (resume: state kept, a short step); a reset
    would restart the integral at zero and the command would jump."""
    rng = np.random.default_rng(4)
    ctl, other = build_controller(config()), build_controller(config())
    for _ in range(300):
        omega, u = 45.0 + rng.normal(0.0, 0.3), 1.0 + rng.normal(0.0, 0.05)
        last = ctl.update(0.005, 40.0, omega, u)
        other.update(0.005, 40.0, omega, u)
    integral = ctl.integral
    assert integral != 0.0
    ctl.resume()
    other.reset()
    assert ctl.integral == integral
    resumed = ctl.update(1e-3, 40.0, 45.0, 1.0)
    restarted = other.update(1e-3, 40.0, 45.0, 1.0)
    assert abs(resumed.torque_command - last.torque_command) < 0.05
    assert abs(restarted.torque_command - last.torque_command) > 5 * abs(
        resumed.torque_command - last.torque_command
    )


def test_describe_yields_the_keys_of_the_shipped_yaml() -> None:
    """describe(ControllerConfig) is exactly config/controller.yaml's keys (NODE_ONLY_KEYS stay out)."""
    from thrust_estimator import config as config_files
    from thrust_estimator.core.controller_params import NODE_ONLY_KEYS
    from thrust_estimator.core.validation import describe

    shipped = config_files.flatten(config_files.load_default_params("shaft_speed_controller"))
    specs = describe(ControllerConfig)
    assert set(specs) == set(shipped) - set(NODE_ONLY_KEYS)
    assert all(spec.doc and spec.rule for spec in specs.values())
    assert specs["nonlinear.kappa"].rule == "> 0 (Theorem 2)"
    assert specs["observer.k1"].rule == "k1 - X_u > 0 (000 Thm 1)"
    assert specs["motor.max_torque"].describe() == "motor-torque limit (.inf: no limit) [N m], > 0"
    # and the shipped file is valid as a whole
    ControllerConfig.from_mapping(config_files.unflatten(shipped))


# ---------------------------------------------------------------------------
# Input faults (docs/estimator.md "Input faults")
# ---------------------------------------------------------------------------

LIMITS = {"max_thrust": 1711.0, "max_speed": 240.0, "max_acceleration": 54400.0, "omega_noise": 5.0}


def _commands(
    spikes: dict[int, float], limits: dict[str, float] | None, scale: dict[int, float] | None = None
) -> tuple[np.ndarray, Any]:
    """Torque commands of a closed loop (T_d = 40 N) whose speed reading is replaced (or scaled) at
    some steps."""
    rng = np.random.default_rng(9)
    cfg = config(input=limits) if limits is not None else config()
    ctl = build_controller(cfg)
    plant = ExactPlant(cfg, None)
    dt, command = 0.01, 0.0
    out = np.zeros(400)
    for k in range(400):
        true_t = plant.step(dt, command)
        omega = plant.omega + 0.628 * rng.standard_normal()
        omega *= (scale or {}).get(k, 1.0)
        res = ctl.update(dt, 40.0, spikes.get(k, omega), plant.u + 0.1 * rng.standard_normal(), true_t)
        command = res.torque_command
        out[k] = command
    return out, ctl


def test_a_spiked_speed_reading_gives_no_torque_spike() -> None:
    clean, _ = _commands({}, LIMITS)
    spikes = {200: 1.0e6, 250: -1.0e6, 300: 400.0, 301: -300.0}  # beyond the speed range
    spiked, ctl = _commands(spikes, LIMITS)
    assert ctl.counters == {"spike_omega": 4}
    # a held reading: the command at and after a spike stays with the clean run's
    assert np.max(np.abs(spiked - clean)) < 0.1 * np.max(np.abs(clean))
    # without the bounds and the dynamic test the same readings reach the torque
    unbounded, ctl0 = _commands(spikes, {"spike_sigmas": math.inf})
    assert ctl0.counters == {"spike_omega": 0}
    assert np.max(np.abs(unbounded - clean)) > np.max(np.abs(clean))


def test_an_in_range_glitch_of_the_speed_reading_is_held_and_counted() -> None:
    """x5, x2, zero and a flipped sign, inside every physical bound: the dynamic test (the defaults)."""
    clean, _ = _commands({}, LIMITS)
    scale = {200: 5.0, 250: 2.0, 300: 0.0, 350: -1.0}
    glitched, ctl = _commands({}, LIMITS, scale)
    assert ctl.counters == {"spike_omega": 4}
    assert np.max(np.abs(glitched - clean)) < 0.1 * np.max(np.abs(clean))
    off, ctl0 = _commands({}, {**LIMITS, "spike_sigmas": math.inf}, scale)
    assert ctl0.counters == {"spike_omega": 0}
    assert np.max(np.abs(off - clean)) > 0.3 * np.max(np.abs(clean))


def test_the_input_limits_are_parameters() -> None:
    cfg = ControllerConfig.from_mapping(config(input=LIMITS))
    assert cfg.input.max_thrust == 1711.0
    assert math.isinf(ControllerConfig.from_mapping(config()).input.max_speed)
    with pytest.raises(ParameterError, match=r"input\.max_thrust"):
        ControllerConfig.from_mapping(config(input={"max_thrust": 0.0}))
    with pytest.raises(ParameterError, match=r"input\.max_sped"):
        ControllerConfig.from_mapping(config(input={"max_sped": 1.0}))
