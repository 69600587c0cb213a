"""Model reduction of damped second-order systems for frequency sweeps.

The steady-state response to a harmonic load ``f e^{i w t}`` of a system with
sparse symmetric mass, damping and stiffness ``M, C, K`` (shape (n, n)) is

    A(w) u(w) = f,        A(w) = K - w^2 M + i w C,

and the quantity of interest is one output ``h(w) = c^T u(w)``. A direct
sweep costs one sparse complex factorisation per frequency.
:func:`rational_krylov_model` replaces it by a Galerkin projection on a small
real basis ``V`` (shape (n, k), ``V^T V = I``),

    (Kr - w^2 Mr + i w Cr) y = fr,    Xr = V^T X V,  fr = V^T f,  u ~ V y,

built by the three steps below.

Hermite interpolation at complex shifts (rational Krylov)
---------------------------------------------------------
At a shift ``w_j`` the matrix ``A_j = A(w_j)`` is factorised once and the
Taylor coefficients of ``u`` about ``w_j``, ``u(w) = sum_m u_m (w - w_j)^m``,
follow from one solve each:

    A_j u_0 = f,    A_j u_m = (2 w_j M - i C) u_{m-1} + M u_{m-2}    (u_{-1} = 0),

(``A(w) = A_j - (w - w_j)(2 w_j M - i C) - (w - w_j)^2 M``). The real and
imaginary parts of ``u_0 .. u_{q-1}`` join the basis, so ``span V`` holds the
complex vectors themselves and the Galerkin model matches ``u`` and its first
``q - 1`` frequency derivatives at every shift (multipoint Pade or rational
Krylov projection [1]_, [2]_; the projection of the second-order matrices
keeps the second-order structure [3]_). A real basis keeps the reduced
matrices real and symmetric, and the model exact at ``-w_j`` too. When the
output is collocated with the load (``c`` proportional to ``f``), the
reduced output is a variational (stationary) approximation of the complex
symmetric form ``f^T A^{-1} f``, whose error is quadratic in the error of
``u``: ``2 q`` moments of ``h`` are matched [4]_.

Adaptive midpoint refinement
----------------------------
The initial shifts are uniform in ``sqrt(f)`` on ``[fmin, fmax]`` (denser at
low frequency, where the resonances of a structure on a soft foundation lie).
At the geometric midpoint ``sqrt(a b)`` of every interval ``[a, b]`` between
neighbouring shifts, where an interpolant is worst, the exact output is
computed (one more factorisation) and compared with the reduced one *before*
that solution is added to the basis; intervals with a relative output error
``>= tol`` are split at their midpoint and checked again. The error is
measured, not estimated; an interval passes when its midpoint error is below
``tol`` (greedy shift selection by the true error, cf. the adaptive rational
Arnoldi methods of [5]_). A budget ``max_shifts`` bounds the factorisations.

Schur sweep
-----------
The dense model is swept through a complex Schur form (:class:`SchurSweep`),
in the spirit of Laub's Hessenberg method for frequency responses [6]_:
with ``Mr = L L^T`` the first-order form ``(s I - A) x = b``, ``s = i w``,
``A = [[0, I], [-L^-1 Kr L^-T, -L^-1 Cr L^-T]]`` is reduced once to
``A = Z T Z^H`` (``T`` upper triangular, O(k^3)); each frequency is then one
triangular solve, O(k^2).

References
----------
.. [1] E. J. Grimme, *Krylov projection methods for model reduction*, PhD
   thesis, University of Illinois at Urbana-Champaign, 1997.
.. [2] A. Ruhe, "Rational Krylov algorithms for nonsymmetric eigenvalue
   problems. II. Matrix pairs", *Linear Algebra Appl.* 197-198 (1994) 283-295.
.. [3] Z. Bai, Y. Su, "Dimension reduction of large-scale second-order
   dynamical systems via a second-order Arnoldi method", *SIAM J. Sci.
   Comput.* 26 (2005) 1692-1709.
.. [4] R. W. Freund, "Krylov-subspace methods for reduced-order modeling in
   circuit simulation", *J. Comput. Appl. Math.* 123 (2000) 395-421.
.. [5] H.-J. Lee, C.-C. Chu, W.-S. Feng, "An adaptive-order rational Arnoldi
   method for model-order reductions of linear time-invariant systems",
   *Linear Algebra Appl.* 415 (2006) 235-261.
.. [6] A. J. Laub, "Efficient multivariable frequency response computations",
   *IEEE Trans. Automat. Control* 26 (1981) 407-408.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .errors import FemError, SolverError
from .solvers import Backend, factorize, fill_reducing_ordering

__all__ = ["ReductionStats", "ReducedModel", "SchurSweep", "rational_krylov_model"]

log = logging.getLogger(__name__)


@dataclass
class ReductionStats:
    """What :func:`rational_krylov_model` did and measured.

    Attributes
    ----------
    reduced_dofs : int
        Size ``m`` of the system the shifts factorise.
    shifts : int
        Complex factorisations (initial shifts plus checked midpoints).
    shift_hz : list of float
        Their frequencies (Hz), ascending.
    midpoint_errors : list of (float, float)
        ``(f, error)`` of every midpoint check (Hz, relative output error).
    max_error : float or None
        Largest error at the accepted midpoints; ``None`` when ``max_shifts``
        stopped the refinement with intervals left unchecked.
    nnz_lu : int
        Nonzeros of L + U of the largest complex factor.
    restriction_time_s : float
        Wall time the caller spent restricting a larger system to the one
        reduced (s; 0 when the system was reduced as given).
    factor_time_s : float
        Wall time of all complex factorisations (s).
    total_time_s : float
        Wall time of the whole reduction, restriction and factorisations
        included (s).
    """

    reduced_dofs: int
    shifts: int
    shift_hz: list
    midpoint_errors: list
    max_error: float | None
    nnz_lu: int
    restriction_time_s: float
    factor_time_s: float
    total_time_s: float

    @property
    def converged(self) -> bool:
        """Whether every interval met the tolerance within ``max_shifts``."""
        return self.max_error is not None


class SchurSweep:
    """Fast sweep of ``(Kr - w^2 Mr + i w Cr) y = fr`` via a complex Schur form.

    With ``Mr = L L^T`` and ``q = L^T y`` the first-order form
    ``s x = A x + b``, ``x = (q, s q)``, ``A = [[0, I], [-Kt, -Ct]]``,
    ``Kt = L^-1 Kr L^-T``, ``Ct = L^-1 Cr L^-T``, ``b = (0, L^-1 fr)``, ``s = i w``,
    is reduced once to ``A = Z T Z^H`` (``T`` upper triangular); each frequency
    is then one triangular solve, O(k^2) instead of O(k^3).

    Parameters
    ----------
    Kr, Mr, Cr : ndarray, shape (k, k)
        Reduced stiffness (N/m), mass (kg) and damping (N s/m); ``Mr``
        symmetric positive definite.
    fr : ndarray, shape (k,)
        Reduced load (N).

    Raises
    ------
    SolverError
        If ``Mr`` is not positive definite.
    """

    def __init__(self, Kr, Mr, Cr, fr):
        k = Kr.shape[0]
        try:
            L = np.linalg.cholesky(0.5 * (Mr + Mr.T))
        except np.linalg.LinAlgError as exc:
            raise SolverError(f"reduced mass matrix is not positive definite: {exc}") from exc
        Li = sla.solve_triangular(L, np.eye(k), lower=True)
        Kt, Ct = Li @ Kr @ Li.T, Li @ Cr @ Li.T
        A = np.block([[np.zeros((k, k)), np.eye(k)], [-Kt, -Ct]])
        self.T, self.Z = sla.schur(A, output="complex")
        self.b = self.Z.conj().T @ np.concatenate([np.zeros(k), Li @ fr])
        self.Li, self.k = Li, k

    def _z(self, frequencies) -> np.ndarray:
        n = self.T.shape[0]
        out = np.empty((n, len(frequencies)), complex)
        # s I - T differs between frequencies on the diagonal only: one matrix, refilled
        S = -self.T
        diag = np.diag_indices(n)
        t = np.diag(self.T).copy()
        for i, f in enumerate(frequencies):
            S[diag] = 2j * np.pi * f - t
            out[:, i] = sla.solve_triangular(S, self.b, check_finite=False)
        return out

    def output(self, c: np.ndarray, frequencies) -> np.ndarray:
        """Output ``c^T y`` at each frequency.

        Parameters
        ----------
        c : ndarray, shape (k,)
            Output vector in reduced coordinates.
        frequencies : array_like, shape (nf,)
            Frequencies (Hz).

        Returns
        -------
        ndarray, complex, shape (nf,)
        """
        cz = (self.Li @ c) @ self.Z[: self.k]
        return cz @ self._z(np.atleast_1d(np.asarray(frequencies, float)))


@dataclass
class ReducedModel:
    """Galerkin projection ``V^T (M, C, K) V`` of a system, for frequency sweeps.

    The reduced system may itself be the restriction ``T^T (M, C, K) T`` of a
    larger one to a subspace (e.g. of the fields with a symmetry); then the
    full field is ``u = T V y``. Only ``V`` (shape (m, k)) and the sparse
    ``T`` are stored, never the dense ``T V`` (shape (n, k)).

    Attributes
    ----------
    V : ndarray, shape (m, k)
        Orthonormal real basis in the coordinates of the reduced system.
    Mr, Cr, Kr : ndarray, shape (k, k)
        Projected mass (kg), damping (N s/m) and stiffness (N/m).
    fr : ndarray, shape (k,)
        Projected load (N).
    stats : ReductionStats
        Shifts, measured midpoint errors and times of the reduction.
    T : sparse matrix, shape (n, m), optional
        Embedding of the reduced system's coordinates in the full DOFs;
        ``None``: the identity (``n = m``).
    """

    V: np.ndarray
    Mr: np.ndarray
    Cr: np.ndarray
    Kr: np.ndarray
    fr: np.ndarray
    stats: ReductionStats
    T: sp.spmatrix | None = None

    @property
    def basis_size(self) -> int:
        """Number ``k`` of basis vectors."""
        return int(self.V.shape[1])

    @property
    def n_dofs(self) -> int:
        """Number ``n`` of full DOFs."""
        return int(self.V.shape[0] if self.T is None else self.T.shape[0])

    @cached_property
    def sweep(self) -> SchurSweep:
        """The Schur form of the reduced system (computed once, O(k^3))."""
        return SchurSweep(self.Kr, self.Mr, self.Cr, self.fr)

    def solve(self, frequency: float) -> np.ndarray:
        """Reduced coordinates ``y`` at ``frequency`` (Hz), complex, shape (k,);
        full field :meth:`field` ``(y)``."""
        w = 2.0 * np.pi * frequency
        return np.linalg.solve(self.Kr - w * w * self.Mr + 1j * w * self.Cr, self.fr)

    def field(self, y: np.ndarray) -> np.ndarray:
        """Full displacement ``T (V y)`` of reduced coordinates ``y``.

        Parameters
        ----------
        y : ndarray, shape (k,) or (k, p)
            Reduced coordinates, real or complex.

        Returns
        -------
        ndarray, shape (n,) or (n, p)
            Displacement (m per unit of the load), dtype of ``y``.
        """
        u = self.V @ y
        return u if self.T is None else self.T @ u

    def row(self, dof: int) -> np.ndarray:
        """Row ``(T V)[dof]`` of the full basis, shape (k,): ``u[dof] = row(dof) @ y``."""
        dof = int(dof)
        if not 0 <= dof < self.n_dofs:
            raise FemError(f"DOF {dof} out of range(0, {self.n_dofs})")
        if self.T is None:
            return self.V[dof].copy()
        return np.asarray(sp.csr_matrix(self.T[[dof]]) @ self.V).ravel()

    def output(self, c: np.ndarray) -> np.ndarray:
        """Reduced output vector ``V^T T^T c`` of a full output vector ``c``.

        Parameters
        ----------
        c : ndarray, shape (n,)
            Output vector on the full DOFs.

        Returns
        -------
        ndarray, shape (k,)
            ``c^T u = output(c) @ y``.
        """
        c = np.asarray(c)
        if c.shape != (self.n_dofs,):
            raise FemError(f"output vector must have shape ({self.n_dofs},), got {c.shape}")
        cs = c if self.T is None else self.T.T @ c
        return self.V.T @ cs

    def response(self, frequencies, dof: int) -> np.ndarray:
        """Complex displacement at one DOF over ``frequencies`` (Hz).

        Returns
        -------
        ndarray, complex, shape (nf,)
            Displacement (m per unit of the load).
        """
        return self.sweep.output(self.row(dof), np.asarray(frequencies, float))


def _orth(V: list[np.ndarray], W: np.ndarray, drop: float = 1e-10) -> np.ndarray:
    """Columns of ``W`` (shape (m, p)) orthonormalised against the blocks ``V``
    (shapes (m, k_i), orthonormal) and each other; columns whose remainder is
    below ``drop`` (relative to their norm) are dropped. Returns shape (m, p')."""
    W = np.array(W, dtype=float, copy=True)
    if W.ndim == 1:
        W = W[:, None]
    nrm0 = np.linalg.norm(W, axis=0)
    W /= np.maximum(nrm0, 1e-300)
    for _ in range(2):
        for Q in V:
            W -= Q @ (Q.T @ W)
    Q, R = np.linalg.qr(W)
    keep = np.abs(np.diag(R)) > drop
    Q = Q[:, keep]
    for _ in range(2):  # re-orthogonalise the kept columns
        for B in V:
            Q -= B @ (B.T @ Q)
        Q, _ = np.linalg.qr(Q)
    return Q


def rational_krylov_model(
    K,
    M,
    C,
    f: np.ndarray,
    c: np.ndarray,
    *,
    fmin: float = 1.0,
    fmax: float = 2000.0,
    n_initial: int = 12,
    n_moments: int = 6,
    tol: float = 1e-3,
    max_shifts: int = 80,
    ordering: np.ndarray | None = None,
) -> ReducedModel:
    """Reduced model by adaptive complex-shift rational Krylov (Hermite interpolation).

    See the module docstring for the method. The returned model has ``T = None``
    (its DOFs are those of ``K``).

    Parameters
    ----------
    K, M, C : sparse matrices, shape (m, m)
        Symmetric stiffness (N/m), mass (kg, positive definite) and damping (N s/m).
    f : ndarray, shape (m,)
        Load vector (N).
    c : ndarray, shape (m,)
        Output vector of the error test: the output is ``c^T u``.
    fmin, fmax : float
        Frequency band (Hz), ``0 < fmin < fmax``.
    n_initial : int
        Initial number of shifts (>= 2), uniform in ``sqrt(f)``.
    n_moments : int
        Taylor coefficients per shift (>= 1; ``2 n_moments`` real basis vectors).
    tol : float
        Relative output error accepted at the interval midpoints.
    max_shifts : int
        Limit on the number of factorisations (a warning is logged when hit).
    ordering : ndarray of int, shape (m,), optional
        Fill-reducing permutation for the complex factors (default:
        :func:`~railvti.fem.solvers.fill_reducing_ordering` of ``K``).

    Returns
    -------
    ReducedModel

    Raises
    ------
    FemError
        On inconsistent shapes or parameters.
    """
    t0 = time.perf_counter()
    K, M, C = (sp.csc_matrix(X) for X in (K, M, C))
    fs, cs = np.asarray(f), np.asarray(c)
    _check_reduction_inputs(K, M, C, fs, cs, fmin, fmax, n_initial, n_moments, tol, max_shifts)
    shifts = _ShiftSolver(
        K, M, C, fs, n_moments, fill_reducing_ordering(K) if ordering is None else ordering
    )
    basis = _ProjectedBasis((K, M, C))
    nodes = list(np.linspace(np.sqrt(fmin), np.sqrt(fmax), n_initial) ** 2)
    for fr in nodes:
        basis.add(shifts.moments(fr))
    errors, worst, converged = _refine(basis, shifts, nodes, fs, cs, tol, max_shifts)
    V, (Kr, Mr, Cr) = basis.result()
    stats = ReductionStats(
        reduced_dofs=int(K.shape[0]),
        shifts=len(nodes),
        shift_hz=sorted(float(x) for x in nodes),
        midpoint_errors=sorted(errors),
        max_error=float(worst) if converged else None,
        nnz_lu=shifts.nnz_lu,
        restriction_time_s=0.0,
        factor_time_s=shifts.factor_time_s,
        total_time_s=time.perf_counter() - t0,
    )
    return ReducedModel(V, Mr, Cr, Kr, V.T @ fs, stats)


def _check_reduction_inputs(K, M, C, fs, cs, fmin, fmax, n_initial, n_moments, tol, max_shifts):
    """Raise :class:`FemError` on inconsistent shapes or parameters."""
    m = K.shape[0]
    if K.shape != (m, m) or M.shape != K.shape or C.shape != K.shape:
        raise FemError(f"K, M, C must be square of one shape, got {K.shape}, {M.shape}, {C.shape}")
    if fs.shape != (m,) or cs.shape != (m,):
        raise FemError(
            f"load and output vectors must have shape ({m},), got {fs.shape} and {cs.shape}"
        )
    if not 0.0 < fmin < fmax:
        raise FemError(f"need 0 < fmin < fmax, got {fmin}, {fmax}")
    if n_initial < 2 or n_moments < 1 or max_shifts < n_initial or not tol > 0.0:
        raise FemError(
            f"need n_initial >= 2, n_moments >= 1, max_shifts >= n_initial and "
            f"tol > 0, got {n_initial}, {n_moments}, {max_shifts}, {tol}"
        )


class _ShiftSolver:
    """The exact response at a shift: one complex factorisation, its Taylor coefficients.

    Keeps the factorisations' time and largest fill for :class:`ReductionStats`.
    """

    def __init__(self, K, M, C, f: np.ndarray, n_moments: int, ordering: np.ndarray):
        self.K, self.M, self.C, self.f = K, M, C, f
        self.n_moments, self.ordering = n_moments, ordering
        self.factor_time_s = 0.0
        self.nnz_lu = 0

    def moments(self, frequency: float) -> list[np.ndarray]:
        """``u_0 .. u_{q-1}`` about ``w_j = 2 pi frequency``, each shape (m,), complex."""
        K, M, C = self.K, self.M, self.C
        w = 2 * np.pi * frequency
        t1 = time.perf_counter()
        F = factorize(K - (w * w) * M + (1j * w) * C, Backend.SUPERLU, ordering=self.ordering)
        self.factor_time_s += time.perf_counter() - t1
        self.nnz_lu = max(self.nnz_lu, F.nnz_factor())
        # A_j u_m = (2 w_j M - i C) u_{m-1} + M u_{m-2}
        us = [F.solve(self.f)]
        prev = np.zeros_like(us[0])
        for _ in range(self.n_moments - 1):
            nxt = F.solve((2 * w) * (M @ us[-1]) - 1j * (C @ us[-1]) + M @ prev)
            prev = us[-1]
            us.append(nxt)
        return us


class _ProjectedBasis:
    """An orthonormal real basis ``V`` grown by blocks, with ``V^T B V`` of each matrix.

    ``V`` lives in one column-major buffer grown by doubling, so that it is
    orthogonalised against and projected with in place, never held twice; only the
    new columns are multiplied when a block joins (incremental projection).
    """

    def __init__(self, matrices: tuple):
        self.matrices = matrices
        self.m = matrices[0].shape[0]
        self._V = np.empty((self.m, 64), order="F")
        self.k = 0
        self._reduced = [np.zeros((0, 0)) for _ in matrices]

    @property
    def V(self) -> np.ndarray:
        """The basis, shape (m, k): a view of the buffer."""
        return self._V[:, : self.k]

    def add(self, us: list[np.ndarray]) -> None:
        """Add the real and imaginary parts of complex vectors ``us`` (each shape (m,))."""
        U = np.column_stack(us)
        q = _orth([self.V], np.concatenate([U.real, U.imag], axis=1))
        p = q.shape[1]
        if not p:
            return
        if self.k + p > self._V.shape[1]:
            grown = np.empty((self.m, max(2 * self._V.shape[1], self.k + p)), order="F")
            grown[:, : self.k] = self.V
            self._V = grown
        V0 = self.V
        for i, B in enumerate(self.matrices):
            Bq = B @ q
            cq = V0.T @ Bq
            self._reduced[i] = np.block([[self._reduced[i], cq], [cq.T, q.T @ Bq]])
        self._V[:, self.k : self.k + p] = q
        self.k += p

    def reduced(self) -> list[np.ndarray]:
        """``V^T B V`` of each matrix, symmetrised, shape (k, k)."""
        return [0.5 * (B + B.T) for B in self._reduced]

    def output(self, f: np.ndarray, c: np.ndarray, frequencies) -> np.ndarray:
        """The reduced model's output ``c^T u`` at ``frequencies`` (Hz), complex."""
        Kr, Mr, Cr = self.reduced()
        return SchurSweep(Kr, Mr, Cr, self.V.T @ f).output(self.V.T @ c, frequencies)

    def result(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """The basis without the buffer's spare columns, and the reduced matrices."""
        return self.V.copy(order="F"), self.reduced()


def _refine(
    basis: _ProjectedBasis,
    shifts: _ShiftSolver,
    nodes: list[float],
    fs: np.ndarray,
    cs: np.ndarray,
    tol: float,
    max_shifts: int,
) -> tuple[list[tuple[float, float]], float, bool]:
    """Adaptive midpoint refinement (module docstring): add shifts until every interval's
    midpoint error is below ``tol`` or the budget is spent.

    Appends the new shifts to ``nodes``; returns the midpoint errors ``[(Hz, error)]``,
    the largest error that passed, and whether every interval passed.
    """
    intervals = list(zip(nodes[:-1], nodes[1:], strict=True))
    errors: list[tuple[float, float]] = []
    worst = 0.0
    converged = True
    while intervals:
        room = max(max_shifts - len(nodes), 0)
        if room < len(intervals):
            # every midpoint costs a factorisation: check only what the budget allows
            log.warning(
                "reduced model: max_shifts = %d reached with %d intervals unchecked",
                max_shifts,
                len(intervals) - room,
            )
            converged = False
            intervals = intervals[:room]
            if not intervals:
                break
        mids = [np.sqrt(a * b) for a, b in intervals]
        Hr = basis.output(fs, cs, mids)
        nxt = []
        for (a, b), fm, hr in zip(intervals, mids, Hr, strict=True):
            us = shifts.moments(fm)
            he = cs @ us[0]
            if he != 0:
                err = float(abs(hr - he) / abs(he))
            else:  # an output node at this frequency: only an exact zero passes
                err = 0.0 if hr == 0 else float("inf")
            errors.append((float(fm), err))
            worst = max(worst, err) if err < tol else worst
            log.info(
                "reduced model: %.1f Hz, output error %.2e (%d shifts)", fm, err, len(nodes) + 1
            )
            basis.add(us)
            nodes.append(fm)
            if err >= tol:
                nxt += [(a, fm), (fm, b)]
        intervals = nxt if converged else []
    return errors, worst, converged
