"""Compiled loops of the HHT step: one pass over memory where numpy takes many.

A step of :class:`~railvti.fem.hht.HHT` on a large track is bound by memory
traffic, not arithmetic: numpy evaluates ``a1 = c0 (u1 - u - dt v - h a)`` and the
carried products' recursions one operation at a time, each a pass over n-long
vectors (about 80 per system per step). These kernels, compiled with numba, read
every input once and write every output once, per system and per step. The
arithmetic per entry is that of the formulas in :mod:`~railvti.fem.hht`, in a
fixed order (no fast-math reassociation), so a system's bits do not depend on the
batch it steps in.

The maps of a mirror-symmetric solve to its halves and back
(:func:`gather_rows`, :func:`expand_parts`) are loops of the same kind, over the
column-major blocks the solver takes and gives, in the summation order of scipy's
sparse products.

The update walks the batch's (n, k) blocks from the multi-RHS solve and the
sparse products in row blocks of :data:`BLOCK` entries, up to :data:`CHUNK` systems
of a row block in turn, so that a row-major block (the products') is read from
memory once per chunk, not once per system. The systems' own arrays reach a
kernel as a tuple per quantity, which numba types in C from the arguments (a
``numba.typed.List`` is built by Python code that a signal can interrupt midway,
and numba then turns the interrupt into a TypeError). There is one compiled
variant per tuple length, cached on disk where the package or the user's cache
directory is writable (``NUMBA_CACHE_DIR``), compiled anew in each process where
neither is.
"""

from __future__ import annotations

import logging

import numba
import numpy as np
import scipy.sparse as sp

from .errors import FemError

__all__ = [
    "BLOCK",
    "CHUNK",
    "check_output",
    "expand_parts",
    "gather_rows",
    "max_abs_difference",
    "rhs_many",
    "subtract_gathered",
    "update_many",
]

log = logging.getLogger(__name__)

#: rows per block: (BLOCK k) doubles of each of four row-major (n, k) blocks stay in
#: the 1-2 MB of a core's L2 cache for k up to ~30
BLOCK = 1024

#: systems per call of a kernel: at most this many compiled variants per kernel
CHUNK = 8


def _jit(fn):
    """``fn`` compiled; cached on disk unless numba finds no writable place for it."""
    options = dict(nogil=True, fastmath=False, boundscheck=False)
    try:
        return numba.njit(cache=True, **options)(fn)
    except RuntimeError as exc:  # "cannot cache function ...: no locator available"
        log.debug("%s compiled in each process, not cached: %s", fn.__name__, exc)
        return numba.njit(cache=False, **options)(fn)


@_jit
def _rhs_many(coef, Ps, f1s, fcs, fs, w1, w2, B, j0):
    n, nr = B.shape[0], coef.shape[0]
    for j in range(len(Ps)):
        P, f1, fc, f = Ps[j], f1s[j], fcs[j], fs[j]
        for i in range(n):
            s = 0.0
            for r in range(nr):
                s += coef[r] * P[r, i]
            B[i, j0 + j] = s + w1 * f1[i] + w2 * (fc[i] - f[i])


def rhs_many(coef: np.ndarray, Ps, f1s, fcs, fs, w1: float, w2: float, B: np.ndarray) -> None:
    """``B[:, j] = coef @ Ps[j] + w1 f1s[j] + w2 (fcs[j] - fs[j])`` for every system j.

    Parameters
    ----------
    coef : ndarray, shape (r,)
    Ps : sequence of ndarray, shape (r, n), length k
    f1s, fcs, fs : sequence of ndarray, shape (n,), length k
    w1, w2 : float
    B : ndarray, shape (n, k)
        Filled in place.
    """
    check_output(B, "B", "CF")
    for j0, sl in _chunks(len(Ps)):
        _rhs_many(
            coef, _tuple(Ps[sl]), _tuple(f1s[sl]), _tuple(fcs[sl]), _tuple(fs[sl]), w1, w2, B, j0
        )


@_jit
def _update_many(X, MX, R0, R1, R2, B, us, vs, as_, Ps, fcs, u1s, v1s, a1s, P1s, c, j0):
    n = X.shape[0]
    c0, dt, h, ga, al, aR, bR, c1 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    gdt, vdt = ga * dt, dt * (1.0 - ga)
    ial, ib = 1.0 / (1.0 + al), 1.0 / (1.0 + c1 * bR)
    for i0 in range(0, n, BLOCK):
        i1 = min(i0 + BLOCK, n)
        for jj in range(len(us)):
            j = j0 + jj
            u, v, a, P, fc = us[jj], vs[jj], as_[jj], Ps[jj], fcs[jj]
            u1, v1, a1, P1 = u1s[jj], v1s[jj], a1s[jj], P1s[jj]
            for i in range(i0, i1):
                # every input of row i read before any output is written: the outputs
                # may be the inputs' own arrays (a state updated in place)
                x, ui, vi, ai = X[i, j], u[i], v[i], a[i]
                mu, r0, r1, r2, bi, fci = MX[i, j], R0[i, j], R1[i, j], R2[i, j], B[i, j], fc[i]
                p0, p1, p2, p3, p4, p5 = P[0, i], P[1, i], P[2, i], P[3, i], P[4, i], P[5, i]
                # x - u first: the step's increment, not rounded at the size of u
                acc = c0 * (((x - ui) - dt * vi) - h * ai)
                # C u1 without its K u1 part, K u1 from A u1 = b - (1+al) G^T F, then C u1
                cu = aR * (mu - r0) + r2 - bR * r1
                ku = ((bi - c0 * mu) * ial - fci - c1 * cu) * ib
                cu += bR * ku
                # X a1 = c0 (X u1 - X u_p), X v1 = X v_p + ga dt X a1 for X = M, C
                ma = c0 * (mu - (p0 + dt * p1 + h * p2))
                ca = c0 * (cu - (p3 + dt * p4 + h * p5))
                u1[i] = x
                a1[i] = acc
                v1[i] = (vi + vdt * ai) + gdt * acc
                P1[0, i] = mu
                P1[1, i] = (p1 + vdt * p2) + gdt * ma
                P1[2, i] = ma
                P1[3, i] = cu
                P1[4, i] = (p4 + vdt * p5) + gdt * ca
                P1[5, i] = ca
                P1[6, i] = ku


def update_many(
    X: np.ndarray,
    MX: np.ndarray,
    rest: tuple[np.ndarray, np.ndarray, np.ndarray],
    B: np.ndarray,
    states,
    fcs,
    out,
    coefs: np.ndarray,
) -> None:
    """The new states of k systems from their solved displacements (HHT's update).

    For each system j, with ``x = X[:, j]`` its new displacement, ``u, v, a, P`` its
    state and carried products (``M u, M v, M a, C u, C v, C a, K u``) and
    ``(R0, R1, R2) = rest`` the damping's products:

        u1 = x,  a1 = c0 (x - u_p),  v1 = v_p + ga dt a1,
        M u1 = MX[:, j],
        C u1 = aR (M u1 - R0) + bR (K u1 - R1) + R2,
        K u1 from  c0 M u1 + (1 + al) (c1 C u1 + K u1) = B[:, j] - (1 + al) fc,
        X a1 = c0 (X u1 - X u_p),  X v1 = X v_p + ga dt X a1  (X = M, C),

    with Newmark's predictors ``u_p = u + dt v + h a``, ``v_p = v + dt (1 - ga) a``.
    A Rayleigh split passes ``R0, R1, R2 = M0 x, K0 x, C0 x``; a plain ``C`` passes
    ``aR = bR = 0`` and ``R2 = C x`` (then ``K u1`` is the step's equation alone).

    Parameters
    ----------
    X : ndarray, shape (n, k)
        The systems' new displacements.
    MX : ndarray, shape (n, k)
        ``M X``.
    rest : three ndarrays, shape (n, k)
        ``R0, R1, R2`` as above.
    B : ndarray, shape (n, k)
        The step's right-hand sides.
    states : sequence of (u, v, a, P), length k
        Each system's state, ``P`` of shape (7, n).
    fcs : sequence of ndarray, shape (n,), length k
        Each system's new coupling force ``G^T F``.
    out : sequence of (u1, v1, a1, P1), length k
        Filled in place. A system's outputs may be its state's own arrays (``out`` is
        ``states``): every row is read before it is written.
    coefs : ndarray, shape (8,)
        ``c0, dt, h, gamma, alpha, aR, bR, c1``.
    """
    R0, R1, R2 = rest
    n, k = X.shape
    blocks = {"MX": MX, "R0": R0, "R1": R1, "R2": R2, "B": B}
    if (
        len(states) != k
        or len(fcs) != k
        or len(out) != k
        or any(Y.shape != (n, k) for Y in blocks.values())
    ):
        raise FemError(
            f"update_many: X {X.shape}, {len(states)} states, {len(fcs)} coupling "
            f"forces, {len(out)} outputs and blocks of shapes "
            f"{[Y.shape for Y in blocks.values()]}; give one of each per column "
            "of X and blocks of X's shape"
        )
    # every array's shape and every output checked before any is written (the loops
    # run without bounds checks, and a refusal leaves the states whole)
    shapes = ((n,), (n,), (n,), (7, n))
    for j, (st, fc, o) in enumerate(zip(states, fcs, out)):
        for what, arrays in ((f"states[{j}]", (*st, fc)), (f"out[{j}]", o)):
            for name, x, shape in zip(("u", "v", "a", "P", "fc"), arrays, (*shapes, (n,))):
                if x.shape != shape:
                    raise FemError(
                        f"update_many: {what}.{name}: expected shape {shape}, got {x.shape}"
                    )
        for name, x in zip(("u1", "v1", "a1", "P1"), o):
            check_output(x, f"out[{j}].{name}")
    for j0, sl in _chunks(len(states)):
        us, vs, as_, Ps = (_tuple(s[i] for s in states[sl]) for i in range(4))
        u1s, v1s, a1s, P1s = (tuple(o[i] for o in out[sl]) for i in range(4))
        _update_many(
            X, MX, R0, R1, R2, B, us, vs, as_, Ps, _tuple(fcs[sl]), u1s, v1s, a1s, P1s, coefs, j0
        )


@_jit
def _gather_rows(indptr, indices, data, X, out):
    for j in range(X.shape[1]):
        for r in range(out.shape[0]):
            s = 0.0
            for p in range(indptr[r], indptr[r + 1]):
                s += data[p] * X[indices[p], j]
            out[r, j] = s


def gather_rows(T: sp.csr_matrix, X: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out = T @ X`` for a CSR ``T`` of a few nonzeros per row, column by column.

    The sums of a row run in the order of its stored entries, from 0, as scipy's
    CSR product sums them: on x86-64, whose scipy builds do not contract a product
    and a sum into one FMA, the bits are that product's. Unlike it, a column-major
    ``X`` is not copied row-major first, and ``out`` is written, not allocated. The
    loop runs column by column: tiled by rows of :data:`BLOCK` with the columns
    inside (``T`` read once), both maps of a mirror solve took longer on the 3D
    ``default`` track (k = 14: 20.4 against 16.3 ms to the halves, 9 against 5 ms
    back).

    Parameters
    ----------
    T : scipy.sparse.csr_matrix, shape (m, n)
        Real.
    X : ndarray, shape (n, k)
        Real; best column-major (a column is then one contiguous read).
    out : ndarray, shape (m, k)
        Filled in place: float64, writable, C or column-major (best), not sharing
        memory with ``X``.

    Returns
    -------
    out : ndarray, shape (m, k)
    """
    if not sp.issparse(T) or T.format != "csr":
        raise FemError(
            f"gather_rows: T must be a CSR matrix, got {type(T).__name__}"
            f"{' (' + T.format + ')' if sp.issparse(T) else ''}"
        )
    if (
        X.ndim != 2
        or out.ndim != 2
        or X.shape[0] != T.shape[1]
        or out.shape != (T.shape[0], X.shape[1])
    ):
        raise FemError(
            f"gather_rows: T {T.shape}, X {X.shape} and out {out.shape} do not make out = T @ X"
        )
    _check_real("gather_rows", ("T", T.data), ("X", X))
    check_output(out, "out", "CF")
    if np.may_share_memory(out, X):
        raise FemError("gather_rows: out shares memory with X; give it its own array")
    _gather_rows(T.indptr, T.indices, T.data, np.require(X, np.float64, "A"), out)
    return out


@_jit
def _expand_parts(Yts, cols, ws, out):
    for j in range(out.shape[1]):
        for i in range(out.shape[0]):
            s = 0.0
            for h in range(len(Yts)):
                w = ws[h][i]
                if w != 0.0:  # an empty row adds nothing, not 0 * Y (NaN for an inf)
                    s += w * Yts[h][j, cols[h][i]]
            out[i, j] = s


def expand_parts(Ys, parts, out: np.ndarray) -> np.ndarray:
    """``out = sum_h T_h Y_h`` with ``(T_h Y)[i] = w_h[i] Y[col_h[i]]``, in one pass.

    Each ``T_h`` has at most one nonzero per row (a row without one has weight 0
    and any column; it adds nothing). The sum over the parts runs from 0 in their
    order, so that with two parts the bits are those of ``T_0 @ Y_0 + T_1 @ Y_1``
    with scipy's products (on x86-64, as :func:`gather_rows`), column by column (as
    :func:`gather_rows`).

    Parameters
    ----------
    Ys : sequence of ndarray, shapes (m_h, k), length p
        Real. Column-major blocks (as CHOLMOD returns them) are read as they are;
        others are copied column-major first.
    parts : sequence of (col, w), length p
        ``col`` (integers, taken as int64; each in ``range(m_h)``, which is not checked:
        a mirror's are when it is built) and ``w`` of shape (n,).
    out : ndarray, shape (n, k)
        Filled in place: float64, writable, C or column-major (best).

    Returns
    -------
    out : ndarray, shape (n, k)
    """
    k = out.shape[1] if out.ndim == 2 else -1
    if (
        len(Ys) != len(parts)
        or not Ys
        or any(Y.ndim != 2 or Y.shape[1] != k for Y in Ys)
        or any(c.shape != (out.shape[0],) or w.shape != c.shape for c, w in parts)
    ):
        raise FemError(
            f"expand_parts: blocks of shapes {[Y.shape for Y in Ys]}, parts of "
            f"shapes {[(c.shape, w.shape) for c, w in parts]} and out {out.shape} "
            "do not make out = sum_h T_h Y_h"
        )
    _check_real("expand_parts", *((f"Ys[{h}]", Y) for h, Y in enumerate(Ys)))
    check_output(out, "out", "CF")
    if any(np.may_share_memory(out, Y) for Y in Ys):
        raise FemError("expand_parts: out shares memory with a block of Ys; give it its own array")
    # Y^T of a column-major Y is row-major: one layout for the tuple whatever the
    # blocks' flags (a one-row or one-column block is both C and F), no copy
    Yts = _tuple(Y.T for Y in Ys)
    _expand_parts(Yts, _tuple((c for c, _ in parts), np.int64), _tuple(w for _, w in parts), out)
    return out


def _check_real(caller: str, *named) -> None:
    """Refuse complex inputs of the real kernels (a cast would drop their imaginary
    parts)."""
    for name, x in named:
        if np.iscomplexobj(x):
            raise FemError(f"{caller}: {name}: the kernels take real arrays, got {x.dtype}")


@_jit
def _subtract_gathered(u, scale, ys, cols, ws):
    for i in range(u.shape[0]):
        s = 0.0
        for h in range(len(ys)):
            s += ws[h][i] * ys[h][cols[h][i]]
        u[i] -= scale * s


def subtract_gathered(u: np.ndarray, scale: float, parts) -> None:
    """``u -= scale sum_h T_h y_h`` in one pass, with ``(T_h y)[i] = w_h[i] y[col_h[i]]``.

    Parameters
    ----------
    u : ndarray, shape (n,)
        Updated in place (float64, writable; a strided view too).
    scale : float
    parts : sequence of (y, col, w)
        ``y`` of shape (m_h,), ``col`` (int64) and ``w`` of shape (n,).
    """
    if not parts:
        return
    check_output(u, "u", "CFS")
    ys, ws = (_tuple(p[i] for p in parts) for i in (0, 2))
    _subtract_gathered(u, float(scale), ys, _tuple((p[1] for p in parts), np.int64), ws)


@_jit
def _max_abs_difference(x, y):
    peak = 0.0
    for i in range(x.shape[0]):
        d = abs(x[i] - y[i])
        if not d <= peak:  # NaN as well: it is returned at once
            if d != d:
                return d
            peak = d
    return peak


def max_abs_difference(x: np.ndarray, y: np.ndarray) -> float:
    """``max |x - y|`` without a temporary, NaN if any difference is NaN.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
    """
    if x.shape != y.shape or x.ndim != 1:
        raise FemError(
            f"max_abs_difference: two vectors of one length, got shapes {x.shape} and {y.shape}"
        )
    return float(_max_abs_difference(*_tuple((x, y))))


def _chunks(k: int):
    """``(j0, slice)`` of the systems of each call: :data:`CHUNK` at a time."""
    return [(j0, slice(j0, min(j0 + CHUNK, k))) for j0 in range(0, k, CHUNK)]


def _tuple(arrays, dtype=np.float64) -> tuple[np.ndarray, ...]:
    """Inputs as read-only views of aligned C-contiguous arrays, so that a tuple's
    arrays share one numba type whatever the caller's flags (copies only what is not
    aligned, C-contiguous and of ``dtype`` already)."""
    out = []
    for x in arrays:
        v = np.require(x, dtype, ["C", "A"]).view()
        v.flags.writeable = False
        out.append(v)
    return tuple(out)


def check_output(x: np.ndarray, name: str, orders: str = "C") -> np.ndarray:
    """An array the kernels fill in place (a copy would be filled and lost): float64,
    writable, aligned, laid out as one of ``orders`` ("C", "F", "S" strided).

    Raises
    ------
    FemError
        Naming ``name`` and what the array is.
    """
    layout = "C" if x.flags.c_contiguous else "F" if x.flags.f_contiguous else "strided"
    if (
        x.dtype != np.float64
        or not x.flags.writeable
        or not x.flags.aligned
        or layout[0].upper() not in orders
    ):
        raise FemError(
            f"{name}: the kernels fill writable aligned float64 arrays laid out "
            f"{' or '.join(orders)} (S: strided) in place, got a {x.dtype} array, "
            f"{'writable' if x.flags.writeable else 'read-only'}, "
            f"{'aligned' if x.flags.aligned else 'unaligned'}, {layout}"
        )
    return x
