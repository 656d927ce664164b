"""`colcon build` of the checkout puts the executables where `ros2 run` looks, and they start."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from thrust_estimator.nodes.run import READY_TEXT
from thrust_estimator.testing.processes import wait_for_text

pytestmark = [pytest.mark.ros, pytest.mark.slow]  # a colcon build; starts the node executables

REPO = Path(__file__).resolve().parents[1]
NODES = ("plant_simulator", "estimator", "controller")
COLCON = Path(sys.executable).with_name("colcon")


@pytest.fixture(scope="module")
def install(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if not COLCON.exists():
        pytest.fail(f"colcon is not installed beside {sys.executable} (make setup installs it)")
    base = tmp_path_factory.mktemp("colcon")
    src = base / "src" / "thrust_estimator"
    # Build from a copy without .venv/build/install, as a colcon workspace would hold it.
    shutil.copytree(
        REPO,
        src,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "build", "install", "log", "__pycache__", "*.egg-info"
        ),
    )
    proc = subprocess.run(
        [str(COLCON), "--log-base", str(base / "log"), "build", "--base-paths", str(base / "src"),
         "--build-base", str(base / "build"), "--install-base", str(base / "install")],
        cwd=base, capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    return base / "install" / "thrust_estimator"


def test_executables_are_installed_under_lib(install: Path) -> None:
    lib = install / "lib" / "thrust_estimator"
    for exe in (*NODES, "thrust-estimator"):
        path = lib / exe
        assert path.is_file(), f"missing {path}"
        assert os.access(path, os.X_OK)
        shebang = path.read_text().splitlines()[0]
        assert shebang.startswith("#!"), shebang
        assert "python" in shebang, shebang
    share = install / "share" / "thrust_estimator"
    assert (share / "package.xml").is_file()
    assert (install / "share" / "ament_index" / "resource_index" / "packages" / "thrust_estimator").is_file()
    for name in ("plant_simulator.yaml", "estimator.yaml", "controller.yaml"):
        assert (share / "config" / name).is_file(), f"config/{name} not installed"
    assert list((share / "config" / "scenarios").glob("*.yaml"))


def test_every_subpackage_is_installed(install: Path) -> None:
    site = next((install / "lib").glob("python3*/site-packages"))
    packages = sorted(p.parent.relative_to(REPO) for p in (REPO / "thrust_estimator").rglob("__init__.py"))
    assert Path("thrust_estimator/config") in packages
    assert Path("thrust_estimator/runs") in packages
    missing = [str(p) for p in packages if not (site / p / "__init__.py").is_file()]
    assert missing == []


def _env(install: Path) -> dict[str, str]:
    site = next((install / "lib").glob("python3*/site-packages"))
    env = dict(os.environ)
    env["PYTHONPATH"] = str(site) + os.pathsep + env.get("PYTHONPATH", "")
    env["AMENT_PREFIX_PATH"] = str(install)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"
    env.pop("THRUST_ESTIMATOR_CONFIG_DIR", None)
    return env


def test_cli_runs_from_the_install(install: Path) -> None:
    exe = install / "lib" / "thrust_estimator" / "thrust-estimator"
    proc = subprocess.run(
        [str(exe), "--help"], env=_env(install), capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "simulate" in proc.stdout


def test_nodes_start_and_stop_cleanly(install: Path, tmp_path: Path) -> None:
    env = _env(install)
    procs = {}
    for exe in NODES:
        log = (tmp_path / f"{exe}.log").open("w")
        procs[exe] = (
            subprocess.Popen(
                [str(install / "lib" / "thrust_estimator" / exe), "--ros-args", "-r", f"__ns:=/colcon_{exe}"],
                env=env, stdout=log, stderr=subprocess.STDOUT, cwd=tmp_path,
            ),
            log,
        )  # fmt: skip
    try:
        for exe, (p, _) in procs.items():  # each imports, builds its node and says that it spins
            wait_for_text(tmp_path / f"{exe}.log", p, READY_TEXT)
        for exe, (p, _) in procs.items():
            log_text = (tmp_path / f"{exe}.log").read_text()
            assert p.poll() is None, f"{exe} exited with {p.returncode}:\n{log_text[-2000:]}"
    finally:
        for p, _ in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for exe, (p, log) in procs.items():
            try:
                rc = p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                rc = p.wait()
            log.close()
            assert rc in (0, 130, -signal.SIGINT), f"{exe} ended with {rc}"
