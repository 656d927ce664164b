"""Output paths of record, report and play (no rclpy): refuse an output that exists or is the input.

:func:`check_new_output` compares resolved paths, so a symlink to the input, the input folder
itself and a path inside it are all refused; :func:`stale_partials` names the temporary folders
a killed recording left (``.<name>.partial-XXXX``, the siblings :class:`~thrust_estimator.bag.BagWriter`
writes into) and :func:`remove_stale_partials` removes them.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterable
from pathlib import Path

from thrust_estimator.core.errors import InputError

__all__ = ["check_new_output", "remove_stale_partials", "stale_partials"]


def check_new_output(option: str, output: Path, inputs: Iterable[Path] = ()) -> None:
    """Refuse ``output`` (named ``option`` in the message) when it exists or collides with an input.

    Collides: resolves to an input, lies inside an input folder, or holds an input.
    """
    if output.exists() or output.is_symlink():
        raise InputError(f"{option} {str(output)!r}: exists already; choose a new path")
    out = output.resolve()
    for path in inputs:
        src = path.resolve()
        if out == src or src in out.parents or out in src.parents:
            raise InputError(f"{option} {str(output)!r}: collides with the input {str(path)!r}")
    parent = output.absolute().parent
    if parent.exists() and not parent.is_dir():
        raise InputError(f"{option} {str(output)!r}: {str(parent)!r} is not a folder")


def stale_partials(output: Path) -> list[Path]:
    """The temporary folders of unfinished bags at ``output`` (left by a killed run), sorted."""
    parent = output.absolute().parent
    if not parent.is_dir():
        return []
    return sorted(p for p in parent.glob(f".{output.name}.partial-*") if p.is_dir())


def remove_stale_partials(output: Path) -> list[Path]:
    """Remove :func:`stale_partials` of ``output``; returns what was removed."""
    found = stale_partials(output)
    for p in found:
        shutil.rmtree(p, ignore_errors=True)
    return found
