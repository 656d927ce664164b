"""Tests of thrust_estimator.runs.simulation with a small fake plant (and the real one when present)."""

from __future__ import annotations

import dataclasses
import gc
import math
import tracemalloc
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from thrust_estimator.bag import BagWriter, read_messages
from thrust_estimator.core.errors import InputError, ParameterError
from thrust_estimator.core.plant import PlantSample
from thrust_estimator.runs.simulation import SimulationStep, run_simulation, stamp_ns


@dataclass(frozen=True)
class FakeScenario:
    name: str = "fake"
    duration: float = 2.0
    setpoint: float | None = 50.0


class FakePlant:
    """omega follows the held torque command through a first-order lag; u_a is a slow sinusoid."""

    def __init__(self, params: Any, scenario: FakeScenario, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.scenario = scenario
        self.t = 0.0
        self.w = float(params.get("omega0", 1.0))
        self.commands: list[float | None] = [] if params.get("record", True) else None  # type: ignore[assignment]
        self.sample = self._sample(0.0)

    def _sample(self, qm: float) -> PlantSample:
        u_a = 0.8 * math.sin(2 * math.pi * 0.5 * self.t)
        thrust = 0.1 * self.w * abs(self.w) - 2.0 * u_a
        sp = self.scenario.setpoint
        quadrant = (1 if u_a >= 0 else 4) if self.w >= 0 else (2 if u_a >= 0 else 3)
        return PlantSample(
            t=self.t,
            omega_meas=self.w + 0.01 * float(self.rng.standard_normal()),
            motor_torque_meas=qm,
            surge_speed_meas=u_a / 0.8,
            omega=self.w,
            motor_torque=qm,
            surge_speed=u_a / 0.8,
            thrust=thrust,
            torque=0.01 * thrust,
            u_a=u_a,
            friction_torque=0.0,
            submergence_ratio=4.0 - self.t,
            quadrant=quadrant,
            thrust_setpoint=math.nan if sp is None else sp,
            torque_command=qm,
            shaft_speed_reference=math.nan,
            axial_flow_speed=math.nan,
            ventilation_factor=1.0,
        )

    def step(self, dt: float, torque_command: float | None = None) -> PlantSample:
        if self.commands is not None:
            self.commands.append(torque_command)
        qm = 2.0 if torque_command is None else torque_command
        self.w += dt * (qm - 0.5 * self.w)
        self.t += dt
        self.sample = self._sample(qm)
        return self.sample


@dataclass(frozen=True)
class Out:
    torque_command: float


class FakeController:
    """A proportional thrust loop; records what it was fed."""

    def __init__(self) -> None:
        self.calls: list[tuple[float, float, float, float, float | None]] = []

    def update(
        self,
        dt: float,
        thrust_setpoint: float,
        omega: float,
        surge_speed: float,
        thrust_estimate: float | None = None,
    ) -> Out:
        self.calls.append((dt, thrust_setpoint, omega, surge_speed, thrust_estimate))
        return Out(torque_command=0.01 * (thrust_setpoint - 0.1 * omega * abs(omega)) + 0.5 * omega)


@dataclass(frozen=True)
class Est:
    thrust: float
    torque: float


class FakeEstimator:
    """Answers every sample but each 10th with thrust = 3 omega, torque = motor torque."""

    def __init__(self) -> None:
        self.calls: list[tuple[float, float, float]] = []

    def update(self, stamp_s: float, omega: float, motor_torque: float) -> Est | None:
        self.calls.append((stamp_s, omega, motor_torque))
        if len(self.calls) % 10 == 0:
            return None
        return Est(3.0 * omega, motor_torque)


def _plant(params: Any, scenario: Any, seed: int) -> FakePlant:
    return FakePlant(params, scenario, seed)


def _topics(path: Path) -> dict[str, list[tuple[int, Any]]]:
    out: dict[str, list[tuple[int, Any]]] = {}
    for topic, stamp, msg in read_messages(path):
        out.setdefault(topic, []).append((stamp, msg))
    return out


def test_stream_counts_per_topic_open_loop(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "b") as bag:
        summary = run_simulation({}, FakeScenario(), rate_hz=200.0, writer=bag, plant_factory=_plant)
    got = _topics(tmp_path / "b")
    assert {t: len(v) for t, v in got.items()} == {
        "/shaft/state": 400,
        "/vessel/velocity": 400,
        "/truth/thrust": 400,
        "/truth/inflow": 400,
        "/thrust/setpoint": 400,
        "/diagnostics": 2,
    }
    assert summary.samples == 400
    assert summary.duration == pytest.approx(2.0)
    assert summary.messages["/shaft/state"] == 400
    assert not summary.controller
    assert math.isnan(summary.thrust_error_rms)
    diag = got["/diagnostics"][0][1]
    assert diag.status[0].name == "plant_simulator: plant"
    assert [s for s, _ in got["/diagnostics"]] == [1_000_000_000, 2_000_000_000]


@pytest.mark.parametrize("rate", [50.0, 200.0, 300.0, 1000.0])
def test_stamps_monotonic_at_one_over_rate(tmp_path: Path, rate: float) -> None:
    with BagWriter(tmp_path / "b") as bag:
        run_simulation({}, FakeScenario(duration=1.0), rate_hz=rate, writer=bag, plant_factory=_plant)
    got = _topics(tmp_path / "b")
    stamps = np.array([s for s, _ in got["/shaft/state"]], dtype=np.int64)
    assert len(stamps) == round(rate)
    assert stamps[0] == round(1e9 / rate)
    steps = np.diff(stamps)
    assert steps.min() >= math.floor(1e9 / rate)
    assert steps.max() <= math.ceil(1e9 / rate)
    assert stamps[-1] == 1_000_000_000
    for topic in ("/vessel/velocity", "/truth/thrust", "/truth/inflow", "/thrust/setpoint"):
        assert [s for s, _ in got[topic]] == stamps.tolist()
    assert stamp_ns(3, 300.0) == 10_000_000


def test_bag_values_match_the_samples(tmp_path: Path) -> None:
    seen: list[SimulationStep] = []
    with BagWriter(tmp_path / "b") as bag:
        run_simulation(
            {}, FakeScenario(duration=0.5), writer=bag, plant_factory=_plant, seed=3, on_sample=seen.append
        )
    got = _topics(tmp_path / "b")
    assert len(seen) == 100
    for (stamp, js), (_, vel), (_, tt), (_, inflow), step in zip(
        got["/shaft/state"],
        got["/vessel/velocity"],
        got["/truth/thrust"],
        got["/truth/inflow"],
        seen,
        strict=True,
    ):
        s = step.sample
        assert stamp == step.stamp_ns
        assert list(js.name) == ["propeller_shaft"]
        assert (js.velocity[0], js.effort[0]) == (s.omega_meas, s.motor_torque_meas)
        assert vel.twist.linear.x == s.surge_speed_meas
        assert (tt.wrench.force.x, tt.wrench.torque.x) == (s.thrust, s.torque)
        assert inflow.twist.linear.x == s.u_a


def test_no_setpoint_topic_without_a_setpoint(tmp_path: Path) -> None:
    with BagWriter(tmp_path / "b") as bag:
        run_simulation({}, FakeScenario(setpoint=None, duration=0.2), writer=bag, plant_factory=_plant)
    assert "/thrust/setpoint" not in _topics(tmp_path / "b")


def test_controller_zero_order_hold_and_estimator(tmp_path: Path) -> None:
    plants: list[FakePlant] = []

    def factory(params: Any, scenario: Any, seed: int) -> FakePlant:
        plants.append(FakePlant(params, scenario, seed))
        return plants[-1]

    ctl, est = FakeController(), FakeEstimator()
    steps: list[SimulationStep] = []
    with BagWriter(tmp_path / "b") as bag:
        summary = run_simulation(
            {},
            FakeScenario(duration=1.0),
            writer=bag,
            controller=ctl,
            estimator=est,
            plant_factory=factory,
            on_sample=steps.append,
        )
    plant = plants[0]
    got = _topics(tmp_path / "b")
    assert len(got["/motor/torque_command"]) == 200
    assert len(got["/thrust/estimate"]) == 180  # every 10th estimate rejected
    assert summary.estimates == 180
    assert summary.controller
    # first step: command from the initial state (sample at t = 0); then sample k's command over step k+1
    assert len(ctl.calls) == 201
    assert ctl.calls[0][2] == pytest.approx(1.0, abs=0.1)
    assert plant.commands[0] == pytest.approx(
        0.01 * (50.0 - 0.1 * ctl.calls[0][2] ** 2) + 0.5 * ctl.calls[0][2]
    )
    for k in range(1, 200):
        assert plant.commands[k] == steps[k - 1].torque_command
    cmd_msgs = got["/motor/torque_command"]
    assert [m.data for _, m in cmd_msgs] == [s.torque_command for s in steps]
    assert [t for t, _ in cmd_msgs] == [s.stamp_ns for s in steps]
    # the estimator sees the measured values at the sample's stamp; its estimate reaches the controller
    assert est.calls[0] == (0.005, steps[0].sample.omega_meas, steps[0].sample.motor_torque_meas)
    assert ctl.calls[1][4] == pytest.approx(3.0 * steps[0].sample.omega_meas)
    assert ctl.calls[10][4] is None  # the 10th estimate was rejected
    est_msgs = got["/thrust/estimate"]
    shaft_stamps = {t for t, _ in got["/shaft/state"]}
    assert all(t in shaft_stamps for t, _ in est_msgs)
    assert est_msgs[0][1].wrench.force.x == pytest.approx(3.0 * steps[0].sample.omega_meas)
    errs = [3.0 * s.sample.omega_meas - s.sample.thrust for s in steps if s.estimate is not None]
    assert summary.thrust_error_rms == pytest.approx(math.sqrt(np.mean(np.square(errs))))


def test_controller_without_setpoint_leaves_no_bag(tmp_path: Path) -> None:
    def run() -> None:
        with BagWriter(tmp_path / "b") as bag:
            run_simulation(
                {}, FakeScenario(setpoint=None), writer=bag, controller=FakeController(), plant_factory=_plant
            )

    with pytest.raises(InputError, match="has no thrust set-point"):
        run()
    assert list(tmp_path.iterdir()) == []


def test_non_finite_command_refused() -> None:
    class Bad:
        def update(self, *args: Any, **kwargs: Any) -> Out:
            return Out(math.nan)

    with pytest.raises(InputError, match="torque_command = nan"):
        run_simulation({}, FakeScenario(), controller=Bad(), plant_factory=_plant)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"rate_hz": 20.0}, "rate_hz"),
        ({"rate_hz": 2000.0}, "rate_hz"),
        ({"rate_hz": math.nan}, "rate_hz"),
        ({"duration": -1.0}, "duration"),
        ({"duration": 1e-4}, "duration"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
    ],
)
def test_bad_settings_refused(kwargs: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as info:
        run_simulation({}, FakeScenario(), plant_factory=_plant, **kwargs)
    assert info.value.name == name


def test_summary_ranges_and_quadrants() -> None:
    omegas: list[float] = []
    thrusts: list[float] = []
    quads: list[int] = []

    def collect(step: SimulationStep) -> None:
        omegas.append(step.sample.omega)
        thrusts.append(step.sample.thrust)
        quads.append(step.sample.quadrant)

    summary = run_simulation(
        {"omega0": -3.0}, FakeScenario(duration=10.0), plant_factory=_plant, on_sample=collect
    )
    assert (summary.omega_min, summary.omega_max) == (min(omegas), max(omegas))
    assert (summary.thrust_min, summary.thrust_max) == (min(thrusts), max(thrusts))
    assert sum(summary.quadrants.values()) == pytest.approx(1.0)
    for q in range(1, 5):
        assert summary.quadrants.get(q, 0.0) == pytest.approx(quads.count(q) / len(quads))
    assert summary.quadrants_visited == tuple(sorted(set(quads)))
    assert len(summary.quadrants_visited) >= 3  # omega crosses zero while u_a oscillates
    assert summary.min_submergence == pytest.approx(4.0 - 10.0)
    text = summary.table()
    assert "quadrants visited" in text
    tiny = dataclasses.replace(summary, quadrants={1: 0.9996, 2: 0.0004})
    assert "1 (100.0 %), 2 (< 0.1 %)" in tiny.table()
    assert "omega range" in text


def test_seed_reaches_the_plant() -> None:
    def measured(seed: int) -> list[float]:
        out: list[float] = []
        run_simulation(
            {},
            FakeScenario(duration=0.2),
            plant_factory=_plant,
            seed=seed,
            on_sample=lambda st: out.append(st.sample.omega_meas),
        )
        return out

    assert measured(1) == measured(1)
    assert measured(1) != measured(2)


def _peak_bytes(tmp: Path, duration: float) -> int:
    gc.collect()
    tracemalloc.start()
    try:
        with BagWriter(tmp / f"bag{duration:g}") as bag:
            run_simulation(
                {"record": False}, FakeScenario(duration=duration), writer=bag, plant_factory=_plant
            )
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_memory_does_not_grow_with_the_run(tmp_path: Path) -> None:
    short = _peak_bytes(tmp_path, 15.0)  # 3000 steps, 15 000 messages (two MCAP chunks)
    long = _peak_bytes(tmp_path, 60.0)  # 12 000 steps, 60 000 messages (seven chunks)
    # holding the samples would cost > 200 B per step (> 1.8 MB more); the chunk buffer is bounded (1 MiB)
    assert long - short < 300_000
    assert long < 4_000_000
