"""Output-path safety for every command that writes (replay, simulate, identify, record, report).

:func:`check_output_paths` refuses, before any work is done, an output that would replace or be
written into one of the command's inputs, or hold one, comparing resolved identities (symlinks and
``..`` resolved, then device and inode of every existing ancestor), never spellings: the output is
the input, a file inside it, a folder around it, or a symlink or hard link to either.  An input
given as the data file of a rosbag2 folder (``run/run.mcap``) stands for its folder (``run``).  It
also refuses an existing output without ``overwrite`` and an output whose nearest existing
ancestor is not a writable folder.  :func:`output_error` is the one wording of a write that fails
anyway (an ``OSError`` at write time: a read-only file system, /proc, a full disk).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from thrust_estimator.core.errors import InputError

__all__ = ["OutputPathError", "bag_root", "check_output_paths", "output_error"]

PathArg = str | os.PathLike[str]


class OutputPathError(InputError):
    """An output path that is refused (the message names the option, the path and the reason)."""


def bag_root(path: PathArg) -> Path:
    """The resolved path that stands for the input ``path``: a bag's data file stands for its folder."""
    p = Path(path).resolve()
    if p.is_file() and (p.parent / "metadata.yaml").is_file():
        return p.parent
    return p


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


def _chain(path: Path) -> list[tuple[Path, tuple[int, int]]]:
    """``path`` and its existing ancestors with their (device, inode), innermost first."""
    out = []
    for p in (path, *path.parents):
        ident = _identity(p)
        if ident is not None:
            out.append((p, ident))
    return out


def _collision(root: Path, out: Path) -> str | None:
    """Why ``out`` may not be written with input ``root`` (both resolved), or None."""
    if out == root:
        return "is the input"
    if out.is_relative_to(root):
        return "is inside the input"
    if root.is_relative_to(out):
        return "holds the input"
    root_id = _identity(root)
    if root_id is not None and any(ident == root_id for _p, ident in _chain(out)):
        return "is (inside) the input, by another name"
    out_id = _identity(out)
    if out_id is not None and any(ident == out_id for _p, ident in _chain(root)[1:]):
        return "holds the input, by another name"
    return None


def check_output_paths(
    inputs: Iterable[PathArg | None],
    output: PathArg,
    overwrite: bool,
    *,
    option: str = "--output",
    make_parents: bool = False,
) -> None:
    """Refuse ``output`` before any work when writing it could lose data or cannot succeed.

    ``inputs``: every path the command reads (bags as folder or data file, params files; None
    entries are skipped).  ``make_parents``: the command creates missing parent folders (else
    the parent must exist).  Raises :class:`OutputPathError` (one line, naming ``option`` and
    ``output``).
    """
    given = Path(output)
    out = given.resolve()
    for item in inputs:
        if item is None:
            continue
        why = _collision(bag_root(item), out) or _collision(Path(item).resolve(), out)
        if why is not None:
            raise OutputPathError(
                f"{option} {str(given)!r} {why} {str(item)!r}; refusing to write over or into an input"
            )
    if (given.exists() or given.is_symlink()) and not overwrite:
        raise OutputPathError(f"{option} {str(given)!r}: exists already (use --overwrite)")
    parent = out.parent
    if not make_parents and not parent.exists():
        raise OutputPathError(f"{option} {str(given)!r}: folder {str(parent)!r} does not exist")
    existing = next(p for p in (parent, *parent.parents) if p.exists())
    if not existing.is_dir():
        raise OutputPathError(f"{option} {str(given)!r}: cannot write: {str(existing)!r} is not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise OutputPathError(
            f"{option} {str(given)!r}: cannot write: folder {str(existing)!r} is not writable"
        )


def output_error(output: PathArg, err: OSError, option: str = "--output") -> OutputPathError:
    """The one-line error of a write to ``output`` that failed with ``err``."""
    text = (err.strerror or str(err) or type(err).__name__).strip().splitlines()
    reason = text[0] if text else type(err).__name__
    return OutputPathError(f"{option} {str(output)!r}: cannot write: {reason}")
