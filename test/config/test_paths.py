"""config.paths.check_output_paths: no path form lets an output replace, or sit in, an input."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from thrust_estimator.config.paths import check_output_paths, output_error
from thrust_estimator.core.errors import InputError


@pytest.fixture
def bag(tmp_path: Path) -> Path:
    """A rosbag2-shaped folder ``run`` (metadata.yaml + run.mcap); the content is not read."""
    b = tmp_path / "run"
    b.mkdir()
    (b / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (b / "run.mcap").write_bytes(b"\x89MCAP0\r\n")
    return b


def refused(inputs: list[Path], output: Path, overwrite: bool = True, match: str = "input") -> str:
    with pytest.raises(InputError, match=match) as info:
        check_output_paths(inputs, output, overwrite)
    text = str(info.value)
    assert "\n" not in text
    return text


def test_output_is_the_input_folder(bag: Path) -> None:
    refused([bag], bag)


def test_input_as_data_file_output_as_its_folder(bag: Path) -> None:
    # the 0.1.0 data loss: replay BAG/run.mcap -o BAG --overwrite replaced BAG
    refused([bag / "run.mcap"], bag)


def test_input_as_folder_output_as_its_data_file(bag: Path) -> None:
    # the other direction: the output turned the input's data file into a folder
    refused([bag], bag / "run.mcap")


def test_output_inside_the_input(bag: Path) -> None:
    refused([bag], bag / "estimates")
    refused([bag / "run.mcap"], bag / "estimates")


def test_input_inside_the_output(bag: Path) -> None:
    refused([bag], bag.parent)
    refused([bag / "run.mcap"], bag.parent)


def test_output_through_a_symlink_to_the_input(bag: Path) -> None:
    link = bag.parent / "link"
    link.symlink_to(bag, target_is_directory=True)
    refused([bag], link)
    refused([link], bag)
    refused([link / "run.mcap"], bag)


def test_output_spelt_with_dot_dot(bag: Path) -> None:
    refused([bag], bag / ".." / bag.name)


def test_relative_and_absolute_spellings(bag: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(bag.parent)
    refused([Path("run")], bag)
    refused([bag / "run.mcap"], Path("run"))


def test_output_a_hard_link_of_the_input_file(bag: Path) -> None:
    other = bag.parent / "copy.mcap"
    os.link(bag / "run.mcap", other)  # same inode, another name: only an identity test sees it
    refused([bag / "run.mcap"], other)


def test_bare_bag_file_input(tmp_path: Path) -> None:
    f = tmp_path / "solo.mcap"
    f.write_bytes(b"x")
    refused([f], f)
    refused([f], tmp_path)
    check_output_paths([f], tmp_path / "out", False)


def test_a_sibling_output_is_fine(bag: Path) -> None:
    check_output_paths([bag], bag.parent / "estimates", False)
    check_output_paths([bag / "run.mcap"], bag.parent / "estimates", False)


def test_params_file_input_and_none_skipped(bag: Path) -> None:
    params = bag.parent / "p.yaml"
    params.write_text("a: 1\n")
    refused([None, params], params)
    check_output_paths([None, params], bag.parent / "q.yaml", False)


def test_existing_output_needs_overwrite(bag: Path) -> None:
    out = bag.parent / "old"
    out.mkdir()
    with pytest.raises(InputError, match="exists already"):
        check_output_paths([bag], out, False)
    check_output_paths([bag], out, True)


def test_output_under_a_regular_file(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("")
    for make_parents in (False, True):
        with pytest.raises(InputError, match="is not a folder") as info:
            check_output_paths([], f / "out", False, make_parents=make_parents)
        assert str(f) in str(info.value)


def test_missing_parent(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        check_output_paths([], tmp_path / "a" / "b", False)
    check_output_paths([], tmp_path / "a" / "b", False, make_parents=True)


def test_output_error_is_one_line(tmp_path: Path) -> None:
    err = output_error(tmp_path / "x", OSError(30, "Read-only file system\nsecond line"))
    assert str(err) == f"--output {str(tmp_path / 'x')!r}: cannot write: Read-only file system"
