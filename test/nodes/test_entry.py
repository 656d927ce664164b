"""The nodes' console scripts: a Ctrl-C while a node imports or checks its params files is exit 130,
with no traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from thrust_estimator.nodes import entry
from thrust_estimator.testing.env import shell_signals

pytestmark = pytest.mark.ros  # the entry points import the node modules (rclpy)


def test_an_interrupt_while_importing_is_status_130(monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupted(_name: str) -> object:
        raise KeyboardInterrupt

    monkeypatch.setattr(entry.importlib, "import_module", interrupted)
    assert entry.estimator(["estimator"]) == entry.INTERRUPTED


@pytest.mark.parametrize("start", [entry.estimator, entry.controller, entry.plant_simulator])
def test_an_interrupt_while_checking_the_params_files_is_status_130(
    start: object, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import thrust_estimator.nodes.run as run

    def interrupted(*_args: object, **_kw: object) -> list[str]:
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "check_ros_args", interrupted)
    assert callable(start)
    assert start(["node", "--ros-args"]) == entry.INTERRUPTED
    assert "Traceback" not in capsys.readouterr().err


def test_sigint_to_a_process_parsing_a_large_params_file(tmp_path: Path) -> None:
    """A real SIGINT, sent once the process is reading its (large) params file: exit 130, quiet."""
    big = tmp_path / "big.yaml"
    with big.open("w") as fh:  # the check reads the whole file before rclpy.init
        fh.write("other_node:\n  ros__parameters:\n")
        for i in range(400_000):
            fh.write(f"    p{i}: {i}.5\n")
    fifo = tmp_path / "started"
    os.mkfifo(fifo)
    code = (  # the child tells the fifo when it starts reading the file: the signal comes during the parse
        "import sys\n"
        "import thrust_estimator.config.params_file as pf\n"
        "read = pf.read_yaml\n"
        "def announced(path):\n"
        "    open(sys.argv[1], 'w').write('x')\n"
        "    return read(path)\n"
        "pf.read_yaml = announced\n"
        "from thrust_estimator.nodes.entry import estimator\n"
        "sys.exit(estimator(['estimator', '--ros-args', '--params-file', sys.argv[2]]))\n"
    )
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="OFF", PYTHONPATH=os.pathsep.join(sys.path))
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(fifo), str(big)],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=shell_signals,
    )
    with fifo.open() as started:
        assert started.read() == "x"
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    assert proc.returncode == entry.INTERRUPTED, err
