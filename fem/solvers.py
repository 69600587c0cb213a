"""Sparse direct solvers behind one interface: factorise once, solve many.

CHOLMOD (scikit-sparse, the ``cholmod`` extra) is the default for real symmetric
positive definite matrices, with its fill-reducing ordering. SciPy's SuperLU is the
fallback when scikit-sparse is missing (logged once per process as a warning that
names the cost, :data:`SUPERLU_COST`, and the cure, :data:`CHOLMOD_INSTALL`) and
the solver for complex or indefinite systems such as the dynamic stiffness
K - w^2 M + i w C.
A sweep over many frequencies orders the sparsity pattern once
(:func:`fill_reducing_ordering`) and hands that permutation to every SuperLU
factorisation.
"""

from __future__ import annotations

import enum
import functools
import logging
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .errors import FemError, SolverError
from .kernels import check_output

__all__ = [
    "Backend",
    "Factor",
    "InversePart",
    "factorize",
    "fill_reducing_ordering",
    "cholmod_available",
    "CHOLMOD_INSTALL",
    "SUPERLU_COST",
]

log = logging.getLogger(__name__)

try:  # pragma: no cover - depends on the machine
    from sksparse import cholmod as _cholmod
except ImportError:  # pragma: no cover
    _cholmod = None

#: how to install CHOLMOD: the ``cholmod`` extra, whose scikit-sparse builds against
#: SuiteSparse >= 7; SuiteSparse 5.x and 6.x need the last release that builds on them
CHOLMOD_INSTALL = (
    "pip install 'railvti[cholmod]' (SuiteSparse 7 or later; with SuiteSparse 5.x or "
    "6.x: pip install 'railvti[cholmod]' scikit-sparse==0.4.16, as scripts/install.sh does)"
)

#: what the SuperLU fallback costs against CHOLMOD, measured on the HHT effective matrix
#: of the 3D ``coarse`` mesh (18 468 DOFs, 2 cores; docs/benchmarks.md, "Sparse solvers")
SUPERLU_COST = (
    "on the 3D coarse mesh it fills 2.9x as much memory, factorises 1.4-2.0x and solves "
    "2.0-2.1x (9 right-hand sides: 2.8-4.3x) as slowly as CHOLMOD"
)


def cholmod_available() -> bool:
    """Whether scikit-sparse's CHOLMOD can be used (``Backend.AUTO`` picks it for real
    symmetric positive definite matrices)."""
    return _cholmod is not None


@functools.cache
def _log_fallback() -> None:
    """Say once per process that SuperLU stands in for CHOLMOD, what it costs and the cure."""
    log.warning(
        "scikit-sparse (CHOLMOD) is not installed: factorising with SuperLU, which is "
        "slower: %s. Install CHOLMOD: %s",
        SUPERLU_COST,
        CHOLMOD_INSTALL,
    )


class Backend(enum.Enum):
    """Direct-solver back-ends."""

    AUTO = "auto"
    CHOLMOD = "cholmod"
    SUPERLU = "superlu"


@dataclass(frozen=True, eq=False)
class InversePart:
    """One term ``T F^{-1} T^T`` of a factor's inverse ``A^{-1} = sum_h T_h F_h^{-1} T_h^T``.

    ``T`` (n, m) has at most one nonzero per row: row ``i`` holds ``weight[i]`` in
    column ``col[i]`` (``weight[i] = 0``: an empty row), so ``T^T e_i`` is one entry
    and ``T y`` a scaled gather, ``(T y)[i] = weight[i] y[col[i]]``.

    Attributes
    ----------
    m : int
        Size of the part's matrix ``F = T^T A T``.
    col : ndarray of int64, shape (n,), or None
        Column of each row's nonzero; ``None`` for ``T = I`` (then ``m = n``).
    weight : ndarray, shape (n,), or None
        Its value; ``None`` for ``T = I``.
    """

    m: int
    col: np.ndarray | None = None
    weight: np.ndarray | None = None

    def entries(self, dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(col[d], weight[d])`` of the DOFs ``d``, shapes (k,): ``T^T e_d`` is
        ``weight[d] e_{col[d]}``."""
        if self.col is None or self.weight is None:  # both or neither: T = I
            return dofs, np.ones(dofs.shape)
        return self.col[dofs], self.weight[dofs]

    def expand(self, y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``T y`` for ``y`` of shape (m,), shape (n,); added into ``out`` if given (for
        ``T = I`` and no ``out``, ``y`` itself)."""
        if self.col is None:
            return y if out is None else np.add(out, y, out=out)
        x = np.take(y, self.col)
        x *= self.weight
        return x if out is None else np.add(out, x, out=out)


class Factor:
    """A factorised sparse matrix; call :meth:`solve` any number of times.

    Attributes
    ----------
    backend : Backend
        The back-end that produced the factor.
    n : int
        Matrix size.
    factor_time : float
        Wall time of the factorisation (s).
    n_solves : int or float
        Number of right-hand-side columns solved so far (a float for a
        :class:`~railvti.fem.mirror.MirrorFactor`, which counts a column of one
        half as half a solve).
    solve_time : float
        Accumulated wall time in :meth:`solve` (s).
    fills_out : bool
        Whether :meth:`solve` writes its ``out`` directly rather than copying its
        solution into it (class attribute).
    """

    #: whether :meth:`solve` writes ``out`` directly (here no: the back-ends allocate
    #: their solution, which is then copied)
    fills_out = False

    def __init__(
        self,
        backend: Backend,
        n: int,
        impl,
        dtype,
        factor_time: float,
        perm: np.ndarray | None = None,
    ):
        self.backend = backend
        self.n = n
        self._impl = impl
        self._perm = perm
        self.dtype = dtype
        self.factor_time = factor_time
        self.n_solves = 0
        self.solve_time = 0.0

    def _rhs(self, b) -> np.ndarray:
        """``b`` as an array, refused unless it has ``n`` rows."""
        b = np.asarray(b)
        if b.shape[0] != self.n:
            raise FemError(f"right-hand side has {b.shape[0]} rows, the matrix has {self.n}")
        return b

    def solve(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Solve ``A x = b`` for ``b`` of shape ``(n,)`` or ``(n, k)``.

        Parameters
        ----------
        b : ndarray, shape (n,) or (n, k)
        out : ndarray, optional
            Where to put ``x``: float64, writable, of ``b``'s shape, a contiguous
            array (C or column-major; a column-major block is what the solvers
            produce). Only for a real factor and a real ``b``. A factor whose
            :attr:`fills_out` is False copies its solution into it.

        Returns
        -------
        x : ndarray, shape (n,) or (n, k)
            ``out`` if given (here a copy into it; the integrators hand ``out`` only to
            a factor whose :attr:`fills_out` is True).
        """
        b = self._rhs(b)
        if out is not None:
            if np.iscomplexobj(b) or np.dtype(self.dtype).kind == "c":
                raise FemError(
                    f"solve: out is for a real factor and a real right-hand side, "
                    f"got a {np.dtype(self.dtype)} factor and a {b.dtype} b; leave "
                    "out to get the solution returned"
                )
            x = _output(out, b.shape, self.n, 1 if b.ndim == 1 else b.shape[1])
            x[...] = self.solve(b).reshape(x.shape)  # a copy: see fills_out
            return out
        t0 = time.perf_counter()
        if self.backend is Backend.CHOLMOD and np.iscomplexobj(b):
            # the factor is real: solve the real and imaginary parts (one 2k-column solve)
            k = 1 if b.ndim == 1 else b.shape[1]
            y = self._impl(np.column_stack([b.real.reshape(self.n, k), b.imag.reshape(self.n, k)]))
            x = (y[:, :k] + 1j * y[:, k:]).reshape(b.shape)
        elif self.backend is Backend.CHOLMOD:
            x = self._impl(b)
        elif self._perm is None:
            x = self._impl.solve(b.astype(np.result_type(b.dtype, self.dtype), copy=False))
        else:
            xp = self._impl.solve(b[self._perm].astype(np.result_type(b.dtype, self.dtype)))
            x = np.empty_like(xp)
            x[self._perm] = xp
        self.solve_time += time.perf_counter() - t0
        self.n_solves += 1 if b.ndim == 1 else b.shape[1]
        return x

    __call__ = solve

    def unit_columns(self, dofs: np.ndarray, width: int | None = None) -> np.ndarray:
        """Columns ``A^{-1} e_d`` of the inverse, one multi-RHS solve.

        Parameters
        ----------
        dofs : ndarray of int, shape (m,)
            The DOFs ``d``.
        width : int, optional
            Columns of the block solved (at least ``m``; default ``m``): the last
            ``width - m`` right-hand sides are zero, so are their solutions.

        Returns
        -------
        ndarray, shape (n, width)
        """
        rhs = _unit_block(self.n, dofs, width)
        return self.solve(rhs).reshape(rhs.shape)

    @property
    def parts(self) -> tuple[InversePart, ...]:
        """The terms of ``A^{-1}`` (:class:`InversePart`): here one, ``T = I``."""
        return (InversePart(self.n),)

    def part_columns(self, h: int, idx: np.ndarray, width: int | None = None) -> np.ndarray:
        """Columns ``F_h^{-1} e_c`` of part ``h`` of :attr:`parts`, one multi-RHS solve.

        Parameters
        ----------
        h : int
            The part (here only 0).
        idx : ndarray of int, shape (k,)
            The indices ``c`` in ``range(parts[h].m)``.
        width : int, optional
            Columns of the block solved, as for :meth:`unit_columns`.

        Returns
        -------
        ndarray, shape (parts[h].m, width)
        """
        if h != 0:
            raise FemError(f"a factor of one part has no part {h}")
        return self.unit_columns(idx, width)

    def nnz_factor(self) -> int:
        """Number of nonzeros in the triangular factor(s) (L, or L + U)."""
        if self.backend is Backend.CHOLMOD:
            return int(self._impl.L().nnz)
        return int(self._impl.L.nnz + self._impl.U.nnz)


def _output(out: np.ndarray | None, shape: tuple[int, ...], n: int, k: int) -> np.ndarray:
    """The (n, k) block a solve fills: a view of ``out`` (checked), or a new
    column-major block."""
    if out is None:
        return np.empty((n, k), order="F")
    if out.shape != shape:
        raise FemError(f"solve: out must have b's shape {shape}, got {out.shape}")
    check_output(out, "solve: out", "CF")
    # a contiguous (n,) or (n, k) array: its (n, k) view shares its memory
    return out.reshape((n, k), order="F" if out.flags.f_contiguous else "C")


def _unit_dofs(n: int, dofs, width: int | None) -> tuple[np.ndarray, int]:
    """``dofs`` as int64 and the block width of a unit-column solve, checked: the DOFs
    in ``range(n)``, the width at least their number (default: their number)."""
    d = np.asarray(dofs, dtype=np.int64).ravel()
    width = d.size if width is None else int(width)
    if width < d.size or (d.size and (d.min() < 0 or d.max() >= n)):
        raise FemError(
            f"unit columns: {d.size} DOFs in range({n}) and a width of at "
            f"least {d.size}, got DOFs in [{d.min(initial=0)}, "
            f"{d.max(initial=0)}] and width {width}"
        )
    return d, width


def _unit_block(n: int, dofs, width: int | None) -> np.ndarray:
    """``[e_d0, e_d1, ..., 0, ...]``, shape (n, width): the right-hand sides of
    :meth:`Factor.unit_columns`."""
    d, width = _unit_dofs(n, dofs, width)
    rhs = np.zeros((n, width), order="F")
    rhs[d, np.arange(d.size)] = 1.0
    return rhs


def fill_reducing_ordering(A) -> np.ndarray:
    """Fill-reducing symmetric permutation of the pattern of ``A``.

    CHOLMOD's analysis (METIS or AMD, whichever fills less) when scikit-sparse
    is installed, else SciPy's reverse Cuthill-McKee. Only the sparsity pattern
    of ``A + A^T`` matters, so the ordering of the stiffness ``K`` serves every
    ``K - w^2 M + i w C`` of the same mesh.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        Real symmetric pattern (positive definite for CHOLMOD's analysis is not
        required: only the pattern is analysed).

    Returns
    -------
    ndarray of int, shape (n,)
        ``perm`` such that ``A[perm][:, perm]`` has little fill.
    """
    A = sp.csc_matrix(A)
    if _cholmod is not None:
        return np.asarray(_cholmod.analyze(A).P(), dtype=np.int64)
    from scipy.sparse.csgraph import reverse_cuthill_mckee  # pragma: no cover

    return np.asarray(reverse_cuthill_mckee(A.tocsr(), symmetric_mode=True), dtype=np.int64)


def _resolve_backend(backend: Backend, is_complex: bool, symmetric: bool) -> Backend:
    """The back-end that factorises: ``AUTO`` picks CHOLMOD for a real symmetric matrix
    when it is installed (else SuperLU, saying once what that costs)."""
    if backend is Backend.AUTO:
        if is_complex or not symmetric:
            backend = Backend.SUPERLU
        elif _cholmod is None:
            _log_fallback()
            backend = Backend.SUPERLU
        else:
            backend = Backend.CHOLMOD
    if backend is Backend.CHOLMOD and _cholmod is None:
        raise SolverError("CHOLMOD requested but scikit-sparse is not installed")
    return backend


def _permutation(ordering, n: int) -> np.ndarray:
    """``ordering`` as an int64 array, refused unless it is a permutation of ``range(n)``."""
    perm = np.asarray(ordering, dtype=np.int64)
    if perm.shape != (n,) or np.any(np.sort(perm) != np.arange(n)):
        raise FemError(f"ordering must be a permutation of range({n}), got shape {perm.shape}")
    return perm


def _with_hint(message: str, hint: str) -> str:
    """``message``, then ``; hint`` if there is a hint."""
    return message + (f"; {hint}" if hint else "")


def _cholesky(A: sp.csc_matrix, name: str, hint: str):
    """CHOLMOD's factor of the real matrix ``A``; :class:`SolverError` if it is not
    positive definite."""
    if np.iscomplexobj(A.data):
        raise FemError("CHOLMOD back-end needs a real matrix; use SuperLU for complex ones")
    try:
        return _cholmod.cholesky(A)
    except _cholmod.CholmodNotPositiveDefiniteError as exc:
        raise SolverError(
            _with_hint(
                f"{name} ({A.shape[0]} DOFs) is not positive definite (CHOLMOD: {exc})", hint
            )
        ) from exc


def _superlu(A: sp.csc_matrix, perm: np.ndarray | None, symmetric: bool, name: str, hint: str):
    """SuperLU's factor of ``A``: in the order ``perm`` with diagonal pivots if given,
    else with its own ordering (symmetric mode for a structurally symmetric ``A``);
    :class:`SolverError` if it fails."""
    try:
        if perm is not None:
            return spla.splu(
                A[perm][:, perm].tocsc(),
                permc_spec="NATURAL",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
        if symmetric:
            # structurally symmetric (real SPD or complex symmetric, e.g. the
            # dynamic stiffness): symmetric mode keeps the minimum-degree
            # ordering of A^T + A by preferring diagonal pivots
            return spla.splu(
                A,
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.1,
                options={"SymmetricMode": True},
            )
        return spla.splu(A, permc_spec="COLAMD")
    except RuntimeError as exc:
        raise SolverError(
            _with_hint(f"{name} ({A.shape[0]} DOFs): SuperLU failed ({exc})", hint)
        ) from exc


def factorize(
    A,
    backend: Backend | str = Backend.AUTO,
    *,
    symmetric: bool = True,
    ordering: np.ndarray | None = None,
    name: str = "matrix",
    hint: str = "",
) -> Factor:
    """Factorise a sparse matrix once for repeated solves.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        The matrix. Real symmetric positive definite matrices go to CHOLMOD
        under ``Backend.AUTO``; complex ones, or ``symmetric=False``, to SuperLU.
    backend : Backend or {"auto", "cholmod", "superlu"}
        Requested back-end.
    symmetric : bool
        Whether ``A`` is symmetric (positive definite for CHOLMOD; for SuperLU
        structural symmetry suffices, e.g. complex symmetric matrices, and
        selects the symmetric-mode ordering).
    ordering : ndarray of int, shape (n,), optional
        A fill-reducing permutation for SuperLU (e.g. from
        :func:`fill_reducing_ordering`, computed once for a frequency sweep).
        ``A`` is permuted symmetrically and factorised in that order with
        diagonal pivots (``SymmetricMode``, ``diag_pivot_thresh = 0``), as suits
        complex symmetric dynamic stiffnesses. Measured on the 53 301-DOF
        symmetric part of the 90 m 3D ``default`` track with CHOLMOD's ordering:
        26.6 M nonzeros in L + U, ~2.5 s per factorisation
        (``docs/receptance3d.md``), far less fill than SuperLU's own orderings.
        Ignored by CHOLMOD, which orders by itself.
    name, hint : str
        What the matrix is and where to look if it cannot be factorised: the
        :class:`SolverError` says both.

    Returns
    -------
    Factor
    """
    backend = Backend(backend)
    A = sp.csc_matrix(A)
    if A.shape[0] != A.shape[1]:
        raise FemError(f"matrix must be square, got shape {A.shape}")
    backend = _resolve_backend(backend, np.iscomplexobj(A.data), symmetric)
    perm = None
    if ordering is not None and backend is Backend.SUPERLU:
        perm = _permutation(ordering, A.shape[0])
    t0 = time.perf_counter()
    if backend is Backend.CHOLMOD:
        impl = _cholesky(A, name, hint)
    else:
        impl = _superlu(A, perm, symmetric, name, hint)
    dt = time.perf_counter() - t0
    log.debug("factorised %d x %d (nnz %d) with %s in %.3f s", *A.shape, A.nnz, backend.value, dt)
    return Factor(backend, A.shape[0], impl, A.dtype, dt, perm)
