"""One-dimensional node distributions for structured, graded meshes.

A structured mesh is a tensor product of 1D node lists. This module builds
those lists: uniform or geometrically graded segments (cell sizes
``h, h q, h q^2, ...``) and their concatenation into one strictly monotone
list of node coordinates.
"""

from __future__ import annotations

import numpy as np
from railvti.fem.errors import FemError
from scipy.optimize import brentq

__all__ = [
    "uniform_nodes",
    "geometric_nodes",
    "growth_for_first_size",
    "join_segments",
]


def uniform_nodes(start: float, stop: float, n: int) -> np.ndarray:
    """``n`` equal cells from ``start`` to ``stop``.

    Returns
    -------
    ndarray, shape (n + 1,)
        Node coordinates, ``start`` and ``stop`` included (same unit as input).
    """
    return geometric_nodes(start, stop, n, 1.0)


def geometric_nodes(start: float, stop: float, n: int, growth: float = 1.0) -> np.ndarray:
    """``n`` cells from ``start`` to ``stop`` with geometric size growth.

    Cell ``k`` (counted from ``start``) has size ``h growth**k``; ``h`` is
    chosen so that the sizes add up to ``stop - start``. ``growth > 1``
    coarsens towards ``stop``, ``growth < 1`` refines towards it.
    ``stop < start`` is allowed (decreasing coordinates).

    Parameters
    ----------
    start, stop : float
        Segment end points.
    n : int
        Number of cells, ``n >= 1``.
    growth : float
        Ratio of consecutive cell sizes, ``> 0``.

    Returns
    -------
    ndarray, shape (n + 1,)
        Node coordinates; the end points are reproduced exactly.
    """
    if int(n) != n or n < 1:
        raise FemError(f"need an integer number of cells >= 1, got {n!r}")
    if not growth > 0:
        raise FemError(f"growth ratio must be > 0, got {growth!r}")
    if start == stop:
        raise FemError(f"empty segment [{start}, {stop}]")
    sizes = np.asarray(growth, dtype=float) ** np.arange(int(n))
    t = np.concatenate([[0.0], np.cumsum(sizes)])
    t /= t[-1]
    nodes = start + (stop - start) * t
    nodes[-1] = stop
    return nodes


def growth_for_first_size(length: float, n: int, first: float) -> float:
    """Growth ratio ``q`` such that ``n`` cells starting at size ``first`` span ``length``.

    Solves ``first (q**n - 1) / (q - 1) = length`` for ``q``.

    Parameters
    ----------
    length : float
        Segment length (> 0).
    n : int
        Number of cells (>= 1).
    first : float
        Size of the first cell, ``0 < first <= length``.

    Returns
    -------
    float
        Growth ratio (1 for a uniform division).
    """
    if length <= 0 or first <= 0 or first > length or n < 1:
        raise FemError(f"need 0 < first <= length and n >= 1, got {first=}, {length=}, {n=}")
    if n == 1:
        return 1.0
    target = length / first

    def f(q: float) -> float:
        if abs(q - 1.0) < 1e-12:
            return n - target
        return (q**n - 1.0) / (q - 1.0) - target

    if abs(f(1.0)) < 1e-12:
        return 1.0
    lo, hi = (1.0, 2.0) if f(1.0) < 0 else (1e-6, 1.0)
    while f(hi) < 0:
        hi *= 2.0
    return float(brentq(f, lo, hi, xtol=1e-14))


def join_segments(*segments: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Concatenate node lists that share their end points.

    Parameters
    ----------
    *segments : ndarray
        1D node lists; each must start where the previous one ends (within
        ``tol`` times the overall extent).
    tol : float
        Relative tolerance of the joints.

    Returns
    -------
    ndarray
        One strictly increasing or strictly decreasing list of nodes.
    """
    if not segments:
        raise FemError("join_segments needs at least one segment")
    parts = [np.asarray(segments[0], dtype=float)]
    extent = max(float(np.ptp(np.asarray(s, dtype=float))) for s in segments) or 1.0
    for s in segments[1:]:
        s = np.asarray(s, dtype=float)
        if abs(s[0] - parts[-1][-1]) > tol * extent:
            raise FemError(f"segments do not join: {parts[-1][-1]} != {s[0]}")
        parts.append(s[1:])
    nodes = np.concatenate(parts)
    d = np.diff(nodes)
    if not (np.all(d > 0) or np.all(d < 0)):
        raise FemError("joined node list is not strictly monotone")
    return nodes
