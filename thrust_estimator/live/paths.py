"""Leftovers of killed recordings (no rclpy); output-path safety is :mod:`thrust_estimator.paths`.

:func:`stale_partials` names the temporary folders
a killed recording left (``.<name>.partial-XXXX``, the siblings :class:`~thrust_estimator.bag.BagWriter`
writes into) and :func:`remove_stale_partials` removes them.
"""

from __future__ import annotations

import shutil
from pathlib import Path

__all__ = ["remove_stale_partials", "stale_partials"]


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
