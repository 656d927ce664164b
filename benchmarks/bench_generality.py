"""Generality: the 001 scheme, the speed aid and the speed map on randomised plants and sensors.

    .venv/bin/python benchmarks/bench_generality.py [--plants 400] [--duration 20] [--jobs 2]
                                                    [--set tuning|held-out|all] [--quick]

Each plant is drawn from its seed (``numpy.random.default_rng(seed)``), and the estimators are told
only what a user's parameter file would carry: the base propeller's open-water tables, the base
shaft and friction, a wake fraction.  What the plant really is differs from that:

- the base: the shipped propeller and shaft, or the other plant of
  ``thrust_estimator/testing/other_plant.py`` (one in two);
- the propeller's four-quadrant coefficients reshaped harmonic by harmonic, c_k (1 + a cos(b k + c)),
  a in [0.03, 0.12] (curves the told tables do not hold);
- friction coefficients each x U(0.75, 1.25), inertia x U(0.8, 1.2);
- the disc inflow lagging (1 - w) U by U(0, 0.5) s, Ornstein-Uhlenbeck turbulence of U(0, 0.06) m/s;
  wake w in U(0, 0.3), told w + U(-0.2, 0.2) (clipped to [0, 0.9]);
- the sensors (``thrust_estimator.core.plant.sensors``): shaft speed noise U(0.005, 0.2) rad/s;
  the torque signal with a level L log-uniform in [1 %, 30 %] of RMS(Q_m): white noise L, slow
  drift L (correlation U(5, 30) s), bias U(-0.5, 0.5) L; a speed log with noise U(0, 0.05) m/s, bias
  U(-0.05, 0.05) m/s, dropouts U(0, 10 %); stamp jitter U(0, 0.5) ms; in-range glitches of omega and
  Q_m at U(0, 0.2)/s each, size 4 (x -3 .. x 5), bursts of 1-3 samples;
- the motion: one of the open-loop scenarios (open-water trapezoid, sinusoid and test, wake screen,
  waves), the first ``--duration`` seconds, 200 Hz.

Seeds first-seed .. first-seed+plants-1. The tuning set (where defaults may be chosen) is the even
seeds below :data:`HELD_OUT_FIRST` (``--set tuning``: 0 .. 398 by default); the held-out set
(reported) is the odd seeds from :data:`HELD_OUT_FIRST` on, on which no default was ever chosen.
``--set held-out`` starts at :data:`REPORTED_FIRST` (5001 .. 5399 by default): seeds 1001 .. 1119,
2001 .. 2119, 3001 .. 3119 and 4001 .. 4399 were reported once each, for earlier defaults, and are
no longer unseen. (The odd seeds below 1000 were once looked at while a default was chosen: they are neither
set.) The glitch line: the glitched samples (omega or Q_m), how many the estimator counted
(``spike_*``), the samples it rejected with no glitch at or just before them (false rejections, in %
of the run), and how far the worst |T_hat - T| within 0.1 s of a glitch exceeds the worst |T_hat -
T| elsewhere in the run (``e+glt``). Thrust NRMSE = RMS(T_est - T_p) / max|T_p| over t >= 2 s.
"floor" (:func:`oracle_floor`) is the told tables read with perfect measurements, the better of the
true J and the true Q_p; on the good-torque line also the best fixed blend of the two, chosen per
plant with the truth. "map" is the C_T speed map (001's T_pCT from omega and the logged U with
the told wake, M5-M10). Good torque signal: L <= 5 %; poor: L >= 15 %.
"""

from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt
from _common import cpu_model

from thrust_estimator import config
from thrust_estimator.core.estimator import BaselineParams, EstimatorParams, ThrustEstimator
from thrust_estimator.core.plant.sensors import SensorParams, measure_series
from thrust_estimator.core.propeller import OpenWaterPropeller
from thrust_estimator.core.speed_aid import SpeedAidedEstimator, SpeedAidParams
from thrust_estimator.testing.other_plant import other_estimator_overrides, other_plant_overrides

FloatArray = npt.NDArray[np.float64]
SETTLE_S = 2.0
RATE_HZ = 200.0
HELD_OUT_FIRST = 1000
"""The first seed of the held-out family; tuning seeds lie below it."""
REPORTED_FIRST = 5000
"""The first seed of ``--set held-out`` by default: the held-out seeds not yet reported."""
SCENARIOS = ("open_water_trapezoid", "open_water_sinusoid", "open_water_test", "wake_screen", "waves")


@dataclass(frozen=True)
class Result:
    """One plant's figures."""

    seed: int
    scenario: str
    other: bool
    torque_level: float
    e001: float
    eaid: float
    emap: float
    spikes: int
    glitches: int
    false_rejections: int
    samples: int
    missed_glitch_error: float
    floor: float
    blend_floor: float


def oracle_floor(
    est: ThrustEstimator, data: dict[str, FloatArray], mask: npt.NDArray[np.bool_], peak: float
) -> tuple[float, float]:
    """(floor, blend floor): the thrust NRMSE of the told tables read with perfect measurements, the
    better of c K_T(J) at the plant's true J (true omega and disc inflow u_a) and the 001 map at the
    true omega and Q_p; and the best fixed blend a t_J + (1 - a) t_Q of the two, a in 0, 0.05 .. 1
    chosen per plant with the truth. No estimator that is told these tables and no thrust does
    better than about this on the run (the plant's curves are reshaped beyond them); an estimate
    below it is luck, not skill."""
    tm = est.thrust_map
    told = OpenWaterPropeller(
        tm.propeller.diameter, tm.propeller.water_density, tm.forward.curve, tm.reverse.curve
    )  # the tables as the map reads them, extended across the beta arcs
    t_j = told.thrust_torque(data["ua"], data["omega"])[0]
    pairs = zip(data["omega"].tolist(), data["qp"].tolist(), strict=True)
    t_q = np.array([tm.evaluate(w, qp).thrust for w, qp in pairs])
    true = data["thrust"]
    blend = min(_nrmse(a * t_j + (1.0 - a) * t_q, true, mask, peak) for a in np.linspace(0.0, 1.0, 21))
    return min(_nrmse(t_j, true, mask, peak), _nrmse(t_q, true, mask, peak)), blend


def _warp(coeffs: dict[str, list[float]], rng: np.random.Generator) -> dict[str, list[float]]:
    a = rng.uniform(0.03, 0.12)
    b = rng.uniform(0.3, 1.5)
    c = rng.uniform(0.0, 2.0 * math.pi)
    out = {}
    for key, values in coeffs.items():
        k = np.arange(len(values))
        out[key] = (
            np.asarray(values) * (1.0 + a * np.cos(b * k + c + (0.5 if key.endswith("_q") else 0.0)))
        ).tolist()
    return out


def draw(seed: int) -> dict[str, Any]:
    """The plant, sensors and the wake told to the estimators, for one seed."""
    rng = np.random.default_rng(seed)
    other = bool(rng.random() < 0.5)
    scenario = SCENARIOS[int(rng.integers(len(SCENARIOS)))]
    plant_base = config.load_default_params("plant_simulator")
    base = (
        other_plant_overrides()
        if other
        else {"propeller": plant_base["propeller"], "shaft": plant_base["shaft"]}
    )
    prop = dict(base["propeller"])
    prop["four_quadrant"] = _warp(dict(prop["four_quadrant"]), rng)
    shaft = dict(base["shaft"])
    shaft["inertia"] = float(shaft["inertia"]) * rng.uniform(0.8, 1.2)
    shaft["friction"] = {
        k: float(v) * (rng.uniform(0.75, 1.25) if k != "epsilon" else 1.0)
        for k, v in dict(shaft["friction"]).items()
    }
    wake = rng.uniform(0.0, 0.3)
    told = float(np.clip(wake + rng.uniform(-0.2, 0.2), 0.0, 0.9))
    overrides: dict[str, Any] = {
        "propeller": prop,
        "shaft": shaft,
        "inflow": {
            "wake_forward": wake,
            "wake_reverse": wake / 2.0,
            "disc_lag": rng.uniform(0.0, 0.5),
            "turbulence": {"enabled": True, "std": rng.uniform(0.0, 0.06), "correlation_time": 0.5},
        },
    }
    if other:
        overrides["drive"] = other_plant_overrides()["drive"]
    level = float(math.exp(rng.uniform(math.log(0.01), math.log(0.3))))
    sensors = {
        "shaft_speed": {
            "noise": rng.uniform(0.005, 0.2),
            "glitch_rate": rng.uniform(0.0, 0.2),
            "glitch_burst": int(rng.integers(1, 4)),
        },
        "motor_torque": {  # absolute sizes: scaled by RMS(Q_m) once the run is known
            "noise": level,
            "drift": level,
            "drift_time": rng.uniform(5.0, 30.0),
            "bias": rng.uniform(-0.5, 0.5) * level,
            "glitch_rate": rng.uniform(0.0, 0.2),
            "glitch_burst": int(rng.integers(1, 4)),
        },
        "vessel_speed": {
            "noise": rng.uniform(0.0, 0.05),
            "bias": rng.uniform(-0.05, 0.05),
            "dropout": rng.uniform(0.0, 0.1),
        },
        "stamp_jitter": rng.uniform(0.0, 5e-4),
    }
    return {
        "other": other,
        "scenario": scenario,
        "overrides": overrides,
        "sensors": sensors,
        "told": (told, told / 2.0),
        "level": level,
    }


def _clean_run(case: dict[str, Any], duration: float, seed: int) -> dict[str, FloatArray]:
    from thrust_estimator.config.scenario import load_plant_params, load_scenario
    from thrust_estimator.runs.simulation import SimulationStep, run_simulation

    spec = load_scenario(case["scenario"])
    params = load_plant_params().with_overrides(case["overrides"])
    rows: list[tuple[float, ...]] = []

    def collect(step: SimulationStep) -> None:
        s = step.sample
        rows.append((step.stamp_ns * 1e-9, s.omega, s.motor_torque, s.surge_speed, s.thrust, s.torque, s.u_a))

    run_simulation(params, spec, rate_hz=RATE_HZ, duration=duration, seed=seed, on_sample=collect)
    arr = np.array(rows, dtype=np.float64)
    return {k: arr[:, i] for i, k in enumerate(("t", "omega", "qm", "u", "thrust", "qp", "ua"))}


def _estimator_params(case: dict[str, Any]) -> EstimatorParams:
    nested: dict[str, Any] = config.load_default_params("thrust_estimator")
    if case["other"]:
        nested = config.deep_merge(nested, other_estimator_overrides())
    p = EstimatorParams.from_mapping(nested)
    wf, wr = case["told"]
    return replace(p, baseline=BaselineParams(True, wf, wr, p.baseline.max_age))


def _nrmse(est: FloatArray, true: FloatArray, mask: npt.NDArray[np.bool_], peak: float) -> float:
    good = mask & np.isfinite(est)
    if not good.any():
        return math.nan
    return float(np.sqrt(np.mean((est[good] - true[good]) ** 2)) / peak)


def evaluate(seed: int, duration: float, aid: SpeedAidParams) -> Result:
    """Run one plant: clean plant, sensors on top, the three estimates against the true thrust."""
    case = draw(seed)
    data = _clean_run(case, duration, seed)
    sens = case["sensors"]
    q_rms = float(np.sqrt(np.mean(data["qm"] ** 2)))
    mt = dict(sens["motor_torque"])
    for key in ("noise", "drift", "bias"):
        mt[key] = mt[key] * q_rms
    sp = SensorParams.from_mapping({**sens, "motor_torque": mt})
    meas = measure_series(sp, data["t"], data["omega"], data["qm"], data["u"], seed)
    params = _estimator_params(case)
    plain = ThrustEstimator(params)
    aided = SpeedAidedEstimator(params, aid)
    n = data["t"].size
    out = np.full((n, 3), np.nan)
    false = 0
    keys = ("spike_omega", "spike_torque", "spike_restart")
    before = 0
    for i in range(n):
        if meas.speed_ok[i]:
            ts = float(data["t"][i])
            plain.update_velocity(ts, float(meas.surge_speed[i]))
            aided.update_velocity(ts, float(meas.surge_speed[i]))
        if not meas.shaft_ok[i]:
            continue
        st, w, q = float(meas.stamp[i]), float(meas.omega[i]), float(meas.motor_torque[i])
        a = plain.update(st, w, q)
        b = aided.update(st, w, q)
        c = plain.counters
        now = sum(c[k] for k in keys)
        # a torque jump is decided one sample later: charge it to this sample or the one before
        if now > before and not (meas.glitched[i] or (i > 0 and meas.glitched[i - 1])):
            false += now - before
        before = now
        if a is not None:
            out[i, 0] = a.thrust
            out[i, 2] = a.thrust_ct
        if b is not None:
            out[i, 1] = b.thrust
    mask = data["t"] >= SETTLE_S
    true = data["thrust"]
    peak = float(np.max(np.abs(true[mask])))
    c = plain.counters
    spikes = c["spike_omega"] + c["spike_torque"]
    near = np.convolve(meas.glitched.astype(float), np.ones(41), mode="same") > 0  # 0.1 s around
    err = np.abs(out[:, 0] - true)
    glitch_err = 0.0  # how far the worst error near a glitch exceeds the worst error away from any
    if (mask & near).any() and (mask & ~near).any():
        worst_near = float(np.nanmax(np.where(mask & near, err, np.nan)))
        worst_far = float(np.nanmax(np.where(mask & ~near, err, np.nan)))
        glitch_err = max(0.0, worst_near - worst_far) / peak
    return Result(
        seed,
        case["scenario"],
        case["other"],
        case["level"],
        _nrmse(out[:, 0], true, mask, peak),
        _nrmse(out[:, 1], true, mask, peak),
        _nrmse(out[:, 2], true, mask, peak),
        spikes,
        int(meas.glitched.sum()),
        false,
        int(meas.shaft_ok.sum()),
        glitch_err,
        *oracle_floor(plain, data, mask, peak),
    )


def _pct(x: float) -> str:
    return "    -" if not math.isfinite(x) else f"{100.0 * x:6.2f}"


def summary(rows: list[Result], label: str) -> None:
    """Median, 95th percentile and worst NRMSE of each estimate over ``rows``."""
    print(f"\n{label}: {len(rows)} plants; thrust NRMSE [% of max|T_p|], t >= {SETTLE_S:g} s")
    print(f"{'estimate':<12}{'median':>8}{'p95':>8}{'worst':>8}")
    for name in ("e001", "eaid", "emap", "floor"):
        v = np.array([getattr(r, name) for r in rows], dtype=np.float64)
        v = v[np.isfinite(v)]
        if v.size == 0:
            continue
        label_ = {"e001": "001", "eaid": "speed aid", "emap": "speed map", "floor": "floor"}[name]
        print(
            f"{label_:<12}{_pct(float(np.median(v))):>8}"
            f"{_pct(float(np.quantile(v, 0.95))):>8}{_pct(float(v.max())):>8}"
        )


def targets(rows: list[Result]) -> None:
    """The package's stated objectives, on ``rows``."""
    good = [r for r in rows if r.torque_level <= 0.05]
    poor = [r for r in rows if r.torque_level >= 0.15]
    if good:
        aid = np.array([r.eaid for r in good])
        floor = np.array([r.floor for r in good])
        blend = np.array([r.blend_floor for r in good])
        over = np.array([r.eaid - min(r.e001, r.emap) for r in good])
        print(
            f"\ngood torque signal (L <= 5 %, {len(good)} plants): "
            f"aided p95 {_pct(float(np.quantile(aid, 0.95)))} % "
            f"(objective <= 3 %; the floor's p95 {_pct(float(np.quantile(floor, 0.95)))} %, "
            f"its best blend's {_pct(float(np.quantile(blend, 0.95)))} %); "
            f"aided - min(001, map) worst {100 * float(over.max()):+.2f} points "
            f"(objective <= +0.5), over it on {int(np.sum(over > 0.005))}"
        )
    if poor:
        ratio = np.array([r.eaid / r.emap for r in poor if r.emap > 0])
        print(
            f"poor torque signal (L >= 15 %, {len(poor)} plants): "
            f"aided / map median {float(np.median(ratio)):.2f}, "
            f"worst {float(ratio.max()):.2f} (objective <= 1.25), over it on {int(np.sum(ratio > 1.25))}"
        )


def select_seeds(span: range, which: str) -> list[int]:
    """The seeds of ``span`` in the set ``which``: ``tuning`` the even ones below HELD_OUT_FIRST,
    ``held-out`` the odd ones from HELD_OUT_FIRST on, ``all`` every one."""
    if which == "tuning":
        return [s for s in span if s % 2 == 0 and s < HELD_OUT_FIRST]
    if which == "held-out":
        return [s for s in span if s % 2 == 1 and s >= HELD_OUT_FIRST]
    return list(span)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0] if __doc__ else None)
    ap.add_argument("--plants", type=int, default=400, help="seeds first .. first+plants-1 (default 400)")
    ap.add_argument(
        "--first-seed",
        type=int,
        default=None,
        help=f"the first seed (default {REPORTED_FIRST} for --set held-out, else 0)",
    )
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds a plant (default 20)")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--set", dest="which", choices=("tuning", "held-out", "all"), default="held-out")
    ap.add_argument("--quick", action="store_true", help="16 plants of 12 s (8 of the set)")
    ap.add_argument("--rows", action="store_true", help="print one row per plant")
    ap.add_argument("--aid", action="append", default=[], help="speed_aid KEY=VALUE (repeatable)")
    args = ap.parse_args(argv)
    if args.quick:
        args.plants, args.duration = 16, 12.0
    if args.first_seed is None:
        args.first_seed = REPORTED_FIRST if args.which == "held-out" else 0
    if args.first_seed < 0:
        ap.error(f"--first-seed {args.first_seed}: must be >= 0")
    span = range(args.first_seed, args.first_seed + args.plants)
    seeds = select_seeds(span, args.which)
    if not seeds:
        ap.error(
            f"--set {args.which} holds no seed of {span.start}..{span.stop - 1} (tuning: even seeds "
            f"below {HELD_OUT_FIRST}; held-out: odd seeds from {HELD_OUT_FIRST} on)"
        )
    aid = SpeedAidParams.from_mapping(
        {"enabled": True, **{k: float(v) for k, _, v in (item.partition("=") for item in args.aid)}}
    )
    print("bench_generality: " + " ".join(["benchmarks/bench_generality.py", *(argv or sys.argv[1:])]))
    print(
        f"machine: {cpu_model()}, Python {platform.python_version()}, numpy {np.__version__}, "
        f"{args.jobs} jobs"
    )
    print(
        f"set: {args.which} (seeds {seeds[0]}..{seeds[-1]}, {len(seeds)} plants), "
        f"{args.duration:g} s each at 200 Hz"
    )
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(evaluate, seeds, [args.duration] * len(seeds), [aid] * len(seeds)))
    if args.rows:
        print(
            f"\n{'seed':>5} {'scenario':<22}{'plant':>7}{'L':>6}{'001':>8}{'aid':>8}{'map':>8}"
            f"{'spikes':>8}{'glitched':>9}{'false':>7}{'|e|glt':>8}{'floor':>8}"
        )
        for r in rows:
            print(
                f"{r.seed:>5} {r.scenario:<22}{'other' if r.other else 'base':>7}{100 * r.torque_level:5.1f}%"
                f"{_pct(r.e001):>8}{_pct(r.eaid):>8}{_pct(r.emap):>8}{r.spikes:>8}{r.glitches:>8}"
                f"{r.false_rejections:>7}{_pct(r.missed_glitch_error):>8}{_pct(r.floor):>8}"
            )
    summary(rows, args.which)
    targets(rows)
    fr = [r.false_rejections / r.samples for r in rows]
    ge = [r.missed_glitch_error for r in rows]
    print(
        f"glitches: {sum(r.glitches for r in rows)} glitched samples, {sum(r.spikes for r in rows)} counted; "
        f"samples rejected away from any glitch: worst {100 * max(fr):.3f} % of a run (objective <= 0.1 %), "
        f"over on {sum(f > 0.001 for f in fr)}; worst |T_hat - T| within 0.1 s of a glitch beyond the "
        f"run's worst elsewhere: {100 * max(ge):.1f} % of the peak (objective: |T_hat - T| <= 25 %)"
    )
    print(f"\nwall time {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
