"""The controller's input rules in closed loop with the plant under lost and queued samples.

The node's rules in the core (ControllerInput.state and .tick, Controller.reset/resume) step a
thrust_step plant at 200 Hz; the node's timer is modelled as rclpy runs it: every input_timeout / 4
on the node clock, once (not once per missed period) after the node did not run, and before the
subscription's queued samples of the same wait.  A starved node (samples queued, depth 20) must
neither command zero torque nor lose its integral; a real silence of the input still commands zero.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from thrust_estimator.config.factory import build_controller_for
from thrust_estimator.config.scenario import load_plant_params, load_scenario
from thrust_estimator.core.input_policy import ControllerInput
from thrust_estimator.core.plant import Plant

NS = 1_000_000_000
PERIOD_NS = 5_000_000
DEPTH = 20  # the shipped input_depth: 100 ms at 200 Hz
GAP_AT_S = 24.0  # T_d = 20 N since 0 s: steady
END_S = 29.0


@dataclass
class _Run:
    thrust: list[float] = field(default_factory=list)
    commands: list[float] = field(default_factory=list)
    zeros: int = 0


def _closed_loop(outage_s: float, starved: bool, seed: int = 3) -> _Run:
    """The plant under the node's input rules; no sample taken over [GAP_AT_S, GAP_AT_S + outage_s):
    ``starved``: the node did not run (samples queue, the last DEPTH kept; its timer waits too),
    else the samples were lost (the node and its timer run)."""
    scenario = load_scenario("thrust_step")
    plant = Plant(load_plant_params(overrides=scenario.plant_overrides), scenario, seed)
    ctl = build_controller_for("nonlinear")
    cfg = ctl.config
    inp = ControllerInput(
        cfg.input_timeout, cfg.estimate_timeout, 0, timeout_periods=cfg.input_timeout_periods
    )
    inp.period_ns = PERIOD_NS
    tick_ns = round(cfg.input_timeout / 4.0 * NS)
    next_tick = tick_ns
    run = _Run()
    command, have_output = 0.0, False
    queue: list[tuple[int, float, float]] = []

    def timer(now: int) -> None:
        nonlocal next_tick, command, have_output
        if next_tick > now:
            return
        was = inp.stale
        if inp.tick(now, tick_ns) and not was:  # the node: one zero command, restart next
            command, have_output = 0.0, False
            run.zeros += 1
        while next_tick <= now:
            next_tick += tick_ns

    for k in range(1, round(END_S * NS / PERIOD_NS) + 1):
        s = plant.step(PERIOD_NS / NS, command)
        stamp = k * PERIOD_NS
        run.thrust.append(s.thrust)
        run.commands.append(command)
        queue = [*queue, (stamp, s.omega_meas, s.surge_speed_meas)][-DEPTH:]
        if GAP_AT_S * NS <= stamp < (GAP_AT_S + outage_s) * NS:
            if not starved:
                queue.clear()  # lost
                timer(stamp)
            continue
        timer(stamp)  # a ready timer runs before the ready subscription
        for q_stamp, omega, surge in queue:
            action, dt = inp.state(q_stamp, stamp, have_output)
            if action == "restart":
                ctl.reset()
            elif action == "resume":
                ctl.resume()
            if action != "repeat":
                out = ctl.update(dt, scenario.thrust_setpoint(q_stamp / NS), omega, surge)
                command, have_output = out.torque_command, True
        queue.clear()
    return run


@pytest.fixture(scope="module")
def reference() -> _Run:
    return _closed_loop(0.0, starved=False)


def _after_gap(run: _Run, ref: _Run) -> tuple[float, float]:
    """(largest |T - T_ref| [N], largest command step [N m]) from the gap to the end."""
    i = round(GAP_AT_S * NS / PERIOD_NS)
    dev = np.abs(np.subtract(run.thrust[i:], ref.thrust[i:]))
    return float(dev.max()), float(np.abs(np.diff(run.commands[i:])).max())


@pytest.mark.parametrize("outage_s", [0.15, 0.3, 0.6, 1.1])
def test_a_starved_node_neither_commands_zero_nor_restarts_its_integral(
    reference: _Run, outage_s: float
) -> None:
    """The node did not run for ``outage_s`` (its queued samples are taken after a late timer tick):
    no zero command, and the thrust follows the undisturbed run (the drive held the last command)."""
    run = _closed_loop(outage_s, starved=True)
    dev, step = _after_gap(run, reference)
    assert run.zeros == 0
    assert dev < 1.0, dev
    assert step < 0.5, step


def test_a_silent_input_still_commands_zero_torque(reference: _Run) -> None:
    """Samples lost for longer than the silence timeout while the node runs: one zero command."""
    run = _closed_loop(0.3, starved=False)
    dev, _step = _after_gap(run, reference)
    assert run.zeros == 1
    assert dev > 10.0


def test_samples_lost_for_less_than_the_silence_timeout_are_stepped_over(reference: _Run) -> None:
    run = _closed_loop(0.15, starved=False)
    dev, _step = _after_gap(run, reference)
    assert run.zeros == 0
    assert dev < 1.0, dev
