"""Mirror-symmetric matrices: the symmetric and antisymmetric halves, factorised apart.

A mirror is a signed permutation ``Q``, ``(Q u)[i] = s_i u[p_i]``, with ``p`` an
involution and ``s_i s_{p_i} = 1`` (so ``Q^2 = I`` and ``Q`` is orthogonal and
symmetric). A matrix with ``Q A Q^T = A`` commutes with ``Q``, so it maps the
symmetric fields (``Q u = u``) and the antisymmetric ones (``Q u = -u``) into
themselves. With orthonormal bases ``Ts`` (n, ns) and ``Ta`` (n, na) of the two
(``ns + na = n``; for a pair ``i < p_i`` the columns ``(e_i +- s_{p_i} e_{p_i}) / sqrt 2``,
for a fixed point ``p_i = i`` the column ``e_i`` in the half its sign ``s_i`` puts it
in),

    A^{-1} = Ts As^{-1} Ts^T + Ta Aa^{-1} Ta^T,    As = Ts^T A Ts,  Aa = Ta^T A Ta,

exactly. Each half is a matrix on half the mesh, and the fill of a nested-dissection
factor of a long slab grows with the square of its cross-section, so the two half
factors hold fewer nonzeros than the full one. Measured on the HHT matrix of the
90 m 3D ``default`` track (247 908 DOFs, CHOLMOD, OpenBLAS on one thread): 77.3 M
nonzeros in L against 23.8 M + 21.9 M for the halves; one solve 0.160 s against
0.060 + 0.043 s; 18 right-hand sides 0.68 s against 0.19 + 0.20 s; factorisation
11.5 s against 4.3 + 4.2 s.

:func:`mirror_bases` builds ``Ts`` and ``Ta``; :func:`factorize_mirrored` returns a
:class:`MirrorFactor`, which solves ``A x = b`` through the two halves and has the
interface of :class:`~railvti.fem.solvers.Factor`.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from .errors import FemError
from .kernels import expand_parts, gather_rows
from .solvers import Backend, Factor, InversePart, _output, _unit_dofs, factorize

__all__ = [
    "validate_mirror",
    "mirror_bases",
    "check_mirror_symmetric",
    "MirrorFactor",
    "factorize_mirrored",
    "MIRROR_TOL",
]

Mirror = tuple[np.ndarray, np.ndarray]

#: relative gap per row, ``|Q A Q^T x - A x| / (|A| |x|)`` (random x), above which a
#: matrix is not taken as mirror-symmetric: mirrored elements integrate to the same
#: matrices up to round-off (~1e-15 of an entry), an asymmetric part differs at O(1)
#: of its rows however small they are against the rest of the matrix
MIRROR_TOL = 1e-9


def validate_mirror(mirror: Mirror, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Check that ``(p, s)`` is a mirror of ``n`` DOFs.

    Parameters
    ----------
    mirror : (array of int, array of float), shapes (n,) and (n,)
        ``(p, s)``: ``(Q u)[i] = s[i] u[p[i]]``.
    n : int
        Number of DOFs.

    Returns
    -------
    p : ndarray of int64, shape (n,)
    s : ndarray of float, shape (n,)

    Raises
    ------
    FemError
        Naming what fails: the shapes, ``p`` not an involution of ``range(n)``, a sign
        other than +1 or -1, or ``s[i] s[p[i]] != 1``.
    """
    p, s = (np.asarray(a) for a in mirror)
    if p.shape != (n,) or s.shape != (n,) or not np.issubdtype(p.dtype, np.integer):
        raise FemError(
            f"a mirror (p, s) needs integer p and signs s of shape ({n},), got "
            f"{p.dtype} {p.shape} and {s.shape}"
        )
    p = p.astype(np.int64)
    if n and (p.min() < 0 or p.max() >= n or not np.array_equal(p[p], np.arange(n))):
        raise FemError(f"a mirror's p must be an involution of range({n}) (p[p[i]] = i)")
    if not np.all(np.abs(s) == 1.0):
        i = int(np.flatnonzero(np.abs(s) != 1.0)[0])
        raise FemError(f"a mirror's signs must be +1 or -1, got {s[i]:g} at DOF {i}")
    if not np.all(s * s[p] == 1.0):
        i = int(np.flatnonzero(s * s[p] != 1.0)[0])
        raise FemError(
            f"a mirror's signs must agree within a pair: s[i] s[p[i]] = 1, but "
            f"DOF {i} has {s[i]:+g} and its image {int(p[i])} {s[p[i]]:+g}"
        )
    return p, s.astype(float)


def mirror_bases(mirror: Mirror, n: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Orthonormal bases of the symmetric and antisymmetric fields of a mirror.

    Parameters
    ----------
    mirror : (ndarray of int, ndarray), shapes (n,) and (n,)
        ``(p, s)``: ``(Q u)[i] = s[i] u[p[i]]``.
    n : int
        Number of DOFs.

    Returns
    -------
    Ts : scipy.sparse.csr_matrix, shape (n, ns)
        Columns spanning ``Q u = u``: one per pair ``i < p[i]`` and per fixed point
        with ``s[i] = +1``, in increasing order of ``i``.
    Ta : scipy.sparse.csr_matrix, shape (n, na)
        Columns spanning ``Q u = -u``: one per pair and per fixed point with
        ``s[i] = -1``. ``ns + na = n`` and ``[Ts Ta]`` is orthogonal.

    Raises
    ------
    FemError
        If ``(p, s)`` is not a mirror (``p`` not an involution, a sign not +-1, or
        ``s[i] s[p[i]] != 1``).
    """
    p, s = validate_mirror(mirror, n)
    i = np.arange(n)
    pair, fixed = i < p, i == p

    def basis(sign: float) -> sp.csr_matrix:
        lead = np.flatnonzero(pair | (fixed & (s == sign)))
        single = p[lead] == lead
        r = np.sqrt(0.5)
        rows = np.concatenate([lead, p[lead[~single]]])
        cols = np.concatenate([np.arange(lead.size), np.flatnonzero(~single)])
        vals = np.concatenate([np.where(single, 1.0, r), sign * s[p[lead[~single]]] * r])
        return sp.csr_matrix((vals, (rows, cols)), shape=(n, lead.size))

    return basis(1.0), basis(-1.0)


def check_mirror_symmetric(
    A, mirror: Mirror, name: str = "matrix", tol: float = MIRROR_TOL
) -> None:
    """Refuse ``A`` unless ``Q A Q^T = A``, row by row.

    The halves of :class:`MirrorFactor` drop the coupling ``Ts^T A Ta``, which is
    zero only for a symmetric ``A``; so the check bounds every row, not the largest:
    ``|Q A Q^T x - A x| <= tol |A| |x|`` for a random ``x`` (two products and one
    of ``|A|``).

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
    mirror : (array of int, array of float)
        ``(p, s)`` (:func:`validate_mirror`).
    name : str
        What ``A`` is, for the message.
    tol : float
        Relative tolerance per row (:data:`MIRROR_TOL`).

    Raises
    ------
    FemError
        Naming ``name`` and the first row that breaks the bound.
    """
    A = A if sp.issparse(A) and A.format in ("csr", "csc") else sp.csr_matrix(A)
    n = A.shape[0]
    p, s = validate_mirror(mirror, n)
    x = np.random.default_rng(0).standard_normal(n)
    qx = s * x[p]  # Q x (= Q^T x: Q is symmetric)
    gap = np.abs(s * (A @ qx)[p] - A @ x)
    bound = tol * (abs(A) @ np.abs(x))
    if np.any(gap > bound):
        i = int(np.argmax(gap - bound))
        rel = gap[i] / max(bound[i], 1e-300) * tol
        raise FemError(
            f"{name} is not symmetric under the mirror given: row {i} of "
            f"Q A Q^T x - A x is {gap[i]:.3e}, {rel:.1e} of |A| |x| "
            f"(tolerance {tol:g})"
        )


class MirrorFactor(Factor):
    """Factors of the two halves of a mirror-symmetric matrix, solving as one.

    ``solve(b) = Ts As^{-1} Ts^T b + Ta Aa^{-1} Ta^T b``. A
    :class:`~railvti.fem.solvers.Factor` with its attributes; ``n_solves`` counts
    columns of the full system (one per column of ``b``, not two), and a column of
    one half (:meth:`part_columns`) as half of one.

    Attributes
    ----------
    halves : (Factor, Factor)
        The symmetric and the antisymmetric half.
    bases : (scipy.sparse.csr_matrix, scipy.sparse.csr_matrix)
        ``Ts`` (n, ns) and ``Ta`` (n, na).
    """

    def __init__(
        self,
        halves: tuple[Factor, Factor],
        bases: tuple[sp.csr_matrix, sp.csr_matrix],
        factor_time: float,
    ):
        self.halves = halves
        self.bases = bases
        self._bases_t = tuple(sp.csr_matrix(T.T) for T in bases)
        # each basis as (column, value) of its rows' one nonzero (column 0, value 0 for
        # an empty row)
        maps = []
        for F, T in zip(halves, bases):
            counts = np.diff(T.indptr)
            if np.any(counts > 1):
                raise FemError("a mirror basis has a row with two nonzeros")
            col, w = np.zeros(T.shape[0], dtype=np.int64), np.zeros(T.shape[0])
            has = counts == 1
            col[has], w[has] = T.indices[T.indptr[:-1][has]], T.data[T.indptr[:-1][has]]
            if col.size and (col.min() < 0 or col.max() >= F.n):  # the kernels trust them
                raise FemError(f"a mirror basis has columns outside its half of {F.n}")
            maps.append((col, w))
        #: each half's (column, weight) of its basis's rows, as its InversePart holds them
        self._maps = maps
        self._parts = (InversePart(halves[0].n, *maps[0]), InversePart(halves[1].n, *maps[1]))
        super().__init__(halves[0].backend, bases[0].shape[0], None, halves[0].dtype, factor_time)

    #: :meth:`solve` writes ``out`` directly (the map back from the halves fills it)
    fills_out = True

    def solve(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Solve ``A x = b`` through the two halves.

        A real ``b`` goes to the halves and back in one pass each way
        (:func:`~railvti.fem.kernels.gather_rows`, :func:`~railvti.fem.kernels.expand_parts`:
        the bits of the sparse products ``Ts^T b`` and ``Ts ys + Ta ya``, without their
        temporaries); a complex one as its real and imaginary parts, one solve of
        twice the columns.

        Parameters
        ----------
        b : ndarray, shape (n,) or (n, k)
        out : ndarray, optional
            Filled with ``x`` (as :meth:`~railvti.fem.solvers.Factor.solve`), directly.

        Returns
        -------
        x : ndarray, shape (n,) or (n, k)
            ``out`` if given, else a new array (column-major for ``k`` columns).
        """
        b = self._rhs(b)
        k = 1 if b.ndim == 1 else b.shape[1]
        if np.iscomplexobj(b):
            if out is not None:
                raise FemError(
                    f"solve: out is for a real right-hand side, got a {b.dtype} "
                    "b; leave out to get the solution returned"
                )
            b2 = b.reshape(self.n, k)
            y = self.solve(np.column_stack([b2.real, b2.imag]))
            self.n_solves -= k  # counted once: as the k columns asked for
            return (y[:, :k] + 1j * y[:, k:]).reshape(b.shape)
        x = _output(out, b.shape, self.n, k)
        t0 = time.perf_counter()
        b2 = b.reshape(self.n, k)
        ys = []
        for F, Tt in zip(self.halves, self._bases_t):
            bh = gather_rows(Tt, b2, np.empty((F.n, k), order="F"))
            # one column: CHOLMOD's vector solve, its fastest path
            ys.append(F.solve(bh[:, 0] if k == 1 else bh).reshape(F.n, k))
        expand_parts(ys, self._maps, x)
        self.solve_time += time.perf_counter() - t0
        self.n_solves += k
        return x.reshape(b.shape) if out is None else out

    __call__ = solve

    def unit_columns(self, dofs: np.ndarray, width: int | None = None) -> np.ndarray:
        """Columns ``A^{-1} e_d``, shape (n, width), as
        :meth:`~railvti.fem.solvers.Factor.unit_columns`.

        A row of ``Ts`` or ``Ta`` has at most one nonzero, so ``T^T e_d`` is that one
        entry and ``T Y`` a scaled gather of rows of ``Y``: the half blocks are built
        and mapped back directly, not by sparse products over the block.
        """
        d, width = _unit_dofs(self.n, dofs, width)
        t0 = time.perf_counter()
        j = np.arange(d.size)
        xt: np.ndarray | None = None  # x transposed, (width, n): a column of x is a row
        for F, (col, w) in zip(self.halves, self._maps):
            rhs = np.zeros((F.n, width), order="F")
            on = w[d] != 0.0
            rhs[col[d[on]], j[on]] = w[d[on]]
            yt = np.asfortranarray(F.solve(rhs).reshape(rhs.shape)).T  # (width, nh), rows
            y = yt[:, col]
            y *= w
            xt = y if xt is None else np.add(xt, y, out=xt)
        assert xt is not None  # two halves
        self.solve_time += time.perf_counter() - t0
        self.n_solves += width
        return xt.T

    @property
    def parts(self) -> tuple[InversePart, InversePart]:
        """The symmetric and the antisymmetric term of ``A^{-1}``
        (:class:`~railvti.fem.solvers.InversePart`, ``T = Ts`` and ``Ta``)."""
        return self._parts

    def part_columns(self, h: int, idx: np.ndarray, width: int | None = None) -> np.ndarray:
        """Columns ``F_h^{-1} e_c`` of half ``h`` (0 symmetric, 1 antisymmetric),
        shape (m_h, width): :meth:`~railvti.fem.solvers.Factor.part_columns`."""
        if h not in (0, 1):
            raise FemError(f"a mirror factor has parts 0 and 1, not {h}")
        F = self.halves[h]
        t0 = time.perf_counter()
        Y = F.unit_columns(idx, width)
        self.solve_time += time.perf_counter() - t0
        self.n_solves += 0.5 * Y.shape[1]
        return Y

    def nnz_factor(self) -> int:
        """Nonzeros of the two halves' factors together."""
        return sum(F.nnz_factor() for F in self.halves)


def factorize_mirrored(
    A,
    mirror: Mirror,
    backend: Backend | str = Backend.AUTO,
    *,
    name: str = "matrix",
    hint: str = "",
) -> MirrorFactor:
    """Factorise a mirror-symmetric matrix as its two halves.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        Real symmetric positive definite with ``Q A Q^T = A`` (checked,
        :func:`check_mirror_symmetric`).
    mirror : (ndarray of int, ndarray)
        ``(p, s)`` of :func:`mirror_bases`.
    backend, name, hint
        As for :func:`~railvti.fem.solvers.factorize`, for each half.

    Returns
    -------
    MirrorFactor
    """
    A = sp.csc_matrix(A)
    if np.iscomplexobj(A.data):
        raise FemError(f"{name}: the halves of a mirror factor are real, got a {A.dtype} matrix")
    check_mirror_symmetric(A, mirror, name)
    t0 = time.perf_counter()
    bases = mirror_bases(mirror, A.shape[0])
    sym, anti = (
        factorize((T.T @ A @ T).tocsc(), backend, name=f"the {half} half of {name}", hint=hint)
        for T, half in zip(bases, ("symmetric", "antisymmetric"), strict=True)
    )
    halves = (sym, anti)
    return MirrorFactor(halves, bases, time.perf_counter() - t0)
