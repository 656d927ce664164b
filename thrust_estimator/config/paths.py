"""Output-path safety for every command that writes (replay, simulate, identify, record, report).

:func:`check_output_paths` refuses, before any work is done, an output that would replace or be
written into one of the command's inputs, or hold one, comparing resolved identities (symlinks and
``..`` resolved, then device and inode of every existing ancestor), never spellings: the output is
the input, a file inside it, a folder around it, or a symlink or hard link to either.  An input
given as the data file of a rosbag2 folder (``run/run.mcap``) stands for its folder (``run``).  It
also refuses an existing output without ``overwrite`` and an output whose nearest existing
ancestor is not a writable folder (tried by creating and removing a hidden folder there, so a
read-only file system or /proc is refused even for root).

What an ``overwrite`` may replace depends on ``kind``: a ``"bag"`` output only a rosbag2 folder that
holds nothing but its own files (``metadata.yaml`` and the data files it lists) or an empty folder,
never a folder with other files in it (notes, videos, another bag); a ``"file"`` output only a
regular file, never a folder.  A bag output named like a data file (``x.mcap``, ``x.db3``) is
refused: a bag is a folder.  :func:`output_lock` holds an output for one writer at a time (a
command that writes for long, like ``record``).  :func:`output_error` is the one wording of a
write that fails anyway (an ``OSError`` at write time: a full disk).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Literal

from thrust_estimator.core.errors import InputError

__all__ = [
    "OutputKind",
    "OutputPathError",
    "bag_root",
    "check_output_paths",
    "foreign_files",
    "output_error",
    "output_lock",
]

PathArg = str | os.PathLike[str]
OutputKind = Literal["bag", "file", "any"]
_DATA_SUFFIXES = (".mcap", ".db3")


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


def foreign_files(folder: Path) -> list[str]:
    """The entries of ``folder`` that are not part of the rosbag2 bag it holds (sorted; folders end in '/').

    A bag's own files are ``metadata.yaml`` and the ``relative_file_paths`` it lists; every entry
    of a folder without a readable ``metadata.yaml`` is foreign.
    """
    import yaml  # local: only when an output exists

    own = {"metadata.yaml"}
    try:
        meta = yaml.safe_load((folder / "metadata.yaml").read_text(encoding="utf-8"))
        files = meta["rosbag2_bagfile_information"]["relative_file_paths"]
        own |= {str(f) for f in files}
    except Exception:  # no metadata, not YAML, another layout: nothing in the folder is the bag's
        own = set()
    names = (p.name + ("/" if p.is_dir() and not p.is_symlink() else "") for p in folder.iterdir())
    return sorted(n for n in names if n.rstrip("/") not in own)


def _replaceable(given: Path, kind: OutputKind) -> str | None:
    """Why the existing ``given`` may not be replaced by an output of ``kind``, or None."""
    is_dir = given.is_dir() and not given.is_symlink()
    if kind == "file" and is_dir:
        return "is a folder; give a file name"
    if kind != "bag":
        return None
    if not is_dir:
        return "exists and is not a bag folder; refusing to replace it"
    if not any(given.iterdir()):
        return None
    if not (given / "metadata.yaml").is_file():
        return "exists and is not a rosbag2 bag; refusing to replace it"
    others = foreign_files(given)
    if others:
        shown = ", ".join(others[:4]) + (", ..." if len(others) > 4 else "")
        return f"holds files that are not part of its bag ({shown}); refusing to replace it"
    return None


def _writable(folder: Path) -> bool:
    """Can a folder be created in ``folder``? (tried: a hidden folder made and removed at once)"""
    if not os.access(folder, os.W_OK | os.X_OK):
        return False
    try:
        probe = tempfile.mkdtemp(prefix=".thrust_estimator-probe-", dir=folder)
    except OSError:
        return False
    os.rmdir(probe)
    return True


def check_output_paths(
    inputs: Iterable[PathArg | None],
    output: PathArg,
    overwrite: bool,
    *,
    option: str = "--output",
    make_parents: bool = False,
    kind: OutputKind = "any",
    overwrite_option: str | None = "--overwrite",
) -> None:
    """Refuse ``output`` before any work when writing it could lose data or cannot succeed.

    ``inputs``: every path the command reads (bags as folder or data file, params files; None
    entries are skipped).  ``make_parents``: the command creates missing parent folders (else
    the parent must exist).  ``kind``: what the command writes at ``output`` (``"bag"``: a
    rosbag2 folder, ``"file"``: one file; see the module docstring for what ``overwrite`` may
    replace; ``overwrite_option``: the option that allows it, None for a command that never
    replaces).  Raises :class:`OutputPathError` (one line, naming ``option`` and ``output``).
    """
    given = Path(output)
    text = os.fspath(output)
    if kind == "file" and text.endswith(("/", os.sep)):
        raise OutputPathError(f"{option} {text!r}: names a folder; give a file name")
    out = given.resolve()
    for item in inputs:
        if item is None:
            continue
        why = _collision(bag_root(item), out) or _collision(Path(item).resolve(), out)
        if why is not None:
            raise OutputPathError(
                f"{option} {str(given)!r} {why} {str(item)!r}; refusing to write over or into an input"
            )
    if kind == "bag" and given.suffix in _DATA_SUFFIXES:
        raise OutputPathError(
            f"{option} {text!r}: a bag is a folder; give its name without {given.suffix!r}"
            f" (e.g. {str(given.with_suffix(''))!r})"
        )
    if given.exists() or given.is_symlink():
        if not overwrite:
            hint = f"use {overwrite_option}" if overwrite_option else "give a new path"
            raise OutputPathError(f"{option} {str(given)!r}: exists already ({hint})")
        why = _replaceable(given, kind)
        if why is not None:
            raise OutputPathError(f"{option} {str(given)!r}: {why}")
    parent = out.parent
    if not make_parents and not parent.exists():
        raise OutputPathError(f"{option} {str(given)!r}: folder {str(parent)!r} does not exist")
    existing = next(p for p in (parent, *parent.parents) if p.exists())
    if not existing.is_dir():
        raise OutputPathError(f"{option} {str(given)!r}: cannot write: {str(existing)!r} is not a folder")
    if not _writable(existing):
        raise OutputPathError(
            f"{option} {str(given)!r}: cannot write: folder {str(existing)!r} is not writable"
        )


@contextlib.contextmanager
def output_lock(output: PathArg, option: str = "--output") -> Iterator[Path]:
    """Hold ``output`` for this process: an exclusive lock on ``.<name>.lock`` beside it.

    A second writer of the same output (another process, or this one) is refused at once
    (:class:`OutputPathError`), instead of one of them losing its work at the end.  The lock is the
    kernel's (``flock``): a killed holder releases it; the file is removed on release.  The parent
    folder is created when missing.  Yields the lock file's path.
    """
    import fcntl

    given = Path(output)
    parent = given.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        lock = parent / f".{given.name}.lock"
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as err:
        raise output_error(output, err, option) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "another process"
            raise OutputPathError(
                f"{option} {str(given)!r}: being written by {holder} (lock {str(lock)!r}); give another path"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}".encode(), 0)
        try:
            yield lock
        finally:
            with contextlib.suppress(OSError):
                lock.unlink()
    finally:
        os.close(fd)


def output_error(output: PathArg, err: OSError, option: str = "--output") -> OutputPathError:
    """The one-line error of a write to ``output`` that failed with ``err``."""
    text = (err.strerror or str(err) or type(err).__name__).strip().splitlines()
    reason = text[0] if text else type(err).__name__
    return OutputPathError(f"{option} {str(output)!r}: cannot write: {reason}")
