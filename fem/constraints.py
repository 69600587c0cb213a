"""Constraints: Dirichlet conditions by elimination, and linear ties.

Prescribed DOFs ``u_c = g`` are removed from the system: with the free set
``f``, ``K_ff u_f = b_f - K_fc g``. :class:`Elimination` keeps the index maps
so that reduced vectors expand back to full ones.

Linear ties ``u_s = sum_k w_sk u_mk`` (hanging nodes of a non-conforming mesh)
are applied on the full numbering by :func:`tie_matrix` and
:func:`apply_ties`: ``A -> Q^T A Q`` with ``Q`` the identity but on the tied
rows, so that the tied DOFs drop out of the equations and ``Q u`` restores them.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import FemError

__all__ = ["Elimination", "tie_matrix", "apply_ties"]


class Elimination:
    """Eliminate prescribed DOFs from matrices and vectors.

    Parameters
    ----------
    ndofs : int
        Size of the full system.
    fixed : array_like of int
        Prescribed DOFs (duplicates allowed).
    values : array_like, optional
        Prescribed values (same length as ``fixed``; default zeros).
    """

    def __init__(self, ndofs: int, fixed, values=None):
        fixed = np.asarray(fixed, dtype=np.int64).ravel()
        if fixed.size and (fixed.min() < 0 or fixed.max() >= ndofs):
            raise FemError(f"fixed DOFs must lie in [0, {ndofs})")
        vals = np.zeros(fixed.size) if values is None else np.asarray(values, float).ravel()
        if vals.shape != fixed.shape:
            raise FemError(f"{fixed.size} fixed DOFs but {vals.size} prescribed values")
        self.ndofs = int(ndofs)
        self.fixed, idx = np.unique(fixed, return_index=True)
        self.values = vals[idx]
        mask = np.ones(ndofs, dtype=bool)
        mask[self.fixed] = False
        self.free = np.flatnonzero(mask)

    def matrix(self, A) -> sp.csc_matrix:
        """The free-free block ``A_ff``."""
        A = sp.csc_matrix(A)
        return A[self.free][:, self.free].tocsc()

    def rhs(self, A, b: np.ndarray) -> np.ndarray:
        """``b_f - A_fc g``."""
        A = sp.csc_matrix(A)
        b = np.asarray(b)
        if not np.iscomplexobj(b):
            b = b.astype(float)  # integer loads; complex (harmonic) loads keep their phase
        return b[self.free] - A[self.free][:, self.fixed] @ self.values

    def reduce(self, v: np.ndarray) -> np.ndarray:
        """Restrict a full vector (or the leading axis of an array) to the free DOFs."""
        return np.asarray(v)[self.free]

    def expand(self, uf: np.ndarray) -> np.ndarray:
        """Full vector from free values, with the prescribed values inserted."""
        uf = np.asarray(uf)
        u = np.zeros((self.ndofs,) + uf.shape[1:], dtype=uf.dtype)
        u[self.free] = uf
        u[self.fixed] = self.values.reshape((-1,) + (1,) * (uf.ndim - 1))
        return u


def tie_matrix(ndofs: int, tied, masters, weights) -> sp.csr_matrix:
    """``Q`` with ``(Q u)_s = sum_k weights[s, k] u[masters[s, k]]`` on the tied DOFs.

    Parameters
    ----------
    ndofs : int
        Size of the system.
    tied : array_like of int, shape (H,)
        Tied (slave) DOFs, distinct.
    masters : array_like of int, shape (H, k)
        DOFs each tied DOF follows; none of them may be tied itself.
    weights : array_like, shape (H, k)
        Interpolation weights (for a partition of unity they sum to 1 per row).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (ndofs, ndofs)
        Identity on the untied rows.
    """
    tied = np.asarray(tied, dtype=np.int64).ravel()
    masters = np.asarray(masters, dtype=np.int64).reshape(tied.size, -1)
    weights = np.asarray(weights, dtype=float).reshape(masters.shape)
    if np.unique(tied).size != tied.size:
        raise FemError("a DOF is tied twice")
    if np.isin(masters, tied).any():
        raise FemError("a master DOF is tied itself; ties must not chain")
    keep = np.ones(ndofs, dtype=bool)
    keep[tied] = False
    ident = np.flatnonzero(keep)
    rows = np.concatenate([ident, np.repeat(tied, masters.shape[1])])
    cols = np.concatenate([ident, masters.ravel()])
    vals = np.concatenate([np.ones(ident.size), weights.ravel()])
    return sp.csr_matrix((vals, (rows, cols)), shape=(ndofs, ndofs))


def apply_ties(Q: sp.csr_matrix, A, tied, diagonal: float = 0.0) -> sp.csc_matrix:
    """``Q^T A Q``, plus ``diagonal`` on the (then empty) rows and columns of ``tied``.

    A positive ``diagonal`` in the stiffness keeps the system regular: each tied
    DOF becomes an independent equation ``d u_s = 0`` (zero load on it), and
    ``Q u`` fills it in afterwards.
    """
    # Q^T of a CSR Q is CSC, so Q^T (A Q) multiplies CSC by CSC: one conversion of Q,
    # none of A (CSC from the assembly)
    out = sp.csr_matrix(Q).T @ (sp.csc_matrix(A) @ sp.csc_matrix(Q))
    if diagonal:
        d = np.zeros(Q.shape[0])
        d[np.asarray(tied, dtype=np.int64).ravel()] = diagonal
        out = out + sp.diags(d)
    return out.tocsc()
