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

__all__ = ["StaticSolution", "solve_static"]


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
    K = sp.csc_matrix(K)
    n = K.shape[0]
    f = np.asarray(f, dtype=float)
    if f.shape != (n,):
        raise FemError(f"load must have shape ({n},), got {f.shape}")
    if coupling is None:
        u = factorize(K, backend).solve(f)
        return StaticSolution(u, np.zeros(0), np.zeros(0), 0)
    geom = coupling.geometry(t)
    check_geometry(geom, n)
    kref = np.asarray(coupling.reference_stiffness(), dtype=float)
    nc, k = geom.dofs.shape
    rows = np.repeat(np.arange(nc), k)
    G = sp.csc_matrix((geom.coeffs.ravel(), (rows, geom.dofs.ravel())), shape=(nc, n))
    Kreg = (K + G.T @ sp.diags(kref) @ G).tocsc()
    fac = factorize(Kreg, backend)
    uf = fac.solve(f)
    Z = fac.solve(G.T.toarray())  # (n, nc)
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
