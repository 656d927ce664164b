"""Tests of thrust_estimator.core.motor (drives, 000 Appendix A unified DC motor)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.motor import (
    DCMotor,
    SpeedLoopDrive,
    SpeedLoopState,
    TorqueDrive,
    speed_loop_step,
)
from thrust_estimator.core.shaft import Friction, Shaft

SHAFT = Shaft(6.07e-3, 1.0, Friction(0.397, 9.28e-3, 6.61e-3, 8.94e-2, 1.0e-3))


def test_torque_drive_limits() -> None:
    d = TorqueDrive(2.0)
    assert d.torque(1.5) == 1.5
    assert d.torque(5.0) == 2.0
    assert d.torque(-5.0) == -2.0
    assert TorqueDrive().torque(1e6) == 1e6
    with pytest.raises(InputError, match="command"):
        d.torque(float("nan"))
    with pytest.raises(ParameterError) as err:
        TorqueDrive.from_mapping({"max_torque": -1.0})
    assert str(err.value) == "motor.max_torque = -1.0: must be > 0"


def _run_speed_loop(
    drive: SpeedLoopDrive, omega_ref: float, steps: int, dt: float = 1e-3
) -> tuple[float, float]:
    state = SpeedLoopState()
    omega, peak = 0.0, 0.0
    for _ in range(steps):
        q_m = speed_loop_step(drive, state, omega_ref, omega, dt)
        q_p = 2.0e-4 * abs(omega) * omega
        omega += dt * SHAFT.acceleration(omega, q_m, q_p)
        peak = max(peak, omega)
    return omega, peak


def test_speed_loop_tracks_without_offset() -> None:
    omega, _ = _run_speed_loop(SpeedLoopDrive(kp=0.05, ki=0.5, max_torque=5.0), 40.0, 4000)
    assert omega == pytest.approx(40.0, abs=0.05)


def test_speed_loop_anti_windup_limits_overshoot() -> None:
    # a large step saturates the drive for a long time; the integrator must not wind up
    drive = SpeedLoopDrive(kp=0.05, ki=0.5, max_torque=2.0)
    omega, peak = _run_speed_loop(drive, 50.0, 8000)
    assert omega == pytest.approx(50.0, abs=0.1)
    # the same PI loop without the clamp winds up and overshoots much more
    integral, w, naive_peak, dt = 0.0, 0.0, 0.0, 1e-3
    for _ in range(8000):
        e = 50.0 - w
        integral += e * dt
        q_m = min(max(drive.kp * e + drive.ki * integral, -2.0), 2.0)
        w += dt * SHAFT.acceleration(w, q_m, 2.0e-4 * abs(w) * w)
        naive_peak = max(naive_peak, w)
    assert peak < 50.0 * 1.06
    assert naive_peak - 50.0 > 2.0 * (peak - 50.0)


def test_speed_loop_clamping_rule() -> None:
    drive = SpeedLoopDrive(kp=1.0, ki=10.0, max_torque=1.0)
    state = SpeedLoopState()
    # saturated upwards by a positive error: the integral holds
    assert speed_loop_step(drive, state, 10.0, 0.0, 0.01) == 1.0
    assert state.integral == 0.0
    # inside the limit: the integral advances by e dt
    assert speed_loop_step(drive, state, 0.5, 0.0, 0.01) == pytest.approx(0.5 + 10.0 * 0.005)
    assert state.integral == pytest.approx(0.005)
    state.reset()
    assert state.integral == 0.0
    with pytest.raises(InputError, match="dt"):
        speed_loop_step(drive, state, 1.0, 0.0, 0.0)


@given(st.floats(-100, 100), st.floats(-100, 100), st.floats(1e-4, 0.1))
def test_speed_loop_output_within_limit(omega_ref: float, omega: float, dt: float) -> None:
    drive = SpeedLoopDrive(kp=0.1, ki=1.0, max_torque=2.0)
    state = SpeedLoopState(integral=3.0)
    q = speed_loop_step(drive, state, omega_ref, omega, dt)
    assert -2.0 <= q <= 2.0
    assert math.isfinite(state.integral)


def test_speed_loop_drive_validation() -> None:
    with pytest.raises(ParameterError) as err:
        SpeedLoopDrive.from_mapping({"kp": 0.1, "ki": -1.0, "max_torque": 1.0})
    assert str(err.value) == "motor.ki = -1.0: must be >= 0"
    with pytest.raises(ParameterError) as err:
        SpeedLoopDrive.from_mapping({"kp": 0.1, "ki": 1.0})
    assert err.value.name == "motor.max_torque"


def test_dc_motor_modes() -> None:
    km, kb, ra = 0.05, 0.06, 0.5
    v = DCMotor("voltage", km, kb, ra)
    assert v.input_gain == pytest.approx(km / ra)
    assert v.damping == pytest.approx(km * kb / ra)
    assert v.shaft_torque(12.0, 30.0) == pytest.approx(km * 12.0 / ra - km * kb / ra * 30.0)
    c = DCMotor("current", km, kb, ra)
    assert c.damping == 0.0
    assert c.shaft_torque(10.0, 30.0) == pytest.approx(km * 10.0)
    t = DCMotor("torque")
    assert t.shaft_torque(1.25, 99.0) == 1.25
    np.testing.assert_allclose(v.shaft_torque(np.array([0.0, 12.0]), 0.0), [0.0, 12.0 * km / ra])
    # the inverse gives back the command
    assert v.shaft_torque(v.command_for(0.3, 25.0), 25.0) == pytest.approx(0.3)


def test_dc_motor_voltage_mode_no_load_speed() -> None:
    # with no load and no friction, J dw/dt + K_n w = u settles at w = u / K_n = V_a / K_b
    m = DCMotor("voltage", 0.05, 0.06, 0.5)
    omega, dt = 0.0, 1e-3
    for _ in range(20000):
        omega += dt * m.shaft_torque(6.0, omega) / 6.07e-3
    assert omega == pytest.approx(6.0 / 0.06, rel=1e-3)


def test_dc_motor_validation() -> None:
    with pytest.raises(ParameterError) as err:
        DCMotor.from_mapping({"mode": "speed"})
    assert err.value.name == "motor.mode"
    assert "'voltage'" in str(err.value)
    with pytest.raises(ParameterError) as err:
        DCMotor.from_mapping({"mode": "voltage", "armature_resistance": 0.0})
    assert str(err.value) == "motor.armature_resistance = 0.0: must be > 0"
    assert DCMotor.from_mapping({"mode": "current", "torque_constant": 0.2}).input_gain == 0.2
