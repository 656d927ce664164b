"""What ``--overwrite`` may replace: only what the command itself writes.

A bag output replaces only a folder that holds nothing but a bag (``metadata.yaml`` and the data
files it lists) or an empty folder; a file output only a file. ``demo --output DIR`` replaces
``DIR/demo_<mode>`` only with ``--overwrite``, checked before the run. ``--png dir/`` and
``--output x.mcap`` are refused with one line. Every refusal leaves the files as they were.
"""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import pytest

from thrust_estimator.cli import main
from thrust_estimator.config import config_dir
from thrust_estimator.config.paths import OutputPathError, check_output_paths, foreign_files

REPO = config_dir().parent
SMALL = REPO / "bags" / "waves_10s"


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
        for p in sorted(folder.rglob("*"))
    }


def _one_line(capsys: pytest.CaptureFixture[str], *needles: str) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err, err
    assert "Traceback" not in err, err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


@pytest.fixture
def user_folder(tmp_path: Path) -> Path:
    """A folder holding a bag of an earlier replay plus the user's own notes and videos."""
    out = tmp_path / "trial"
    assert main(["replay", str(SMALL), "--output", str(out), "--no-progress"]) == 0
    (out / "NOTES.txt").write_text("sea state 4, port shaft\n")
    (out / "videos").mkdir()
    (out / "videos" / "deck.mp4").write_bytes(b"\x00" * 16)
    return out


def test_foreign_files_lists_what_is_not_the_bag(user_folder: Path) -> None:
    assert foreign_files(user_folder) == ["NOTES.txt", "videos/"]


def test_replay_overwrite_keeps_a_folder_with_the_users_files(
    user_folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = _digest(user_folder)
    capsys.readouterr()
    assert main(["replay", str(SMALL), "--output", str(user_folder), "--overwrite", "--no-progress"]) == 2
    _one_line(capsys, "NOTES.txt", "videos/", "refusing to replace it")
    assert _digest(user_folder) == before


def test_simulate_overwrite_keeps_a_folder_with_the_users_files(
    user_folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    before = _digest(user_folder)
    capsys.readouterr()
    args = ["simulate", "--scenario", "waves", "--duration", "0.1", "--output", str(user_folder)]
    assert main([*args, "--overwrite"]) == 2
    _one_line(capsys, "NOTES.txt")
    assert _digest(user_folder) == before


def test_overwrite_replaces_a_bag_of_its_own(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "trial"
    assert main(["replay", str(SMALL), "--output", str(out), "--no-progress"]) == 0
    assert main(["replay", str(SMALL), "--output", str(out), "--overwrite", "--no-progress"]) == 0
    assert foreign_files(out) == []


def test_a_file_output_never_replaces_a_folder(tmp_path: Path) -> None:
    folder = tmp_path / "figs"
    folder.mkdir()
    (folder / "keep.png").write_bytes(b"png")
    with pytest.raises(OutputPathError, match="is a folder"):
        check_output_paths([], folder, True, kind="file")
    assert (folder / "keep.png").read_bytes() == b"png"


def test_report_png_naming_a_folder_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "dir"
    assert main(["report", str(SMALL), "--png", f"{target}/"]) == 2
    _one_line(capsys, "names a folder")
    assert not target.exists()


def test_bag_output_named_like_a_data_file_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "x.mcap"
    assert main(["replay", str(SMALL), "--output", str(out), "--no-progress"]) == 2
    _one_line(capsys, "a bag is a folder", repr(str(tmp_path / "x")))
    assert list(tmp_path.iterdir()) == []


def test_demo_refuses_an_existing_bag_without_overwrite_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    existing = tmp_path / "demo_pi"
    shutil.copytree(SMALL, existing)
    before = _digest(tmp_path)
    args = ["demo", "--modes", "pi", "--duration", "0.2", "--output", str(tmp_path)]
    assert main(args) == 2
    err = _one_line(capsys, "demo_pi", "exists already")
    assert "running" not in capsys.readouterr().out, err  # refused before the run
    assert _digest(tmp_path) == before
    assert main([*args, "--overwrite"]) == 0
    assert foreign_files(existing) == []


@pytest.mark.parametrize("where", ["onto_file", "proc"])
def test_demo_output_that_cannot_be_written_is_refused_before_the_run(
    tmp_path: Path, where: str, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    out = blocker if where == "onto_file" else Path("/proc/thrust_estimator_demo")
    assert main(["demo", "--modes", "pi", "--duration", "0.2", "--output", str(out)]) == 2
    _one_line(capsys, "cannot write")
    assert "running" not in capsys.readouterr().out
    assert blocker.read_text() == "x"
