"""Sparse assembly with a sparsity pattern built once and refilled.

:class:`Pattern` maps a batch of element matrices ``(E, nd, nd)`` with their
DOF arrays ``(E, nd)`` onto the ``data`` array of a CSC matrix. The index map
is computed once; :meth:`Pattern.assemble` then costs one ``np.bincount``.
One :class:`Pattern` takes several element groups (rail beams, pads,
hexahedra, ...), so M, C and K of a model share one pattern and can be
added by adding their ``data`` arrays.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from .errors import FemError

__all__ = [
    "Pattern",
    "ElementGroup",
    "GroupMatrices",
    "assemble_system",
]


class ElementGroup:
    """DOF connectivity of a batch of like elements.

    Parameters
    ----------
    dofs : array_like of int, shape (E, nd)
        Global DOF numbers of each element's local DOFs. Entries ``< 0``
        mark DOFs that do not exist (e.g. a spring to ground); their rows and
        columns are dropped.
    name : str
        Label used in error messages and for per-group damping.
    """

    def __init__(self, dofs, name: str = "group"):
        d = np.asarray(dofs, dtype=np.int64)
        if d.ndim != 2:
            raise FemError(f"element group {name!r}: dofs must be (E, nd), got shape {d.shape}")
        self.dofs = d
        self.name = name

    @property
    def n_elements(self) -> int:
        return self.dofs.shape[0]

    @property
    def nd(self) -> int:
        return self.dofs.shape[1]


class Pattern:
    """CSC sparsity pattern of a union of element groups.

    Parameters
    ----------
    ndofs : int
        Matrix size.
    groups : sequence of ElementGroup
        Element groups whose local matrices will be scattered.
    """

    def __init__(self, ndofs: int, groups: Sequence[ElementGroup]):
        self.ndofs = n = int(ndofs)
        self.groups = list(groups)
        for g in self.groups:
            if g.dofs.size and g.dofs.max() >= n:
                raise FemError(
                    f"element group {g.name!r} references DOF {g.dofs.max()} >= ndofs {n}"
                )
        # keys c * n + r of every (row, col) entry; large groups whose DOFs come in
        # node blocks (ux, uy, uz, ...) are keyed per node pair, 1/nc^2 of the work
        plans = [_plan(g, n) for g in self.groups]
        keys = [p.keys for p in plans]
        diag = np.arange(n, dtype=np.int64)
        keys.append(diag * (n + 1))
        allk = np.concatenate(keys)
        uniq = _sorted_unique(allk[allk >= 0])
        self.nnz = uniq.size
        self.indices = (uniq % n).astype(np.int32)
        self.indptr = np.searchsorted(uniq // n, np.arange(n + 1)).astype(np.int32)
        self._maps = [p.positions(uniq) for p in plans]
        self._all_valid = [bool(np.all(m >= 0)) for m in self._maps]

    def group_index(self, group: ElementGroup | str) -> int:
        for i, g in enumerate(self.groups):
            if g is group or g.name == group:
                return i
        raise FemError(f"element group {group!r} is not part of this pattern")

    def scatter(self, group, Ke, out: np.ndarray | None = None) -> np.ndarray:
        """Add element matrices of one group into a ``data`` array.

        Parameters
        ----------
        group : ElementGroup or str
            The group the matrices belong to.
        Ke : ndarray, shape (E, nd, nd)
            Element matrices.
        out : ndarray, shape (nnz,), optional
            Accumulator; a new zero array when omitted.
        """
        i = self.group_index(group)
        m = self._maps[i]
        Ke = np.asarray(Ke, dtype=float)
        if Ke.shape != m.shape:
            raise FemError(
                f"group {self.groups[i].name!r}: element matrices must have shape "
                f"{m.shape}, got {Ke.shape}"
            )
        if out is None:
            out = np.zeros(self.nnz)
        if self._all_valid[i]:
            out += np.bincount(m.ravel(), weights=Ke.ravel(), minlength=self.nnz)
        else:
            valid = m >= 0
            out += np.bincount(m[valid], weights=Ke[valid], minlength=self.nnz)
        return out

    def assemble(self, contributions) -> sp.csc_matrix:
        """Assemble ``{group: Ke}`` (or a sequence of pairs) into a CSC matrix."""
        items = contributions.items() if hasattr(contributions, "items") else contributions
        data = np.zeros(self.nnz)
        for group, Ke in items:
            self.scatter(group, Ke, out=data)
        return self.matrix(data)

    def matrix(self, data: np.ndarray) -> sp.csc_matrix:
        """A CSC matrix on this pattern with the given ``data``."""
        if data.shape != (self.nnz,):
            raise FemError(f"data must have shape ({self.nnz},), got {data.shape}")
        return sp.csc_matrix(
            (data, self.indices.copy(), self.indptr.copy()), shape=(self.ndofs, self.ndofs)
        )


class _DofPlan:
    """Scatter plan of a group keyed entry by entry."""

    def __init__(self, g: ElementGroup, n: int):
        d = g.dofs
        r = np.broadcast_to(d[:, :, None], (g.n_elements, g.nd, g.nd))
        c = np.broadcast_to(d[:, None, :], (g.n_elements, g.nd, g.nd))
        self.keys = np.where((r >= 0) & (c >= 0), c * n + r, -1).ravel()
        self.shape = (g.n_elements, g.nd, g.nd)

    def positions(self, uniq: np.ndarray) -> np.ndarray:
        pos = np.searchsorted(uniq, self.keys)
        pos[self.keys < 0] = -1
        return pos.reshape(self.shape)


class _NodePlan:
    """Scatter plan of a group whose DOFs come in blocks of ``nc`` per node."""

    def __init__(self, g: ElementGroup, n: int, nc: int):
        E, nd = g.dofs.shape
        nn = nd // nc
        base = g.dofs.reshape(E, nn, nc)[:, :, 0]
        pair = base[:, None, :] * n + base[:, :, None]  # (E, row node, col node)
        upair, self.inv = np.unique(pair.ravel(), return_inverse=True)
        cb, ra = upair // n, upair % n
        k = np.arange(nc)
        # (pair, row comp, col comp) -> key
        self.keys = (
            (cb[:, None, None] + k[None, None, :]) * n + (ra[:, None, None] + k[None, :, None])
        ).ravel()
        self.E, self.nn, self.nc, self.npair = E, nn, nc, upair.size

    def positions(self, uniq: np.ndarray) -> np.ndarray:
        E, nn, nc = self.E, self.nn, self.nc
        P = np.searchsorted(uniq, self.keys).reshape(self.npair, nc, nc)
        m = P[self.inv.reshape(E, nn, nn)]  # (E, a, b, ka, kb)
        return m.transpose(0, 1, 3, 2, 4).reshape(E, nn * nc, nn * nc)


def _sorted_unique(a: np.ndarray) -> np.ndarray:
    # an explicit sort: NumPy 2's hash-based np.unique is several times slower
    # on tens of millions of int64 keys
    a = np.sort(a)
    if a.size == 0:
        return a
    keep = np.empty(a.size, dtype=bool)
    keep[0] = True
    np.not_equal(a[1:], a[:-1], out=keep[1:])
    return a[keep]


def _plan(g: ElementGroup, n: int):
    d = g.dofs
    E, nd = d.shape
    if E * nd * nd >= 200_000 and d.size and d.min() >= 0:
        for nc in (6, 3, 2):
            if nd % nc == 0 and nd > nc:
                blk = d.reshape(E, nd // nc, nc)
                if np.array_equal(blk, blk[:, :, :1] + np.arange(nc)):
                    return _NodePlan(g, n, nc)
    return _DofPlan(g, n)


class GroupMatrices:
    """Element matrices of one group: any of stiffness ``K``, damping ``C``, mass ``M``.

    Parameters
    ----------
    group : ElementGroup
        Connectivity.
    K, C, M : ndarray, shape (E, nd, nd) or (U, nd, nd), optional
        Element matrices (SI).
    index : ndarray of int, shape (E,), optional
        Element ``e`` uses matrix ``index[e]`` of ``K``, ``C``, ``M``, which then hold
        only the ``U`` distinct matrices of a mesh with congruent elements
        (:func:`railvti.fem.congruence.unique_elements`).
    rayleigh : (float, float), optional
        ``(alpha, beta)`` when ``C = alpha M + beta K`` for every element of the group
        (Rayleigh damping): an integrator may then take the group's share of ``C u``
        from ``M u`` and ``K u`` (:class:`railvti.fem.hht.RayleighSplit`).
    """

    def __init__(
        self,
        group: ElementGroup,
        K=None,
        C=None,
        M=None,
        index=None,
        rayleigh: tuple[float, float] | None = None,
    ):
        self.group = group
        self.K, self.C, self.M = K, C, M
        self.rayleigh = None if rayleigh is None else (float(rayleigh[0]), float(rayleigh[1]))
        self.index = None if index is None else np.asarray(index, dtype=np.int64)
        if self.index is not None and self.index.shape != (group.n_elements,):
            raise FemError(
                f"group {group.name!r}: index must have shape "
                f"({group.n_elements},), got {self.index.shape}"
            )

    def element_matrices(self, name: str) -> np.ndarray | None:
        """The ``(E, nd, nd)`` matrices ``name`` (``"K"``, ``"C"`` or ``"M"``), or None."""
        Ke = getattr(self, name)
        if Ke is None or self.index is None:
            return Ke
        return np.asarray(Ke)[self.index]


def assemble_system(ndofs: int, parts: Sequence[GroupMatrices]):
    """Assemble M, C, K of several groups on one shared pattern.

    Returns
    -------
    M, C, K : scipy.sparse.csc_matrix, shape (ndofs, ndofs)
    pattern : Pattern
    """
    pattern = Pattern(ndofs, [p.group for p in parts])
    data = {name: np.zeros(pattern.nnz) for name in ("M", "C", "K")}
    for p in parts:
        for name in ("M", "C", "K"):
            Ke = p.element_matrices(name)
            if Ke is not None:
                pattern.scatter(p.group, Ke, out=data[name])
                del Ke  # one (E, nd, nd) array at a time
    return pattern.matrix(data["M"]), pattern.matrix(data["C"]), pattern.matrix(data["K"]), pattern
