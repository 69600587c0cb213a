"""Files and folders written whole or not at all: the one way railvti replaces what it wrote.

:func:`atomic_file` writes a file through a temporary sibling (``.<name>.tmp``),
flushed to disk and renamed over the target, so that a reader (a resumed run,
ParaView, a second sweep) and a run killed at any moment find either the old file
or the new one, never half of one. :func:`replace_folder` puts a complete folder
in place of another with two renames; :func:`restore_folder` finishes or undoes
one cut between them. Users: the checkpoints (:mod:`railvti.checkpoint`), the
VTK series' collection file (:mod:`railvti.mesh.vtkio`), a sweep's case folders
and tables (:mod:`railvti.sweep.store`) and the command line's ``--out`` swap
(:mod:`railvti.cli._outdir`).

This module imports nothing of the project (the standard library only) so that
every layer may import it: it is the one application-level module that
``railvti.mesh`` may import besides ``railvti.fem`` (docs/architecture.md).
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["atomic_file", "replace_folder", "restore_folder", "sync_folder", "temporary_sibling"]


def sync_folder(folder: str | Path) -> None:
    """Flush ``folder``'s entries (a rename in it) to disk."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def temporary_sibling(path: str | Path) -> Path:
    """Where :func:`atomic_file` writes ``path`` before it is renamed into place
    (``<folder>/.<name>.tmp``): what a kill mid-write can leave behind."""
    path = Path(path)
    return path.with_name(f".{path.name}.tmp")


@contextlib.contextmanager
def atomic_file(path: str | Path, mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """Open ``path`` for writing through a temporary sibling that replaces it on
    success.

    The file object written to is ``<folder>/.<name>.tmp``; when the block ends
    without an exception it is flushed to disk (``fsync``) and renamed over
    ``path`` (``os.replace``), and the rename flushed too. On an exception the
    temporary file is removed and ``path`` is left as it was.

    Parameters
    ----------
    path : path
        The file to write (its folder must exist).
    mode : str
        ``"w"`` (text) or ``"wb"`` (binary).
    **open_kwargs
        Passed to :func:`open` (``newline``, ``encoding``).

    Yields
    ------
    file object
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_file: mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    tmp = temporary_sibling(path)
    try:
        with open(tmp, mode, **open_kwargs) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        sync_folder(path.parent)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def replace_folder(new: str | Path, final: str | Path, aside: str | Path) -> None:
    """Put the complete folder ``new`` at ``final``.

    An existing ``final`` is renamed to ``aside`` first and removed once ``new`` is
    in place; if ``new`` cannot be renamed, ``final`` is put back and the
    ``OSError`` raised. A process killed between the two renames leaves ``final``
    missing and its old content complete at ``aside``: :func:`restore_folder`.

    Parameters
    ----------
    new, final, aside : path
        Siblings on one file system; ``aside`` must not exist.
    """
    new, final, aside = Path(new), Path(final), Path(aside)
    if final.exists():
        os.rename(final, aside)
    try:
        os.rename(new, final)
    except OSError:
        if aside.exists() and not final.exists():
            os.rename(aside, final)
        raise
    shutil.rmtree(aside, ignore_errors=True)


def restore_folder(final: str | Path, aside: str | Path) -> None:
    """Finish a :func:`replace_folder` cut short: ``aside`` is removed if a folder is
    at ``final``, else put back there (the old content, complete)."""
    final, aside = Path(final), Path(aside)
    if final.exists():
        shutil.rmtree(aside, ignore_errors=True)
    else:
        os.rename(aside, final)
