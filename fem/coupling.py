"""Nonlinear point couplings: a few scalar force laws acting on interpolated DOFs.

A coupling of ``nc`` points defines, at time ``t``, the *gaps*

    g_j = sum_a c_ja u[d_ja] + r_j(t),        j = 0 .. nc-1,

through a small, time-varying, sparse operator ``G`` (DOF numbers ``d`` and
coefficients ``c`` of shape ``(nc, k)``) and an offset ``r``. Each point carries a
scalar force ``F_j = F(g_j)`` that does work on ``g_j``, so its contribution to
the internal force vector is ``G^T F``. The wheel-rail contact is one such
coupling (``g`` is the Hertz compression), but this module knows nothing of it.

Integrators solve the ``nc``-dimensional nonlinear problem by Newton using the
Schur complement ``W = G A^{-1} G^T`` of the factorised effective matrix ``A``;
:class:`InverseColumns` caches the columns of ``A^{-1}`` the couplings need, so
moving coupling points cost no refactorisation and, amortised, less than one
solve per step.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import ConvergenceError, FemError
from .mirror import validate_mirror
from .solvers import Factor

__all__ = [
    "CouplingGeometry",
    "PointCoupling",
    "InverseColumns",
    "LookAhead",
    "Stateful",
    "scatter_coupling_force",
    "solve_gaps",
    "check_geometry",
]


@dataclass(frozen=True)
class CouplingGeometry:
    """Where the coupling points sit at one instant.

    Attributes
    ----------
    dofs : ndarray of int, shape (nc, k)
        Global DOFs entering each gap.
    coeffs : ndarray, shape (nc, k)
        Their coefficients (e.g. beam shape functions, -1 for a wheel).
    offset : ndarray, shape (nc,)
        Gap offset r(t) (e.g. the rail irregularity), in the units of ``g``.
    """

    dofs: np.ndarray
    coeffs: np.ndarray
    offset: np.ndarray

    def gaps(self, u: np.ndarray) -> np.ndarray:
        """g = G u + r, shape (nc,)."""
        return np.einsum("jk,jk->j", self.coeffs, u[self.dofs]) + self.offset


@runtime_checkable
class PointCoupling(Protocol):
    """What an integrator needs from a nonlinear point coupling."""

    def geometry(self, t: float) -> CouplingGeometry:
        """Operator G and offset r at time ``t`` (s)."""
        ...

    def force(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force ``F(g)`` and tangent ``dF/dg``, both shape (nc,)."""
        ...

    def reference_stiffness(self) -> np.ndarray:
        """A positive stiffness per point, shape (nc,), to regularise static solves."""
        ...


@runtime_checkable
class LookAhead(Protocol):
    """Optional for a :class:`PointCoupling`: the DOFs it will touch soon, so that an
    integrator computes their columns of ``A^{-1}`` in one batch ahead of need."""

    def upcoming_dofs(self, t: float) -> np.ndarray:
        """DOFs the coupling will involve from time ``t`` (s) on, shortly; shape (m,)."""
        ...


@runtime_checkable
class Stateful(Protocol):
    """Optional for a :class:`PointCoupling` that keeps state between calls (e.g. the
    starting point of an inner solve): a checkpoint saves it and a resumed run puts it
    back, so that the resumed steps repeat the uninterrupted ones bit for bit."""

    def state_dict(self) -> dict[str, np.ndarray]:
        """The state, as arrays (copies)."""
        ...

    def load_state_dict(self, state: Mapping[str, np.ndarray]) -> None:
        """Put back a state of :meth:`state_dict`."""
        ...


def scatter_coupling_force(ndofs: int, geom: CouplingGeometry, F: np.ndarray) -> np.ndarray:
    """The internal force vector ``G^T F``, shape (ndofs,)."""
    return np.bincount(
        geom.dofs.ravel(), weights=(geom.coeffs * F[:, None]).ravel(), minlength=ndofs
    )


class InverseColumns:
    """Cache of columns ``A^{-1} e_d`` of a factorised matrix.

    Columns are computed on demand, several at once (one multi-RHS solve), and
    kept in least-recently-used order within a memory budget. The columns of the
    last DOF set asked for are also kept side by side as a matrix ``Z`` (n, m):
    coupling points stay in one element for several steps, and then
    :meth:`block` and :meth:`combine` are one gather and one matrix-vector product.
    Several systems sharing ``A`` (:meth:`~railvti.fem.hht.HHT.step_many`) share the
    columns and keep one ``Z`` each, by ``slot``.

    A mirror symmetry of ``A`` halves the solves: with ``Q`` the signed permutation
    ``(Q u)[i] = s_i u[p_i]`` (``p`` an involution) and ``Q A Q^T = A``, the column
    of ``d`` is ``s_d Q A^{-1} e_{p_d}``, so of a DOF and its mirror image (the
    two rails under one axle) only one column is solved for.

    Parameters
    ----------
    factor : Factor
        Factorisation of ``A``.
    max_bytes : float
        Memory budget of the cache (bytes). At least 64 columns are kept.
    mirror : (ndarray of int, ndarray), optional
        ``(p, s)``, both shape (n,): a symmetry ``Q A Q^T = A`` as above (the
        caller guarantees it).
    """

    def __init__(self, factor: Factor, max_bytes: float = 4e9,
                 mirror: tuple[np.ndarray, np.ndarray] | None = None):  # fmt: skip
        self.factor = factor
        self.capacity = max(64, int(max_bytes // (8 * factor.n)))
        self._cols: OrderedDict[int, np.ndarray] = OrderedDict()
        self.misses = 0
        self.mirrored = 0
        self._mirror = None
        if mirror is not None:
            self._mirror = validate_mirror(mirror, factor.n)
        self._slots: dict[int, _Slot] = {}

    def _ensure(self, flat: list[int]) -> list[np.ndarray]:
        """The cached columns of ``flat`` (computing missing ones in one solve).

        A column's bits do not depend on which columns were asked for before, nor
        with it, so that a run resumed from a checkpoint with an empty cache
        recomputes the same numbers: of a DOF and its mirror image the lower one is
        always the one solved for, and the block of right-hand sides has an even
        width (padded with a zero column). Measured with OpenBLAS on one thread (as
        the integrator's steps run): a multi-RHS solve computes its columns in
        pairs, and a column solved in an odd-width block differs in its last bits
        (1e-26 of 1e-9) from the same column in an even-width one
        (``tests/test_checkpoint.py``)."""
        missing = [d for d in dict.fromkeys(flat) if d not in self._cols]
        if missing:
            self.misses += len(missing)
            images: list[int] = []
            if self._mirror is not None:
                p = self._mirror[0]
                images = [d for d in missing if p[d] < d]
                solve = [int(p[d]) for d in images if int(p[d]) not in self._cols]
                solve += [d for d in missing if p[d] >= d]
                missing = list(dict.fromkeys(solve))
            if missing:
                sol = self.factor.unit_columns(np.array(missing), len(missing) + len(missing) % 2)
                sol = np.asfortranarray(sol)
                for i, d in enumerate(missing):
                    # a copy: a view would keep the whole block alive past the budget
                    self._cols[d] = sol[:, i].copy()
            for d in images:
                p, sg = self._mirror
                self._cols[d] = sg[d] * sg * self._cols[int(p[d])][p]
            self.mirrored += len(images)
        cols = []
        for d in flat:
            self._cols.move_to_end(d)
            cols.append(self._cols[d])
        while len(self._cols) > self.capacity:
            self._cols.popitem(last=False)
        return cols

    def has(self, dofs, slot: int = 0) -> bool:
        """Whether every column of ``dofs`` is cached (``slot``: the system asking)."""
        d = np.asarray(dofs, dtype=np.int64).ravel()
        sl = self._slots.get(slot)
        if sl is not None and d.tobytes() == sl.key:  # the set of the last step
            return True
        return all(x in self._cols for x in d.tolist())

    def prefetch(self, dofs) -> None:
        """Compute the missing columns of ``dofs`` in one multi-RHS solve (at most
        :attr:`capacity` of them are kept)."""
        flat = list(dict.fromkeys(np.ravel(dofs).tolist()))[: self.capacity]
        self._ensure(flat)

    @property
    def n_slots(self) -> int:
        """Number of systems whose matrix of columns is kept."""
        return len(self._slots)

    def release(self, slot: int) -> None:
        """Drop the matrix ``Z`` of ``slot`` (the cached columns stay)."""
        self._slots.pop(slot, None)

    def _gather(self, dofs, slot: int) -> tuple[np.ndarray, np.ndarray]:
        """``(B, Z)`` of the flat DOF list: ``Z[:, j] = A^{-1} e_{d_j}``, ``B = Z[d]``."""
        d = np.asarray(dofs, dtype=np.int64).ravel()
        key = d.tobytes()
        sl = self._slots.setdefault(slot, _Slot())
        if key != sl.key:
            cols = self._ensure(d.tolist())
            # a wheel entering the next element changes a few of the m columns: Z
            # (column-major, so that a column is contiguous) is patched, not rebuilt
            if sl.d is not None and sl.d.shape == d.shape:
                changed = np.flatnonzero(d != sl.d)
            else:
                sl.Z = np.empty((self.factor.n, d.size), order="F")
                changed = np.arange(d.size)
            for j in changed:
                sl.Z[:, j] = cols[j]
            sl.B = sl.Z[d]
            sl.d = d
            sl.key = key
        return sl.B, sl.Z

    def block(self, dofs: np.ndarray, slot: int = 0) -> np.ndarray:
        """``A^{-1}[d_i, d_j]`` for the flat DOF list ``dofs``, shape (m, m), from the
        matrix of columns of system ``slot``."""
        return self._gather(dofs, slot)[0]

    def combine(self, dofs: np.ndarray, weights: np.ndarray, slot: int = 0) -> np.ndarray:
        """``sum_j w_j A^{-1} e_{d_j}``, shape (n,), from the matrix of system ``slot``."""
        return self._gather(dofs, slot)[1] @ np.ravel(weights)


@dataclass
class _Slot:
    """One system's matrix ``Z`` of the columns of its last DOF set (and ``B = Z[d]``)."""

    key: bytes | None = None
    d: np.ndarray | None = None
    Z: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    B: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))


def solve_gaps(
    g0: np.ndarray,
    W: np.ndarray,
    scale: float,
    law,
    g_start: np.ndarray,
    *,
    tol: float,
    max_iter: int = 50,
    shift: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Newton solve of ``g - g0 + scale W (F(g) - shift (g - g_s)) = 0`` for the gaps.

    Parameters
    ----------
    g0 : ndarray, shape (nc,)
        Gaps of the linear predictor (coupling forces removed).
    W : ndarray, shape (nc, nc)
        Schur complement ``G A^{-1} G^T``.
    scale : float
        Weight of the coupling force in the discrete equation (``1 + alpha`` in HHT).
    law : callable
        ``law(g) -> (F, dF)``.
    g_start : ndarray, shape (nc,)
        Initial guess.
    tol : float
        Convergence when ``max |residual| <= tol`` (units of ``g``).
    max_iter : int
        Iteration limit.
    shift : ndarray, shape (nc,), optional
        Regularising stiffness already contained in ``A`` (static solves):
        the equation becomes ``g - g0 + scale W (F(g) - shift g) = 0``, with
        ``g0`` computed accordingly by the caller.

    Returns
    -------
    g, F, iterations
    """
    g = np.array(g_start, dtype=float)
    k = np.zeros_like(g) if shift is None else shift
    nc = g.size
    eye = np.eye(nc)

    def residual(gg):
        F, dF = law(gg)
        return gg - g0 + scale * W @ (F - k * gg), F, dF

    R, F, dF = residual(g)
    for it in range(1, max_iter + 1):
        if np.max(np.abs(R)) <= tol:
            return g, F, it - 1
        J = eye + scale * W * (dF - k)[None, :]
        dg = np.linalg.solve(J, -R)
        # backtracking keeps Newton monotone when a point enters or leaves contact
        step, norm0 = 1.0, np.linalg.norm(R)
        while True:
            g_new = g + step * dg
            R_new, F_new, dF_new = residual(g_new)
            if np.linalg.norm(R_new) < norm0 or step < 1e-4:
                break
            step *= 0.5
        g, R, F, dF = g_new, R_new, F_new, dF_new
    if np.max(np.abs(R)) <= tol:
        return g, F, max_iter
    raise ConvergenceError(
        f"coupling Newton did not converge in {max_iter} iterations: "
        f"max |residual| = {np.max(np.abs(R)):.3e} > tol {tol:.1e}"
    )


def check_geometry(geom: CouplingGeometry, ndofs: int) -> None:
    """Raise :class:`FemError` unless ``geom``'s shapes agree and its DOFs lie in [0, ndofs)."""
    if geom.dofs.shape != geom.coeffs.shape or geom.dofs.shape[0] != geom.offset.shape[0]:
        raise FemError(
            f"coupling geometry shapes disagree: dofs {geom.dofs.shape}, "
            f"coeffs {geom.coeffs.shape}, offset {geom.offset.shape}"
        )
    if geom.dofs.size and (geom.dofs.min() < 0 or geom.dofs.max() >= ndofs):
        raise FemError(f"coupling DOFs outside [0, {ndofs})")
