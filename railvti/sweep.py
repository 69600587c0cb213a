"""Sweeps on disk: every case of a study in its own folder, resumable, on any executor.

A study is a base :class:`~railvti.config.RunConfig` and what to sweep over
(:class:`SweepOptions`): vehicle/track pairs, speeds, irregularity profiles and
any other configuration key (``vary``). :func:`run_sweep` runs every case and
writes::

    DIR/sweep.json               the study, the code version, counts, failures
    DIR/cases.csv                one row per case: parameters, status, figures, timings
    DIR/envelope.csv             per group (pair and varied values) and speed: envelopes
    DIR/envelope_models.png      the groups' DAF envelopes against speed
    DIR/rail_acceleration_models.png   peak rail acceleration against speed
    DIR/<group>/                 that group's envelope (railvti.studies.EnvelopeStudy)
    DIR/cases/<case>/            summary.json, history.csv, spectra.csv, case.json

Cases on one assembled system run in batches on one factor
(:func:`railvti.analysis.transient.simulate_many`). One task is one batch; a
task returns its results and the client writes each case atomically: into
``cases/.<case>.tmp``, ``case.json`` last, then renamed into place. A case folder
therefore exists only when complete. A case whose folder holds the same digest
(a hash of its resolved configuration and of :func:`code_version`) is not run
again, so a killed sweep started again ends with the results of an uninterrupted
one. A case that fails is recorded with its error and the others go on.

Executors: ``"serial"`` (in this process, a progress bar over the steps too),
``"processes"`` (default: a pool of local processes) or a Dask scheduler, given
by address (``"tcp://host:8786"``) or as a :class:`distributed.Client`. A worker
lost mid-task costs only the rerun of its batch: Dask reschedules it, and
nothing was written by the worker.
"""

from __future__ import annotations

import contextlib
import csv
import enum
import functools
import hashlib
import itertools
import json
import logging
import os
import shutil
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .config import ModelKind, RunConfig
from .configio import from_mapping, to_mapping
from .errors import ConfigError, RailvtiError
from .heap import retain_freed_memory
from .output.tables import null_nan, write_json
from .provenance import code_version
from .studies import DEFAULT_BATCH_3D, EnvelopeStudy, envelope_from_cases

__all__ = [
    "SweepOptions",
    "Study",
    "Case",
    "CaseStatus",
    "Outcome",
    "SweepResult",
    "Executor",
    "PAIRS",
    "CASE_FILE",
    "DASK_TIMEOUT_S",
    "load_study",
    "run_sweep",
    "run_batch",
    "batch_key",
    "case_digest",
    "plan_batches",
    "varied_label",
]

log = logging.getLogger(__name__)

#: pair label -> (vehicle model, track model); "2d" and "3d" are the paper's pairs
PAIRS: dict[str, tuple[ModelKind, ModelKind]] = {
    "2d": (ModelKind.TWO_D, ModelKind.TWO_D),
    "3d": (ModelKind.THREE_D, ModelKind.THREE_D),
    "3d-on-2d": (ModelKind.THREE_D, ModelKind.TWO_D),
    "2d-on-3d": (ModelKind.TWO_D, ModelKind.THREE_D),
}

#: keys a study sets through its own fields, not through ``vary``
_SWEPT_KEYS = ("model", "vehicle_model", "track_model", "speed_kmh", "irregularity")


class CaseStatus(enum.Enum):
    """A case's ``status`` in ``cases.csv``."""

    OK = "ok"
    FAILED = "failed"


def varied_label(key: str, value: Any) -> str:
    """``name=value`` of a varied key in folder names and reports (the key's last part)."""
    name = key.rsplit(".", 1)[-1]
    return f"{name}={value:g}" if isinstance(value, float) else f"{name}={value}"


class Executor(enum.Enum):
    """Where the batches of a sweep run (besides a Dask scheduler)."""

    #: one after the other in the calling process
    SERIAL = "serial"
    #: a pool of local processes
    PROCESSES = "processes"


@dataclass(frozen=True)
class SweepOptions:
    """The ``[sweep]`` table of a study file.

    Attributes
    ----------
    models : tuple of str
        Vehicle/track pairs (:data:`PAIRS`): ``2d``, ``3d``, ``3d-on-2d`` (the
        27-DOF vehicle on the 2D track), ``2d-on-3d``.
    speeds_kmh : tuple of float
        Speeds (km/h).
    profiles : tuple of str
        Irregularity presets (or ``smooth``).
    batch_size : int or None
        Largest number of cases run together on one factor; ``None``: up to 27
        on the 3D track (:data:`railvti.studies.DEFAULT_BATCH_3D`), one on the 2D
        track (:func:`plan_batches`).
    case_plots : bool
        Write each case's PNGs too (about a second per case).
    """

    models: tuple[str, ...] = ("2d",)
    speeds_kmh: tuple[float, ...] = tuple(float(v) for v in range(200, 361, 20))
    profiles: tuple[str, ...] = ("D11", "D12", "D13")
    batch_size: int | None = None
    case_plots: bool = False

    def __post_init__(self):
        for key, values in (
            ("models", self.models),
            ("speeds_kmh", self.speeds_kmh),
            ("profiles", self.profiles),
        ):
            if not values:
                raise ConfigError(f"key 'sweep.{key}': expected at least one value, got none")
            if len(set(values)) != len(values):
                raise ConfigError(
                    f"key 'sweep.{key}': expected distinct values, got {list(values)}"
                )
        for m in self.models:
            if m not in PAIRS:
                raise ConfigError(
                    f"key 'sweep.models': expected pairs among {', '.join(PAIRS)}, got {m!r}"
                )
        for v in self.speeds_kmh:
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(
                    f"key 'sweep.speeds_kmh': expected positive finite speeds (km/h), got {v}"
                )
        from railvti.contact.irregularity import preset_names

        canonical = {n.lower(): n for n in (*preset_names(), "smooth")}
        for p in self.profiles:
            if p.lower() not in canonical:
                raise ConfigError(
                    f"key 'sweep.profiles': expected presets among "
                    f"{', '.join(preset_names())}, smooth; got {p!r}"
                )
        # one spelling per profile: 'd11' and 'D11' are one case, one folder, one digest
        names = tuple(canonical[p.lower()] for p in self.profiles)
        if len(set(names)) != len(names):
            raise ConfigError(
                f"key 'sweep.profiles': expected distinct values, got {list(self.profiles)}"
            )
        object.__setattr__(self, "profiles", names)
        if self.batch_size is not None and self.batch_size < 1:
            raise ConfigError(
                f"key 'sweep.batch_size': expected a positive number of cases, "
                f"got {self.batch_size}"
            )


def _set_key(mapping: dict, key: str, value: Any) -> None:
    *parents, leaf = key.split(".")
    node = mapping
    for p in parents:
        if not isinstance(node.get(p), dict):
            raise ConfigError(
                f"key 'sweep.vary.{key}': {p!r} is not a section of the configuration"
            )
        node = node[p]
    if leaf not in node:
        raise ConfigError(f"key 'sweep.vary.{key}': no such configuration key")
    node[leaf] = value


@dataclass(frozen=True)
class Case:
    """One case of a study.

    Attributes
    ----------
    config : RunConfig
    model : str
        Its pair (:data:`PAIRS`).
    varied : tuple of (key, value)
        The values of the study's ``vary`` keys.
    name : str
        Its folder under ``cases/``.
    group : str
        Its envelope group: the pair and the varied values.
    """

    config: RunConfig
    model: str
    varied: tuple[tuple[str, Any], ...] = ()

    @property
    def group(self) -> str:
        return "_".join([self.model] + [varied_label(k, v) for k, v in self.varied])

    @property
    def name(self) -> str:
        c = self.config
        return f"{self.group}_{c.irregularity}_{c.speed_kmh:g}kmh"

    @functools.cached_property
    def digest(self) -> str:
        return case_digest(self.config)


@dataclass(frozen=True)
class Study:
    """A base configuration and what a sweep varies.

    Attributes
    ----------
    base : RunConfig
        Everything but the swept values.
    sweep : SweepOptions
    vary : tuple of (key, tuple of values)
        Further configuration keys to sweep, dotted (``"track.pad_stiffness"``);
        every combination of their values is a group of cases.
    """

    base: RunConfig = field(default_factory=RunConfig)
    sweep: SweepOptions = field(default_factory=SweepOptions)
    vary: tuple[tuple[str, tuple], ...] = ()

    def __post_init__(self):
        for key, values in self.vary:
            if key.split(".")[0] in _SWEPT_KEYS:
                raise ConfigError(
                    f"key 'sweep.vary.{key}': sweep it with sweep.models, "
                    "sweep.speeds_kmh or sweep.profiles"
                )
            if not values:
                raise ConfigError(f"key 'sweep.vary.{key}': expected a non-empty list of values")
        self.cases()  # every varied value must make a valid configuration

    def cases(self) -> list[Case]:
        """Every case, by pair, varied values, profile and speed."""
        out = []
        base = self.base.to_mapping()
        keys = [k for k, _ in self.vary]
        for values in itertools.product(*(v for _, v in self.vary)):
            mapping = json.loads(json.dumps(base))  # a deep copy of plain data
            for k, v in zip(keys, values):
                _set_key(mapping, k, v)
            cfg = from_mapping(RunConfig, mapping, where="sweep.vary") if keys else self.base
            varied = tuple(zip(keys, values))
            for m in self.sweep.models:
                vehicle, track = PAIRS[m]
                pair = cfg.replace(
                    model=track if vehicle is track else ModelKind.TWO_D,
                    vehicle_model=None if vehicle is track else vehicle,
                    track_model=None if vehicle is track else track,
                )
                for p in self.sweep.profiles:
                    for s in self.sweep.speeds_kmh:
                        c = pair.replace(speed_kmh=float(s), irregularity=p)
                        if c.output.vtk_every:
                            raise ConfigError(
                                "key 'output.vtk_every': a sweep writes no VTK "
                                "frames; run the case alone (railvti run)"
                            )
                        out.append(Case(c, m, varied))
        return out

    def to_mapping(self) -> dict:
        return {
            "base": self.base.to_mapping(),
            "sweep": to_mapping(self.sweep),
            "vary": {k: list(v) for k, v in self.vary},
        }


def load_study(path: str | Path) -> Study:
    """A study from TOML: any run-configuration keys, and a ``[sweep]`` table
    (:class:`SweepOptions`) with an optional ``[sweep.vary]`` table of dotted keys
    and their lists of values::

        [track3d]
        mesh = "coarse"

        [sweep]
        models = ["2d", "3d"]
        speeds_kmh = [200, 280, 360]
        profiles = ["D11"]

        [sweep.vary]
        "track.pad_stiffness" = [100e6, 200e6]
    """
    import tomllib

    p = Path(path)
    try:
        data = tomllib.loads(p.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read the study: {exc.strerror or exc}") from exc
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{p}: invalid TOML: {exc}") from exc
    sweep = data.pop("sweep", {})
    if not isinstance(sweep, dict):
        raise ConfigError(f"{p}: key 'sweep': expected a table, got {type(sweep).__name__}")
    vary = sweep.pop("vary", {})
    if not isinstance(vary, dict):
        raise ConfigError(f"{p}: key 'sweep.vary': expected a table, got {type(vary).__name__}")
    pairs = []
    for k, v in vary.items():
        if not isinstance(v, list):
            raise ConfigError(f"{p}: key 'sweep.vary.{k}': expected a list of values, got {v!r}")
        pairs.append((k, tuple(v)))
    swept = {
        "model": "models",
        "vehicle_model": "models",
        "track_model": "models",
        "speed_kmh": "speeds_kmh",
        "irregularity": "profiles",
    }
    for key, where in swept.items():
        if key in data:
            raise ConfigError(f"{p}: key {key!r}: a study sweeps it; set sweep.{where} instead")
    base = from_mapping(RunConfig, data, where=str(p))
    options = from_mapping(SweepOptions, sweep, where=f"{p}: [sweep]")
    try:
        return Study(base, options, tuple(pairs))
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from exc


# --------------------------------------------------------------------------- identity
def case_digest(config: RunConfig) -> str:
    """Hash of a case's resolved configuration and of :func:`code_version`."""
    text = json.dumps(
        {"config": null_nan(config.to_mapping()), "code": code_version()},
        sort_keys=True,
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- tasks
@dataclass
class Outcome:
    """What a task returns for one case.

    Attributes
    ----------
    result : Result or None
    error : str or None
        ``"<ExceptionType>: <message>"`` of a failed case.
    task_s : float
        The task's wall time (s, build and run, shared by the batch).
    worker : str
        ``host:pid`` of the process that ran it.
    code : str
        That process's :func:`code_version` (a Dask worker may run other code).
    trace : str
        The traceback's last lines of a failed case.
    """

    result: Any
    error: str | None
    task_s: float
    worker: str = ""
    code: str = ""
    trace: str = ""

    @classmethod
    def failure(cls, exc: BaseException, task_s: float = 0.0) -> Outcome:
        import traceback

        trace = "".join(traceback.format_exception(exc, limit=-4))
        return cls(None, f"{type(exc).__name__}: {exc}", task_s, _worker(), code_version(), trace)


def _worker() -> str:
    import socket

    return f"{socket.gethostname()}:{os.getpid()}"


def _batch_key(config: RunConfig) -> tuple:
    from .analysis.transient import integration_key
    from .model import system_key

    return system_key(config), integration_key(config)


def _relative_steps(config: RunConfig) -> float:
    """An estimate of a case's steps, to order the cases of one batch group: the
    track's length less both end margins over the speed. The group shares the track,
    the vehicle and ``dt``, so this orders the cases as their steps do when they share
    ``end_margin`` too (and nearly so otherwise: the wheel base, which this leaves
    out, shortens every case's travel alike)."""
    from .model import track_length

    return (track_length(config) - 2 * config.simulation.end_margin) / config.speed_kmh


def plan_batches(
    cases: Sequence[Case], batch_size: int | None = None, parallel: int = 1
) -> list[list[Case]]:
    """Group cases that share an assembled system and the integration parameters into
    batches of at most ``batch_size`` (default: :data:`~railvti.studies.DEFAULT_BATCH_3D`
    on the 3D track, one on the 2D track).

    Each group makes as few batches as that allows. While the sweep has fewer
    batches on the 3D track than ``parallel`` (those that run at once: local
    processes, Dask workers), the 3D group with the most cases per batch is split
    once more: every batch holds a factor and solves for all its cases at once, and
    two processes on two cores each run their batch almost as fast as one alone
    (measured on the 3D ``default`` track: a 9-case step 0.51 s beside another
    against 0.45 s alone). The 2D track's cases (seconds each) do not count: they
    fill in beside the 3D batches.

    A batch lasts as long as its slowest case, so a group's cases are dealt to its
    batches by their number of steps (travel over speed), longest first, back and
    forth: the batches' sizes differ by one at most and their steps nearly balance.
    Within a batch the cases keep the study's order.

    Parameters
    ----------
    cases : sequence of Case
    batch_size : int, optional
        Largest batch (positive).
    parallel : int
        Batches that can run at once.

    Returns
    -------
    list of list of Case
    """
    if batch_size is not None and batch_size < 1:
        raise ConfigError(f"batch_size: expected a positive number of cases, got {batch_size}")
    groups: dict[tuple, list[Case]] = {}
    for c in cases:
        groups.setdefault(_batch_key(c.config), []).append(c)
    members = list(groups.values())
    caps = [
        batch_size or (DEFAULT_BATCH_3D if m[0].config.track_kind is ModelKind.THREE_D else 1)
        for m in members
    ]
    counts = [-(-len(m) // cap) for m, cap in zip(members, caps)]
    # the 3D track's batches are what keeps the workers busy (a 2D case takes ~2 s):
    # they are split while there are fewer of them than run at once
    heavy = [i for i, m in enumerate(members) if m[0].config.track_kind is ModelKind.THREE_D]
    while heavy and sum(counts[i] for i in heavy) < parallel:
        g = max(heavy, key=lambda i: len(members[i]) / counts[i])
        if counts[g] == len(members[g]):
            break  # every batch holds one case
        counts[g] += 1
    batches = []
    for group, count in zip(members, counts):
        order = sorted(range(len(group)), key=lambda i: -_relative_steps(group[i].config))
        dealt: list[list[int]] = [[] for _ in range(count)]
        for rank, i in enumerate(order):
            lap, pos = divmod(rank, count)
            dealt[pos if lap % 2 == 0 else count - 1 - pos].append(i)
        batches += [[group[i] for i in sorted(b)] for b in dealt]
    return batches


def batch_key(batch: Sequence[Case]) -> str:
    """The Dask key of a batch: its cases' digests, so that a batch resubmitted by
    another client is recognised as the same task."""
    return (
        "railvti-batch-"
        + hashlib.sha256("".join(c.digest for c in batch).encode()).hexdigest()[:16]
    )


def run_batch(configs: Sequence[RunConfig], progress: bool = False) -> list[Outcome]:
    """Run configurations that share one system together; a batch that fails is run
    again case by case so that only the failing cases are lost.

    This is the unit of work of every executor (picklable, importable by workers).
    """
    from .analysis.transient import simulate_many
    from .model import build_models

    # the steps' vectors reuse freed memory, whatever the worker's environment set
    # (Dask's MALLOC_TRIM_THRESHOLD_ made a 3D step 1.6 times slower: railvti.heap)
    retain_freed_memory()
    t0 = time.perf_counter()
    try:
        results = simulate_many(build_models(list(configs)), progress=progress)
    except Exception as exc:  # noqa: BLE001 - a case's failure is data; the study goes on
        if len(configs) > 1:
            log.warning("batch of %d failed (%s); running its cases one by one", len(configs), exc)
            return [o for c in configs for o in run_batch([c], progress)]
        return [Outcome.failure(exc, time.perf_counter() - t0)]
    dt = time.perf_counter() - t0
    return [Outcome(r, None, dt, _worker(), code_version()) for r in results]


def _limit_threads() -> None:
    """Process-pool initializer: one BLAS thread per worker, the workers share the cores."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _run_serial(batches, progress) -> Iterator[tuple[int, list[Outcome]]]:
    for i, b in enumerate(batches):
        yield i, run_batch([c.config for c in b], progress=progress)


def _collect(futures: dict, completed, batches) -> Iterator[tuple[int, list[Outcome]]]:
    """``(batch index, outcomes)`` as the futures complete (``completed``: the
    executor's ``as_completed``); a task that raised fails its batch's cases: a local
    worker killed by the kernel breaks the pool, and every pending batch ends here
    (the next run of the sweep reruns them); Dask raises KilledWorker after retries."""
    for fut in completed(futures):
        i = futures[fut]
        try:
            yield i, fut.result()
        except Exception as exc:  # noqa: BLE001 - the task's failure is the cases' data
            yield i, [Outcome.failure(exc)] * len(batches[i])


def _run_processes(batches, workers) -> Iterator[tuple[int, list[Outcome]]]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn, not fork: the parent may hold BLAS and matrix-product threads
    pool = ProcessPoolExecutor(
        workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_limit_threads if workers > 1 else None,
    )
    try:
        futures = {pool.submit(run_batch, [c.config for c in b]): i for i, b in enumerate(batches)}
        yield from _collect(futures, as_completed, batches)
    except BaseException:
        # interrupted (Ctrl-C, SIGTERM): stop the workers now rather than let them
        # finish every queued batch; the cases written so far are kept
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        raise
    pool.shutdown(wait=True)


#: seconds to wait for a Dask scheduler
DASK_TIMEOUT_S = 30.0


@contextlib.contextmanager
def _connected(scheduler) -> Iterator[Executor | Any]:
    """``scheduler`` (:func:`_resolve`'d) as an :class:`Executor` or a connected
    :class:`distributed.Client`; a client made here is closed at the end."""
    if isinstance(scheduler, Executor) or not isinstance(scheduler, str):
        yield scheduler
        return
    try:
        from distributed import Client
    except ImportError as exc:
        raise ConfigError(
            "scheduler: a Dask address needs dask.distributed; install it "
            "with pip install 'railvti[dist]'"
        ) from exc
    try:
        client = Client(scheduler, timeout=DASK_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        raise ConfigError(
            f"scheduler: cannot reach the Dask scheduler {scheduler!r} "
            f"within {DASK_TIMEOUT_S:g} s: {exc}"
        ) from exc
    try:
        yield client
    finally:
        client.close()


def _run_dask(batches, client) -> Iterator[tuple[int, list[Outcome]]]:
    from distributed import as_completed

    futures = {
        client.submit(run_batch, [c.config for c in b], key=batch_key(b)): i
        for i, b in enumerate(batches)
    }
    yield from _collect(futures, as_completed, batches)


# --------------------------------------------------------------------------- on disk
CASE_FILE = "case.json"
_FIXED_COLUMNS = ("case", "status", "model", "vehicle", "track", "profile", "speed_kmh")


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
            "model": case.model,
            "vehicle": c.vehicle_kind.value,
            "track": c.track_kind.value,
            "profile": c.irregularity,
            "speed_kmh": c.speed_kmh,
            **{f"vary.{k}": v for k, v in case.varied},
            "digest": case.digest,
            **figures,
        }
    )


def _completed(folder: Path, case: Case) -> dict | None:
    """The row of a case folder written for the same digest, or None."""
    try:
        meta = json.loads((folder / CASE_FILE).read_text())
    except (OSError, ValueError):
        return None
    return meta.get("row") if meta.get("digest") == case.digest else None


def _write_case(cases_dir: Path, case: Case, outcome: Outcome, plots: bool) -> dict:
    """Write one case's outputs atomically; returns its row of ``cases.csv``."""
    from .paper_case import case_figures
    from .results import Quantity

    r = outcome.result
    final = cases_dir / case.name
    tmp = cases_dir / f".{case.name}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    r.to_dir(tmp, plots=plots)
    summary = r.summary()
    row = _row(
        case, CaseStatus.OK, task_s=outcome.task_s, worker=outcome.worker, **_flatten(summary)
    )
    lead = r.channels[r.indices(Quantity.CONTACT_FORCE)[0]].column()
    write_json(
        tmp / CASE_FILE,
        {
            "digest": case.digest,
            "code_version": code_version(),
            "model": case.model,
            "varied": dict(case.varied),
            "leading_contact_column": lead,
            "row": row,
            "figures": case_figures(r),
        },
    )
    # a case folder exists only complete: the old one goes aside, the new one in place
    if final.exists():
        log.warning(
            "case %s: replacing outputs of another configuration or code version", case.name
        )
        trash = cases_dir / f".{case.name}.old"
        shutil.rmtree(trash, ignore_errors=True)
        os.rename(final, trash)
        os.rename(tmp, final)
        shutil.rmtree(trash)
    else:
        os.rename(tmp, final)
    return row


def _leading_spectrum(folder: Path) -> tuple[np.ndarray, np.ndarray]:
    """The leading wheel's contact-force spectrum of a case folder (Hz, N)."""
    meta = json.loads((folder / CASE_FILE).read_text())
    with open(folder / "spectra.csv", newline="") as fh:
        header = next(csv.reader(fh))
    j = header.index(meta["leading_contact_column"])
    data = np.loadtxt(folder / "spectra.csv", delimiter=",", skiprows=1, usecols=(0, j), ndmin=2)
    return data[:, 0], data[:, 1]


def _write_csv(path: Path, rows: Sequence[dict], first: Sequence[str] = _FIXED_COLUMNS) -> Path:
    """Write ``rows`` (the union of their keys, ``first`` first) atomically."""
    columns: dict[str, None] = dict.fromkeys(first)
    for r in rows:
        columns.update(dict.fromkeys(r))
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(columns), restval="")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)
    return path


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
    cases: list
    rows: list
    studies: dict
    skipped: int
    wall_s: float
    paths: list = field(default_factory=list)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if r["status"] != CaseStatus.OK.value]


def _envelopes(
    out: Path, cases: Sequence[Case], rows: Sequence[dict], sweep: SweepOptions
) -> dict[str, EnvelopeStudy]:
    studies = {}
    for group in dict.fromkeys(c.group for c in cases):
        members = [(c, r) for c, r in zip(cases, rows) if c.group == group]
        figures, spectra = {}, {}
        for c, r in members:
            if r["status"] != CaseStatus.OK.value:
                continue
            k = (c.config.irregularity, c.config.speed_kmh)
            figures[k] = (
                r.get("contact_force_daf_max"),
                r.get("pad_force_daf_max"),
                r.get("rail_acceleration_peak_m_s2"),
            )
            spectra[k] = _leading_spectrum(out / "cases" / c.name)
        studies[group] = envelope_from_cases(
            np.asarray(sweep.speeds_kmh, dtype=float),
            list(sweep.profiles),
            figures,
            spectra,
            sleeper_spacing=members[0][0].config.track.sleeper_spacing,
        )
    return studies


def _envelope_table(path: Path, studies: dict[str, EnvelopeStudy]) -> Path:
    rows = []
    for g, s in studies.items():
        for j, v in enumerate(s.speeds_kmh):
            rows.append(
                {
                    "group": g,
                    "speed_kmh": f"{v:g}",
                    "contact_force_daf_envelope": f"{s.contact_envelope[j]:.6f}",
                    "pad_force_daf_envelope": f"{s.pad_envelope[j]:.6f}",
                    "rail_acceleration_peak_max_m_s2": f"{s.rail_acceleration_envelope[j]:.4f}",
                }
            )
    return _write_csv(path, rows, first=())


def _cleanup(cases_dir: Path) -> None:
    """Remove what an interrupted sweep left half-written."""
    for p in cases_dir.glob(".*.tmp"):
        shutil.rmtree(p, ignore_errors=True)
    for p in cases_dir.glob(".*.old"):
        final = cases_dir / p.name[1:-4]
        if final.exists():
            shutil.rmtree(p, ignore_errors=True)
        else:  # killed between the two renames: the old folder is still complete
            os.rename(p, final)


def run_sweep(
    study: Study,
    out: str | Path,
    *,
    scheduler: str | Executor | Any = Executor.PROCESSES,
    workers: int | None = None,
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
        their digest matches).
    scheduler : Executor, str or distributed.Client
        ``Executor.SERIAL`` / ``"serial"``, ``Executor.PROCESSES`` /
        ``"processes"`` (default), or a Dask scheduler: its address
        (``"tcp://host:8786"``) or a client.
    workers : int, optional
        Processes of the local pool; default: the CPUs this process may use, on
        the 3D track no more than the batches that fit in the available memory
        (:data:`BATCH_MEMORY_3D` each). The cases are dealt into at least as many
        batches as run at once: the workers, or the Dask cluster's worker
        processes (:func:`plan_batches`).
    progress : bool
        Progress bar over the cases on stderr (and over the steps with ``serial``).
    plots : bool
        Write the envelope PNGs.
    on_case : callable, optional
        Called with each case's row once the case is written (or has failed).

    Returns
    -------
    SweepResult
    """
    from tqdm import tqdm

    t0 = time.perf_counter()
    scheduler = _resolve(scheduler)
    if workers is not None:
        if scheduler is not Executor.PROCESSES:
            raise ConfigError(
                "workers: a number of processes goes with the 'processes' "
                f"scheduler, not with {_scheduler_name(scheduler)}"
            )
        if workers < 1:
            raise ConfigError(f"workers: expected a positive number of processes, got {workers}")
    cases = study.cases()
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        raise ConfigError("sweep: two cases would share a folder; give distinct values")
    out = Path(out)
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    with _locked(out), contextlib.ExitStack() as stack:
        _cleanup(cases_dir)
        rows: list[dict | None] = [_completed(cases_dir / c.name, c) for c in cases]
        skipped = sum(r is not None for r in rows)
        todo = [c for c, r in zip(cases, rows) if r is None]
        if scheduler is Executor.PROCESSES and workers is None:
            workers = _local_workers(todo)
        # a sweep with nothing left to run rewrites its tables without a scheduler
        where = stack.enter_context(_connected(scheduler)) if todo else scheduler
        batches = plan_batches(
            todo, study.sweep.batch_size, _parallel(where, workers) if todo else 1
        )
        log.info(
            "sweep: %d cases, %d complete, %d to run in %d batches",
            len(cases),
            skipped,
            len(todo),
            len(batches),
        )
        index = {c.name: i for i, c in enumerate(cases)}
        traces: dict[str, str] = {}
        runner = _runner(batches, where, workers, progress)
        with tqdm(
            total=len(cases), initial=skipped, disable=not progress, unit="case", desc="sweep"
        ) as bar:
            for b, outcomes in runner:
                for case, o in zip(batches[b], outcomes):
                    row = _record(cases_dir, case, o, study.sweep.case_plots, traces)
                    rows[index[case.name]] = row
                    if on_case is not None:
                        on_case(row)
                    bar.update()
        rows_done: list[dict] = [r for r in rows if r is not None]
        paths = [_write_csv(out / "cases.csv", rows_done)]
        studies = _envelopes(out, cases, rows_done, study.sweep)
        paths.append(_envelope_table(out / "envelope.csv", studies))
        for g, s in studies.items():
            s.to_dir(out / g, plots=plots)
        if plots:
            from .output.plots import plot_model_envelopes

            paths += plot_model_envelopes(studies, out)
        wall = time.perf_counter() - t0
        failed = [r for r in rows_done if r["status"] != CaseStatus.OK.value]
        paths.append(
            write_json(
                out / "sweep.json",
                {
                    "study": study.to_mapping(),
                    "code_version": code_version(),
                    "cases": len(cases),
                    "skipped": skipped,
                    "run": len(todo),
                    "batches": len(batches),
                    "failed": [
                        {
                            "case": r["case"],
                            "error": r["error"],
                            "traceback": traces.get(r["case"], ""),
                        }
                        for r in failed
                    ],
                    "wall_s": wall,
                },
            )
        )
    return SweepResult(out, cases, rows_done, studies, skipped, wall, paths)


def _record(cases_dir: Path, case: Case, o: Outcome, plots: bool, traces: dict[str, str]) -> dict:
    """Write a case that ran, or record why it did not; returns its row."""
    error, trace = o.error, o.trace
    if error is None and o.code != code_version():
        error = (
            f"VersionError: the worker {o.worker} runs railvti {o.code}, this client "
            f"{code_version()}; install the same code on every worker"
        )
    if error is None:
        try:
            return _write_case(cases_dir, case, o, plots)
        except (OSError, RailvtiError) as exc:  # a full disk costs the case, not the sweep
            error = f"{type(exc).__name__}: {exc}"
            shutil.rmtree(cases_dir / f".{case.name}.tmp", ignore_errors=True)
    log.warning("case %s failed: %s", case.name, error)
    traces[case.name] = trace
    return _row(case, CaseStatus.FAILED, worker=o.worker, error=error)


def _scheduler_name(scheduler) -> str:
    return scheduler.value if isinstance(scheduler, Executor) else "a Dask scheduler"


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Hold ``out/.lock`` exclusively: two sweeps into one folder would remove each
    other's half-written cases."""
    import fcntl

    with open(out / ".lock", "w") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(f"{out}: another sweep is writing into this folder") from None
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _resolve(scheduler) -> Executor | str | Any:
    """``scheduler`` as an :class:`Executor`, a Dask address or a client (checked)."""
    if isinstance(scheduler, str):
        if "://" in scheduler:
            return scheduler
        try:
            return Executor(scheduler)
        except ValueError:
            raise ConfigError(
                f"scheduler: expected serial, processes or a Dask address "
                f"(tcp://HOST:PORT), got {scheduler!r}"
            ) from None
    return scheduler


#: memory (bytes) a local worker needs for a batch on the 3D track: a ``default``
#: batch (a factor, the 4 GB budget of cached columns, the cases' states) peaked at
#: 5.8 GB with 9 cases and 6.3 GB with 13 and 14 (the paper's 3D sweep on two
#: workers), with room for the model's assembly and a finer mesh
BATCH_MEMORY_3D = 10e9


def _available_memory() -> float:
    """Memory (bytes) available to new processes: ``MemAvailable`` of
    ``/proc/meminfo`` (free and reclaimable), else the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024
    except OSError:
        pass
    return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def _cpus() -> int:
    """The CPUs this process may run on (its affinity, e.g. a SLURM allocation)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _local_workers(cases: Sequence[Case]) -> int:
    """Default local processes: the CPUs, and on the 3D track no more than the
    batches that fit in the available memory together (:data:`BATCH_MEMORY_3D`)."""
    cpus = _cpus()
    if not any(c.config.track_kind is ModelKind.THREE_D for c in cases):
        return cpus
    return max(1, min(cpus, int(_available_memory() // BATCH_MEMORY_3D)))


def _parallel(where, workers: int | None) -> int:
    """Batches that run at once: one in this process, the local workers, or the Dask
    cluster's worker processes (CHOLMOD holds the GIL: a second thread of one worker
    would wait for the first)."""
    if where is Executor.SERIAL:
        return 1
    if where is Executor.PROCESSES:
        return workers or 1
    return max(1, len(where.nthreads()))  # keyed by worker address


def _runner(batches, where, workers, progress) -> Iterable[tuple[int, list[Outcome]]]:
    if not batches:
        return iter(())
    if where is Executor.SERIAL:
        return _run_serial(batches, progress)
    if where is Executor.PROCESSES:
        return _run_processes(batches, min(workers, len(batches)))
    return _run_dask(batches, where)  # a distributed.Client
