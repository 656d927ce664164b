"""Errors shared by the commands: an error of a file's contents as one line that names the file."""

from __future__ import annotations

from thrust_estimator.core.errors import InputError
from thrust_estimator.core.errors import in_file as _in_file

__all__ = ["in_file"]


def in_file(path: str, exc: Exception) -> InputError:
    """``exc`` as one InputError line that names the file ``path`` (once)."""
    return InputError(_in_file(path, str(exc)))
