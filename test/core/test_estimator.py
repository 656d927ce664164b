"""Tests of the estimator core: parameters, input faults, baselines, accuracy on simulated data.

The plant here is a shaft (M11, M12) driven by the open-water tables (M2-M3)
at a prescribed advance speed, written out in this file (RK4 on a fine grid).
"""

from __future__ import annotations

import bisect
import copy
import dataclasses
import functools
import math
import random
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from thrust_estimator import config
from thrust_estimator.core.errors import ParameterError
from thrust_estimator.core.estimator import (
    COUNTER_KEYS,
    BaselineParams,
    Estimate,
    EstimatorParams,
    InputParams,
    ThrustEstimator,
)
from thrust_estimator.core.four_quadrant import FourQuadrantPropeller
from thrust_estimator.core.propeller import OpenWaterCurve, wageningen


def _bump_table(
    j_lo: float, j_hi: float, j1: float, j2: float, scale: float, kt0: float
) -> dict[str, list[float]]:
    """A K_Q table that falls except on [j1, j2] (zone 2), K_T falling through 0 near j_hi."""
    j = np.round(np.linspace(j_lo, j_hi, round((j_hi - j_lo) / 0.05) + 1), 6)

    def prim(x: np.ndarray) -> np.ndarray:
        return -0.08 * (x**3 / 3 - (j1 + j2) * x**2 / 2 + j1 * j2 * x)

    kq = scale * (prim(j) - prim(np.array(j_hi)) + 0.002)
    kt = kt0 - 0.4 * j - 0.05 * j**2
    return {"j": j.tolist(), "kt": kt.tolist(), "kq": kq.tolist()}


def _wageningen_table(pitch: float, j_max: float) -> dict[str, list[float]]:
    j = np.round(np.arange(0.0, j_max + 1e-9, 0.05), 6)
    kt, kq = wageningen(j, pitch, 0.55, 4)
    return {"j": j.tolist(), "kt": list(map(float, kt)), "kq": list(map(float, kq))}


def _nested(**over: Any) -> dict[str, Any]:
    """The INTERFACE.md layout for a propeller that is NOT the shipped default."""
    data: dict[str, Any] = {
        "propeller": {
            "diameter": 0.3,
            "water_density": 1025.0,
            "forward": _bump_table(-1.5, 1.2, -0.5, 0.0, 1.0, 0.5),
            "reverse": _bump_table(-1.2, 0.9, -0.6, -0.1, 0.8, 0.4),
        },
        "shaft": {
            "inertia": 0.012,
            "gear_ratio": 1.5,
            "friction": {"kf1": 0.2, "kf2": 0.02, "kf3": 0.01, "kf4": 0.1, "epsilon": 2e-3},
        },
        "observer": {"l1": 5.0, "l2": 150.0, "tau1": 10.0},
        "use_sim_time": True,  # ROS node settings at the top level are ignored
    }
    for key, value in over.items():
        section, _, name = key.partition("__")
        if name:
            data.setdefault(section, {})[name] = value
        else:
            data[section] = value
    return data


PARAMS = EstimatorParams.from_mapping(_nested())


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------


def test_from_mapping_builds_everything_with_defaults() -> None:
    p = PARAMS
    assert p.propeller.diameter == 0.3
    assert p.shaft.gear_ratio == 1.5
    assert p.observer.l2 == 150.0
    assert p.input == InputParams()
    assert p.baseline == BaselineParams()
    assert p.four_quadrant is None
    assert EstimatorParams.from_mapping(p.to_mapping()) == p


def test_the_shipped_parameter_file_loads() -> None:
    p = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator"))
    est = ThrustEstimator(p)
    assert est.gain_report.prop1_holds
    assert est.thrust_map.forward.zone2 is not None


@pytest.mark.parametrize(
    ("over", "name"),
    [
        ({"observer__l2": -1.0}, "observer.l2"),
        ({"observer__l1": -1.0}, "observer.l1"),  # unstable: S1
        ({"observer__max_substep": 0.0}, "observer.max_substep"),
        ({"observer__gain": 1.0}, "observer.gain"),
        ({"input__max_gap": 0.0}, "input.max_gap"),
        ({"input__max_backstep": -1.0}, "input.max_backstep"),
        ({"input__max_dt": 0.1}, "input.max_dt"),
        ({"baseline__wake_fraction": 1.2}, "baseline.wake_fraction"),
        ({"baseline__enabled": "yes"}, "baseline.enabled"),
        ({"baseline__max_age": 0.0}, "baseline.max_age"),
        ({"thrust_map__blend": 0.9}, "thrust_map.blend"),
        ({"thrust_map__forward_zone2": [-0.1, 0.0]}, "thrust_map.forward_zone2"),
        ({"shaft__inertia": -1.0}, "shaft.inertia"),
        ({"input": 3}, "input"),
    ],
)
def test_bad_values_name_the_yaml_parameter(over: dict[str, Any], name: str) -> None:
    with pytest.raises(ParameterError) as err:
        EstimatorParams.from_mapping(_nested(**over))
    assert err.value.name == name
    assert "\n" not in str(err.value)


def test_missing_sections_and_bad_table_values_are_named() -> None:
    data = _nested()
    del data["observer"]
    with pytest.raises(ParameterError, match=r"^observer = None: is required"):
        EstimatorParams.from_mapping(data)
    data = _nested()
    data["propeller"]["reverse"]["kq"][3] = float("nan")
    with pytest.raises(ParameterError) as err:
        EstimatorParams.from_mapping(data)
    assert err.value.name == "propeller.reverse.kq[3]"


def test_four_quadrant_coefficients_are_optional() -> None:
    data = _nested()
    data["propeller"]["four_quadrant"] = {
        "a_t": [0.02, 0.18],
        "b_t": [0.0, -0.75],
        "a_q": [0.002, 0.027],
        "b_q": [0.0, -0.11],
    }
    p = EstimatorParams.from_mapping(data)
    assert p.four_quadrant is not None
    assert EstimatorParams.from_mapping(p.to_mapping()) == p


# ---------------------------------------------------------------------------
# a simulated run
# ---------------------------------------------------------------------------


def _interp(x: float, xs: list[float], ys: list[float]) -> float:
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect.bisect_right(xs, x) - 1
    return ys[i] + (x - xs[i]) / (xs[i + 1] - xs[i]) * (ys[i + 1] - ys[i])


def _simulate(
    data: dict[str, Any], qm: Callable[[float], float], ua: Callable[[float], float], t_end: float, w0: float
) -> dict[str, np.ndarray]:
    """Shaft M11 + friction M12 + open-water propeller M1-M3 at u_a(t); RK4, h = 0.1 ms."""
    prop, shaft = data["propeller"], data["shaft"]
    d, rho = prop["diameter"], prop["water_density"]
    fj, fq, ft = prop["forward"]["j"], prop["forward"]["kq"], prop["forward"]["kt"]
    rj, rq, rt = prop["reverse"]["j"], prop["reverse"]["kq"], prop["reverse"]["kt"]
    fr = shaft["friction"]
    jm, rg = shaft["inertia"], shaft["gear_ratio"]
    c1 = fr["kf1"] * 2 / math.pi

    def loads(t: float, w: float) -> tuple[float, float]:
        if w == 0.0:
            return 0.0, 0.0
        j = 2 * math.pi * ua(t) / (w * d)
        js, ts, qs = (fj, ft, fq) if w >= 0 else (rj, rt, rq)
        c = rho * d**4 * abs(w) * w / (4 * math.pi**2)
        return c * _interp(j, js, ts), c * d * _interp(j, js, qs)

    def f(t: float, w: float) -> float:
        qf = c1 * math.atan(w / fr["epsilon"]) + fr["kf2"] * w + fr["kf3"] * math.atan(fr["kf4"] * w)
        return float((rg * qm(t) - loads(t, w)[1] - qf) / jm)

    h = 1e-4
    n = round(t_end / h)
    w = w0
    ws = np.empty(n + 1)
    ws[0] = w
    for i in range(n):
        t = i * h
        k1 = f(t, w)
        k2 = f(t + h / 2, w + h / 2 * k1)
        k3 = f(t + h / 2, w + h / 2 * k2)
        k4 = f(t + h, w + h * k3)
        w += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ws[i + 1] = w
    t_arr = np.arange(n + 1) * h
    tq = np.array([loads(float(t), float(x)) for t, x in zip(t_arr, ws, strict=True)])
    return {
        "t": t_arr,
        "omega": ws,
        "qm": np.array([qm(float(t)) for t in t_arr]),
        "ua": np.array([ua(float(t)) for t in t_arr]),
        "thrust": tq[:, 0],
        "torque": tq[:, 1],
    }


def _qm(t: float) -> float:
    return 1.2 + 0.9 * math.sin(0.7 * t)


def _ua(t: float) -> float:
    return 0.6 + 0.5 * math.sin(0.4 * t + 1.0)


@functools.cache
def _run() -> dict[str, np.ndarray]:
    return _simulate(_nested(), _qm, _ua, 8.0, 25.0)


def _feed(est: ThrustEstimator, sim: dict[str, np.ndarray], every: int = 50) -> list[tuple[int, Estimate]]:
    out = []
    for i in range(0, sim["t"].size, every):
        est.update_velocity(float(sim["t"][i]), float(sim["ua"][i]))
        e = est.update(float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i]))
        assert e is not None
        out.append((i, e))
    return out


def _nrmse(est: np.ndarray, true: np.ndarray) -> float:
    return float(np.sqrt(np.mean((est - true) ** 2)) / np.max(np.abs(true)))


def test_thrust_tracks_another_propeller_and_friction() -> None:
    sim = _run()
    assert sim["omega"].min() > 5.0
    est = ThrustEstimator(PARAMS)
    out = _feed(est, sim)
    idx = np.array([i for i, _ in out])
    that = np.array([e.thrust for _, e in out])
    qhat = np.array([e.torque for _, e in out])
    after = sim["t"][idx] > 2.0
    assert _nrmse(that[after], sim["thrust"][idx][after]) < 0.03
    assert _nrmse(qhat[after], sim["torque"][idx][after]) < 0.02
    zones = {e.zone for _, e in out}
    assert 3 in zones
    # with u_a = U and w = 0, the CT baseline from the tables is exact here
    ct = np.array([e.thrust_ct for _, e in out])
    np.testing.assert_allclose(ct, sim["thrust"][idx], rtol=1e-9, atol=1e-9)
    # M23: the advance speed from torque alone, in zone 3
    z3 = np.array([e.zone == 3 for _, e in out]) & after
    ua_hat = np.array([e.u_a_hat for _, e in out])
    assert np.sqrt(np.mean((ua_hat[z3] - sim["ua"][idx][z3]) ** 2)) < 0.05
    assert est.counters["accepted"] == len(out)


def test_a_wageningen_propeller_with_no_zone2() -> None:
    table = _wageningen_table(1.2, 1.2)
    data = _nested()
    data["propeller"]["forward"] = table
    data["propeller"]["reverse"] = table
    p = EstimatorParams.from_mapping(data)
    est = ThrustEstimator(p)
    assert est.thrust_map.forward.zone2 is None

    def ua(t: float) -> float:
        return 0.5 + 0.3 * math.sin(0.5 * t)

    sim = _simulate(data, lambda t: 1.5 + 0.5 * math.sin(0.6 * t), ua, 5.0, 25.0)
    out = _feed(est, sim)
    idx = np.array([i for i, _ in out])
    that = np.array([e.thrust for _, e in out])
    after = sim["t"][idx] > 2.0
    assert _nrmse(that[after], sim["thrust"][idx][after]) < 0.02


# ---------------------------------------------------------------------------
# input faults
# ---------------------------------------------------------------------------


def _clean(every: int = 50) -> tuple[dict[str, np.ndarray], list[tuple[int, Estimate]]]:
    sim = _run()
    return sim, _feed(ThrustEstimator(PARAMS), sim, every)


def _check_no_spike(values: list[Estimate], clean: list[tuple[int, Estimate]]) -> None:
    peak = max(abs(e.thrust) for _, e in clean)
    for e in values:
        for v in (e.thrust, e.torque, e.omega_hat, e.j_hat, e.u_a_hat, e.thrust_static):
            assert math.isfinite(v)
        assert abs(e.thrust) <= 1.05 * peak


@pytest.mark.parametrize(
    ("bad", "key"),
    [
        ((math.nan, 0), "nonfinite"),  # (value, field index: 0 omega, 1 torque, 2 stamp)
        ((math.inf, 1), "nonfinite"),
        ((-math.inf, 0), "nonfinite"),
        ((math.nan, 2), "nonfinite"),
    ],
)
def test_nonfinite_samples_are_dropped_and_counted(bad: tuple[float, int], key: str) -> None:
    sim, clean = _clean()
    est = ThrustEstimator(PARAMS)
    got: list[Estimate] = []
    value, field = bad
    for n, (i, _) in enumerate(clean):
        t, w, q = float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i])
        if n % 37 == 5:
            sample = [w, q, t]
            sample[field] = value
            assert est.update(sample[2], sample[0], sample[1]) is None
            continue
        e = est.update(t, w, q)
        assert e is not None
        got.append(e)
    assert est.counters[key] == sum(1 for n in range(len(clean)) if n % 37 == 5)
    _check_no_spike(got, clean)
    # dropping a sample only stretches one interval: the estimates stay with the clean run
    ref = {e.stamp: e.thrust for _, e in clean}
    peak = max(abs(v) for v in ref.values())
    assert max(abs(e.thrust - ref[e.stamp]) for e in got) < 0.02 * peak


def test_duplicate_and_out_of_order_stamps_are_dropped() -> None:
    sim, clean = _clean()
    est = ThrustEstimator(PARAMS)
    got = []
    for n, (i, _) in enumerate(clean):
        t, w, q = float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i])
        est.update_velocity(t, float(sim["ua"][i]))
        e = est.update(t, w, q)
        assert e is not None
        got.append(e)
        if n % 50 == 10:
            assert est.update(t, w + 5.0, q) is None  # duplicate stamp
        if n % 50 == 30:
            assert est.update(t - 0.012, 0.0, -3.0) is None  # late sample (out of order)
    c = est.counters
    assert c["duplicate"] == sum(1 for n in range(len(clean)) if n % 50 == 10)
    assert c["out_of_order"] == sum(1 for n in range(len(clean)) if n % 50 == 30)
    assert c["accepted"] == len(clean)
    # dropped samples leave no trace: identical to the clean run
    for (_, a), b in zip(clean, got, strict=True):
        assert a == b


def test_a_gap_reinitialises_without_a_spike() -> None:
    sim, clean = _clean()
    est = ThrustEstimator(PARAMS)
    got = []
    for i, _ in clean:
        t = float(sim["t"][i])
        if 3.0 < t < 3.5:  # 0.5 s without data > max_gap = 0.1 s
            continue
        e = est.update(t, float(sim["omega"][i]), float(sim["qm"][i]))
        assert e is not None
        got.append(e)
    assert est.counters["gap"] == 1
    restart = [e for e in got if e.reinitialised]
    assert len(restart) == 2  # the first sample and the one after the gap
    assert restart[1].stamp >= 3.5
    assert restart[1].omega_hat == pytest.approx(float(np.interp(restart[1].stamp, sim["t"], sim["omega"])))
    _check_no_spike(got, clean)
    # and it converges back to the clean run within ~0.3 s
    ref = {e.stamp: e.thrust for _, e in clean}
    peak = max(abs(v) for v in ref.values())
    late = [e for e in got if e.stamp > 3.8]
    assert max(abs(e.thrust - ref[e.stamp]) for e in late) < 0.02 * peak


def test_time_jumping_backwards_restarts() -> None:
    sim, clean = _clean()
    est = ThrustEstimator(PARAMS)
    half = [ie for ie in clean if sim["t"][ie[0]] < 4.0]
    got = []
    for _ in range(2):  # the replay is started again
        for i, _ in half:
            e = est.update(float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i]))
            assert e is not None
            got.append(e)
    assert est.counters["time_backwards"] == 1
    assert est.counters["out_of_order"] == 0
    _check_no_spike(got, clean)
    # the second pass is the first one again (same state after the restart)
    first, second = got[: len(half)], got[len(half) :]
    for a, b in zip(first, second, strict=True):
        assert b.thrust == pytest.approx(a.thrust, rel=1e-12, abs=1e-12)


def test_reset_and_counters() -> None:
    est = ThrustEstimator(PARAMS)
    assert set(est.counters) == set(COUNTER_KEYS)
    assert est.update(0.0, 20.0, 1.0) is not None
    assert est.update(0.005, "x", 1.0) is None  # type: ignore[arg-type]
    est.reset()
    e = est.update(0.0, 20.0, 1.0)  # same stamp after reset: a fresh start, not a duplicate
    assert e is not None
    assert e.reinitialised
    assert est.counters["accepted"] == 2
    assert est.counters["nonfinite"] == 1
    est.counters["accepted"] = 99  # a copy
    assert est.counters["accepted"] == 2


# ---------------------------------------------------------------------------
# baselines and reconfiguration
# ---------------------------------------------------------------------------


def test_static_map() -> None:
    est = ThrustEstimator(PARAMS)
    prop = PARAMS.propeller
    for w in (30.0, -30.0):
        e = est.update(0.0 if w > 0 else 1.0, w, 1.0)
        assert e is not None
        kt0 = prop.curve(w).kt_at(0.0)
        assert e.thrust_static == pytest.approx(
            kt0 * prop.water_density * prop.diameter**4 * abs(w) * w / (4 * math.pi**2)
        )


_UNRELATED = {"spike_sigmas": math.inf}
"""Samples at unrelated operating points (no shaft could go from one to the next): the dynamic test off."""


def test_ct_baseline_from_tables_wake_and_staleness() -> None:
    est = ThrustEstimator(
        EstimatorParams.from_mapping(
            _nested(
                baseline={"wake_fraction": 0.3, "wake_fraction_reverse": 0.1, "max_age": 0.2},
                input=_UNRELATED,
            )
        )
    )
    prop = PARAMS.propeller
    e = est.update(0.0, 30.0, 1.0)
    assert e is not None
    assert math.isnan(e.thrust_ct)  # no surge speed yet
    assert est.update_velocity(0.0, 1.0)
    e = est.update(0.005, 30.0, 1.0)
    assert e is not None
    assert e.thrust_ct == pytest.approx(float(prop.thrust_torque(0.7, 30.0)[0]), rel=1e-9)
    assert est.update_velocity(0.01, -1.0)
    e = est.update(0.01, -30.0, -1.0)
    assert e is not None
    assert e.thrust_ct == pytest.approx(float(prop.thrust_torque(-0.9, -30.0)[0]), rel=1e-9)
    e = est.update(0.3, -30.0, -1.0)  # the surge speed is 0.29 s old > max_age
    assert e is not None
    assert math.isnan(e.thrust_ct)
    assert not est.update_velocity(0.3, math.nan)
    assert est.counters["velocity_rejected"] == 1
    # omega = 0: C_T held at the table end, so the baseline still sees the inflow
    assert est.update_velocity(0.3, 1.0)
    e = est.update(0.305, 0.0, 0.0)
    assert e is not None
    assert math.isfinite(e.thrust_ct)
    assert e.thrust_ct != 0.0


def test_ct_baseline_beyond_the_table_is_continuous_in_speed() -> None:
    est = ThrustEstimator(PARAMS)
    values = []
    for k, w in enumerate(np.linspace(2.0, -2.0, 41)):
        t = 0.005 * k
        est.update_velocity(t, 1.5)
        e = est.update(t, float(w), 0.0)
        assert e is not None
        values.append(e.thrust_ct)
    assert np.all(np.isfinite(values))
    assert np.max(np.abs(np.diff(values))) < 0.1 * np.max(np.abs(values))


def test_ct_baseline_from_four_quadrant_coefficients() -> None:
    data = _nested(input=_UNRELATED)
    coeffs = {
        "a_t": [0.025, 0.178, 0.015],
        "b_t": [0.0, -0.748, -0.014],
        "a_q": [0.0025, 0.027, 0.0016],
        "b_q": [0.0, -0.11, 0.0002],
    }
    data["propeller"]["four_quadrant"] = coeffs
    est = ThrustEstimator(EstimatorParams.from_mapping(data))
    ref = FourQuadrantPropeller.from_mapping(data["propeller"])
    est.update_velocity(0.0, -0.8)
    for k, w in enumerate((25.0, -25.0, 0.0)):
        e = est.update(0.005 * k, w, 0.5)
        assert e is not None
        assert e.thrust_ct == pytest.approx(float(ref.thrust_torque(-0.8, w)[0]), rel=1e-9)


def test_baseline_disabled_gives_nan() -> None:
    est = ThrustEstimator(EstimatorParams.from_mapping(_nested(baseline={"enabled": False})))
    est.update_velocity(0.0, 1.0)
    e = est.update(0.0, 20.0, 1.0)
    assert e is not None
    assert math.isnan(e.thrust_ct)


def test_reconfigure_keeps_the_state() -> None:
    sim, _ = _clean()
    est = ThrustEstimator(PARAMS)
    for i in range(0, 20000, 50):
        est.update(float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i]))
    state = (est.observer.omega_hat, est.observer.torque_hat, est.last_stamp)
    data = _nested(observer={"l1": 4.0, "l2": 120.0, "tau1": 5.0})
    data["propeller"]["forward"] = _wageningen_table(1.0, 1.2)
    est.reconfigure(EstimatorParams.from_mapping(data))
    assert (est.observer.omega_hat, est.observer.torque_hat, est.last_stamp) == state
    assert est.params.observer.l1 == 4.0
    assert est.thrust_map.forward.zone2 is None
    i = 20000
    e = est.update(float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i]))
    assert e is not None
    assert not e.reinitialised
    assert math.isfinite(e.thrust)
    with pytest.raises(ParameterError):
        est.reconfigure(copy.copy("not params"))  # type: ignore[arg-type]


_CLOCKS = ("time", "time_ns", "monotonic", "monotonic_ns", "perf_counter", "perf_counter_ns",
           "process_time", "process_time_ns", "thread_time", "thread_time_ns")  # fmt: skip


def _patch_clocks(monkeypatch: pytest.MonkeyPatch, read: Callable[[], float]) -> None:
    """Every clock of ``time`` (and any copy of one in a core module's namespace) reads ``read()``."""
    originals = {getattr(time, name): name for name in _CLOCKS}
    fakes: dict[str, Callable[[], float | int]] = {}
    for name in _CLOCKS:
        fakes[name] = (lambda: int(read() * 1e9)) if name.endswith("_ns") else read
        monkeypatch.setattr(time, name, fakes[name])
    for mod_name, module in list(sys.modules.items()):
        if mod_name.startswith("thrust_estimator.core") and module is not None:
            for attr, value in list(vars(module).items()):
                if callable(value) and value in originals:
                    monkeypatch.setattr(module, attr, fakes[originals[value]])


@pytest.mark.parametrize("clock", ["frozen", "jumping"])
def test_update_is_independent_of_the_wall_clock(monkeypatch: pytest.MonkeyPatch, clock: str) -> None:
    """Same stamps, same estimates, whatever the clocks read: frozen, or jumping back and forth by days."""
    sim, clean = _clean()
    rng = random.Random(7)
    if clock == "frozen":
        _patch_clocks(monkeypatch, lambda: 1000.0)
    else:
        _patch_clocks(monkeypatch, lambda: rng.uniform(-1.0e6, 1.0e6))
    assert time.monotonic() != time.monotonic() or clock == "frozen"  # the patch is in force
    again = _feed(ThrustEstimator(PARAMS), sim)
    assert [e for _, e in again] == [e for _, e in clean]


def test_gap_threshold_is_configurable() -> None:
    p = EstimatorParams.from_mapping(_nested(input={"max_gap": 0.5}))
    est = ThrustEstimator(p)
    assert est.update(0.0, 20.0, 1.0) is not None
    e = est.update(0.3, 20.0, 1.0)
    assert e is not None
    assert not e.reinitialised
    e = est.update(0.9, 20.0, 1.0)
    assert e is not None
    assert e.reinitialised
    assert est.counters["gap"] == 1


def test_curve_tables_are_not_the_default() -> None:
    """The test propeller is not the shipped one: other D, rho, tables, zones."""
    fwd = OpenWaterCurve.from_mapping(_nested()["propeller"]["forward"], "propeller.forward")
    assert fwd.j_max == pytest.approx(1.2)
    zone2 = ThrustEstimator(PARAMS).thrust_map.forward.zone2
    assert zone2 is not None
    assert zone2[0] < -0.5


def test_describe_yields_the_parameter_keys_of_the_shipped_yaml() -> None:
    """describe(EstimatorParams) is the one source of the estimator's parameter keys and ranges.

    The node declares every key of config/estimator.yaml plus the optional sections at their
    defaults (``to_mapping``); ``propeller.four_quadrant`` (optional, not shipped) is outside.
    """
    from thrust_estimator import config
    from thrust_estimator.core.validation import describe

    shipped = config.load_default_params("thrust_estimator")
    specs = describe(EstimatorParams)
    declared = set(config.flatten(EstimatorParams.from_mapping(shipped).to_mapping()))
    assert set(specs) == declared
    assert set(config.flatten(shipped)) <= set(specs)
    assert "observer.max_substep" in specs
    assert all(spec.doc and spec.rule for spec in specs.values())
    assert specs["shaft.friction.kf1"].describe() == "Coulomb friction kf1 (M12) [N m], in (0, 1e+07]"


# ---------------------------------------------------------------------------
# physically impossible samples (docs/estimator.md "Input faults")
# ---------------------------------------------------------------------------

Q_MAX = 5.0  # the drive's torque range of this test's rig [N m]
W_MAX = 50.0  # its speed range [rad/s]
NOISE = 0.5  # omega noise bound [rad/s]


def _bounded(**over: Any) -> EstimatorParams:
    """PARAMS with the input-fault bounds of the docs' derivation: A = (R_gb Q_max + Qp_max + Q_f) / J_m."""
    from thrust_estimator.core.estimator import output_limits

    shaft = PARAMS.shaft
    qp_max = output_limits(PARAMS.propeller, W_MAX)[1]
    acc = (shaft.gear_ratio * Q_MAX + qp_max + float(shaft.friction.torque(W_MAX))) / shaft.inertia
    bounds = {"max_speed": W_MAX, "max_motor_torque": Q_MAX, "max_acceleration": acc, "omega_noise": NOISE}
    return EstimatorParams.from_mapping(_nested(input={**bounds, **over}))


def test_the_bounds_default_to_off_and_the_shipped_file_sets_them() -> None:
    inp = InputParams()
    assert math.isinf(inp.max_speed)
    assert math.isinf(inp.max_motor_torque)
    assert math.isinf(inp.max_acceleration)
    assert inp.stuck_samples == 0
    shipped = EstimatorParams.from_mapping(config.load_default_params("thrust_estimator")).input
    assert shipped.max_speed == 240.0
    assert shipped.max_motor_torque == 30.0
    assert 1e4 < shipped.max_acceleration < 1e5
    with pytest.raises(ParameterError, match=r"input\.max_speed"):
        EstimatorParams.from_mapping(_nested(input={"max_speed": -1.0}))


@pytest.mark.parametrize(
    ("field", "value", "key"),
    [
        (0, 1.0e6, "spike_omega"),  # a bit flip in omega (unfiltered: T_hat ~ -2e9 N)
        (0, -1.0e6, "spike_omega"),
        (0, 45.0, "spike_omega"),  # in range, but 20 rad/s in 5 ms is more than the shaft can do
        (1, 1.0e6, "spike_torque"),
        (1, -6.0, "spike_torque"),  # beyond the drive's range
    ],
)
def test_a_spike_is_rejected_counted_and_leaves_no_trace(field: int, value: float, key: str) -> None:
    sim, clean = _clean()
    params = _bounded()
    est = ThrustEstimator(params)
    got: list[Estimate] = []
    spikes = 0
    for n, (i, _) in enumerate(clean):
        t, w, q = float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i])
        est.update_velocity(t, float(sim["ua"][i]))
        if n % 41 == 20:
            sample = [w, q]
            sample[field] = value if abs(value) > 40.0 else (w + 20.0 if field == 0 else value)
            assert est.update(t - 0.002, sample[0], sample[1]) is None
            spikes += 1
        e = est.update(t, w, q)
        assert e is not None
        got.append(e)
    c = est.counters
    assert c[key] == spikes
    assert c["accepted"] == len(clean)
    assert c["clamped"] == 0
    # the spike is dropped before it reaches the observer: the run is the clean one
    for (_, a), b in zip(clean, got, strict=True):
        assert b.thrust == pytest.approx(a.thrust, rel=1e-12, abs=1e-12)


def test_a_restart_from_an_impossible_sample_is_refused() -> None:
    est = ThrustEstimator(_bounded())
    assert est.update(0.0, 1.0e6, 1.0) is None  # first sample: the range test alone
    assert est.update(0.005, 20.0, 1.0e6) is None
    e = est.update(0.010, 20.0, 1.0)
    assert e is not None
    assert e.reinitialised
    assert est.counters["spike_omega"] == 1
    assert est.counters["spike_torque"] == 1


def test_a_sample_inside_the_worst_case_rate_bound_is_rejected_by_the_dynamics() -> None:
    """A sample just inside A dt + 2 nu (the worst case) is one the shaft's present state cannot explain."""
    sim, clean = _clean()
    params = _bounded()
    est = ThrustEstimator(params)
    dt = float(sim["t"][50] - sim["t"][0])
    offset = 0.9 * (params.input.max_acceleration * dt + 2.0 * NOISE)
    got = []
    for n, (i, _) in enumerate(clean):
        t, w, q = float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i])
        e = est.update(t, w + (offset if n == 600 else 0.0), q)
        assert (e is None) == (n == 600)
        if e is not None:
            got.append(e)
    assert est.counters["spike_omega"] == 1
    ref = {e.stamp: e.thrust for _, e in clean}
    peak = max(abs(v) for v in ref.values())
    assert max(abs(e.thrust - ref[e.stamp]) for e in got) < 0.05 * peak


def test_with_the_dynamic_test_off_a_plausible_wrong_sample_is_accepted_and_decays() -> None:
    sim, clean = _clean()
    params = _bounded(spike_sigmas=math.inf)
    est = ThrustEstimator(params)
    t_max, q_max = est.output_limits
    ref = {e.stamp: e.thrust for _, e in clean}
    peak = max(abs(v) for v in ref.values())
    dt = float(sim["t"][50] - sim["t"][0])
    offset = 0.9 * (params.input.max_acceleration * dt + 2.0 * NOISE)
    got = []
    for n, (i, _) in enumerate(clean):
        t, w, q = float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i])
        e = est.update(t, w + (offset if n == 600 else 0.0), q)
        assert e is not None
        got.append(e)
    assert est.counters["spike_omega"] == 0
    for e in got:
        assert abs(e.thrust) <= t_max
        assert abs(e.torque) <= q_max
    late = [e for e in got if e.stamp > float(sim["t"][clean[600][0]]) + 1.0]
    assert max(abs(e.thrust - ref[e.stamp]) for e in late) < 0.02 * peak


def test_the_estimate_is_clamped_to_the_physically_possible_range() -> None:
    from thrust_estimator.core.estimator import output_limits

    params = _bounded(max_speed=28.0)
    est = ThrustEstimator(params)
    t_max, q_max = est.output_limits
    assert (t_max, q_max) == output_limits(params.propeller, 28.0)
    prop = params.propeller
    kq = max(abs(float(x)) for c in (prop.forward, prop.reverse) for x in c.kq)
    assert q_max == pytest.approx(kq * prop.water_density * prop.diameter**5 * 28.0**2 / (4 * math.pi**2))
    assert output_limits(prop, 2.4e154) == (math.inf, math.inf)  # beyond sqrt(max float): no bound, no raise
    # the drive at its torque limit while the speed reading stays at 25 rad/s: Qp_hat -> R_gb Q_m - Q_f
    out = [est.update(k * 0.005, 25.0, 4.9) for k in range(400)]
    assert all(e is not None for e in out)
    assert est.counters["clamped"] > 0
    for e in out:
        assert e is not None
        assert abs(e.torque) <= q_max
        assert abs(e.thrust) <= t_max
    assert out[-1] is not None
    assert out[-1].torque == q_max


def test_a_stuck_reading_is_diagnosed_not_rejected() -> None:
    est = ThrustEstimator(_bounded(stuck_samples=10))
    for k in range(15):
        assert est.update(k * 0.005, 20.0, 1.0 + 0.01 * k) is not None
    assert est.stuck
    assert est.counters["stuck"] == 5  # readings 11..15 (the 11th is the 10th repeat)
    assert est.update(15 * 0.005, 20.1, 1.0) is not None
    assert not est.stuck
    assert est.counters["stuck"] == 5
    off = ThrustEstimator(_bounded())
    for k in range(100):
        off.update(k * 0.005, 20.0, 1.0)
    assert not off.stuck
    assert off.counters["stuck"] == 0


def test_twenty_percent_dropped_delayed_or_duplicated() -> None:
    """A seeded lossy link: 20 % of the samples dropped, delayed (arrive late) or sent twice."""
    sim, clean = _clean()
    rng = np.random.default_rng(20)
    est = ThrustEstimator(_bounded())
    arrivals: list[tuple[float, float, float]] = []
    late: list[tuple[int, tuple[float, float, float]]] = []
    fate = rng.choice(4, size=len(clean), p=[0.8, 0.2 / 3, 0.2 / 3, 0.2 / 3])
    for n, (i, _) in enumerate(clean):
        sample = (float(sim["t"][i]), float(sim["omega"][i]), float(sim["qm"][i]))
        while late and late[0][0] <= n:
            arrivals.append(late.pop(0)[1])
        if fate[n] == 1:  # dropped
            continue
        if fate[n] == 2:  # delayed by 1-3 samples (arrives after later ones)
            late.append((n + int(rng.integers(1, 4)), sample))
            late.sort(key=lambda x: x[0])
            continue
        arrivals.append(sample)
        if fate[n] == 3:  # duplicated
            arrivals.append(sample)
    got = [e for e in (est.update(*s) for s in arrivals) if e is not None]
    c = est.counters
    delayed = int(np.sum(fate == 2))
    assert c["duplicate"] == int(np.sum(fate == 3))
    assert delayed // 2 < c["out_of_order"] <= delayed  # a delayed sample behind a lost one is in order
    assert c["accepted"] + c["out_of_order"] + c["duplicate"] == len(arrivals)
    assert c["spike_omega"] == 0
    ref = {e.stamp: e.thrust for _, e in clean}
    peak = max(abs(v) for v in ref.values())
    _check_no_spike(got, clean)
    assert max(abs(e.thrust - ref[e.stamp]) for e in got if e.stamp > 2.0) < 0.03 * peak


def _hand_layout(p: EstimatorParams) -> dict[str, Any]:
    """The INTERFACE.md layout of the parameters, written out field by field."""
    curve = lambda c: {"j": c.j.tolist(), "kt": c.kt.tolist(), "kq": c.kq.tolist()}  # noqa: E731
    pr = p.propeller
    prop: dict[str, Any] = {
        "diameter": pr.diameter,
        "water_density": pr.water_density,
        "forward": curve(pr.forward),
        "reverse": curve(pr.reverse),
    }
    if p.four_quadrant is not None:
        fq = p.four_quadrant
        prop["four_quadrant"] = {k: getattr(fq, k).tolist() for k in ("a_t", "b_t", "a_q", "b_q")}
    ob = p.observer
    return {
        "propeller": prop,
        "shaft": p.shaft.to_mapping(),
        "observer": {"l1": ob.l1, "l2": ob.l2, "tau1": ob.tau1, "max_substep": ob.max_substep},
        "input": {f.name: getattr(p.input, f.name) for f in dataclasses.fields(InputParams)},
        "thrust_map": p.thrust_map.to_mapping(),
        "baseline": {
            f: getattr(p.baseline, f)
            for f in ("enabled", "wake_fraction", "wake_fraction_reverse", "max_age")
        },
        "speed_aid": p.speed_aid.to_mapping(),
        "output": {f: getattr(p.output, f) for f in ("smoothing_time_constant", "noise_time_constant")},
    }


@pytest.mark.parametrize("four_quadrant", [False, True])
def test_to_mapping_is_the_interface_layout(four_quadrant: bool) -> None:
    """The generic inverse gives the documented layout, key order included, and builds the same set."""
    data = config.load_default_params("thrust_estimator")
    if four_quadrant:
        data["propeller"]["four_quadrant"] = {
            "a_t": [0.02, 0.18],
            "b_t": [0.0, -0.75],
            "a_q": [0.002, 0.027],
            "b_q": [0.0, -0.11],
        }
    p = EstimatorParams.from_mapping(data)
    out = p.to_mapping()
    want = _hand_layout(p)
    assert out == want
    assert list(out) == list(want)
    assert list(out["propeller"]) == list(want["propeller"])
    assert EstimatorParams.from_mapping(out) == p
