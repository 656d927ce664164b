"""INTERFACE.md's promise: the three shipped YAMLs form a working closed loop, one process each.

The plant, the estimator and the controller run as separate processes started
from their console scripts with ``--params-file config/<file>.yaml`` (no
launch system); this test publishes a thrust set-point and checks that the
true thrust follows it and that the estimate tracks the true thrust. The
plant runs at twice real time (``real_time_factor``); the estimator and the
controller compute from the message stamps, so the pace does not change what
they compute. Discovery is kept on this host on a domain of its own.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from harness import RosHarness
from std_msgs.msg import Float64

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
DOMAIN_ID = 40 + os.getpid() % 50
SETPOINT = 20.0  # N
SETTLE_S = 8.0  # simulated seconds before the figures are taken
WINDOW_S = 3.0  # simulated seconds averaged


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(DOMAIN_ID),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        FASTDDS_BUILTIN_TRANSPORTS="UDPv4",
    )
    return env


@pytest.fixture
def processes(tmp_path: Path) -> Iterator[dict[str, subprocess.Popen[bytes]]]:
    specs = {
        "plant_simulator": ["plant_simulator.yaml", "-p", "real_time_factor:=2.0"],
        "estimator": ["estimator.yaml"],
        "controller": ["controller.yaml"],
    }
    procs: dict[str, subprocess.Popen[bytes]] = {}
    logs = {}
    for exe, (params, *extra) in specs.items():
        logs[exe] = (tmp_path / f"{exe}.log").open("wb")
        cmd = [str(BIN / exe), "--ros-args", "--params-file", str(REPO / "config" / params), *extra]
        procs[exe] = subprocess.Popen(cmd, env=_env(), stdout=logs[exe], stderr=subprocess.STDOUT)
    try:
        yield procs
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for exe, p in procs.items():
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            logs[exe].close()


def test_shipped_yamls_close_the_loop(
    processes: dict[str, subprocess.Popen[bytes]], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.setenv("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4")
    with RosHarness(domain_id=DOMAIN_ID) as ros:
        truth = ros.collect("truth/thrust", WrenchStamped)
        estimate = ros.collect("thrust/estimate", WrenchStamped)
        setpoint = ros.publisher("thrust/setpoint", Float64)

        def t_of(msg: WrenchStamped) -> float:
            return float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)

        def settled() -> bool:
            setpoint.publish(Float64(data=SETPOINT))
            for exe, p in processes.items():
                if p.poll() is not None:
                    log = (tmp_path / f"{exe}.log").read_text(errors="replace")
                    raise AssertionError(f"{exe} exited with {p.returncode}:\n{log[-2000:]}")
            if not truth or not estimate:
                return False
            first = t_of(truth[0])
            return (
                t_of(truth[-1]) - first > SETTLE_S + WINDOW_S
                and t_of(estimate[-1]) - first > SETTLE_S + WINDOW_S
            )

        assert ros.spin_until(settled, timeout=120.0), (
            f"no closed loop: {len(truth)} truth/thrust, {len(estimate)} thrust/estimate messages"
        )
        t_end = t_of(truth[-1])
        last = [m.wrench.force.x for m in truth if t_of(m) > t_end - WINDOW_S]
        est_end = t_of(estimate[-1])
        last_est = [m.wrench.force.x for m in estimate if t_of(m) > est_end - WINDOW_S]
    mean_truth = sum(last) / len(last)
    mean_est = sum(last_est) / len(last_est)
    print(f"closed loop: mean T = {mean_truth:.2f} N, mean T^ = {mean_est:.2f} N over {len(last)} samples")
    assert mean_truth == pytest.approx(SETPOINT, rel=0.05), "true thrust does not follow thrust/setpoint"
    assert mean_est == pytest.approx(mean_truth, rel=0.05), "thrust/estimate does not track truth/thrust"
