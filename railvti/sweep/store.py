"""A sweep's folder on disk: one complete folder per case, found again by its digest.

Layout::

    DIR/.railvti-output          the marker of a railvti command's folder
    DIR/.lock                    held (flock) by the sweep writing into DIR
    DIR/cases/<case>/            summary.json, history.csv, spectra.csv, case.json
    DIR/cases.csv                one row per case: parameters, status, figures, timings
    DIR/sweep.json               the study, the code version, counts, failures

A case is written into ``cases/.<case>.tmp``, ``case.json`` last, and then put in
place (:func:`railvti.atomic.replace_folder`), so a case folder exists only when
complete; :meth:`CaseStore.completed` gives the row of a folder written for the
same digest, so a killed sweep started again runs only what is missing. A sweep
folder is resumed by the next sweep into it; ``overwrite`` empties it first. A
folder that holds files no railvti command wrote is never written into, and
another command's folder only with ``overwrite``.
"""

from __future__ import annotations

import contextlib
import csv
import enum
import fcntl
import json
import logging
import shutil
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from ..atomic import atomic_file, replace_folder, restore_folder
from ..choices import OUTPUT_MARKER
from ..errors import ConfigError, RailvtiError
from ..output.tables import null_nan, write_json
from ..provenance import code_version
from .execute import Outcome
from .study import Case

__all__ = ["CASE_FILE", "CaseStatus", "CaseStore", "write_csv"]

log = logging.getLogger(__name__)

#: a case's identity and row, written last into its folder
CASE_FILE = "case.json"
_CASES = "cases"
_LOCK = ".lock"
_FIXED_COLUMNS = ("case", "status", "pair", "vehicle", "track", "profile", "speed_kmh")


class CaseStatus(enum.Enum):
    """A case's ``status`` in ``cases.csv``."""

    OK = "ok"
    FAILED = "failed"


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        elif isinstance(v, list | tuple):
            out.update(_flatten(dict(enumerate(v)), key + "."))
        else:
            out[key] = v
    return out


def _row(case: Case, status: CaseStatus, **figures) -> dict:
    """A case's row of ``cases.csv``, JSON-ready (NaN is None: the same on resume)."""
    c = case.config
    return null_nan(
        {
            "case": case.name,
            "status": status.value,
            "pair": case.pair,
            "vehicle": c.vehicle_kind.value,
            "track": c.track_kind.value,
            "profile": c.irregularity,
            "speed_kmh": c.speed_kmh,
            **{f"vary.{k}": v for k, v in case.varied},
            "digest": case.digest,
            **figures,
        }
    )


def write_csv(path: Path, rows: Sequence[dict], first: Sequence[str] = _FIXED_COLUMNS) -> Path:
    """Write ``rows`` (the union of their keys, ``first`` first) atomically."""
    columns: dict[str, None] = dict.fromkeys(first)
    for r in rows:
        columns.update(dict.fromkeys(r))
    with atomic_file(path, newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns), restval="")
        w.writeheader()
        w.writerows(rows)
    return path


def _is_sweep(folder: Path) -> bool:
    return (folder / OUTPUT_MARKER).is_file() and (folder / _CASES).is_dir()


def check_folder(out: Path, overwrite: bool) -> None:
    """Fail if ``out`` cannot take a sweep: a file, a folder of files no railvti
    command wrote, another command's folder (unless ``overwrite``), or, to be
    emptied, the current folder or one above it."""
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out}: expected a folder for the sweep, got a file")
    if not (out.is_dir() and any(out.iterdir())):
        return
    if not (out / OUTPUT_MARKER).is_file():
        raise ConfigError(
            f"{out} holds files that no railvti command wrote; it is not used "
            "for a sweep, give another folder"
        )
    if not (overwrite or _is_sweep(out)):
        raise ConfigError(
            f"{out} holds another railvti command's output; give --overwrite "
            "(overwrite=True) to replace it, or another folder"
        )
    cwd = Path.cwd().resolve()
    if overwrite and (cwd == out.resolve() or out.resolve() in cwd.parents):
        raise ConfigError(f"{out} is the current folder or holds it; it is not replaced")


class CaseStore:
    """The case folders and tables of the sweep folder :attr:`out`."""

    def __init__(self, out: str | Path):
        self.out = Path(out)
        self.cases_dir = self.out / _CASES

    @contextlib.contextmanager
    def opened(self, overwrite: bool = False) -> Iterator[CaseStore]:
        """Check the folder (:func:`check_folder`), create it and hold its lock: two
        sweeps into one folder would remove each other's half-written cases. With
        ``overwrite`` it is emptied first; otherwise what a killed sweep left
        half-written is cleaned up and the complete cases are kept."""
        check_folder(self.out, overwrite)
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            lock = open(self.out / _LOCK, "w")  # noqa: SIM115 - held for the whole sweep
        except OSError as exc:
            raise ConfigError(f"{self.out}: cannot create the sweep's folder: {exc}") from exc
        with lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(
                    f"{self.out}: another sweep is writing into this folder"
                ) from None
            if overwrite:
                for p in self.out.iterdir():
                    if p.name != _LOCK:
                        shutil.rmtree(p) if p.is_dir() else p.unlink()
            (self.out / OUTPUT_MARKER).write_text("written by railvti envelope\n")
            self.cases_dir.mkdir(exist_ok=True)
            self._cleanup()
            yield self

    def _tmp(self, case: Case) -> Path:
        return self.cases_dir / f".{case.name}.tmp"

    def _aside(self, name: str) -> Path:
        return self.cases_dir / f".{name}.old"

    def _cleanup(self) -> None:
        """Remove what an interrupted sweep left half-written; put back a case folder
        it was replacing."""
        for p in self.cases_dir.glob(".*.tmp"):
            shutil.rmtree(p, ignore_errors=True)
        for p in self.cases_dir.glob(".*.old"):
            restore_folder(self.cases_dir / p.name[1:-4], p)

    def completed(self, case: Case) -> dict | None:
        """The row of ``case``'s folder if it was written for the same digest, or None."""
        try:
            meta = json.loads((self.cases_dir / case.name / CASE_FILE).read_text())
        except (OSError, ValueError):
            return None
        return meta.get("row") if meta.get("digest") == case.digest else None

    def _write(self, case: Case, outcome: Outcome, plots: bool) -> dict:
        """Write one case's outputs atomically; returns its row of ``cases.csv``."""
        from ..paper_case import case_figures
        from ..results import Quantity

        r = outcome.result
        final, tmp = self.cases_dir / case.name, self._tmp(case)
        shutil.rmtree(tmp, ignore_errors=True)
        r.to_dir(tmp, plots=plots)
        row = _row(
            case,
            CaseStatus.OK,
            task_s=outcome.task_s,
            worker=outcome.worker,
            **_flatten(r.summary()),
        )
        lead = r.channels[r.indices(Quantity.CONTACT_FORCE)[0]].column()
        write_json(
            tmp / CASE_FILE,
            {
                "digest": case.digest,
                "code_version": code_version(),
                "pair": case.pair,
                "varied": dict(case.varied),
                "leading_contact_column": lead,
                "row": row,
                "figures": case_figures(r),
            },
        )
        if final.exists():
            log.warning(
                "case %s: replacing outputs of another configuration or code version", case.name
            )
        replace_folder(tmp, final, self._aside(case.name))
        return row

    def record(self, case: Case, outcome: Outcome, plots: bool) -> tuple[dict, str]:
        """Write a case that ran, or record why it did not; returns its row and, for
        a failed case, the traceback's last lines ('' otherwise)."""
        error, trace = outcome.error, outcome.trace
        if error is None and outcome.code != code_version():
            error = (
                f"VersionError: the worker {outcome.worker} runs railvti {outcome.code}, this "
                f"client {code_version()}; install the same code on every worker"
            )
        if error is None:
            try:
                return self._write(case, outcome, plots), ""
            except (OSError, RailvtiError) as exc:  # a full disk costs the case, not the sweep
                error = f"{type(exc).__name__}: {exc}"
                shutil.rmtree(self._tmp(case), ignore_errors=True)
        log.warning("case %s failed: %s", case.name, error)
        return _row(case, CaseStatus.FAILED, worker=outcome.worker, error=error), trace

    def leading_spectrum(self, case: Case) -> tuple[np.ndarray, np.ndarray]:
        """The leading wheel's contact-force spectrum of a complete case (Hz, N)."""
        folder = self.cases_dir / case.name
        meta = json.loads((folder / CASE_FILE).read_text())
        with open(folder / "spectra.csv", newline="") as fh:
            header = next(csv.reader(fh))
        j = header.index(meta["leading_contact_column"])
        data = np.loadtxt(
            folder / "spectra.csv", delimiter=",", skiprows=1, usecols=(0, j), ndmin=2
        )
        return data[:, 0], data[:, 1]
