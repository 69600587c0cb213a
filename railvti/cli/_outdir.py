"""``--out`` and ``--overwrite``: an output folder written whole or not at all.

The command writes into a temporary folder beside ``--out`` and renames it into
place when it has written everything, so an interrupted or failed run leaves no
``summary.json`` (nor any other file) at ``--out``. ``--out`` is checked before
any work: an existing file, a folder that holds files (unless ``--overwrite``,
which replaces it as a whole) or a path that cannot be created fail at once.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from ..errors import ConfigError

__all__ = ["add_out_option", "check_out", "OutputFolder", "output_folder"]


def add_out_option(p: argparse.ArgumentParser, *, required: bool = True,
                   help: str = "output directory") -> None:  # noqa: A002  # fmt: skip
    """``--out DIR`` and ``--overwrite``."""
    p.add_argument("--out", required=required, metavar="DIR", help=help)
    p.add_argument("--overwrite", action="store_true",
                   help="replace an --out folder that holds an earlier run, as a whole")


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


def check_out(out: str | Path | None, overwrite: bool = False) -> None:
    """Fail now (before any import of the numerics) if ``out`` cannot take a run."""
    if out is None:
        return
    final = Path(out).absolute()
    _check(final, overwrite)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create a folder beside {final}: "
                          f"{exc.strerror or exc}") from exc  # fmt: skip
    if not os.access(final.parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out: cannot create a folder beside {final}: "
                          f"{final.parent} is not writable")  # fmt: skip


def _check(final: Path, overwrite: bool) -> None:
    if final.exists() and not final.is_dir():
        raise ConfigError(f"--out: expected a folder, got the existing file {final}")
    if final.is_dir() and any(final.iterdir()) and not overwrite:
        raise ConfigError(f"--out: {final} holds an earlier run; give --overwrite to "
                          "replace it, or another folder")  # fmt: skip


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def _remove_stale(final: Path) -> None:
    """Remove the temporary folders of runs into ``final`` that were killed (SIGKILL,
    power loss): their process is gone."""
    for p in final.parent.glob(f".{final.name}.tmp-*"):
        pid = p.name.rsplit("-", 1)[-1]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(p, ignore_errors=True)


@contextlib.contextmanager
def output_folder(out: str | Path, overwrite: bool = False) -> Iterator[OutputFolder]:
    """Check ``out`` now and yield a temporary folder beside it; on success the
    temporary folder replaces ``out``; on any error or interrupt it is removed.

    Raises
    ------
    ConfigError
        ``out`` is a file, holds files (without ``overwrite``), or its temporary
        sibling cannot be created (a read-only or missing parent that cannot be made).
    """
    final = Path(out).absolute()
    _check(final, overwrite)
    tmp = final.parent / f".{final.name}.tmp-{os.getpid()}"
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        _remove_stale(final)
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
    except OSError as exc:
        raise ConfigError(f"--out: cannot create a folder beside {final}: "
                          f"{exc.strerror or exc}") from exc  # fmt: skip
    try:
        yield OutputFolder(final, tmp)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    try:
        _check(final, overwrite)  # another process may have written there meanwhile
    except ConfigError as exc:
        raise ConfigError(f"{exc}; this run's files are in {tmp}") from None
    if final.exists():
        old = final.parent / f".{final.name}.old-{os.getpid()}"
        os.rename(final, old)
        os.rename(tmp, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, final)
