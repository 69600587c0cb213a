"""Running a sweep's batches: one task per batch, on any :class:`concurrent.futures.Executor`.

The unit of work is :func:`run_batch` (picklable, importable by workers): it builds
the batch's models on one assembled system, runs them together and returns one
:class:`Outcome` per case; it writes nothing, so a worker lost mid-task costs only
the rerun of its batch. Every scheduler is an executor of the standard interface:
``"serial"`` an :class:`InProcessExecutor` (the task runs at its submission, in
this process, with a progress bar over the steps), ``"processes"`` a
:class:`LocalProcessPool` (a :class:`~concurrent.futures.ProcessPoolExecutor`
whose workers use one BLAS thread each), and a Dask scheduler (its address or a
:class:`distributed.Client`) that client's ``get_executor()``; Dask reschedules the
task of a worker it lost. :func:`run_batches` is the one submit-and-collect path.
"""

from __future__ import annotations

import contextlib
import enum
import logging
import multiprocessing
import os
import signal
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent import futures as cf
from dataclasses import dataclass
from typing import Any

from ..config import RunConfig
from ..errors import ConfigError
from ..heap import retain_freed_memory
from ..provenance import code_version
from .study import Case

__all__ = [
    "Scheduler",
    "Outcome",
    "Pool",
    "InProcessExecutor",
    "LocalProcessPool",
    "DASK_TIMEOUT_S",
    "resolve_scheduler",
    "open_pool",
    "run_batch",
    "run_batches",
]

log = logging.getLogger(__name__)

#: seconds to wait for a Dask scheduler
DASK_TIMEOUT_S = 30.0


class Scheduler(enum.Enum):
    """Where the batches of a sweep run (besides a Dask scheduler)."""

    #: one after the other in the calling process
    SERIAL = "serial"
    #: a pool of local processes
    PROCESSES = "processes"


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


def run_batch(configs: Sequence[RunConfig], progress: bool = False) -> list[Outcome]:
    """Run configurations that share one system together; a batch that fails is run
    again case by case so that only the failing cases are lost.

    This is the task every executor runs (picklable, importable by workers).

    Parameters
    ----------
    configs : sequence of RunConfig
        Cases with one :func:`railvti.model.system_key` and integration parameters.
    progress : bool
        Progress bar over the steps on stderr.

    Returns
    -------
    list of Outcome
        One per configuration, in their order.
    """
    from ..analysis.transient import simulate_many
    from ..model import build_models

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


class InProcessExecutor(cf.Executor):
    """An executor that runs each task at its submission, in the calling process."""

    def submit(self, fn: Callable, /, *args, **kwargs) -> cf.Future:
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # noqa: BLE001 - the task's failure goes to its future
            future.set_exception(exc)
        return future


def _start_worker(pids, limit_threads: bool) -> None:
    """Process-pool initializer: report this worker's pid (to stop it on an interrupt)
    and, beside other workers, use one BLAS thread: the workers share the cores."""
    pids.send(os.getpid())
    if limit_threads:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1)


class LocalProcessPool(cf.ProcessPoolExecutor):
    """A pool of ``workers`` local processes (spawned, not forked: the parent may hold
    BLAS and matrix-product threads), each with one BLAS thread when there are several.

    ``shutdown(wait=False)`` cancels the queued tasks and stops the running ones
    (as Dask's executor does): an interrupted sweep does not wait for every running
    batch to finish. The workers report their pids through a pipe of the pool's own.
    """

    def __init__(self, workers: int):
        context = multiprocessing.get_context("spawn")
        self.workers = workers
        self._pids, writer = context.Pipe(duplex=False)
        super().__init__(
            workers,
            mp_context=context,
            initializer=_start_worker,
            initargs=(writer, workers > 1),
        )

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        super().shutdown(wait=wait, cancel_futures=cancel_futures or not wait)
        if not wait:
            while self._pids.poll():
                with contextlib.suppress(ProcessLookupError):
                    os.kill(self._pids.recv(), signal.SIGTERM)


@dataclass
class Pool:
    """An executor and what :func:`run_batches` needs to know of it.

    Attributes
    ----------
    executor : concurrent.futures.Executor
    parallel : int
        Batches that run at once.
    ahead : int
        Batches submitted beyond those, so that no worker waits while this process
        writes the cases that came in (0 for an :class:`InProcessExecutor`: its
        tasks run at their submission).
    steps_progress : bool
        Whether a task may draw a progress bar over its steps (it runs here).
    """

    executor: cf.Executor
    parallel: int
    ahead: int = 0
    steps_progress: bool = False


def resolve_scheduler(scheduler: Any, workers: int | None = None) -> Scheduler | str | Any:
    """``scheduler`` as a :class:`Scheduler`, a Dask address or a client, checked with
    ``workers`` (a number of local processes goes with ``"processes"`` only)."""
    if isinstance(scheduler, str) and "://" not in scheduler:
        try:
            scheduler = Scheduler(scheduler)
        except ValueError:
            raise ConfigError(
                f"scheduler: expected serial, processes or a Dask address "
                f"(tcp://HOST:PORT), got {scheduler!r}"
            ) from None
    if workers is not None:
        if scheduler is not Scheduler.PROCESSES:
            name = scheduler.value if isinstance(scheduler, Scheduler) else "a Dask scheduler"
            raise ConfigError(
                "workers: a number of processes goes with the 'processes' "
                f"scheduler, not with {name}"
            )
        if workers < 1:
            raise ConfigError(f"workers: expected a positive number of processes, got {workers}")
    return scheduler


@contextlib.contextmanager
def _dask_client(scheduler: Any) -> Iterator[Any]:
    """A connected :class:`distributed.Client`: ``scheduler`` itself, or one made for
    its address here (and closed at the end)."""
    if not isinstance(scheduler, str):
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


@contextlib.contextmanager
def open_pool(
    scheduler: Scheduler | str | Any, workers: int | None = None, progress: bool = False
) -> Iterator[Pool]:
    """The :class:`Pool` of a :func:`resolve_scheduler`'d scheduler.

    ``workers`` is the number of local processes of ``"processes"`` (required
    there); ``progress`` draws a progress bar over the steps of the tasks run in
    this process. On an exception (an interrupt) the executor is shut down at once,
    its queued tasks cancelled and its running ones stopped; otherwise it is shut
    down once its tasks are done.
    """
    with contextlib.ExitStack() as stack:
        if scheduler is Scheduler.SERIAL:
            pool = Pool(InProcessExecutor(), 1, steps_progress=progress)
        elif scheduler is Scheduler.PROCESSES:
            if workers is None:
                raise ConfigError("workers: the 'processes' scheduler needs a number of processes")
            pool = Pool(LocalProcessPool(workers), workers, ahead=workers)
        else:
            client = stack.enter_context(_dask_client(scheduler))
            # worker processes, not threads: CHOLMOD holds the GIL, a second thread
            # of one worker would wait for the first
            parallel = max(1, len(client.nthreads()))
            pool = Pool(client.get_executor(), parallel, ahead=parallel)
        try:
            yield pool
        except BaseException:
            pool.executor.shutdown(wait=False)
            raise
        pool.executor.shutdown(wait=True)


def run_batches(
    pool: Pool, batches: Sequence[Sequence[Case]]
) -> Iterator[tuple[int, list[Outcome]]]:
    """``(batch index, outcomes)`` of every batch, as they complete.

    At most ``pool.parallel + pool.ahead`` batches are submitted at a time; the next
    is submitted once one has come in and been handled by the caller. A task that
    raised fails its batch's cases: a local worker killed by the kernel breaks the
    pool and every pending batch ends here (the next run of the sweep reruns them);
    Dask raises ``KilledWorker`` after its retries.
    """
    queue = iter(enumerate(batches))
    pending: dict[cf.Future, int] = {}

    def submit_next() -> None:
        for i, batch in queue:
            configs = [c.config for c in batch]
            pending[pool.executor.submit(run_batch, configs, pool.steps_progress)] = i
            return

    for _ in range(pool.parallel + pool.ahead):
        submit_next()
    while pending:
        done, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
        for future in done:
            i = pending.pop(future)
            try:
                outcomes = future.result()
            except Exception as exc:  # noqa: BLE001 - the task's failure is the cases' data
                outcomes = [Outcome.failure(exc) for _ in batches[i]]
            yield i, outcomes
            submit_next()
