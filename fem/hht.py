"""HHT-alpha time integration of M a + C v + K u + G^T F(G u + r) = f(t).

Theory
------
The Hilber-Hughes-Taylor method (Hilber, Hughes & Taylor 1977, "Improved
numerical dissipation for time integration algorithms in structural dynamics",
Earthq. Eng. Struct. Dyn. 5:283-292; Hughes 1987, *The Finite Element
Method*, §9.3) keeps Newmark's update formulas

    u_{n+1} = u_n + dt v_n + dt^2 [(1/2 - beta) a_n + beta a_{n+1}]
    v_{n+1} = v_n + dt [(1 - gamma) a_n + gamma a_{n+1}]

and evaluates the internal and external forces at the weighted instant
``t_{n+1+alpha} = (1 + alpha) t_{n+1} - alpha t_n``:

    M a_{n+1} + (1+alpha) [C v + K u + f_c(u)]_{n+1} - alpha [C v + K u + f_c(u)]_n
        = (1+alpha) f_{n+1} - alpha f_n.

Parameters: ``alpha`` in [-1/3, 0] (default -0.05, ABAQUS's default for
moderate dissipation), ``beta = (1 - alpha)^2 / 4``, ``gamma = (1 - 2 alpha) / 2``.
For linear systems the scheme is unconditionally stable and second-order
accurate; alpha = 0 is the trapezoidal rule (no numerical damping, period
error only); the spectral radius for dt/T -> infinity is (1+alpha)/(1-alpha),
so high-frequency noise is damped while the low modes barely are.

Implementation
--------------
With a constant ``dt`` the effective matrix (:func:`effective_matrix`)

    A = M / (beta dt^2) + (1+alpha) gamma / (beta dt) C + (1+alpha) K

is factorised once. A step is one solve ``u* = A^{-1} b`` for the linear
predictor, then, if a :class:`~railvti.fem.coupling.PointCoupling` is present, a
Newton iteration on its ``nc`` gaps only, using the cached columns
``Z = A^{-1} G^T`` (:class:`~railvti.fem.coupling.InverseColumns`):

    g = G u* + r - (1+alpha) W F(g),   W = G Z,
    u_{n+1} = u* - (1+alpha) Z F(g).

The right-hand side needs ``K u_n``, ``M u_p`` and ``C`` times a combination of
``u_n, v_n, a_n``. The state carries the products ``M u, M v, M a, C u, C v,
C a, K u`` (:attr:`HHTState.products`), and a step takes only two sparse
products, ``M u_{n+1}`` and ``C u_{n+1}``: the others follow from Newmark's
update formulas, which are linear, and ``K u_{n+1}`` from the step's own
equation ``A u_{n+1} = b - (1+alpha) G^T F``. With a :class:`RayleighSplit`
(``C`` Rayleigh damping plus a rest ``M0, K0, C0``) the step takes ``M u_{n+1}``
and the rest's three smaller products instead, and ``C u_{n+1}`` from the same
equation. A mirror symmetry of the system (``mirror``) factorises ``A`` as its
symmetric and antisymmetric halves (:mod:`railvti.fem.mirror`). Round-off in the carried ``M a,
M v`` (and ``C a, C v``) propagates with the amplification matrix of the scheme's
``dt/T -> infinity`` limit: a double eigenvalue ``-(1+alpha)/(1-alpha)``, so it
stays bounded for ``alpha < 0`` but grows linearly for ``alpha = 0``. Every
:data:`REFRESH_PRODUCTS` steps the products are therefore recomputed from
``u, v, a`` (seven products, a few hundredths of a product per step). The
per-step cost is therefore one
solve, two sparse products, one pass over the ``nc k`` cached
columns the gaps touch (``W`` needs only their ``(nc k)^2`` entries; ``Z F``
is one combination of them) and O(nc^2) Newton algebra, plus on average a
fraction of a solve for columns not yet cached, however the coupling points
move.

Systems that share ``M, C, K`` and ``dt`` but not their loads, couplings or states
(one vehicle at several speeds on one track) step in lockstep with
:meth:`HHT.step_many`: one multi-RHS solve and one pass of the step's products per
step for all of them, and one cache of columns.

The state (:class:`HHTState`) is a plain set of arrays (:meth:`HHTState.to_dict`,
:meth:`HHTState.from_dict`): :mod:`railvti.checkpoint` writes it with the rest of a
run's checkpoint, from which :func:`railvti.analysis.transient.resume` continues.
"""

from __future__ import annotations

import logging
import os
import threading
import weakref
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, fields
from typing import Any, cast

import numpy as np
import scipy.sparse as sp

from .coupling import (
    CouplingGeometry,
    Extent,
    InverseColumns,
    PointCoupling,
    check_geometry,
    scatter_coupling_force,
    solve_gaps,
)
from .errors import ConvergenceError, FemError
from .kernels import check_output, rhs_many, update_many
from .mirror import factorize_mirrored
from .solvers import Backend, Factor, factorize

__all__ = [
    "HHTParameters",
    "HHTState",
    "HHT",
    "LoadFunction",
    "RayleighSplit",
    "effective_matrix",
    "validate_dt",
    "REFRESH_PRODUCTS",
]

#: steps between recomputations of the carried products: bounds their round-off drift
#: (linear in the steps for alpha = 0) to ~100 eps at 1/20 of a product per step
REFRESH_PRODUCTS = 128

log = logging.getLogger(__name__)

#: external load ``f(t) -> (n,)`` in N (and N m for rotations)
LoadFunction = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class HHTParameters:
    """HHT-alpha parameters; ``beta`` and ``gamma`` follow from ``alpha``.

    Attributes
    ----------
    alpha : float
        Dissipation parameter in [-1/3, 0]; 0 is the trapezoidal rule.
    """

    alpha: float = -0.05

    def __post_init__(self):
        if not (-1.0 / 3.0 - 1e-12 <= self.alpha <= 0.0):
            raise FemError(f"HHT alpha must lie in [-1/3, 0], got {self.alpha}")

    @property
    def beta(self) -> float:
        return (1.0 - self.alpha) ** 2 / 4.0

    @property
    def gamma(self) -> float:
        return (1.0 - 2.0 * self.alpha) / 2.0

    @property
    def spectral_radius_infinity(self) -> float:
        """(1 + alpha) / (1 - alpha)."""
        return (1.0 + self.alpha) / (1.0 - self.alpha)


def validate_dt(dt: float) -> float:
    """The time step ``dt`` (s) as a float.

    This and :class:`HHTParameters` are the one check of the integration
    parameters; configuration layers call them and re-word the error.

    Raises
    ------
    FemError
        Unless ``dt > 0`` (NaN is rejected too).
    """
    if not dt > 0:
        raise FemError(f"time step must be positive, got {dt}")
    return float(dt)


def _newmark_coefficients(dt: float, params: HHTParameters) -> tuple[float, float]:
    """``(1 / (beta dt^2), gamma / (beta dt))``."""
    be = params.beta
    return 1.0 / (be * dt * dt), params.gamma / (be * dt)


def _csc_system(M, C, K) -> tuple[sp.csc_matrix, sp.csc_matrix, sp.csc_matrix]:
    M, C, K = (sp.csc_matrix(X) for X in (M, C, K))
    n = K.shape[0]
    if K.shape != (n, n) or M.shape != (n, n) or C.shape != (n, n):
        raise FemError(f"M, C, K shapes differ: {M.shape}, {C.shape}, {K.shape}")
    return M, C, K


#: relative asymmetry per row, ``|X x - X^T x| / (|X| |x|)``, above which a matrix is
#: refused: round-off of assembled symmetric element matrices is ~1e-16
_ASYMMETRY_TOL = 1e-10


def _rowwise(X: sp.csc_matrix, name: str) -> sp.csr_matrix:
    """``X`` in CSR for the step's products, without a copy.

    The transpose of a CSC matrix is a CSR matrix on the same arrays, and ``X`` is
    symmetric (the Cholesky factor of ``A`` needs it), so ``X.T`` is ``X`` row-wise.
    On the ``fine`` 3D mesh the copies this saves are ~2.7 GB. The symmetry is
    checked row by row with a random vector: ``|X x - X^T x| <= tol |X| |x|``
    (two products and a temporary array of ``|X|``'s values, once per run).
    """
    x = np.random.default_rng(0).standard_normal(X.shape[0])
    absX = sp.csc_matrix((np.abs(X.data), X.indices, X.indptr), shape=X.shape)
    bound = _ASYMMETRY_TOL * (absX @ np.abs(x))
    gap = np.abs(X @ x - X.T @ x)
    if np.any(gap > bound):
        i = int(np.argmax(gap - bound))
        raise FemError(
            f"{name} is not symmetric: row {i} of {name} x and {name}^T x differ "
            f"by {gap[i]:.3e}, {gap[i] / max(bound[i], 1e-300) * _ASYMMETRY_TOL:.1e}"
            f" of |{name}| |x|; HHT needs symmetric M, C and K"
        )
    return X.T


def effective_matrix(M, C, K, dt: float, params: HHTParameters = HHTParameters()) -> sp.csc_matrix:
    """The HHT effective matrix that :class:`HHT` factorises.

    ``A = M / (beta dt^2) + (1+alpha) gamma / (beta dt) C + (1+alpha) K``.

    Parameters
    ----------
    M, C, K : sparse matrices, shape (n, n)
        Mass, damping and stiffness.
    dt : float
        Time step (s).
    params : HHTParameters
        Integration parameters.

    Returns
    -------
    A : scipy.sparse.csc_matrix, shape (n, n)
    """
    dt = validate_dt(dt)
    M, C, K = _csc_system(M, C, K)
    c0, c1 = _newmark_coefficients(dt, params)
    al = params.alpha
    return (c0 * M + (1 + al) * c1 * C + (1 + al) * K).tocsc()


@dataclass
class HHTState:
    """Everything needed to continue a run.

    Attributes
    ----------
    t : float
        Time (s).
    step : int
        Number of steps taken.
    u, v, a : ndarray, shape (n,)
        Displacement, velocity, acceleration.
    f : ndarray, shape (n,)
        External load at ``t``.
    fc : ndarray, shape (n,)
        Coupling force vector ``G^T F`` at ``t``.
    coupling_force : ndarray, shape (nc,)
        Coupling forces ``F`` at ``t`` (empty without coupling).
    gaps : ndarray, shape (nc,)
        Coupling gaps ``g`` at ``t``.
    newton_iterations : int
        Newton iterations of the last step.
    products : ndarray, shape (7, n) or (0, 0)
        ``M u, M v, M a, C u, C v, C a, K u`` at ``t`` (computed from ``u, v, a``
        when empty, e.g. for a state built by hand).
    """

    t: float
    step: int
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    f: np.ndarray
    fc: np.ndarray
    coupling_force: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gaps: np.ndarray = field(default_factory=lambda: np.zeros(0))
    newton_iterations: int = 0
    products: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def to_dict(self) -> dict[str, np.ndarray]:
        return {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_dict(cls, d) -> HHTState:
        kw: dict[str, Any] = {f.name: np.array(d[f.name]) for f in fields(cls) if f.name in d}
        kw["t"] = float(kw["t"])
        kw["step"] = int(kw["step"])
        kw["newton_iterations"] = int(kw["newton_iterations"])
        return cls(**kw)


@dataclass(frozen=True, eq=False)
class RayleighSplit:
    """``C = alpha (M - M0) + beta (K - K0) + C0``: Rayleigh damping outside a rest.

    The system's parts split into Rayleigh-damped ones (one ``alpha``, ``beta``) and a
    rest with mass ``M0``, stiffness ``K0`` and damping ``C0`` (on the 3D track: the
    ballast and subgrade against the sleepers, rails, pads, far field and vehicle).
    The step then needs ``M u`` and the rest's three small products instead of ``M u``
    and ``C u`` (:class:`HHT`). ``C u`` is then derived, not a product: its round-off
    is ``b_R`` times that of the derived ``K u``, and the carried ``C a``, ``C v`` drift
    between refreshes by up to ~1e-10 of their size at dt = 50 us (3e-8 at alpha = 0),
    against ~1e-12 without the split. Their weight in the right-hand side is
    ``(1+alpha) (c1 h - dt (1-gamma))`` (zero at alpha = 0, ~-0.002 dt at -0.05), so
    the displacements move by ~1e-13 of their size.

    Attributes
    ----------
    alpha : float
        Mass-proportional coefficient (1/s).
    beta : float
        Stiffness-proportional coefficient (s).
    M0, K0, C0 : sparse matrices, shape (n, n)
        The rest's mass, stiffness and damping, symmetric.
    """

    alpha: float
    beta: float
    M0: sp.spmatrix
    K0: sp.spmatrix
    C0: sp.spmatrix


#: relative gap per row, ``|C x - C' x| / (|C| |x|)``, above which a RayleighSplit is
#: refused (``C'`` the split's damping): the two assemble the same element matrices in
#: another order, ~1e-15 apart; a split of another system differs at O(1)
_SPLIT_TOL = 1e-9


#: nonzeros of K from which the step's two products run on two threads
_THREADED_NNZ = 200_000
_POOL: ThreadPoolExecutor | None = None
_POOL_LOCK = threading.Lock()


def _matvec_pool() -> ThreadPoolExecutor:
    """The one worker thread of :meth:`HHT._matvecs`, made on first use (per process)."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(max_workers=1, thread_name_prefix="hht-matvec")
        return _POOL


def _forget_pool() -> None:
    """In a forked child the parent's worker thread does not exist: make a new one."""
    global _POOL, _POOL_LOCK
    _POOL, _POOL_LOCK = None, threading.Lock()


os.register_at_fork(after_in_child=_forget_pool)


def _per_system(k: int, loads, couplings) -> tuple[list, list]:
    """One load and one coupling per system (None where not given); FemError otherwise."""
    loads = [None] * k if loads is None else list(loads)
    couplings = [None] * k if couplings is None else list(couplings)
    if len(loads) != k or len(couplings) != k:
        raise FemError(
            f"step_many: {k} states, {len(loads)} loads and "
            f"{len(couplings)} couplings; give one of each per system"
        )
    return loads, couplings


def _check_own_arrays(states, n: int) -> None:
    """Refuse to overwrite states whose arrays overlap (``[s, s]``, ``u is v``, two
    views of one buffer) or that the update cannot fill in place: it reads a row of
    each input before writing that row of its own output only."""
    spans = []
    for j, arrays in enumerate(states):
        for name, x, shape in zip(("u", "v", "a", "products"), arrays, ((n,), (n,), (n,), (7, n))):
            where = f"step_many(overwrite=True): states[{j}].{name}"
            if x.shape != shape:
                raise FemError(f"{where}: expected shape {shape}, got {x.shape}")
            check_output(x, where)
            spans.append((*_byte_bounds(x), f"states[{j}].{name}"))
    spans.sort()
    for (_, hi, first), (lo, _, second) in zip(spans, spans[1:]):
        if lo < hi:
            raise FemError(
                f"step_many(overwrite=True): {second} shares memory with "
                f"{first}; give each state its own arrays"
            )


def _byte_bounds(x: np.ndarray) -> tuple[int, int]:
    """The first and one past the last byte ``x`` addresses (numpy's ``byte_bounds``,
    which moved between numpy 1 and 2)."""
    lo = hi = x.__array_interface__["data"][0]
    for size, stride in zip(x.shape, x.strides):
        extent = (size - 1) * stride
        lo, hi = (lo + extent, hi) if extent < 0 else (lo, hi + extent)
    return lo, hi + x.itemsize


def _row_halves(X: sp.csr_matrix) -> tuple[int, sp.csr_matrix, sp.csr_matrix]:
    """``(r, X[:r], X[r:])`` with ``r`` the row that halves the nonzeros of ``X``.

    The two blocks share ``X``'s ``data`` and ``indices`` (slices, not copies); only
    their row pointers are new."""
    ip = X.indptr
    r = int(np.searchsorted(ip, ip[-1] // 2))

    def rows(a: int, b: int) -> sp.csr_matrix:
        lo, hi = ip[a], ip[b]
        # the arrays are set on an empty matrix: the constructor would prune (copy) a
        # slice that is less than half of its base array
        block = sp.csr_matrix((b - a, X.shape[1]), dtype=X.dtype)
        block.indptr = (ip[a : b + 1] - lo).astype(X.indptr.dtype)
        block.indices, block.data = X.indices[lo:hi], X.data[lo:hi]
        return block

    return r, rows(0, r), rows(r, X.shape[0])


def _forget_slot(ref: weakref.ref, slot: int) -> None:
    """Finalizer of a coupling: free its slot in the integrator, if that still lives."""
    integ = ref()
    if integ is not None:
        integ._forget(slot)


class HHT:
    """HHT-alpha integrator with one factorisation per run.

    Parameters
    ----------
    M, C, K : sparse matrices, shape (n, n)
        Mass, damping and stiffness: symmetric (an asymmetric one is refused) with
        ``A`` positive definite. The step's products use them in place, not a
        copy: do not change them while the integrator is in use.
    dt : float
        Constant time step (s).
    params : HHTParameters
        Integration parameters.
    coupling : PointCoupling, optional
        Nonlinear point coupling solved by Newton inside each step.
    backend : Backend
        Linear solver back-end for ``A``.
    newton_tol : float
        Absolute tolerance on the gap residual (units of the gaps, e.g. m).
    newton_max_iter : int
        Newton iteration limit; exceeding it raises :class:`ConvergenceError`.
    cache_bytes : float
        Memory budget of the cache of ``A^{-1}`` columns (bytes). The default 4 GB
        holds the columns of the 20 m between the paper's front and rear wheels on
        the 3D ``default`` mesh (about 1070 columns of 2 MB; half of that with a
        ``mirror``), which every wheel of a rail then shares. Each system of
        :meth:`step_many` also keeps its own matrices of the distinct columns its
        points touch (for the 27-DOF vehicle on ``default``, 40 columns of n doubles,
        ~79 MB; 20 n, ~40 MB, with a ``mirror``), outside this budget.
    rayleigh : RayleighSplit, optional
        ``C`` as Rayleigh damping plus a rest (checked row by row against ``C``). The
        step then forms ``M u1`` and the rest's products ``M0 u1, K0 u1, C0 u1``, and
        ``K u1``, ``C u1`` from the step's equation: on the 90 m 3D ``default`` track
        9.9 M nonzeros instead of the 16.3 M of ``M`` and ``C`` (``docs/theory.md`` §5).
    mirror : (ndarray of int, ndarray), optional
        A mirror symmetry ``(p, s)`` of ``M``, ``C`` and ``K`` (signed permutation,
        see :mod:`~railvti.fem.mirror`; checked on ``A``). ``A`` is then factorised
        as its symmetric and antisymmetric halves
        (:func:`~railvti.fem.mirror.factorize_mirrored`: on the 3D ``default``
        track 59 % of the full factor's nonzeros, a solve 64-86 % of the full
        one's in four runs on a shared machine), and the cache keeps the halves'
        columns, which a DOF and its mirror image share
        (:class:`~railvti.fem.coupling.InverseColumns`).
    """

    def __init__(
        self,
        M,
        C,
        K,
        dt: float,
        params: HHTParameters = HHTParameters(),
        coupling: PointCoupling | None = None,
        *,
        backend: Backend | str = Backend.AUTO,
        newton_tol: float = 1e-12,
        newton_max_iter: int = 50,
        cache_bytes: float = 4e9,
        mirror: tuple[np.ndarray, np.ndarray] | None = None,
        rayleigh: RayleighSplit | None = None,
    ):
        self.dt = validate_dt(dt)
        self.M, self.C, self.K = _csc_system(M, C, K)
        self.n = self.K.shape[0]
        self.params = params
        self.coupling = coupling
        self.newton_tol = newton_tol
        self.newton_max_iter = newton_max_iter
        self._c0, self._c1 = _newmark_coefficients(self.dt, params)
        al, ga, c0, c1, dt = params.alpha, params.gamma, self._c0, self._c1, self.dt
        h = dt * dt * (0.5 - params.beta)
        # the right-hand side on the carried (Mu, Mv, Ma, Cu, Cv, Ca, Ku); see step_many
        self._rhs_coef = np.array(
            [
                c0,
                c0 * dt,
                c0 * h,
                (1 + al) * c1,
                (1 + al) * c1 * dt - 1.0,
                (1 + al) * (c1 * h - dt * (1 - ga)),
                al,
            ]
        )
        # the products of a step, row-wise: CSR is ~1.6x faster than CSC in scipy
        rows = [_rowwise(X, name) for X, name in zip((self.M, self.C, self.K), "MCK")]
        A = effective_matrix(self.M, self.C, self.K, self.dt, params)
        name = "the HHT effective matrix c0 M + (1 + alpha) (c1 C + K)"
        hint = "a DOF with neither mass nor stiffness, or a negative mass, damping or stiffness"
        self.factor: Factor = (
            factorize(A, backend, name=name, hint=hint)
            if mirror is None
            else factorize_mirrored(A, mirror, backend, name=name, hint=hint)
        )
        self.M, self.C, self.K = rows
        self._row_cuts: dict[int, tuple] = {}  # id(X) -> (X, r, X[:r], X[r:])
        self.rayleigh = None if rayleigh is None else self._checked_split(rayleigh)
        self._cache_bytes = cache_bytes
        self._blocks: tuple | None = None  # see _workspace
        self._watched: set[int] = set()  # slots of the cache with a finalizer
        self.cache: InverseColumns | None = None
        if coupling is not None:
            self._columns()

    def _checked_split(self, r: RayleighSplit) -> RayleighSplit:
        """``r`` with its rest in CSR, refused unless it gives ``C`` row by row."""
        rest = [
            _rowwise(sp.csc_matrix(X), name)
            for X, name in zip((r.M0, r.K0, r.C0), ("M0", "K0", "C0"))
        ]
        if any(X.shape != self.K.shape for X in rest):
            raise FemError(f"Rayleigh split: M0, K0, C0 must have shape {self.K.shape}")
        x = np.random.default_rng(1).standard_normal(self.n)
        M0x, K0x, C0x = (X @ x for X in rest)
        split = r.alpha * (self.M @ x - M0x) + r.beta * (self.K @ x - K0x) + C0x
        absC = sp.csr_matrix(
            (np.abs(self.C.data), self.C.indices, self.C.indptr), shape=self.C.shape
        )
        # the bound holds every term's size, so rows where C is empty (the rest's, tied
        # DOFs) are bounded by the round-off of M - M0 and K - K0, not by zero
        absx = np.abs(x)
        size = (
            absC @ absx
            + r.alpha * (abs(self.M) @ absx + abs(rest[0]) @ absx)
            + r.beta * (abs(self.K) @ absx + abs(rest[1]) @ absx)
            + abs(rest[2]) @ absx
        )
        gap, bound = np.abs(self.C @ x - split), _SPLIT_TOL * size
        if np.any(gap > bound):
            i = int(np.argmax(gap - bound))
            raise FemError(
                f"Rayleigh split: alpha (M - M0) + beta (K - K0) + C0 is not C "
                f"(row {i}: {gap[i]:.3e} apart); give the rest's matrices of "
                "this system"
            )
        return RayleighSplit(r.alpha, r.beta, *rest)

    # ------------------------------------------------------------------ setup
    def initial_state(
        self,
        u0: np.ndarray,
        v0: np.ndarray | None = None,
        a0: np.ndarray | None = None,
        t0: float = 0.0,
        load: LoadFunction | np.ndarray | None = None,
        coupling: PointCoupling | None = None,
    ) -> HHTState:
        """State at ``t0``; ``a0`` is computed from equilibrium when omitted.

        Without ``a0`` the mass matrix must be non-singular. Starting from a
        static equilibrium (:func:`railvti.fem.static.solve_static`), pass
        ``a0 = zeros`` instead: then massless DOFs are allowed. ``coupling`` is
        that of the system this state belongs to (:meth:`step_many`; default: the
        integrator's own).
        """
        coupling = self.coupling if coupling is None else coupling
        u0 = np.asarray(u0, dtype=float).copy()
        v0 = np.zeros(self.n) if v0 is None else np.asarray(v0, dtype=float).copy()
        f0 = self._load(load, t0)
        fc, F, g = self._coupling_force(coupling, u0, t0)
        if a0 is None:
            r = f0 - self.C @ v0 - self.K @ u0 - fc
            a0 = factorize(self.M, backend=Backend.AUTO).solve(r)
        a0 = np.asarray(a0, dtype=float).copy()
        return HHTState(float(t0), 0, u0, v0, a0, f0, fc, F, g, 0, self.products(u0, v0, a0))

    def _load(self, load, t) -> np.ndarray:
        if load is None:
            return np.zeros(self.n)
        if callable(load):
            f = np.asarray(load(t), dtype=float)
        else:
            f = np.asarray(load, dtype=float)
        if f.shape != (self.n,):
            raise FemError(f"load must have shape ({self.n},), got {f.shape}")
        return f

    def _geometry(self, coupling: PointCoupling, t: float) -> CouplingGeometry:
        geom = coupling.geometry(t)
        check_geometry(geom, self.n)
        return geom

    def _coupling_force(self, coupling, u, t):
        if coupling is None:
            return np.zeros(self.n), np.zeros(0), np.zeros(0)
        geom = self._geometry(coupling, t)
        g = geom.gaps(u)
        F, _ = coupling.force(g)
        return scatter_coupling_force(self.n, geom, F), F, g

    # ------------------------------------------------------------------ stepping
    def _matvecs(self, pairs, out) -> None:
        """``out[i][:] = X_i @ x_i`` for ``pairs = [(X_i, x_i), ...]`` on two threads.

        scipy's CSR product releases the GIL, and a step's BLAS runs on one thread,
        so a second thread takes the lower rows of every product: each matrix is cut
        once at the row that halves its nonzeros (:func:`_row_halves`, views of its
        arrays). Giving whole products to the two threads instead left the main one
        waiting for ``C`` (2.5 times the nonzeros of ``M`` on the 3D track): 9 ms of a
        17 ms pair on the 90 m ``default`` track. Below :data:`_THREADED_NNZ`
        nonzeros handing work over costs more than it saves (2D track: 35 against
        100 us for two products).
        """
        if self.K.nnz < _THREADED_NNZ:
            for (X, x), y in zip(pairs, out):
                y[:] = X @ x
            return
        halves = [self._halves(X) for X, _ in pairs]
        later = [
            _matvec_pool().submit(lower.dot, x) for (_, x), (_, _, lower) in zip(pairs, halves)
        ]
        for (_, x), (r, upper, _), y in zip(pairs, halves, out):
            y[:r] = upper @ x
        for fut, (r, _, _), y in zip(later, halves, out):
            y[r:] = fut.result()

    def _halves(self, X: sp.csr_matrix) -> tuple[int, sp.csr_matrix, sp.csr_matrix]:
        """``X``'s row halves (:func:`_row_halves`), cut once per matrix."""
        entry = self._row_cuts.get(id(X))
        if entry is None or entry[0] is not X:  # the entry holds X: its id is not reused
            entry = self._row_cuts[id(X)] = (X, *_row_halves(X))
        return entry[1:]

    def products(self, u: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``M u, M v, M a, C u, C v, C a, K u`` as rows of one array, shape (7, n)."""
        M, C = self.M, self.C
        pairs = [(M, u), (M, v), (M, a), (C, u), (C, v), (C, a), (self.K, u)]
        P = np.empty((7, self.n))
        self._matvecs(pairs, P)
        return P

    def step(self, s: HHTState, load: LoadFunction | np.ndarray | None = None) -> HHTState:
        """Advance one step from ``s``; ``load`` gives f at the new time."""
        return self.step_many([s], [load], [self.coupling])[0]

    def step_many(
        self,
        states: Sequence[HHTState],
        loads: Sequence[LoadFunction | np.ndarray | None] | None = None,
        couplings: Sequence[PointCoupling | None] | None = None,
        *,
        overwrite: bool = False,
    ) -> list[HHTState]:
        """Advance ``k`` systems that share ``M, C, K`` and ``dt`` one step in lockstep.

        The systems differ in their loads, their couplings and their states (e.g.
        one vehicle at several speeds or on several profiles, on one track). They
        share the factor and the cache of ``A^{-1}`` columns (a column does not
        depend on the system), and per step take one multi-RHS solve of shape
        (n, k) and one pass of the products over the ``k`` displacements;
        each system's Newton runs on its own gaps. With ``k = 1`` this is
        :meth:`step`. The results equal ``k`` separate runs to round-off. An
        integrator steps one batch at a time: its work blocks are reused from step to
        step, so two threads must not call it at once.

        Parameters
        ----------
        states : sequence of HHTState, length k
        loads : sequence, length k, optional
            Each system's load (as for :meth:`step`); default none.
        couplings : sequence of PointCoupling or None, length k, optional
            Each system's coupling; default none. A coupling object may keep state
            between calls (the wheel-rail contact keeps its last compressions), so
            give each system its own. A system may leave the batch at any step
            (then :meth:`release` its coupling).
        overwrite : bool
            Write the new states into the arrays of ``states`` (``u, v, a`` and the
            carried products), as ``overwrite_a`` in scipy.linalg: the old states then
            hold the new values and must not be used again. It saves a third of the
            update's memory traffic (a new array is read from memory before it is
            written). The states are written only once every system's coupling has
            converged: after a :class:`ConvergenceError` they are intact. The old
            objects keep their time, step, load and coupling fields: do not read
            them. Each state must own its arrays (FemError otherwise). Default
            False.

        Returns
        -------
        list of HHTState, length k
        """
        k = len(states)
        if k == 0:
            return []
        loads, couplings = _per_system(k, loads, couplings)
        if any(c is not None for c in couplings):
            self._columns()
        B, U, MU, Uc, rest = self._workspace(k)
        Ps, f1s = self._carried_and_loads(states, loads)
        olds = [(s.u, s.v, s.a, P) for s, P in zip(states, Ps)]
        if overwrite:  # before the solve and the couplings: a refusal changes nothing
            _check_own_arrays(olds, self.n)
        # b = (1+al) f1 - al f + al (K u + G^T F + C v) + c0 M u_p - (1+al) (C v_p
        # - c1 C u_p), with u_p, v_p Newmark's predictors: one pass over the seven
        # carried products per system
        al = self.params.alpha
        rhs_many(
            self._rhs_coef, Ps, f1s, [s.fc for s in states], [s.f for s in states], 1 + al, al, B
        )
        U = self._solve_block(B, U, k)
        out = [self._couple(j, k, s, c, U[:, j]) for j, (s, c) in enumerate(zip(states, couplings))]
        aR, bR = self._new_products(U, Uc, MU, rest)
        new_states = olds if overwrite else self._new_arrays(k)
        p, dt = self.params, self.dt
        update_many(
            U,
            MU,
            (rest[0], rest[1], rest[2]),
            B,
            olds,
            [o[3] for o in out],
            new_states,
            np.array([self._c0, dt, dt * dt * (0.5 - p.beta), p.gamma, al, aR, bR, self._c1]),
        )
        return [
            HHTState(t1, s.step + 1, u1, v1, a1, f1, fc1, F, g, iters, P1)
            for s, f1, (t1, F, g, fc1, iters), (u1, v1, a1, P1) in zip(states, f1s, out, new_states)
        ]

    def _carried_and_loads(
        self, states: Sequence[HHTState], loads: list
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Each system's carried products (recomputed when missing, and every
        ``REFRESH_PRODUCTS`` steps against drift) and its load at the step's end."""
        Ps, f1s = [], []
        for s, load in zip(states, loads):
            fresh = s.products.shape != (7, self.n) or (
                s.step > 0 and s.step % REFRESH_PRODUCTS == 0
            )
            Ps.append(self.products(s.u, s.v, s.a) if fresh else s.products)
            f1s.append(self._load(load, s.t + self.dt))
        return Ps, f1s

    def _solve_block(self, B: np.ndarray, U: np.ndarray | None, k: int) -> np.ndarray:
        """``A^{-1} B``, shape (n, k) column-major, into ``U`` where the factor fills it."""
        # a single system solves a vector: CHOLMOD's one-column solve is its fastest path
        into = None if U is None else U[:, 0] if k == 1 else U
        X = self.factor.solve(B[:, 0] if k == 1 else B, out=into)
        return np.asfortranarray(X.reshape(self.n, k)) if U is None else U

    def _couple(
        self, j: int, k: int, s: HHTState, coupling: PointCoupling | None, u_free: np.ndarray
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, int]:
        """System ``j``'s coupling forces on its uncoupled solution ``u_free`` (corrected
        in place): ``(t1, F, gaps, the force on the DOFs, Newton iterations)``. A failure
        in a batch names the system (``ConvergenceError.system``)."""
        t1 = s.t + self.dt
        if coupling is None:
            return t1, np.zeros(0), np.zeros(0), np.zeros(self.n), 0
        try:
            F, g, iters, fc1 = self._solve_coupling(coupling, s, u_free, t1)
        except ConvergenceError as exc:
            if k == 1:
                raise
            err = ConvergenceError(f"system {j} of {k}: {exc}")
            err.system = j  # which of ``states`` failed, for the caller
            raise err from exc
        return t1, F, g, fc1, iters

    def _new_products(
        self, U: np.ndarray, Uc: np.ndarray, MU: np.ndarray, rest: np.ndarray
    ) -> tuple[float, float]:
        """The products of the new displacements the carried ones need: ``M u1`` and
        ``C u1`` (or, with a Rayleigh split, ``M u1`` and the rest's products); the others
        follow by Newmark's recursion and the step's equation. Returns the split's
        ``(alpha, beta)`` (zeros without one)."""
        Uc[:] = U  # CSR times a C-ordered block: no copy per product
        if self.rayleigh is None:
            self._matvecs([(self.M, Uc), (self.C, Uc)], [MU, rest[2]])
            return 0.0, 0.0  # rest[0:2] stay zero (_workspace)
        R = self.rayleigh
        self._matvecs(
            [(self.M, Uc), (R.M0, Uc), (R.K0, Uc), (R.C0, Uc)], [MU, rest[0], rest[1], rest[2]]
        )
        return R.alpha, R.beta

    def _new_arrays(self, k: int) -> list[tuple[np.ndarray, ...]]:
        """Arrays for ``k`` new states: ``u, v, a`` (n,) and the carried products (7, n)."""
        n = self.n
        return [(np.empty(n), np.empty(n), np.empty(n), np.empty((7, n))) for _ in range(k)]

    def _workspace(self, k: int) -> tuple[np.ndarray, ...]:
        """The step's (n, k) blocks ``B`` and ``U`` (column-major, as the solve takes and
        gives them; ``U`` None unless the factor solves into it, ``fills_out``), ``M U``,
        ``U`` row-major (for the products) and the three of the damping's products,
        kept while ``k`` stays: made anew each step, the 3D track's ~130 MB (k = 14)
        would be page-faulted in anew too."""
        split = self.rayleigh is not None
        if self._blocks is None or self._blocks[0].shape[1] != k or self._blocks[5] != split:
            n = self.n
            # without a split the kernel's rest is (0, 0, C u1): the zeros once
            rest = np.empty((3, n, k)) if split else np.zeros((3, n, k))
            # U only for a factor that solves into it; another returns a column-major
            # block of its own (CHOLMOD's), and a copy into U would only add a pass
            U = np.empty((n, k), order="F") if self.factor.fills_out else None
            self._blocks = (
                np.empty((n, k), order="F"),
                U,
                np.empty((n, k)),
                np.empty((n, k)),
                rest,
                split,
            )
        return self._blocks[:5]

    def release(self, coupling: PointCoupling) -> None:
        """Free the cache's matrix of columns for ``coupling``'s system.

        For a system that leaves a :meth:`step_many` batch early (its coupling's
        garbage collection frees it too)."""
        if self.cache is not None:
            self.cache.release(id(coupling))

    def warm_cache(self, couplings: Sequence[PointCoupling | None], t: float) -> int:
        """Compute, before the first step, the columns of ``A^{-1}`` that the couplings
        reach from ``t`` on before any of them enters DOFs it has never involved
        (:meth:`~railvti.fem.coupling.Extent.extent_dofs`; for a train, the rail
        from its last wheel to beyond its first), one multi-RHS solve per part of the
        factor.

        Without it the steps compute these columns themselves, a look-ahead at a time;
        on one BLAS thread (as :func:`railvti.analysis.transient.simulate` runs both)
        the numbers are the same either way: a column's bits do not depend on the
        block it was solved in (:class:`~railvti.fem.coupling.InverseColumns`).
        Like the factorisation, this is set-up that does not grow with the number of
        steps: on the 90 m 3D ``default`` track it is about a third of all the
        columns a passage solves.

        Parameters
        ----------
        couplings : sequence of PointCoupling or None
            The systems' couplings (those without :class:`~railvti.fem.coupling.Extent`
            are skipped).
        t : float
            Time (s) the steps start from.

        Returns
        -------
        int
            DOFs warmed: 0 if no coupling has an extent, or its columns do not fit in
            the cache's budget together (then the steps compute them as they go).
        """
        # cast: mypy does not narrow one protocol (PointCoupling) to another by isinstance
        spans = [cast(Extent, c).extent_dofs(t) for c in couplings if isinstance(c, Extent)]
        if not spans:
            return 0
        cache = self._columns()
        d = np.unique(np.concatenate(spans))
        if not cache.fits(d):
            return 0
        cache.prefetch(d)
        return int(d.size)

    def _columns(self) -> InverseColumns:
        """The cache of ``A^{-1}`` columns, created on first need."""
        if self.cache is None:
            self.cache = InverseColumns(self.factor, self._cache_bytes)
        return self.cache

    def _forget(self, slot: int) -> None:
        """Drop the cache's matrix of a system whose coupling is gone."""
        self._watched.discard(slot)
        if self.cache is not None:
            self.cache.release(slot)

    def _solve_coupling(self, coupling: PointCoupling, s: HHTState, u: np.ndarray, t1: float):
        """Newton on the gaps of ``coupling``'s system from its linear predictor ``u``
        (updated in place to ``u_{n+1}``); returns ``F, g, iterations, G^T F``."""
        al = self.params.alpha
        slot = id(coupling)  # the cache keeps one matrix of columns per system
        if slot not in self._watched:
            # a system dropped without release() frees its matrix with its coupling
            self._watched.add(slot)
            # the finalizer holds the integrator weakly: a coupling that outlives it
            # (a model kept by the caller) must not keep its factor alive
            weakref.finalize(coupling, _forget_slot, weakref.ref(self), slot)
        geom = self._geometry(coupling, t1)
        nc, k = geom.dofs.shape
        cache = self._columns()
        if isinstance(coupling, Extent) and not cache.has(geom.dofs, slot):
            # one batch of columns for the next stretch, not a few at every step
            cache.prefetch(np.concatenate([geom.dofs.ravel(), coupling.upcoming_dofs(t1)]))
        # W = G A^{-1} G^T from the (nc k)^2 entries of A^{-1} the gaps touch
        Bk = cache.block(geom.dofs, slot).reshape(nc, k, nc, k)
        W = np.einsum("ia,iajb,jb->ij", geom.coeffs, Bk, geom.coeffs)
        g0 = geom.gaps(u)
        g_start = s.gaps if s.gaps.shape == g0.shape else g0
        try:
            g, F, iters = solve_gaps(
                g0,
                W,
                1 + al,
                coupling.force,
                g_start,
                tol=self.newton_tol,
                max_iter=self.newton_max_iter,
            )
        except ConvergenceError as exc:
            raise ConvergenceError(f"step {s.step + 1} (t = {t1:.6f} s): {exc}") from exc
        cache.subtract(u, geom.dofs, geom.coeffs * F[:, None], 1 + al, slot)
        return F, g, iters, scatter_coupling_force(self.n, geom, F)
