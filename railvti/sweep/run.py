"""A sweep from start to end: :func:`run_sweep`, and :func:`envelope`, the command's function.

:func:`run_sweep` is a short sequence of steps: resolve the scheduler, open the
folder (:class:`~railvti.sweep.store.CaseStore`), find the cases complete on disk,
plan the rest in batches (:func:`~railvti.sweep.plan.plan_batches`), run them on
the scheduler's executor (:func:`~railvti.sweep.execute.run_batches`) writing each
case as it comes in, and write the tables and envelopes. :func:`envelope` is
``railvti envelope`` as a function, with the command's defaults.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import RunConfig
from ..output.tables import write_json
from ..provenance import code_version
from .envelope import EnvelopeStudy, group_envelopes, write_envelope_table
from .execute import Scheduler, open_pool, resolve_scheduler, run_batches
from .plan import local_workers, plan_batches
from .store import CaseStatus, CaseStore, write_csv
from .study import Case, Study, resolve_study

__all__ = ["SweepResult", "run_sweep", "envelope"]

log = logging.getLogger(__name__)


@dataclass
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    out : Path
    cases : list of Case
    rows : list of dict
        One per case, as in ``cases.csv`` (``status`` is ``ok`` or ``failed``).
    studies : dict
        ``{group: EnvelopeStudy}``.
    skipped : int
        Cases found complete on disk and not run again.
    wall_s : float
    paths : list of Path
        The files written at the top level (the case folders apart).
    """

    out: Path
    cases: list[Case]
    rows: list[dict]
    studies: dict[str, EnvelopeStudy]
    skipped: int
    wall_s: float
    paths: list[Path] = field(default_factory=list)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if r["status"] != CaseStatus.OK.value]


@dataclass
class _Run:
    """What the running step hands to the tables: the batches it ran and the
    tracebacks of the cases that failed."""

    batches: int = 0
    traces: dict[str, str] = field(default_factory=dict)


def _run_missing(
    store: CaseStore,
    study: Study,
    cases: Sequence[Case],
    rows: list[dict | None],
    scheduler: Any,
    workers: int | None,
    progress: bool,
    on_case: Callable[[dict], None] | None,
) -> _Run:
    """Run the cases whose row is None, in batches, writing each as it comes in and
    filling in its row."""
    from tqdm import tqdm

    todo = [c for c, r in zip(cases, rows) if r is None]
    run = _Run()
    if not todo:  # a sweep with nothing left to run reaches no scheduler
        return run
    if scheduler is Scheduler.PROCESSES:
        # no more processes than cases: a batch alone keeps its BLAS threads
        workers = min(workers or local_workers(todo), len(todo))
    index = {c.name: i for i, c in enumerate(cases)}
    with (
        tqdm(
            total=len(cases),
            initial=len(cases) - len(todo),
            disable=not progress,
            unit="case",
            desc="sweep",
        ) as bar,
        open_pool(scheduler, workers, progress) as pool,
    ):
        batches = plan_batches(todo, study.sweep.batch_size, pool.parallel)
        run.batches = len(batches)
        log.info("sweep: %d cases, %d to run in %d batches", len(cases), len(todo), len(batches))
        for b, outcomes in run_batches(pool, batches):
            for case, o in zip(batches[b], outcomes):
                row, trace = store.record(case, o, study.sweep.case_plots)
                rows[index[case.name]] = row
                if trace:
                    run.traces[case.name] = trace
                if on_case is not None:
                    on_case(row)
                bar.update()
    return run


def _write_tables(
    store: CaseStore,
    study: Study,
    cases: Sequence[Case],
    rows: list[dict],
    run: _Run,
    skipped: int,
    plots: bool,
    t0: float,
) -> SweepResult:
    """``cases.csv``, ``envelope.csv``, the groups' envelopes, the figures, ``sweep.json``."""
    out = store.out
    paths = [write_csv(out / "cases.csv", rows)]
    studies = group_envelopes(store, cases, rows, study.sweep)
    paths.append(write_envelope_table(out / "envelope.csv", studies))
    for g, s in studies.items():
        s.to_dir(out / g, plots=plots)
    if plots:
        from ..output.plots import plot_model_envelopes

        paths += plot_model_envelopes(studies, out)
    wall = time.perf_counter() - t0
    failed = [r for r in rows if r["status"] != CaseStatus.OK.value]
    paths.append(
        write_json(
            out / "sweep.json",
            {
                "study": study.to_mapping(),
                "code_version": code_version(),
                "cases": len(cases),
                "skipped": skipped,
                "run": len(cases) - skipped,
                "batches": run.batches,
                "failed": [
                    {
                        "case": r["case"],
                        "error": r["error"],
                        "traceback": run.traces.get(r["case"], ""),
                    }
                    for r in failed
                ],
                "wall_s": wall,
            },
        )
    )
    return SweepResult(out, list(cases), rows, studies, skipped, wall, paths)


def run_sweep(
    study: Study,
    out: str | Path,
    *,
    scheduler: str | Scheduler | Any = Scheduler.PROCESSES,
    workers: int | None = None,
    overwrite: bool = False,
    progress: bool = False,
    plots: bool = True,
    on_case: Callable[[dict], None] | None = None,
) -> SweepResult:
    """Run every case of ``study`` not already complete in ``out``.

    Parameters
    ----------
    study : Study
    out : path
        The sweep's folder (created; an earlier sweep's cases are reused where
        their digest matches). A folder of files no railvti command wrote is
        refused, and another command's folder unless ``overwrite``.
    scheduler : Scheduler, str or distributed.Client
        ``Scheduler.SERIAL`` / ``"serial"``, ``Scheduler.PROCESSES`` /
        ``"processes"`` (default), or a Dask scheduler: its address
        (``"tcp://host:8786"``) or a client.
    workers : int, optional
        Processes of the local pool; default: the CPUs this process may use, on
        the 3D track no more than the batches that fit in the available memory
        (:data:`~railvti.sweep.plan.BATCH_MEMORY_3D` each). The cases are dealt
        into at least as many batches as run at once: the workers, or the Dask
        cluster's worker processes (:func:`~railvti.sweep.plan.plan_batches`).
    overwrite : bool
        Empty ``out`` first (an earlier sweep's, or another railvti command's
        folder) instead of resuming the sweep in it.
    progress : bool
        Progress bar over the cases on stderr (and over the steps with ``serial``).
    plots : bool
        Write the envelope PNGs.
    on_case : callable, optional
        Called with each case's row once the case is written (or has failed).

    Returns
    -------
    SweepResult

    Raises
    ------
    ConfigError
        A bad scheduler or number of workers, an unreachable Dask scheduler, a
        folder that cannot take the sweep, or another sweep writing into it.
    """
    t0 = time.perf_counter()
    scheduler = resolve_scheduler(scheduler, workers)
    cases = study.cases()
    with CaseStore(out).opened(overwrite) as store:
        rows = [store.completed(c) for c in cases]
        skipped = sum(r is not None for r in rows)
        run = _run_missing(store, study, cases, rows, scheduler, workers, progress, on_case)
        done = [r for r in rows if r is not None]  # every case has its row now
        return _write_tables(store, study, cases, done, run, skipped, plots, t0)


def envelope(
    study: Study | RunConfig | str | Path | None = None,
    *,
    out: str | Path,
    pairs: Sequence[str] | None = None,
    speeds_kmh: Sequence[float] | None = None,
    profiles: Sequence[str] | None = None,
    batch_size: int | None = None,
    case_plots: bool | None = None,
    scheduler: str | Scheduler | Any = Scheduler.PROCESSES,
    workers: int | None = None,
    overwrite: bool = False,
    progress: bool = False,
    plots: bool = True,
) -> SweepResult:
    """Sweep vehicle/track pairs x speeds x profiles into ``out``: ``railvti envelope``.

    The defaults are the command's: the default preset's configuration
    (:meth:`RunConfig.from_preset`), the 2D pair, 200, 220, ... 360 km/h and the
    profiles D11, D12, D13, batches of up to 27 cases on the 3D track, local
    processes. Cases already complete in ``out`` for the same configuration and
    code are not run again.

    Parameters
    ----------
    study : Study, RunConfig, path or None
        A study, a base configuration, a study file (TOML: run-configuration keys
        and a ``[sweep]`` table, :func:`~railvti.sweep.study.load_study`) or None
        (the default preset's configuration).
    out : path
        The sweep's folder (see :func:`run_sweep`).
    pairs : sequence of str, optional
        Vehicle/track pairs ``2d``, ``3d``, ``3d-on-2d``, ``2d-on-3d``, or
        ``["all"]``; default: the study's.
    speeds_kmh : sequence of float, optional
        Speeds (km/h); default: the study's.
    profiles : sequence of str, optional
        Irregularity presets; default: the study's.
    batch_size : int, optional
        Largest number of cases run together on one factor; default: the study's.
    case_plots : bool, optional
        Write each case's PNGs too; default: the study's (no).
    scheduler, workers, overwrite, progress, plots
        As :func:`run_sweep`.

    Returns
    -------
    SweepResult
        ``result.studies[group].contact_envelope`` (shape (n_speeds,)) and the
        cases' rows; ``result.failed`` lists the cases that failed.

    Examples
    --------
    >>> import railvti
    >>> res = railvti.envelope(out="sweep", pairs=["2d"], speeds_kmh=[250, 330])  # doctest: +SKIP
    >>> res.studies["2d"].contact_envelope  # doctest: +SKIP
    """
    resolved = resolve_study(
        study,
        pairs=pairs,
        speeds_kmh=speeds_kmh,
        profiles=profiles,
        batch_size=batch_size,
        case_plots=case_plots,
    )
    return run_sweep(
        resolved,
        out,
        scheduler=scheduler,
        workers=workers,
        overwrite=overwrite,
        progress=progress,
        plots=plots,
    )
