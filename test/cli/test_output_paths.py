"""Outputs that collide with an input or cannot be written: every writing command, one line, exit 2.

Tests run as root here, and root ignores permission bits: an unwritable output is a path under a
regular file (``file/out``: "not a folder") or on /proc (the kernel refuses any new entry).
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest
from test_identify import _shaft_run_bag

from thrust_estimator.cli import main
from thrust_estimator.config import config_dir
from thrust_estimator.core.shaft import Friction, Shaft

REPO = config_dir().parent
PROC = Path("/proc")


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    b = tmp_path / "waves"
    shutil.copytree(REPO / "bags" / "waves_10s", b)
    (b / "waves_10s.mcap").rename(b / "waves.mcap")
    meta = (b / "metadata.yaml").read_text().replace("waves_10s.mcap", "waves.mcap")
    (b / "metadata.yaml").write_text(meta)
    return b


def _one_error_line(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


@pytest.mark.parametrize(
    ("given", "output"),
    [
        ("waves.mcap", "."),  # input as its data file, output as its folder (0.1.0 deleted the bag)
        (".", "waves.mcap"),  # input as its folder, output as its data file (0.1.0 made it a folder)
        (".", "."),
        (".", "sub"),
        ("waves.mcap", "sub"),
        (".", ".."),  # the output would hold the input
    ],
)
def test_replay_never_writes_over_or_into_its_input(
    bag: Path, given: str, output: str, capsys: pytest.CaptureFixture[str]
) -> None:
    before = _digest(bag.parent)
    src = bag if given == "." else bag / given
    out = bag if output == "." else (bag.parent if output == ".." else bag / output)
    status = main(["replay", str(src), "--output", str(out), "--overwrite", "--no-progress"])
    assert status == 2
    _one_error_line(capsys, "input")
    assert _digest(bag.parent) == before


def test_replay_through_a_symlink_of_the_input(bag: Path, capsys: pytest.CaptureFixture[str]) -> None:
    link = bag.parent / "link"
    link.symlink_to(bag, target_is_directory=True)
    before = _digest(bag)
    assert main(["replay", str(bag), "--output", str(link), "--overwrite", "--no-progress"]) == 2
    _one_error_line(capsys, "input")
    assert main(["replay", str(link / "waves.mcap"), "--output", str(bag), "--overwrite"]) == 2
    _one_error_line(capsys, "input")
    assert _digest(bag) == before
    assert link.is_symlink()


def test_replay_params_file_is_an_input(
    bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    params = tmp_path / "est.yaml"
    shutil.copy(config_dir() / "estimator.yaml", params)
    assert main(["replay", str(bag), "--params", str(params), "--output", str(params), "--overwrite"]) == 2
    _one_error_line(capsys, "input")
    assert params.read_text() == (config_dir() / "estimator.yaml").read_text()


def test_simulate_into_an_input_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    params = tmp_path / "bagdir" / "plant.yaml"
    params.parent.mkdir()
    shutil.copy(config_dir() / "plant_simulator.yaml", params)
    (params.parent / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")  # looks like a bag
    args = ["simulate", "--scenario", "waves", "--duration", "0.1", "--params", str(params)]
    assert main([*args, "--output", str(params.parent), "--overwrite"]) == 2
    _one_error_line(capsys, "input")
    assert params.is_file()


@pytest.mark.parametrize("where", ["under_file", "proc"])
def test_simulate_unwritable_output_one_line(
    tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = blocker / "out" if where == "under_file" else PROC / "thrust_estimator_test_bag"
    status = main(["simulate", "--scenario", "waves", "--duration", "0.1", "--output", str(out)])
    assert status == 2
    _one_error_line(capsys, str(out))
    assert blocker.read_text() == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


@pytest.mark.parametrize("where", ["under_file", "proc"])
def test_replay_unwritable_output_one_line(
    bag: Path, tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = blocker / "out" if where == "under_file" else PROC / "thrust_estimator_test_bag"
    assert main(["replay", str(bag), "--output", str(out), "--no-progress"]) == 2
    _one_error_line(capsys, str(out))


@pytest.fixture(scope="module")
def rig_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    bag = tmp_path_factory.mktemp("rig") / "rig"
    _shaft_run_bag(bag, Shaft(0.012, 1.0, Friction(kf1=0.15, kf2=0.02, kf3=0.05, kf4=0.3, epsilon=0.01)))
    return bag


@pytest.mark.slow
@pytest.mark.parametrize("where", ["under_file", "proc"])
def test_identify_unwritable_output_one_line(
    rig_bag: Path, tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    out = blocker / "shaft.yaml" if where == "under_file" else PROC / "thrust_estimator_test.yaml"
    assert main(["identify", "friction", str(rig_bag), "--epsilon", "0.01", "--output", str(out)]) == 2
    _one_error_line(capsys, str(out))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_identify_output_into_its_input(rig_bag: Path, capsys: pytest.CaptureFixture[str]) -> None:
    before = _digest(rig_bag)
    for out in (rig_bag, rig_bag / "shaft.yaml", rig_bag / "metadata.yaml"):
        assert main(["identify", "friction", str(rig_bag), "--output", str(out), "--overwrite"]) == 2
        _one_error_line(capsys, "input")
    assert _digest(rig_bag) == before


def test_identify_output_is_its_base(
    rig_bag: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    base = tmp_path / "base.yaml"
    shutil.copy(config_dir() / "estimator.yaml", base)
    args = ["identify", "friction", str(rig_bag), "--base", str(base), "--output", str(base), "--overwrite"]
    assert main(args) == 2
    _one_error_line(capsys, "input")
