"""Fuzz: random params files and random or mutated bags through every command, in-process.

Each run must end with exit 0, 1 or 2 and no exception (no traceback); a refusal (exit 2) is one
line ``thrust-estimator: error: ...`` on stderr; and nothing is half-written: the output path is
either absent or complete (a bag readable to its end, a file that is not empty), and no temporary
leftover remains beside it.  Seeded and derandomised (the ``ci`` profile of test/conftest.py),
bounded example counts; ``play`` and ``record`` are covered where no graph is needed (the
refusals before any message is published, the argument checks).
"""

from __future__ import annotations

import contextlib
import io
import shutil
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bag"))
from two_sources import write_joint_bag

from thrust_estimator.bag.reader import open_bag_reader, reading
from thrust_estimator.cli import main
from thrust_estimator.config import config_dir

SHIPPED = yaml.safe_load((config_dir() / "estimator.yaml").read_text())
FUZZ = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def base_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 0.3 s simulated open-loop bag with truth (the input every mutation starts from)."""
    out = tmp_path_factory.mktemp("base") / "base"
    assert main(["simulate", "--scenario", "waves", "--duration", "0.3", "--output", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """20 shaft/state samples: the input of the params-file runs."""
    return write_joint_bag(tmp_path_factory.mktemp("small") / "small", 20)


@contextlib.contextmanager
def _captured() -> Iterator[io.StringIO]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        yield err


def _run(args: list[str]) -> tuple[int, str]:
    with _captured() as err:
        status = main(args)
    return status, err.getvalue()


def _check(status: int, err: str, output: Path | None, kind: str = "bag") -> None:
    assert status in (0, 1, 2), (status, err)
    assert "Traceback" not in err, err
    if status == 2:
        lines = [line for line in err.splitlines() if line.strip()]
        if lines and lines[0].startswith("usage: "):  # argparse's usage error: the usage, then one line
            assert lines[-1].startswith("thrust-estimator"), err
            assert ": error: " in lines[-1], err
        else:
            assert len(lines) == 1, err
            assert lines[0].startswith("thrust-estimator: error: "), err
    if output is None:
        return
    leftovers = [p.name for p in output.parent.iterdir() if p.name.startswith(f".{output.name}.")]
    assert leftovers == [], leftovers
    if status != 0:
        assert not output.exists(), (status, err)
        return
    assert output.exists()
    if kind == "bag":
        reader = open_bag_reader(output)
        try:
            for _ in reading(output, reader.messages()):
                pass
        finally:
            reader.close()
    else:
        assert output.stat().st_size > 0


# --------------------------------------------------------------------------- params files

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**400), 10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.lists(st.floats(-1e6, 1e6), max_size=4),
    st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)
TEXT_VALUES = st.sampled_from(
    ["6e-3", "1E5", ".inf", "-.nan", "0x1f", "1_000", "'1.0'", "~", "[", "*a", "&a x"]
)


def _keys(tree: object, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    if not isinstance(tree, dict):
        return [prefix]
    out = [prefix] if prefix else []
    for k, v in tree.items():
        out += _keys(v, (*prefix, str(k)))
    return out


PATHS = _keys(SHIPPED["/**/thrust_estimator"]["ros__parameters"]) if "/**/thrust_estimator" in SHIPPED else []
NODE_KEY = next(iter(SHIPPED))
PATHS = PATHS or _keys(SHIPPED[NODE_KEY]["ros__parameters"])


@st.composite
def params_texts(draw: st.DrawFn) -> bytes:
    """A params file: the shipped one with keys replaced, removed or added, or raw text or bytes."""
    how = draw(st.sampled_from(["mutate", "mutate", "mutate", "text", "bytes", "yaml_text"]))
    if how == "bytes":
        return draw(st.binary(max_size=64))
    if how == "text":
        return draw(st.text(max_size=80)).encode("utf-8", "surrogatepass")
    doc = yaml.safe_load(yaml.safe_dump(SHIPPED))
    params = doc[NODE_KEY]["ros__parameters"]
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        node = params
        for part in path[:-1]:
            node = node.setdefault(part, {}) if isinstance(node, dict) else {}
        if not isinstance(node, dict):
            continue
        action = draw(st.sampled_from(["set", "del", "add"]))
        if action == "set":
            node[path[-1]] = draw(SCALARS)
        elif action == "del":
            node.pop(path[-1], None)
        else:
            node[draw(st.text(min_size=1, max_size=6))] = draw(SCALARS)
    text = yaml.safe_dump(doc, allow_unicode=True)
    if how == "yaml_text":
        line = draw(st.integers(0, max(text.count("\n") - 1, 0)))
        rows = text.splitlines()
        key = rows[line].split(":")[0]
        rows[line] = f"{key}: {draw(TEXT_VALUES)}"
        text = "\n".join(rows) + "\n"
    return text.encode("utf-8", "surrogatepass")


@FUZZ
@given(params_texts())
def test_replay_and_simulate_with_random_params_files(small_bag: Path, body: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        params = Path(tmp) / "p.yaml"
        params.write_bytes(body)
        out = Path(tmp) / "out"
        status, err = _run(
            ["replay", str(base_bag), "--params", str(params), "--output", str(out), "--no-progress"]
        )
        _check(status, err, out)
        sim = Path(tmp) / "sim"
        args = ["simulate", "--scenario", "waves", "--duration", "0.02", "--estimator-params", str(params)]
        status, err = _run([*args, "--output", str(sim)])
        _check(status, err, sim)


# --------------------------------------------------------------------------- mutated bags


@st.composite
def mutations(draw: st.DrawFn) -> list[tuple[str, int, int]]:
    """Edits of a bag: bytes of its data file set, the file cut, metadata lines changed or removed."""
    edits = []
    for _ in range(draw(st.integers(1, 4))):
        what = draw(st.sampled_from(["byte", "byte", "cut", "meta_line", "meta_cut"]))
        edits.append((what, draw(st.integers(0, 2**31)), draw(st.integers(0, 255))))
    return edits


def _mutate(bag: Path, edits: list[tuple[str, int, int]]) -> None:
    data_file = next(bag.glob("*.mcap"))
    data = bytearray(data_file.read_bytes())
    meta = bag / "metadata.yaml"
    rows = meta.read_text().splitlines()
    for what, where, value in edits:
        if what == "byte" and data:
            data[where % len(data)] = value
        elif what == "cut" and data:
            del data[where % len(data) :]
        elif what == "meta_line" and rows:
            i = where % len(rows)
            head = rows[i].split(":")[0]
            rows[i] = f"{head}: {value if value % 2 else -value}"
        elif what == "meta_cut" and rows:
            del rows[where % len(rows) :]
    data_file.write_bytes(bytes(data))
    meta.write_text("\n".join(rows) + "\n")


@settings(FUZZ, max_examples=25)
@given(mutations())
def test_replay_report_identify_on_mutated_bags(base_bag: Path, edits: list[tuple[str, int, int]]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        shutil.copytree(base_bag, bag)
        _mutate(bag, edits)
        out = Path(tmp) / "out"
        _check(*_run(["replay", str(bag), "--output", str(out), "--no-progress"]), out)
        params = Path(tmp) / "id.yaml"
        _check(*_run(["identify", "friction", str(bag), "--output", str(params)]), params, kind="file")


@settings(FUZZ, max_examples=3)
@given(mutations())
def test_report_on_mutated_bags(base_bag: Path, edits: list[tuple[str, int, int]]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        shutil.copytree(base_bag, bag)
        _mutate(bag, edits)
        png = Path(tmp) / "r.png"
        _check(*_run(["report", str(bag), "--png", str(png)]), png, kind="file")


@settings(FUZZ, max_examples=25)
@given(
    n=st.integers(0, 30),
    joint=st.sampled_from(["propeller_shaft", "other", ""]),
    args=st.lists(
        st.sampled_from(["--joint", "x", "--state-topic", "/nope", "--connection", "a=0"]), max_size=3
    ),
)
def test_replay_on_random_small_bags_and_arguments(n: int, joint: str, args: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        bag = write_joint_bag(Path(tmp) / "in", n, name=joint)
        out = Path(tmp) / "out"
        _check(*_run(["replay", str(bag), "--output", str(out), "--no-progress", *args]), out)


@pytest.mark.ros  # record imports rclpy (its checks run before any node is made)
@settings(FUZZ, max_examples=20)
@given(
    st.lists(
        st.sampled_from(
            [
                "--duration",
                "-1",
                "0",
                "nan",
                "--topics",
                "/a",
                "",
                "--storage",
                "mcap",
                "--wait",
                "x",
                "OUT.mcap",
            ]
        ),
        max_size=5,
    )
)
def test_record_argument_checks(extra: list[str]) -> None:
    """record with arguments it must refuse before it touches the graph (an existing OUT, x.mcap,
    a bad --duration, no topic): exit 2, one line (or argparse's usage error), nothing written."""
    with tempfile.TemporaryDirectory() as tmp:
        existing = Path(tmp) / "rec"
        existing.mkdir()
        out = str(existing) if "OUT.mcap" not in extra else str(Path(tmp) / "x.mcap")
        args = [a for a in extra if a != "OUT.mcap"]
        status, err = _run(["record", out, "--topics", "/a", *args, "--duration", "-1"])
        assert status == 2, err
        _check(status, err, None)
        assert sorted(p.name for p in Path(tmp).iterdir()) == ["rec"]
        assert list(existing.iterdir()) == []
