"""``--out`` and ``--overwrite``: an output folder written whole or not at all.

The command writes into a temporary folder beside ``--out`` and renames it into
place when it has written everything (:func:`railvti.atomic.replace_folder`), so an
interrupted or failed run leaves no ``summary.json`` (nor any other file) at
``--out``. ``--out`` is checked before any work: an existing file, a folder that
holds files (unless ``--overwrite``) or a path that cannot be created fail at once.
``--overwrite`` replaces only a folder that a railvti command wrote (it holds
:data:`MARKER`), never the current folder or one above it.

A temporary folder holds a lock (``flock``) while its run lives; the next run into
the same ``--out`` removes the temporary folders whose lock it can take (killed
runs), and puts back a replaced folder if a run was stopped between the two renames
of the swap (which defers SIGINT and SIGTERM).

A stopped run whose temporary folder holds a checkpoint (:mod:`railvti.checkpoint`)
is kept: ``--resume`` takes it over and finishes it into ``--out``; a new run into
that ``--out`` is refused unless ``--overwrite`` discards it.
"""

from __future__ import annotations

import argparse
import contextlib
import fcntl
import glob
import os
import shutil
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from ..atomic import replace_folder, restore_folder, temporary_sibling
from ..choices import CHECKPOINT_FILE, OUTPUT_MARKER
from ..errors import ConfigError
from ..interrupts import signals_deferred

__all__ = [
    "add_out_option",
    "check_out",
    "OutputFolder",
    "output_folder",
    "partial_runs",
    "resume_hint",
    "MARKER",
]

#: the file that marks a folder as a railvti command's output
MARKER = OUTPUT_MARKER
_LOCK = ".lock"
#: in a temporary folder: the run was started with --overwrite (its resumption replaces
#: --out as the run would have)
_REPLACES = ".replaces-out"


def add_out_option(
    p: argparse.ArgumentParser, *, required: bool = True, help: str = "output directory"
) -> None:  # noqa: A002
    """``--out DIR`` and ``--overwrite``."""
    p.add_argument("--out", required=required, metavar="DIR", help=help)
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an --out folder that an earlier railvti run wrote, as a whole",
    )


class OutputFolder:
    """Where a command writes (:attr:`path`, temporary) and where it ends up
    (:attr:`final`)."""

    def __init__(self, final: Path, path: Path):
        self.final = final
        self.path = path

    def shown(self, p: str | Path) -> Path:
        """``p`` (written under :attr:`path`) as it will be once in place."""
        p = Path(p)
        try:
            return self.final / p.relative_to(self.path)
        except ValueError:
            return p


def _final(out: str | Path) -> Path:
    # a symlinked --out (out -> /scratch/run) is replaced where it points
    return Path(out).expanduser().resolve()


def _check(final: Path, overwrite: bool) -> None:
    if final.exists() and not final.is_dir():
        raise ConfigError(f"--out: expected a folder, got the existing file {final}")
    if not (final.is_dir() and any(final.iterdir())):
        return
    if not overwrite:
        raise ConfigError(
            f"--out: {final} is not empty; give --overwrite to replace an "
            "earlier run's folder, or another folder"
        )
    cwd = Path.cwd().resolve()
    if cwd == final or final in cwd.parents:
        raise ConfigError(f"--out: {final} is the current folder or holds it; it is not replaced")
    if not (final / MARKER).exists():
        raise ConfigError(
            f"--out: {final} holds files that no railvti run wrote; it is "
            "not replaced, give another folder"
        )


def check_out(out: str | Path | None, overwrite: bool = False, *, resume: bool = False) -> None:
    """Fail now (before any import of the numerics) if ``out`` cannot take a run (or,
    with ``resume``, has no stopped run to go on from); creates nothing."""
    if out is None:
        return
    final = _final(out)
    stopped = partial_runs(final)
    if resume and not stopped:
        raise ConfigError(
            f"--resume: {final} has no stopped run to go on from (no "
            "temporary folder with a checkpoint beside it)"
        )
    if not resume and not overwrite and stopped:
        raise ConfigError(
            f"--out: a stopped run of {final} can go on: railvti run --resume "
            f"{out}; or give --overwrite to start afresh (it is discarded)"
        )
    # a resumed run replaces --out if the run it goes on was started to
    _check(final, overwrite or (resume and (stopped[0] / _REPLACES).exists()))
    parent = final.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out: cannot create {final}: {parent} is not a writable folder")


def _tmp_glob(final: Path, kind: str) -> list[Path]:
    return [
        Path(p) for p in glob.glob(glob.escape(str(final.parent / f".{final.name}.")) + f"{kind}-*")
    ]


def _live(p: Path) -> bool:
    """Whether a running process holds the lock of the temporary folder ``p`` (a shared
    lock tests it, creating nothing)."""
    try:
        fd = os.open(p / _LOCK, os.O_RDONLY)
    except OSError:
        return False  # no lock file: created and killed at once
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def partial_runs(out: str | Path) -> list[Path]:
    """The temporary folders beside ``out`` of stopped runs that hold a checkpoint,
    the latest checkpoint first."""
    final = _final(out)
    found = []
    for p in _tmp_glob(final, "tmp"):
        try:  # a folder may go (taken over, or cleaned) while we look
            found.append(((p / CHECKPOINT_FILE).stat().st_mtime, p))
        except OSError:
            continue
    return [p for _, p in sorted(found, reverse=True) if not _live(p)]


def _cleanup(final: Path, discard: bool = False) -> None:
    """Remove killed runs' temporary folders (their lock is free) but those holding a
    checkpoint (unless ``discard``), and put back a folder replaced by a run stopped
    during its swap."""
    for p in _tmp_glob(final, "tmp"):
        if _live(p) or ((p / CHECKPOINT_FILE).is_file() and not discard):
            continue
        shutil.rmtree(p, ignore_errors=True)
    for p in _tmp_glob(final, "old"):
        restore_folder(final, p)


@contextlib.contextmanager
def output_folder(
    out: str | Path, overwrite: bool = False, *, resume: bool = False
) -> Iterator[OutputFolder]:
    """Check ``out`` now and yield a temporary folder beside it (with ``resume``: the
    latest stopped run's, taken over); on success the temporary folder replaces
    ``out``. On an error or interrupt it is removed, unless it holds a checkpoint:
    then it is kept for ``--resume`` and the exception carries ``railvti_stopped = out``
    (:func:`resume_hint`). A checkpoint is removed only once the run is in place.

    Raises
    ------
    ConfigError
        As :func:`check_out`; or the temporary sibling cannot be created or taken
        over; or the finished run cannot be moved into place (the message says
        where it is).
    """
    check_out(out, overwrite, resume=resume)
    final = _final(out)
    tag = f"{socket.gethostname()}-{os.getpid()}"
    tmp = final.parent / f".{final.name}.tmp-{tag}"
    lock, overwrite = _open_tmp(final, tmp, overwrite, resume)
    try:
        try:
            yield OutputFolder(final, tmp)
        except BaseException as exc:
            _drop_unless_checkpointed(tmp, exc, out)
            raise
        _put_in_place(final, tmp, tag, overwrite, out)
    finally:
        lock.close()


def _open_tmp(final: Path, tmp: Path, overwrite: bool, resume: bool) -> tuple[IO, bool]:
    """Clean up beside ``final``, then create and lock the temporary folder ``tmp`` (with
    ``resume``: take over the latest stopped run's); returns the lock's file (held for
    the run) and whether the run replaces ``final`` (a resumed run as it was started)."""
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        _cleanup(final, discard=overwrite and not resume)
        if resume:
            lock = _take_over(final, tmp)
            return lock, overwrite or (tmp / _REPLACES).exists()
        return _new_tmp(tmp, overwrite), overwrite
    except OSError as exc:
        raise ConfigError(
            f"--out: cannot create a folder beside {final}: {exc.strerror or exc}"
        ) from exc


def _new_tmp(tmp: Path, overwrite: bool) -> IO:
    """Create the temporary folder ``tmp`` afresh, locked and marked as a railvti run's
    (and as replacing ``--out`` if ``overwrite``, for its resumption); returns the lock's
    file."""
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    lock = open(tmp / _LOCK, "w")  # noqa: SIM115 - held for the whole run
    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    (tmp / MARKER).write_text("written by railvti\n")
    if overwrite:
        (tmp / _REPLACES).touch()
    return lock


def _drop_unless_checkpointed(tmp: Path, exc: BaseException, out: str | Path) -> None:
    """After a failed or stopped run: keep ``tmp`` for ``--resume`` if it holds a
    checkpoint (``exc`` then carries ``railvti_stopped``), else remove it."""
    if (tmp / CHECKPOINT_FILE).is_file():
        # kept for --resume (resume_hint says so); any exception may carry it
        exc.railvti_stopped = out  # type: ignore[attr-defined]
    else:
        shutil.rmtree(tmp, ignore_errors=True)


def _put_in_place(final: Path, tmp: Path, tag: str, overwrite: bool, out: str | Path) -> None:
    """Swap the finished run ``tmp`` into ``final`` (signals deferred) and drop what a
    resumption needed. Refused, the files kept aside, if ``final`` can no longer take
    it; an interrupt held during a completed swap carries ``railvti_completed``."""
    try:
        _check(final, overwrite)  # another process may have written there meanwhile
    except ConfigError as exc:
        raise ConfigError(f"{exc}; this run's files are in {_keep(tmp, final, tag)}") from None
    old = final.parent / f".{final.name}.old-{tag}"
    swapped = False
    try:
        with signals_deferred():  # the swap, whole or not at all
            (tmp / _LOCK).unlink()
            try:
                replace_folder(tmp, final, old)
                swapped = True
            except OSError as exc:
                raise ConfigError(
                    f"--out: cannot move the run into {final} "
                    f"({exc.strerror or exc}); its files are in "
                    f"{_keep(tmp, final, tag)}"
                ) from exc
            # in place and complete: nothing to resume (kept until now, so that a
            # kill before the swap left a stopped run to go on from)
            ckpt = final / CHECKPOINT_FILE
            for path in (ckpt, temporary_sibling(ckpt), final / _REPLACES):
                path.unlink(missing_ok=True)
    except BaseException as exc:
        if swapped and not isinstance(exc, Exception):  # held during the swap: done
            exc.railvti_completed = out  # type: ignore[attr-defined]
        raise


def _keep(tmp: Path, final: Path, tag: str) -> Path:
    """Rename a run's temporary folder to one no later run removes; returns it."""
    kept = final.parent / f".{final.name}.kept-{tag}"
    os.rename(tmp, kept)
    return kept


def _take_over(final: Path, tmp: Path):
    """Lock the latest stopped run of ``final`` and rename its folder to ``tmp``; returns
    the lock's file (held for the run)."""
    for stopped in partial_runs(final):
        lock = None
        try:
            lock = open(stopped / _LOCK, "a")  # noqa: SIM115 - held for the whole run
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            if stopped != tmp:
                os.rename(stopped, tmp)
            return lock
        except OSError:  # another process took it (or it went) meanwhile
            if lock is not None:
                lock.close()
    raise ConfigError(f"--resume: the stopped run of {final} was taken by another process")


def resume_hint(exc: BaseException) -> str:
    """What to tell the user about the stopped run ``exc`` left beside ``--out``, or ''.

    After an interrupt (Ctrl-C, SIGTERM) the run goes on with ``--resume``; after an
    error the last checkpoint is kept (going on may meet the error again); a
    checkpoint that cannot be resumed (unreadable, of other code) is discarded by
    ``--overwrite``."""
    from ..errors import CheckpointError, CheckpointMismatch

    out = getattr(exc, "railvti_stopped", None)
    if out is None:
        return ""
    from ..checkpoint import checkpoint_step

    runs = partial_runs(out)
    at = checkpoint_step(runs[0]) if runs else None
    if at is None or (isinstance(exc, CheckpointError) and not isinstance(exc, CheckpointMismatch)):
        return (
            f"; the stopped run beside {out} cannot go on: --overwrite starts afresh "
            "and discards it"
        )
    if isinstance(exc, CheckpointMismatch):
        return (
            f"; its checkpoint (step {at[0]} of {at[1]}) is kept: railvti run --resume "
            f"{out} goes on with the configuration it was started with"
        )
    if isinstance(exc, Exception):
        return (
            f"; the last checkpoint (step {at[0]} of {at[1]}) is kept: railvti run "
            f"--resume {out} goes on from it, --overwrite discards it"
        )
    return (
        f"; the run is checkpointed at step {at[0]} of {at[1]}: go on with railvti run "
        f"--resume {out}"
    )
