"""Track receptance (Fig. 5b): direct sweep of the 2D track, reduced model of the 3D track.

Loading: an *axle*, i.e. the same vertical load on both rails at the mid-span
(or sleeper) nearest the centre ``x = L/2`` of the mesh. By symmetry each rail
then carries its wheel load as in the 2D model (one rail, half sleepers), so
the left-rail deflection under 85 kN per rail (a 170 kN axle) is compared with
the 2D deflection under 85 kN, and the receptance is the left-rail displacement
per newton on each rail.

Receptance by a reduced (projection) model
------------------------------------------
A direct complex sweep of ``A(w) = K - w^2 M + i w C`` is too slow on the
``default`` mesh (one SuperLU factorisation of the full system, measured on an
earlier 223 572-DOF ``default``: 190 s and 7 GB with CHOLMOD's ordering, much more
with SuperLU's own).
:func:`reduced_model` therefore

1. restricts the system *exactly* to the fields symmetric about ``z = 0`` and
   ``x = L/2`` (the centred axle load has both symmetries;
   :meth:`Track3D.symmetric_basis`; tied DOFs left out): 53 301 DOFs on
   ``default``, one complex factorisation ~2.5 s, 27M nonzeros;
2. builds a real orthonormal basis from complex shifts ``w_j``: at each shift
   ``A(w_j)`` is factorised once and the first ``n_moments`` Taylor
   coefficients of ``u(w) = A(w)^-1 f`` (one solve each) are added (real and
   imaginary parts), so the Galerkin model matches ``u`` and its first
   derivatives at every shift;
3. refines adaptively: the exact response at the midpoint of every
   unconverged interval is compared with the reduced one *before* it is
   added; intervals with output error ``> tol`` are split.

The small dense model is swept through a complex Schur form (one triangular
solve per frequency). Measured on the 90 m ``default`` mesh (alone on 2 cores):
67 shifts, basis 792, largest midpoint error 8.0e-4, 289 s in total; on an
earlier default mesh, errors against independent direct complex solves were
5e-7 or less at 20-1500 Hz (docs/receptance3d.md).

Static deflection under 85 kN per rail at the centre mid-span (measured):
coarse 1.2028 mm (18 468 DOFs), default 1.1882 mm (247 881 DOFs), against
1.0546 mm of the 2D model (ratio 1.14 and 1.13).
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railvti.fem.frequency import frequency_response
from railvti.fem.solvers import Backend, factorize, fill_reducing_ordering
from railvti.track.track3d import Track3D

from ..config import ModelKind, RunConfig
from ..output.tables import null_nan
from ..signals import band_peaks, detect_peaks
from .static import LoadPoint, _load_node, axle_load, build_track3d_model, track2d_matrices

__all__ = [
    "Receptance", "Receptance3D", "receptance2d", "receptance3d", "ReducedModel",
    "ReductionStats", "reduced_model", "PEAK_PROMINENCE",
]

log = logging.getLogger(__name__)

#: Peak detection threshold of the 3D receptance (prominence of ``log |H|``).
PEAK_PROMINENCE = 0.05


@dataclass
class Receptance:
    """Receptance |u/F| of the rail at a point, over frequency (Fig. 5b).

    Attributes
    ----------
    frequency : ndarray, shape (nf,)
        Frequencies (Hz).
    response : ndarray, complex, shape (nf,)
        Displacement per unit force (m/N).
    peaks_hz : ndarray
        Detected resonances (Hz).
    load_x : float
        Load and response position (m).
    point : LoadPoint
        Mid-span or above a sleeper.
    model : ModelKind
        The track model that computed it.
    extra : dict
        Model-specific figures for ``summary.json`` (JSON-ready values).
    """

    frequency: np.ndarray
    response: np.ndarray
    peaks_hz: np.ndarray
    load_x: float
    point: LoadPoint
    model: ModelKind = ModelKind.TWO_D
    extra: dict = field(default_factory=dict)

    @property
    def amplitude(self) -> np.ndarray:
        return np.abs(self.response)

    @property
    def resonances_hz(self) -> dict[str, float]:
        """The three resonances of Fig. 5b: most prominent peak per band (:func:`band_peaks`),
        ``nan`` where the sweep has no maximum in a band."""
        return band_peaks(self.frequency, self.amplitude)

    def summary(self) -> dict:
        return {
            "model": self.model.value,
            "point": self.point.value,
            "load_x_m": self.load_x,
            "peaks_hz": [float(p) for p in self.peaks_hz],
            "resonances_hz": null_nan(self.resonances_hz),
            "frequency_range_hz": [float(self.frequency[0]), float(self.frequency[-1])],
            **self.extra,
        }

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "receptance.csv", out / "summary.json"]
        np.savetxt(
            paths[0],
            np.column_stack([self.frequency, self.amplitude, np.angle(self.response)]),
            delimiter=",", header="frequency_hz,receptance_m_per_n,phase_rad", comments="",
            fmt="%.9g",
        )
        paths[1].write_text(json.dumps(self.summary(), indent=2))
        if plots:
            from ..output.plots import plot_receptance

            paths.append(plot_receptance([self], out / "receptance.png"))
        return paths


def receptance2d(
    config: RunConfig | None = None,
    point: LoadPoint = LoadPoint.MIDSPAN,
    frequencies=None,
) -> Receptance:
    """Direct-sweep receptance of the 2D track (default 1-2000 Hz every 1 Hz)."""
    config = RunConfig() if config is None else config
    freqs = np.arange(1.0, 2001.0) if frequencies is None else np.asarray(frequencies, float)
    track, M, C, K = track2d_matrices(config)
    node, x = _load_node(track, point)
    d = track.rail.dof(node, "v")
    f = np.zeros(K.shape[0])
    f[d] = 1.0
    H = frequency_response(M, C, K, f, freqs, [d])[:, 0]
    return Receptance(freqs, H, detect_peaks(freqs, np.abs(H)), x, point)


@dataclass
class ReductionStats:
    """What :func:`reduced_model` did and measured.

    Attributes
    ----------
    reduced_dofs : int
        Size of the system the shifts factorise (the symmetric part, or all DOFs).
    shifts : int
        Complex factorisations (initial shifts plus accepted midpoints).
    shift_hz : list of float
        Their frequencies (Hz), ascending.
    midpoint_errors : list of (float, float)
        ``(f, error)`` of every midpoint check (Hz, relative output error).
    max_error : float or None
        Largest error at the accepted midpoints; ``None`` when ``max_shifts``
        stopped the refinement with intervals left unchecked.
    nnz_lu : int
        Nonzeros of L + U of the largest complex factor.
    symmetry_time_s, factor_time_s, total_time_s : float
        Wall time of the symmetric restriction, of all factorisations, and of
        the whole reduction (s; the total includes the other two).
    """

    reduced_dofs: int
    shifts: int
    shift_hz: list
    midpoint_errors: list
    max_error: float | None
    nnz_lu: int
    symmetry_time_s: float
    factor_time_s: float
    total_time_s: float

    @property
    def converged(self) -> bool:
        """Whether every interval met the tolerance within ``max_shifts``."""
        return self.max_error is not None


@dataclass
class ReducedModel:
    """Galerkin projection ``V^T (M, C, K) V`` of the track for frequency sweeps.

    Attributes
    ----------
    V : ndarray, shape (n, k)
        Orthonormal real basis.
    Mr, Cr, Kr : ndarray, shape (k, k)
    fr : ndarray, shape (k,)
        Projected load.
    stats : ReductionStats
        Shifts, measured midpoint errors and times of the reduction.
    """

    V: np.ndarray
    Mr: np.ndarray
    Cr: np.ndarray
    Kr: np.ndarray
    fr: np.ndarray
    stats: ReductionStats

    def solve(self, frequency: float) -> np.ndarray:
        """Reduced coordinates ``y`` at ``frequency`` (Hz); full field ``V @ y``."""
        w = 2.0 * np.pi * frequency
        return np.linalg.solve(self.Kr - w * w * self.Mr + 1j * w * self.Cr, self.fr)

    def response(self, frequencies, dof: int) -> np.ndarray:
        """Complex displacement at one DOF (m per unit load) over ``frequencies`` (Hz)."""
        return _ReducedSweep(self.Kr, self.Mr, self.Cr, self.fr).output(
            self.V[dof], np.asarray(frequencies, float))


class _ReducedSweep:
    """Fast sweep of ``(Kr - w^2 Mr + i w Cr) y = fr`` via a complex Schur form.

    With ``Mr = L L^T`` and ``q = L^T y`` the first-order form
    ``s x = A x + b``, ``x = (q, s q)``, ``A = [[0, I], [-Kt, -Ct]]``,
    ``Kt = L^-1 Kr L^-T``, ``Ct = L^-1 Cr L^-T``, ``b = (0, L^-1 fr)``, ``s = i w``,
    is reduced once to ``A = Z T Z^H`` (``T`` upper triangular); each frequency
    is then one triangular solve, O(k^2) instead of O(k^3).
    """

    def __init__(self, Kr, Mr, Cr, fr):
        import scipy.linalg as sla

        k = Kr.shape[0]
        L = np.linalg.cholesky(0.5 * (Mr + Mr.T))
        Li = sla.solve_triangular(L, np.eye(k), lower=True)
        Kt, Ct = Li @ Kr @ Li.T, Li @ Cr @ Li.T
        A = np.block([[np.zeros((k, k)), np.eye(k)], [-Kt, -Ct]])
        self.T, self.Z = sla.schur(A, output="complex")
        self.b = self.Z.conj().T @ np.concatenate([np.zeros(k), Li @ fr])
        self.Li, self.k = Li, k

    def _z(self, frequencies):
        import scipy.linalg as sla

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
        """``c^T y`` at each frequency, shape (nf,)."""
        cz = (self.Li @ c) @ self.Z[: self.k]
        return cz @ self._z(frequencies)


def _orth(V: list[np.ndarray], W: np.ndarray, drop: float = 1e-10) -> np.ndarray:
    """Columns of ``W`` orthonormalised against the blocks ``V`` and each other."""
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


def reduced_model(track: Track3D, f: np.ndarray, *, fmin: float = 1.0, fmax: float = 2000.0,
                  n_initial: int = 12, n_moments: int = 6, tol: float = 1e-3,
                  max_shifts: int = 80,
                  symmetric: bool = True,
                  output_dof: int | None = None) -> ReducedModel:  # fmt: skip
    """Reduced model by adaptive complex-shift rational Krylov (Hermite interpolation).

    1. If ``symmetric`` and the load is symmetric about ``z = 0`` and
       ``x = L/2``, the system is restricted exactly to the symmetric subspace
       (:meth:`Track3D.symmetric_basis`, ~n/4 DOFs).
    2. Shifts: ``n_initial`` frequencies uniform in ``sqrt(f)`` on
       ``[fmin, fmax]``. At each shift ``w_j`` the complex dynamic stiffness
       ``A_j = K - w_j^2 M + i w_j C`` is factorised once, and the first
       ``n_moments`` Taylor coefficients of ``u(w)`` about ``w_j``
       (``A_j u_m = (2 w_j M - i C) u_{m-1} + M u_{m-2}``, ``u_0 = A_j^-1 f``;
       one solve each, cheap next to the factorisation) join the basis (real
       and imaginary parts): the Galerkin reduced model then matches ``u`` and
       its first ``n_moments - 1`` frequency derivatives at every shift.
    3. Adaptive refinement: at the geometric midpoint of every interval not yet
       converged, the exact response (one more factorisation) is compared with
       the reduced one *before* that solution is added; intervals whose
       output error exceeds ``tol`` are split. This error is measured, not
       estimated, at the points where an interpolant is worst (between nodes).

    Parameters
    ----------
    track : Track3D
    f : ndarray, shape (n,)
        Load vector (N).
    fmin, fmax : float
        Frequency band (Hz).
    n_initial : int
        Initial number of shifts.
    n_moments : int
        Taylor coefficients per shift (``2 n_moments`` real basis vectors).
    tol : float
        Relative output error accepted at the interval midpoints.
    max_shifts : int
        Limit on the number of factorisations (a warning is logged when hit).
    symmetric : bool
        Use the symmetric subspace when the load allows it.
    output_dof : int, optional
        DOF of the output for the error test (default: the DOF of ``|f|`` max).
    """
    t0 = time.perf_counter()
    K, M, C = track.K, track.M, track.C
    d = int(np.argmax(np.abs(f))) if output_dof is None else int(output_dof)
    T = None
    if symmetric:
        T = track.symmetric_basis()
        if np.linalg.norm(f - T @ (T.T @ f)) > 1e-12 * np.linalg.norm(f):
            log.info("reduced model: load not symmetric, full system used")
            T = None
    if T is not None:
        K, M, C = ((T.T @ A @ T).tocsc() for A in (K, M, C))
        fs = T.T @ f
        cs = np.asarray(T[d].todense()).ravel()
    else:
        fs = f
        cs = np.zeros(f.size)
        cs[d] = 1.0
    perm = fill_reducing_ordering(K)
    t_sym = time.perf_counter() - t0
    blocks: list[np.ndarray] = []
    t_fac = 0.0
    nnz_lu = 0

    def exact(fr):
        nonlocal t_fac, nnz_lu
        w = 2 * np.pi * fr
        t1 = time.perf_counter()
        F = factorize(K - (w * w) * M + (1j * w) * C, Backend.SUPERLU, ordering=perm)
        t_fac += time.perf_counter() - t1
        nnz_lu = max(nnz_lu, F.nnz_factor())
        # Taylor coefficients of u(w) about w_j: A_j u_m = (2 w_j M - i C) u_{m-1} + M u_{m-2}
        us = [F.solve(fs)]
        prev = np.zeros_like(us[0])
        for _ in range(n_moments - 1):
            nxt = F.solve((2 * w) * (M @ us[-1]) - 1j * (C @ us[-1]) + M @ prev)
            prev = us[-1]
            us.append(nxt)
        return us

    proj = {"V": np.zeros((fs.size, 0)), "r": [np.zeros((0, 0))] * 3}

    def add(us):
        U = np.column_stack(us)
        q = _orth(blocks, np.concatenate([U.real, U.imag], axis=1))
        if not q.shape[1]:
            return
        blocks.append(q)
        # incremental projection: only the new columns are multiplied
        V0 = proj["V"]
        for i, B in enumerate((K, M, C)):
            Bq = B @ q
            R0, c = proj["r"][i], V0.T @ Bq
            proj["r"][i] = np.block([[R0, c], [c.T, q.T @ Bq]])
        proj["V"] = np.hstack([V0, q])

    def reduced_output(freqs):
        V = proj["V"]
        Kr, Mr, Cr = (0.5 * (B + B.T) for B in proj["r"])
        sw = _ReducedSweep(Kr, Mr, Cr, V.T @ fs)
        return sw.output(V.T @ cs, np.atleast_1d(freqs))

    nodes = list(np.linspace(np.sqrt(fmin), np.sqrt(fmax), n_initial) ** 2)
    for fr in nodes:
        add(exact(fr))
    intervals = list(zip(nodes[:-1], nodes[1:], strict=True))
    errors: list[tuple[float, float]] = []
    worst = 0.0
    converged = True
    while intervals:
        room = max(max_shifts - len(nodes), 0)
        if room < len(intervals):
            # every midpoint costs a factorisation: check only what the budget allows
            log.warning("reduced model: max_shifts = %d reached with %d intervals unchecked",
                        max_shifts, len(intervals) - room)  # fmt: skip
            converged = False
            intervals = intervals[:room]
            if not intervals:
                break
        mids = [np.sqrt(a * b) for a, b in intervals]
        Hr = reduced_output(mids)
        nxt = []
        for (a, b), fm, hr in zip(intervals, mids, Hr, strict=True):
            us = exact(fm)
            he = cs @ us[0]
            err = float(abs(hr - he) / abs(he))
            errors.append((float(fm), err))
            worst = max(worst, err) if err < tol else worst
            log.info("reduced model: %.1f Hz, output error %.2e (%d shifts)", fm, err,
                     len(nodes) + 1)  # fmt: skip
            add(us)
            nodes.append(fm)
            if err >= tol:
                nxt += [(a, fm), (fm, b)]
        intervals = nxt if converged else []
    V = proj["V"]
    blocks.clear()
    Kr, Mr, Cr = (0.5 * (B + B.T) for B in proj["r"])
    fr_ = V.T @ fs
    Vfull = np.asarray(T @ V) if T is not None else V
    stats = ReductionStats(reduced_dofs=int(K.shape[0]), shifts=len(nodes),
                           shift_hz=sorted(float(x) for x in nodes),
                           midpoint_errors=sorted(errors),
                           max_error=float(worst) if converged else None, nnz_lu=nnz_lu,
                           symmetry_time_s=t_sym, factor_time_s=t_fac,
                           total_time_s=time.perf_counter() - t0)  # fmt: skip
    return ReducedModel(Vfull, Mr, Cr, Kr, fr_, stats)


@dataclass
class Receptance3D(Receptance):
    """:class:`Receptance` plus operating deflection shapes at the peaks (``ods_*.vtu``)."""

    track: Track3D | None = field(default=None, repr=False)
    reduced: ReducedModel | None = field(default=None, repr=False)

    def write_ods(self, out: str | Path) -> list[Path]:
        """One ``.vtu`` per peak with real and imaginary displacement (m/N)."""
        from railvti.mesh.vtkio import write_vtu

        paths = []
        for fp in self.peaks_hz:
            u = self.reduced.V @ self.reduced.solve(float(fp))
            ud = self.track.soil_displacement(u)
            paths.append(write_vtu(Path(out) / f"ods_{fp:.0f}Hz.vtu", self.track.mesh.points,
                                   self.track.mesh.cells, cell_data=self.track.mesh.cell_data(),
                                   point_data={"displacement_real_m_N": ud.real,
                                               "displacement_imag_m_N": ud.imag}))  # fmt: skip
        return paths

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        paths = super().to_dir(out, plots=plots)
        if self.track is not None and self.reduced is not None:
            paths += self.write_ods(out)
        return paths


def receptance3d(config: RunConfig | None = None, point: LoadPoint = LoadPoint.MIDSPAN,
                 frequencies=None, tol: float = 1e-3) -> Receptance3D:  # fmt: skip
    """Receptance of the 3D track (left rail, unit force on each rail) by a reduced model.

    Default frequencies: 1-500 Hz every 1 Hz, then 502-2000 Hz every 2 Hz.
    The reduced model (:func:`reduced_model`: symmetric quarter of the system,
    adaptive complex-shift rational Krylov) is built for the band of
    ``frequencies`` with output error ``tol`` at the interval midpoints.
    The mesh, its length and the faces with infinite elements come from
    ``config.track3d``.
    ``extra``: ``dofs``, ``reduced_dofs``, ``basis_size``, ``shifts``,
    ``reduction_converged``, ``max_midpoint_error`` (``None`` if not converged),
    ``factor_time_s`` (all shifts), ``reduction_time_s`` (the whole reduction,
    factorisations included), ``sweep_time_s``, ``nnz_lu`` (largest complex factor).
    """
    config = RunConfig() if config is None else config
    if frequencies is None:
        freqs = np.concatenate([np.arange(1.0, 501.0), np.arange(502.0, 2001.0, 2.0)])
    else:
        freqs = np.asarray(frequencies, float)
    track = build_track3d_model(config)
    f, x, d = axle_load(track, point, -1.0)  # upward unit force: H = u/F directly
    red = reduced_model(track, f, fmin=float(freqs.min()), fmax=float(freqs.max()), tol=tol,
                        output_dof=d)
    t0 = time.perf_counter()
    H = red.response(freqs, d)
    t_sweep = time.perf_counter() - t0
    st = red.stats
    extra = {
        "mesh_preset": config.track3d.mesh.value,
        "length_m": track.mesh.geometry.length,
        "dofs": track.n_dofs,
        "basis_size": int(red.V.shape[1]),
        "reduced_dofs": st.reduced_dofs,
        "shifts": st.shifts,
        "reduction_converged": st.converged,
        "max_midpoint_error": st.max_error,
        "nnz_lu": st.nnz_lu,
        "build_time_s": track.timings.get("mesh_and_build_s"),
        "factor_time_s": st.factor_time_s,
        "reduction_time_s": st.total_time_s,
        "sweep_time_s": t_sweep,
    }
    log.info("3D receptance: %d DOFs (%d symmetric), %d shifts, basis %d, max midpoint error "
             "%s, factorisations %.1f s, reduction %.1f s", track.n_dofs, st.reduced_dofs,
             st.shifts, red.V.shape[1], st.max_error, st.factor_time_s,
             st.total_time_s)  # fmt: skip
    # the first (track-on-ballast) resonance of the 3D model is flattened by radiation into
    # the continuum: log-prominence 0.09 on the 90 m mesh, below the 2D default of 0.1
    peaks = detect_peaks(freqs, np.abs(H), prominence=PEAK_PROMINENCE)
    return Receptance3D(freqs, H, peaks, x, point, model=ModelKind.THREE_D,
                        extra=extra, track=track, reduced=red)  # fmt: skip
