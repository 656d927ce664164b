"""record: an existing OUT is refused without suggesting an option record does not have; a second
record into the same OUT is refused at its start (the first keeps its recording)."""

from __future__ import annotations

import threading
from pathlib import Path

import pytest
from live_helpers import spun

from thrust_estimator.config.paths import OutputPathError, output_lock
from thrust_estimator.core.errors import InputError
from thrust_estimator.live.record import record

pytestmark = [pytest.mark.ros]


def test_existing_output_names_no_overwrite_option(tmp_path: Path) -> None:
    (tmp_path / "rec").mkdir()
    with pytest.raises(InputError, match="exists already") as info:
        record(tmp_path / "rec", ["/x"], wait_s=0.1)
    assert "--overwrite" not in str(info.value)
    assert "give a new path" in str(info.value)


def test_a_second_writer_of_one_output_is_refused_while_the_first_holds_it(tmp_path: Path) -> None:
    out = tmp_path / "rec"
    with output_lock(out, option="OUT") as lock:
        assert lock.exists()
        with pytest.raises(OutputPathError, match=r"being written by pid \d+"):
            record(out, ["/x"], wait_s=0.1)
        with pytest.raises(OutputPathError, match="being written"), output_lock(out):
            pass
    assert not lock.exists()
    assert not out.exists()
    with output_lock(out):  # released: the next writer may take it
        pass


def test_two_records_into_one_output_the_second_refused_at_once(tmp_path: Path) -> None:
    out = tmp_path / "rec"
    with spun("idle") as (ctx, _nodes, _ex):
        first_ready = threading.Event()
        stop = threading.Event()
        box: dict[str, object] = {}

        def first() -> None:
            try:
                box["result"] = record(
                    out,
                    ["/rosout"],
                    wait_s=5.0,
                    context=ctx,
                    stop=stop,
                    on_ready=lambda _t: first_ready.set(),
                )
            except BaseException as exc:  # reported below
                box["error"] = exc
                first_ready.set()

        thread = threading.Thread(target=first)
        thread.start()
        try:
            assert first_ready.wait(30), "the first record did not start"
            assert "error" not in box, box
            with pytest.raises(OutputPathError, match="being written"):
                record(out, ["/rosout"], wait_s=0.1, context=ctx)
        finally:
            stop.set()
            thread.join(30)
    assert "error" not in box, box
    assert (out / "metadata.yaml").is_file()  # the first kept its bag
