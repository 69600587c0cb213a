"""Benchmarks of railvti: ``python -m benchmarks`` runs them all.

Each benchmark module exposes ``main(argv=None, small=False) -> dict`` and
reports wall times both in seconds and as a ratio to a fixed numpy/scipy
baseline workload timed in the same process (:func:`baseline_seconds`), so that
results from different machines can be compared.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = [
    "baseline_seconds",
    "best_time",
    "machine_info",
    "write_json",
    "RESULTS_DIR",
    "BENCHMARKS",
]

#: default output directory of ``python -m benchmarks``
RESULTS_DIR = Path(__file__).resolve().parent / "results"

#: benchmark module names, run in this order
BENCHMARKS = (
    "bench_core",
    "bench_2d",
    "bench_3d",
    "bench_passage3d",
    "bench_batch",
    "bench_widths",
)


def best_time(fn, repeat: int) -> float:
    """Shortest wall time (s) of ``repeat`` calls of ``fn``."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def baseline_seconds(repeat: int = 5) -> float:
    """Best-of-``repeat`` time (s) of a fixed reference workload.

    The workload is 200 products of a 20 000 x 20 000 tridiagonal sparse matrix
    with a vector plus 20 solves with its SuperLU factor: single-threaded,
    memory-bound sparse algebra like a time step of the 2D model (dense LAPACK
    is avoided: its thread pool makes timings erratic on a shared machine).
    """
    n = 20_000
    A = sp.diags([-np.ones(n - 1), 2.5 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
    lu = spla.splu(A)
    x = np.linspace(0.0, 1.0, n)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(200):
            y = A @ x
        for _ in range(20):
            y = lu.solve(x)
        best = min(best, time.perf_counter() - t0)
    assert y.shape == (n,)
    return best


def machine_info() -> dict:
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "processor": platform.processor(),
    }


def write_json(path: str | Path, data: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        json.dump(data, fh, indent=2, default=float)
    return path
