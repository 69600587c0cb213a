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
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .errors import ConvergenceError, FemError
from .kernels import subtract_gathered
from .solvers import Factor

__all__ = [
    "CouplingGeometry",
    "PointCoupling",
    "InverseColumns",
    "Extent",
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
class Extent(Protocol):
    """Optional for a :class:`PointCoupling` whose DOFs are known ahead (wheels moving
    along a rail; fixed points): an integrator computes their columns of ``A^{-1}``
    in batches, all it can before the first step and the next stretch's ahead of need.
    """

    def extent_dofs(self, t: float) -> np.ndarray:
        """DOFs the coupling will involve from time ``t`` (s) on before it reaches DOFs
        it has never involved (e.g. all the rail between a train's last and first
        wheel); shape (m,)."""
        ...

    def upcoming_dofs(self, t: float) -> np.ndarray:
        """DOFs the coupling will involve from time ``t`` (s) on, shortly; shape (m,)."""
        ...


def scatter_coupling_force(ndofs: int, geom: CouplingGeometry, F: np.ndarray) -> np.ndarray:
    """The internal force vector ``G^T F``, shape (ndofs,)."""
    return np.bincount(
        geom.dofs.ravel(), weights=(geom.coeffs * F[:, None]).ravel(), minlength=ndofs
    )


#: the width of a block of unit right-hand sides is a multiple of this (see
#: :meth:`InverseColumns._ensure`)
BLOCK = 4


class InverseColumns:
    """Cache of columns ``A^{-1} e_d`` of a factorised matrix, kept by the parts of
    the factor's inverse.

    A factor's inverse is a sum of parts, ``A^{-1} = sum_h T_h F_h^{-1} T_h^T``, each
    ``T_h`` with at most one nonzero per row (:attr:`Factor.parts
    <railvti.fem.solvers.Factor.parts>`): one part, ``T = I``, for a plain factor;
    the symmetric and the antisymmetric half for a mirror-symmetric matrix
    (:class:`~railvti.fem.mirror.MirrorFactor`). With ``T_h^T e_d = w_h[d]
    e_{c_h[d]}``,

        A^{-1} e_d = sum_h w_h[d] T_h y_h[c_h[d]],     y_h[c] = F_h^{-1} e_c,

    and the cache keeps the part columns ``y_h[c]``. Of a mirror pair (the two rails
    under one axle) both DOFs have the same ``c_h``, so their columns share one
    solve and one copy in memory; a DOF on the mirror plane (a wheelset's vertical
    motion) has a column in one half only.

    Columns are computed on demand, several at once (one multi-RHS solve per part),
    and kept in least-recently-used order within a memory budget. The part columns of
    the last DOF set asked for are also kept side by side, one matrix ``Z_h`` per
    part: coupling points stay in one element for several steps, and then
    :meth:`block` is one gather and :meth:`combine` one matrix-vector product per
    part and the map ``T_h``. Several systems sharing ``A``
    (:meth:`~railvti.fem.hht.HHT.step_many`) share the columns and keep their own
    ``Z_h``, by ``slot``.

    Parameters
    ----------
    factor : Factor
        Factorisation of ``A``.
    max_bytes : float
        Memory budget of the cache (bytes). At least 64 columns of ``n`` doubles
        are kept.

    Attributes
    ----------
    capacity : int
        The budget in columns of ``n`` doubles.
    misses : int
        Part columns solved for (zero padding not counted).
    mirrored : int
        DOFs whose columns were all there when first asked for, solved for another
        DOF with the same part columns (its mirror image).
    """

    def __init__(self, factor: Factor, max_bytes: float = 4e9):
        self.factor = factor
        self.parts = factor.parts
        self.capacity = max(64, int(max_bytes // (8 * factor.n)))
        self._budget = self.capacity * factor.n  # doubles
        self._stored = 0
        self._cols: OrderedDict[tuple[int, int], np.ndarray] = OrderedDict()
        self._served: set[int] = set()
        self.misses = 0
        self.mirrored = 0
        self._slots: dict[int, _Slot] = {}

    def _keys(self, d: np.ndarray) -> list[list[int]]:
        """Per part, the indices ``c_h[d]`` the DOFs ``d`` need, first occurrences in order."""
        keys = []
        for part in self.parts:
            c, w = part.entries(d)
            keys.append(list(dict.fromkeys(c[w != 0.0].tolist())))
        return keys

    def _ensure(self, d: np.ndarray, keys: list[list[int]] | None = None) -> None:
        """Compute the missing part columns of the DOFs ``d`` (one solve per part);
        ``keys``: their :meth:`_keys`, if known.

        A column's bits do not depend on which columns were asked for before, nor
        with it, so that a run resumed from a checkpoint with an empty cache
        recomputes the same numbers: each is the solution for a unit vector of its
        part, and the block of right-hand sides has a width that is a multiple of
        :data:`BLOCK` (padded with zero columns). Measured with OpenBLAS on one thread
        (as the integrator's steps run), a column's last bits (1e-26 of 1e-9) depend
        on how the solve groups the columns of a block: a supernodal CHOLMOD factor in
        pairs, a simplicial one in fours (``tests/test_checkpoint.py``,
        ``tests/test_coupling.py``)."""
        keys = self._keys(d) if keys is None else keys
        new = np.array(
            [x for x in dict.fromkeys(d.tolist()) if x not in self._served], dtype=np.int64
        )
        if new.size:
            self._served.update(new.tolist())
            # a new DOF is mirrored if its part columns were there, or were solved for
            # a new DOF before it (its image) in this call
            ok = np.ones(new.size, dtype=bool)
            for h, part in enumerate(self.parts):
                col, w = part.entries(new)
                on = np.flatnonzero(w != 0.0)
                first = np.zeros(new.size, dtype=bool)
                first[on[np.unique(col[on], return_index=True)[1]]] = True
                cached = np.zeros(new.size, dtype=bool)
                cached[on] = [(h, x) in self._cols for x in col[on].tolist()]
                ok &= ~first | cached
            self.mirrored += int(np.count_nonzero(ok))
        for h, (part, cs) in enumerate(zip(self.parts, keys)):
            missing = [c for c in cs if (h, c) not in self._cols]
            if missing:
                self.misses += len(missing)
                width = len(missing) + (-len(missing)) % BLOCK
                Y = np.asfortranarray(
                    self.factor.part_columns(h, np.array(missing, dtype=np.int64), width)
                )
                for i, c in enumerate(missing):
                    # a copy: a view would keep the whole block alive past the budget
                    self._cols[(h, c)] = Y[:, i].copy()
                self._stored += len(missing) * part.m
            for c in cs:
                self._cols.move_to_end((h, c))
        while self._stored > self._budget and len(self._cols) > sum(map(len, keys)):
            (h, _), y = self._cols.popitem(last=False)
            self._stored -= y.size

    def fits(self, dofs) -> bool:
        """Whether the columns of ``dofs`` fit in the budget together."""
        d = np.asarray(dofs, dtype=np.int64).ravel()
        return sum(len(cs) * part.m for part, cs in zip(self.parts, self._keys(d))) <= self._budget

    def has(self, dofs, slot: int = 0) -> bool:
        """Whether every column of ``dofs`` is cached (``slot``: the system asking)."""
        d = np.asarray(dofs, dtype=np.int64).ravel()
        sl = self._slots.get(slot)
        if sl is not None and d.tobytes() == sl.key:  # the set of the last step
            return True
        return all((h, c) in self._cols for h, cs in enumerate(self._keys(d)) for c in cs)

    def prefetch(self, dofs) -> None:
        """Compute the missing columns of ``dofs`` in one multi-RHS solve per part: all
        of them if they fit in the budget together (:meth:`fits`), else the first
        :attr:`capacity` DOFs."""
        flat = np.array(list(dict.fromkeys(np.ravel(dofs).tolist())), dtype=np.int64)
        self._ensure(flat if self.fits(flat) else flat[: self.capacity])

    @property
    def n_slots(self) -> int:
        """Number of systems whose matrices of columns are kept."""
        return len(self._slots)

    def release(self, slot: int) -> None:
        """Drop the matrices ``Z_h`` of ``slot`` (the cached columns stay)."""
        self._slots.pop(slot, None)

    def _gather(self, dofs, slot: int) -> _Slot:
        """The slot of ``slot`` with its ``Z_h`` and ``B = A^{-1}[d, d]`` for the flat DOF
        list ``dofs``."""
        d = np.asarray(dofs, dtype=np.int64).ravel()
        key = d.tobytes()
        sl = self._slots.setdefault(slot, _Slot())
        if key == sl.key:
            return sl
        keys = self._keys(d)
        self._ensure(d, keys)
        if len(sl.Z) != len(self.parts):
            sl.Z = [np.empty((part.m, 0), order="F") for part in self.parts]
            sl.keys = [[] for _ in self.parts]
        B = np.zeros((d.size, d.size))
        sl.cols, sl.w = [], []
        for h, (part, cs) in enumerate(zip(self.parts, keys)):
            # the columns in the order of first use in d, whatever came before: the
            # sums of combine() then round alike in a run resumed with a fresh cache
            if len(cs) != sl.Z[h].shape[1]:
                sl.Z[h] = np.empty((part.m, len(cs)), order="F")
                fill = list(enumerate(cs))
            else:
                # a wheel entering the next element changes a few of the columns: Z_h
                # (column-major, so that a column is contiguous) is patched, not rebuilt
                fill = [(j, c) for j, (c, old) in enumerate(zip(cs, sl.keys[h])) if c != old]
            for j, c in fill:
                sl.Z[h][:, j] = self._cols[(h, c)]
            pos = {c: j for j, c in enumerate(cs)}
            col, w = part.entries(d)
            # the column of Z_h that holds each DOF's part column
            z = np.array([pos.get(x, 0) for x in col.tolist()], dtype=np.int64)
            sl.cols.append(z)
            sl.w.append(w)
            # A^{-1}[d_i, d_j] = sum_h w_h[d_i] w_h[d_j] y_h[c_h[d_j]][c_h[d_i]]
            if len(cs):
                B += np.outer(w, w) * sl.Z[h][col][:, z]
        sl.B, sl.key, sl.keys = B, key, keys
        return sl

    def block(self, dofs: np.ndarray, slot: int = 0) -> np.ndarray:
        """``A^{-1}[d_i, d_j]`` for the flat DOF list ``dofs``, shape (m, m), from the
        matrices of columns of system ``slot``."""
        return self._gather(dofs, slot).B

    def combine(self, dofs: np.ndarray, weights: np.ndarray, slot: int = 0) -> np.ndarray:
        """``sum_j w_j A^{-1} e_{d_j}``, shape (n,), from the matrices of system ``slot``:
        ``sum_h T_h Z_h z_h`` with ``z_h`` the weights summed per column of ``Z_h``."""
        out = None
        for part, y in self._part_sums(dofs, weights, slot):
            out = part.expand(y, out)
        return np.zeros(self.factor.n) if out is None else out

    def subtract(
        self, u: np.ndarray, dofs: np.ndarray, weights: np.ndarray, scale: float, slot: int = 0
    ) -> None:
        """``u -= scale`` :meth:`combine` ``(dofs, weights, slot)``, in place: one pass
        over ``u`` (a step's correction of its predictor by the coupling forces)."""
        gathered = []
        for part, y in self._part_sums(dofs, weights, slot):
            if part.col is None:
                u -= scale * y
            else:
                gathered.append((y, part.col, part.weight))
        subtract_gathered(u, scale, gathered)

    def _part_sums(self, dofs, weights, slot: int):
        """``(part, Z_h z_h)`` of each part with columns for ``dofs``, ``z_h`` the weights
        summed per column of ``Z_h``: ``combine`` is ``sum_h T_h Z_h z_h``."""
        sl = self._gather(dofs, slot)
        wt = np.ravel(weights)
        for part, Z, j, w in zip(self.parts, sl.Z, sl.cols, sl.w):
            if Z.shape[1]:
                yield part, Z @ np.bincount(j, weights=wt * w, minlength=Z.shape[1])


@dataclass
class _Slot:
    """One system's matrices ``Z_h`` of the part columns of its last DOF set (``key``,
    its bytes): ``keys[h]`` lists the indices ``c`` of the columns of ``Z_h``, ``cols[h]`` and
    ``w[h]`` give each DOF's column and weight, ``B = A^{-1}[d, d]``."""

    key: bytes | None = None
    Z: list[np.ndarray] = field(default_factory=list)
    keys: list[list[int]] = field(default_factory=list)
    cols: list[np.ndarray] = field(default_factory=list)
    w: list[np.ndarray] = field(default_factory=list)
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
