"""Sweeps on disk: every case of a study in its own folder, resumable, on any executor.

A study (:mod:`~railvti.sweep.study`) is a base :class:`~railvti.config.RunConfig`
and what to sweep over: vehicle/track pairs, speeds, irregularity profiles and
any other configuration key (``vary``). :func:`run_sweep` (:mod:`~railvti.sweep.run`)
runs every case not yet complete and writes::

    DIR/sweep.json               the study, the code version, counts, failures
    DIR/cases.csv                one row per case: parameters, status, figures, timings
    DIR/envelope.csv             per group (pair and varied values) and speed: envelopes
    DIR/envelope_models.png      the groups' DAF envelopes against speed
    DIR/rail_acceleration_models.png   peak rail acceleration against speed
    DIR/<group>/                 that group's envelope (EnvelopeStudy)
    DIR/cases/<case>/            summary.json, history.csv, spectra.csv, case.json

The cases are dealt into batches on one factor (:mod:`~railvti.sweep.plan`), run
as tasks on a :class:`concurrent.futures.Executor` (:mod:`~railvti.sweep.execute`:
in this process, local processes or Dask) and written by this process one
complete folder per case, found again by its digest on the next run
(:mod:`~railvti.sweep.store`); the envelopes are drawn from the case folders
(:mod:`~railvti.sweep.envelope`). :func:`envelope` is ``railvti envelope`` as a
function.
"""

from .envelope import SPECTRUM_GRID_HZ, EnvelopeStudy, envelope_from_cases
from .execute import DASK_TIMEOUT_S, Outcome, Scheduler, run_batch
from .plan import BATCH_MEMORY_3D, DEFAULT_BATCH_3D, local_workers, plan_batches
from .run import SweepResult, envelope, run_sweep
from .store import CASE_FILE, CaseStatus
from .study import (
    PAIRS,
    Case,
    Study,
    SweepOptions,
    case_digest,
    load_study,
    resolve_study,
    varied_label,
)

__all__ = [
    "SweepOptions",
    "Study",
    "Case",
    "CaseStatus",
    "Outcome",
    "SweepResult",
    "Scheduler",
    "EnvelopeStudy",
    "PAIRS",
    "CASE_FILE",
    "DASK_TIMEOUT_S",
    "DEFAULT_BATCH_3D",
    "BATCH_MEMORY_3D",
    "SPECTRUM_GRID_HZ",
    "envelope",
    "envelope_from_cases",
    "load_study",
    "local_workers",
    "resolve_study",
    "run_sweep",
    "run_batch",
    "case_digest",
    "plan_batches",
    "varied_label",
]
