"""The process's heap during a run: freed memory kept for reuse (glibc's malloc).

A step of a 3D run allocates and frees tens of MB of vectors (each system's new
state, the solve's blocks). glibc serves an allocation above ``M_MMAP_THRESHOLD``
with a fresh ``mmap`` and returns the top of its heap to the system above
``M_TRIM_THRESHOLD``: memory that comes back is page-faulted in and zeroed by the
kernel at every step. Both thresholds normally rise on their own with the sizes
freed, but setting either one (as Dask's nanny does for its workers,
``MALLOC_TRIM_THRESHOLD_=65536``) fixes them for the process. Measured on the 90 m
3D ``default`` track, 14 cases in lockstep: 936 ms per step under Dask's setting
(70 s of system time in 192 s, 12.5 M page faults) against 590 ms with the
thresholds below (24 s, 1.7 M). A sweep's batches set them
(:func:`railvti.sweep.run_batch`, in the processes it runs them in, Dask's workers
among them); a run in a process whose environment sets neither keeps glibc's own
rising thresholds.

Dask's ``distributed.nanny.pre-spawn-environ`` sets a worker's environment only
where its nanny runs, in that machine's configuration, and a sweep connects to
workers that already run: the batch sets the thresholds itself, one way for every
executor (Dask's workers, the local pool's processes, the serial one).
"""

from __future__ import annotations

import ctypes
import logging
import os

__all__ = ["MMAP_THRESHOLD", "TRIM_THRESHOLD", "retain_freed_memory"]

log = logging.getLogger(__name__)

#: bytes from which glibc maps an allocation on its own: its upper limit on 64-bit
#: systems (``HEAP_MAX_SIZE / 2``); a (n, k) block of the 3D track up to k = 16
MMAP_THRESHOLD = 32 * 1024 * 1024
#: free bytes at the top of the heap that glibc keeps rather than return
TRIM_THRESHOLD = 1024 * 1024 * 1024

# mallopt's parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3


def retain_freed_memory() -> bool:
    """Set glibc's malloc to keep freed memory for reuse, for the rest of the process.

    Sets ``M_MMAP_THRESHOLD`` to :data:`MMAP_THRESHOLD` and ``M_TRIM_THRESHOLD`` to
    :data:`TRIM_THRESHOLD` (``mallopt``), replacing what the environment set
    (``MALLOC_TRIM_THRESHOLD_``) and glibc's own adjustment of both. The process's
    resident memory then stays near its peak rather than fall back between steps
    (Dask pauses a worker at 80 % of its memory limit: size the limit to the peak,
    ``docs/guide/sweep.md``). Elsewhere than glibc (macOS, musl) it does nothing.

    Returns
    -------
    bool
        Whether the thresholds were set.
    """
    try:
        glibc = os.confstr("CS_GNU_LIBC_VERSION")
    except (ValueError, OSError):  # not a name this system knows
        glibc = None
    if not glibc:
        return False
    try:
        mallopt = ctypes.CDLL(None).mallopt  # the process's own C library
        # both or neither: set the trim threshold only once the mmap one took
        ok = (
            mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD) == 1
            and mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD) == 1
        )
    except (OSError, AttributeError) as exc:
        log.debug("malloc thresholds left as they are: %s", exc)
        return False
    if ok:
        log.info(
            "malloc: freed memory kept for reuse (mmap threshold %d MiB, trim threshold %d MiB)",
            MMAP_THRESHOLD >> 20,
            TRIM_THRESHOLD >> 20,
        )
    return ok
