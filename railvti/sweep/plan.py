"""How a sweep's cases are dealt into batches, and how many run at once on this machine.

Cases that share an assembled system and the integration parameters
(:func:`railvti.model.system_key`, :func:`railvti.analysis.transient.integration_key`)
run as one batch on one factor (:func:`railvti.analysis.transient.simulate_many`).
:func:`plan_batches` groups them, splits the 3D track's groups while fewer batches
than run at once would leave workers idle, and deals each group's cases to its
batches by their number of steps so that the batches last about as long.
:func:`local_workers` is the default number of local processes: the CPUs this
process may use and, on the 3D track, no more than the batches that fit in the
available memory (:data:`BATCH_MEMORY_3D` each).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from ..config import ModelKind, RunConfig
from ..errors import ConfigError
from .study import Case

__all__ = ["DEFAULT_BATCH_3D", "BATCH_MEMORY_3D", "plan_batches", "local_workers"]

#: largest batch on the 3D track: the paper's 27 cases of one pair (9 speeds, 3 profiles)
DEFAULT_BATCH_3D = 27

#: memory (bytes) a local worker needs for a batch on the 3D track: a ``default``
#: batch (a factor, the 4 GB budget of cached columns, the cases' states) peaked at
#: 5.8 GB with 9 cases and 6.3 GB with 13 and 14 (the paper's 3D sweep on two
#: workers), with room for the model's assembly and a finer mesh
BATCH_MEMORY_3D = 10e9


def _batch_key(config: RunConfig) -> tuple:
    from ..analysis.transient import integration_key
    from ..model import system_key

    return system_key(config), integration_key(config)


def _relative_steps(config: RunConfig) -> float:
    """An estimate of a case's steps, to order the cases of one batch group: the
    track's length less both end margins over the speed. The group shares the track,
    the vehicle and ``dt``, so this orders the cases as their steps do when they share
    ``end_margin`` too (and nearly so otherwise: the wheel base, which this leaves
    out, shortens every case's travel alike)."""
    from ..model import track_length

    return (track_length(config) - 2 * config.simulation.end_margin) / config.speed_kmh


def _on_3d_track(case: Case) -> bool:
    return case.config.track_kind is ModelKind.THREE_D


def plan_batches(
    cases: Sequence[Case], batch_size: int | None = None, parallel: int = 1
) -> list[list[Case]]:
    """Group cases that share an assembled system and the integration parameters into
    batches of at most ``batch_size`` (default: :data:`DEFAULT_BATCH_3D` on the 3D
    track, one on the 2D track).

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
    caps = [batch_size or (DEFAULT_BATCH_3D if _on_3d_track(m[0]) else 1) for m in members]
    counts = [-(-len(m) // cap) for m, cap in zip(members, caps)]
    # the 3D track's batches are what keeps the workers busy (a 2D case takes ~2 s):
    # they are split while there are fewer of them than run at once
    heavy = [i for i, m in enumerate(members) if _on_3d_track(m[0])]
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


def local_workers(cases: Sequence[Case]) -> int:
    """Default local processes for ``cases``: the CPUs, and on the 3D track no more
    than the batches that fit in the available memory together
    (:data:`BATCH_MEMORY_3D`)."""
    cpus = _cpus()
    if not any(_on_3d_track(c) for c in cases):
        return cpus
    return max(1, min(cpus, int(_available_memory() // BATCH_MEMORY_3D)))
