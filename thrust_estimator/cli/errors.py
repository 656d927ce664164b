"""Errors shared by the commands: an error of a file's contents as one line that names the file."""

from __future__ import annotations

from thrust_estimator.core.errors import InputError

__all__ = ["in_file"]


def in_file(path: str, exc: Exception) -> InputError:
    """``exc`` as one InputError line that names the file ``path`` (once)."""
    text = str(exc)
    return InputError(text if path in text else f"{path}: {text}")
