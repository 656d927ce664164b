"""Bad parameter files through every command: syntax, type, unknown key, range; one line, file and key."""

from __future__ import annotations

from pathlib import Path

import pytest

from thrust_estimator.cli import main
from thrust_estimator.config import config_dir

BAG = str(config_dir().parent / "bags" / "waves_10s")

FAULTS = {
    "syntax": ("observer: {l1: 3.0, l2: [\n", "not valid YAML"),
    "type": ("observer: {l1: abc}\n", "observer.l1"),
    "unknown": ("observer: {l3: 1.0}\n", "observer.l3"),
    "range": ("input: {max_speed: -5.0}\n", "input.max_speed"),
}


def _file(tmp_path: Path, node: str, body: str) -> str:
    path = tmp_path / f"{node}.yaml"
    indented = "".join(f"    {line}\n" for line in body.splitlines())
    path.write_text(f"{node}:\n  ros__parameters:\n{indented}")
    return str(path)


@pytest.mark.parametrize("fault", sorted(FAULTS))
@pytest.mark.parametrize("command", ["replay", "simulate", "identify"])
def test_a_bad_estimator_params_file_is_one_line_naming_file_and_key(
    tmp_path: Path, fault: str, command: str, capsys: pytest.CaptureFixture[str]
) -> None:
    body, needle = FAULTS[fault]
    params = _file(tmp_path, "thrust_estimator", body)
    out = tmp_path / "out"
    argv = {
        "replay": ["replay", BAG, "--params", params, "--output", str(out), "--no-progress"],
        "simulate": [
            "simulate",
            "--scenario",
            "waves",
            "--duration",
            "0.1",
            "--estimator-params",
            params,
            "--output",
            str(out),
        ],
        "identify": ["identify", "friction", BAG, "--base", params, "--output", str(out)],
    }[command]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:"), err
    assert "\n" not in err
    assert "estimator.yaml" in err or "thrust_estimator.yaml" in err
    assert needle in err
    assert not out.exists()


@pytest.mark.parametrize("fault", ["syntax", "type", "unknown"])
def test_a_bad_plant_params_file_is_one_line(
    tmp_path: Path, fault: str, capsys: pytest.CaptureFixture[str]
) -> None:
    body = {
        "syntax": "shaft: {inertia: [\n",
        "type": "shaft: {inertia: heavy}\n",
        "unknown": "shaft: {inertai: 1.0}\n",
    }[fault]
    params = _file(tmp_path, "plant_simulator", body)
    assert main(["simulate", "--scenario", "waves", "--duration", "0.1", "--no-bag", "--params", params]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("thrust-estimator: error:")
    assert "\n" not in err
    assert "plant_simulator.yaml" in err
