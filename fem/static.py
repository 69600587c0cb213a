"""Static equilibrium K u + G^T F(G u + r) = f, with optional nonlinear couplings.

Without a coupling this is one factorisation and one solve. With one, DOFs
held only by the coupling (a wheel resting on a rail) make ``K`` singular, so
the coupling's reference stiffness ``k`` is added to the matrix,

    (K + G^T k G) u = f - G^T [F(g) - k (g - r)],

which is the same equation, and the ``nc`` gaps are found by Newton on the
Schur complement ``W = G (K + G^T k G)^{-1} G^T``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .coupling import PointCoupling, check_geometry, solve_gaps
from .errors import FemError
from .solvers import Backend, factorize

__all__ = ["StaticSolution", "StaticSolver", "solve_static"]


@dataclass(frozen=True)
class StaticSolution:
    """Result of :func:`solve_static`.

    Attributes
    ----------
    u : ndarray, shape (n,)
        Displacements.
    coupling_force : ndarray, shape (nc,)
        Coupling forces F (empty without coupling).
    gaps : ndarray, shape (nc,)
        Gaps g at equilibrium.
    iterations : int
        Newton iterations.
    """

    u: np.ndarray
    coupling_force: np.ndarray
    gaps: np.ndarray
    iterations: int


def solve_static(
    K,
    f: np.ndarray,
    coupling: PointCoupling | None = None,
    t: float = 0.0,
    *,
    backend: Backend | str = Backend.AUTO,
    tol: float = 1e-13,
    max_iter: int = 100,
) -> StaticSolution:
    """Solve the static problem.

    Parameters
    ----------
    K : sparse matrix, shape (n, n)
        Stiffness, positive definite once the coupling stiffness is added.
    f : ndarray, shape (n,)
        Load (N).
    coupling : PointCoupling, optional
        Nonlinear point coupling, evaluated at time ``t``.
    tol : float
        Absolute tolerance on the gap residual.
    """
    return StaticSolver(K, coupling, t, backend=backend).solve(
        f, coupling, t, tol=tol, max_iter=max_iter
    )


def _operator(geom, n: int) -> sp.csc_matrix:
    """``G`` of a coupling geometry, shape (nc, n)."""
    nc, k = geom.dofs.shape
    rows = np.repeat(np.arange(nc), k)
    return sp.csc_matrix((geom.coeffs.ravel(), (rows, geom.dofs.ravel())), shape=(nc, n))


#: where to look when a stiffness matrix is singular or indefinite
_HINT = "a body or DOF without support (a rigid-body motion), or a zero or negative stiffness"


class StaticSolver:
    """Static equilibria of one stiffness with a coupling at several instants, on one factor.

    The matrix factorised is ``K_0 = K + G_0^T k G_0`` with the coupling's
    operator ``G_0`` at ``t0`` (the regularisation of :func:`solve_static`). At
    another instant, or for another coupling of the same kind (the same wheels
    at another speed), the coupling points have moved: the regularised matrix
    ``K_t = K + G^T k G`` differs from ``K_0`` by the rank-``2 nc`` term
    ``U C U^T``, ``U = [G^T, G_0^T]``, ``C = diag(k, -k_0)``, and the
    Sherman-Morrison-Woodbury formula

        K_t^{-1} = K_0^{-1} - Y (C^{-1} + U^T Y)^{-1} Y^T,    Y = K_0^{-1} U,

    solves with ``K_t`` at the cost of one multi-RHS solve of ``K_0`` with the
    ``1 + nc`` right-hand sides ``[f, G^T]`` and dense ``2 nc`` algebra, instead of a
    factorisation. ``C^{-1} + U^T Y`` is non-singular whenever ``K_t`` is (the
    coupling holds what ``K`` leaves free). A moving start needs the equilibria at
    ``-dt, 0, +dt``; a batch of cases on one track needs them for every case.

    Parameters
    ----------
    K : sparse matrix, shape (n, n)
    coupling : PointCoupling, optional
        The coupling whose geometry at ``t0`` regularises ``K``.
    t0 : float
        Its instant (s).
    backend : Backend
    """

    def __init__(
        self,
        K,
        coupling: PointCoupling | None = None,
        t0: float = 0.0,
        *,
        backend: Backend | str = Backend.AUTO,
    ):
        self.K = sp.csc_matrix(K)
        self.n = self.K.shape[0]
        self._geom0 = None
        if coupling is None:
            self.factor = factorize(self.K, backend, name="the stiffness matrix K", hint=_HINT)
            return
        geom = coupling.geometry(t0)
        check_geometry(geom, self.n)
        self._geom0 = geom
        self._k0 = np.asarray(coupling.reference_stiffness(), dtype=float)
        self._G0 = _operator(geom, self.n)
        self.factor = factorize(
            (self.K + self._G0.T @ sp.diags(self._k0) @ self._G0).tocsc(),
            backend,
            name="the stiffness matrix K with the coupling's reference springs",
            hint=_HINT,
        )
        self._Z0: np.ndarray | None = None  # K_0^{-1} G_0^T, on first need

    def _same_points(self, geom) -> bool:
        g0 = self._geom0
        return (
            g0 is not None
            and g0.dofs.shape == geom.dofs.shape
            and np.array_equal(g0.dofs, geom.dofs)
            and np.array_equal(g0.coeffs, geom.coeffs)
        )

    def solve(
        self,
        f: np.ndarray,
        coupling: PointCoupling | None = None,
        t: float = 0.0,
        *,
        tol: float = 1e-13,
        max_iter: int = 100,
    ) -> StaticSolution:
        """Equilibrium ``K u + G^T F(G u + r) = f`` with ``coupling`` at ``t`` (s).

        Parameters
        ----------
        f : ndarray, shape (n,)
            Load (N).
        coupling : PointCoupling, optional
            Required if the solver was built with one (it may be another object of
            the same kind, e.g. the same wheels at another speed).
        tol, max_iter
            Newton tolerance on the gaps and iteration limit.
        """
        f = np.asarray(f, dtype=float)
        if f.shape != (self.n,):
            raise FemError(f"load must have shape ({self.n},), got {f.shape}")
        if (coupling is None) != (self._geom0 is None):
            raise FemError(
                "StaticSolver: solve with a coupling exactly when the solver was built with one"
            )
        if coupling is None:
            return StaticSolution(self.factor.solve(f), np.zeros(0), np.zeros(0), 0)
        geom = coupling.geometry(t)
        check_geometry(geom, self.n)
        kref = np.asarray(coupling.reference_stiffness(), dtype=float)
        G = _operator(geom, self.n)
        if self._same_points(geom) and np.array_equal(kref, self._k0):
            uf = self.factor.solve(f)
            Z = self.factor.solve(G.T.toarray())  # (n, nc)
        else:
            uf, Z = self._woodbury(f, G, kref)
        W = G @ Z
        r = geom.offset
        # unknown g; the regularised equation in terms of g reads
        # g - (G uf + r) + W (F(g) - k (g - r)) = 0  ->  shift k, g0 = G uf + r - W k r;
        # g0 is also the solution for the linear law F = k g, the starting guess
        g0 = G @ uf + r - W @ (kref * r)
        g, F, it = solve_gaps(
            g0, W, 1.0, coupling.force, g0, tol=tol, max_iter=max_iter, shift=kref
        )
        u = uf - Z @ (F - kref * (g - r))
        return StaticSolution(u, F, g, it)

    def _woodbury(self, f: np.ndarray, G: sp.csc_matrix, k: np.ndarray):
        """``K_t^{-1} f`` and ``K_t^{-1} G^T`` for ``K_t = K + G^T k G``."""
        nc = G.shape[0]
        if self._Z0 is None:
            self._Z0 = self.factor.solve(self._G0.T.toarray())
        X = self.factor.solve(np.column_stack([f, G.T.toarray()]))  # (n, 1 + nc)
        Y = np.column_stack([X[:, 1:], self._Z0])  # K_0^{-1} U, (n, 2 nc)
        U = sp.vstack([G, self._G0]).tocsr()  # U^T, (2 nc, n)
        Cinv = np.diag(np.concatenate([1.0 / k, -1.0 / self._k0]))
        S = Cinv + U @ Y
        X = X - Y @ np.linalg.solve(S, U @ X)
        return X[:, 0], X[:, 1 : 1 + nc]
