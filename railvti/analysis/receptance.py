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
   :meth:`Track3D.symmetric_basis` ``T``; tied DOFs left out): 53 301 DOFs on
   ``default``, one complex factorisation ~2.5 s, 27M nonzeros;
2. reduces that system by adaptive complex-shift rational Krylov
   (:func:`railvti.fem.reduction.rational_krylov_model`, where the theory and
   references are): at each complex shift ``w_j`` one factorisation of
   ``A(w_j)`` and the first ``n_moments`` Taylor coefficients of
   ``u(w) = A(w)^-1 f`` join a real orthonormal basis (Hermite interpolation
   of ``u`` at every shift); the exact response at the midpoint of every
   unconverged interval is compared with the reduced one *before* it is
   added, and intervals with output error ``> tol`` are split.

The model keeps the basis of the symmetric part and the sparse ``T``, never the
dense ``T V`` (n x k, ~1.6 GB on ``default``): full fields and single DOFs are
computed from them (:meth:`~railvti.fem.reduction.ReducedModel.field`,
:meth:`~railvti.fem.reduction.ReducedModel.row`).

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

import dataclasses
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railvti.fem.frequency import frequency_response
from railvti.fem.reduction import ReducedModel, ReductionStats, rational_krylov_model

from ..config import ModelKind, RunConfig
from ..model import TrackModel, build_track_model
from ..output.tables import null_nan, write_json
from ..signals import band_peaks, detect_peaks
from .static import LoadPoint, _load_node, _track2d, _track3d, axle_load, build_track3d_model

__all__ = [
    "Receptance",
    "Receptance3D",
    "receptance2d",
    "receptance3d",
    "ReducedModel",
    "ReductionStats",
    "reduced_model",
    "PEAK_PROMINENCE",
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
            delimiter=",",
            header="frequency_hz,receptance_m_per_n,phase_rad",
            comments="",
            fmt="%.9g",
        )
        write_json(paths[1], self.summary())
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
    model = build_track_model(config.as_model(ModelKind.TWO_D))
    track, M, C, K = _track2d(model), model.M, model.C, model.K
    node, x = _load_node(track, point)
    d = track.rail.dof(node, "v")
    f = np.zeros(K.shape[0])
    f[d] = 1.0
    H = frequency_response(M, C, K, f, freqs, [d])[:, 0]
    return Receptance(freqs, H, detect_peaks(freqs, np.abs(H)), x, point)


def reduced_model(
    model: TrackModel,
    f: np.ndarray,
    *,
    fmin: float = 1.0,
    fmax: float = 2000.0,
    n_initial: int = 12,
    n_moments: int = 6,
    tol: float = 1e-3,
    max_shifts: int = 80,
    symmetric: bool = True,
    output_dof: int | None = None,
) -> ReducedModel:
    """Reduced model of the 3D track for a frequency sweep.

    1. If ``symmetric`` and the load is symmetric about ``z = 0`` and
       ``x = L/2``, the system is restricted exactly to the symmetric subspace
       ``T`` (:meth:`Track3D.symmetric_basis`, ~n/4 DOFs): ``T^T (K, M, C) T``.
    2. That system is reduced by adaptive complex-shift rational Krylov
       (:func:`railvti.fem.reduction.rational_krylov_model`: Hermite
       interpolation of ``u`` at complex shifts, midpoint refinement by the
       measured output error, Schur sweep).

    The returned model keeps the reduced-space basis ``V`` and the sparse
    ``T`` (:attr:`ReducedModel.T`), not the dense ``T V``: full fields by
    :meth:`ReducedModel.field`, single DOFs by :meth:`ReducedModel.row`.

    Parameters
    ----------
    model : TrackModel
        The 3D track alone, assembled (:func:`railvti.analysis.static.build_track3d_model`).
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

    Returns
    -------
    ReducedModel
        ``stats.restriction_time_s``: the symmetric restriction (s).
    """
    t0 = time.perf_counter()
    K, M, C = model.K, model.M, model.C
    d = int(np.argmax(np.abs(f))) if output_dof is None else int(output_dof)
    T = None
    if symmetric:
        T = _track3d(model).symmetric_basis()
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
    t_sym = time.perf_counter() - t0
    red = rational_krylov_model(
        K,
        M,
        C,
        fs,
        cs,
        fmin=fmin,
        fmax=fmax,
        n_initial=n_initial,
        n_moments=n_moments,
        tol=tol,
        max_shifts=max_shifts,
    )
    stats = dataclasses.replace(
        red.stats, restriction_time_s=t_sym, total_time_s=time.perf_counter() - t0
    )
    return dataclasses.replace(red, stats=stats, T=T)


@dataclass
class Receptance3D(Receptance):
    """:class:`Receptance` plus operating deflection shapes at the peaks (``ods_*.vtu``)."""

    track_model: TrackModel | None = field(default=None, repr=False)
    reduced: ReducedModel | None = field(default=None, repr=False)

    def write_ods(self, out: str | Path) -> list[Path]:
        """One ``.vtu`` per peak with real and imaginary displacement (m/N)."""
        from railvti.mesh.vtkio import write_vtu

        paths = []
        red, track_model = self.reduced, self.track_model
        if red is None or track_model is None:
            raise ValueError("no reduced model kept to draw the deflection shapes from")
        track = _track3d(track_model)
        for fp in self.peaks_hz:
            u = red.field(red.solve(float(fp)))
            ud = track.soil_displacement(u)
            paths.append(
                write_vtu(
                    Path(out) / f"ods_{fp:.0f}Hz.vtu",
                    track.mesh.points,
                    track.mesh.cells,
                    cell_data=track.mesh.cell_data(),
                    point_data={"displacement_real_m_N": ud.real, "displacement_imag_m_N": ud.imag},
                )
            )
        return paths

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        paths = super().to_dir(out, plots=plots)
        if self.track_model is not None and self.reduced is not None:
            paths += self.write_ods(out)
        return paths


def receptance3d(
    config: RunConfig | None = None,
    point: LoadPoint = LoadPoint.MIDSPAN,
    frequencies=None,
    tol: float = 1e-3,
) -> Receptance3D:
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
    model = build_track3d_model(config)
    track = _track3d(model)
    f, x, d = axle_load(model, point, -1.0)  # upward unit force: H = u/F directly
    red = reduced_model(
        model, f, fmin=float(freqs.min()), fmax=float(freqs.max()), tol=tol, output_dof=d
    )
    t0 = time.perf_counter()
    H = red.response(freqs, d)
    t_sweep = time.perf_counter() - t0
    st = red.stats
    extra = {
        "mesh_preset": config.track3d.mesh.value,
        "length_m": track.mesh.geometry.length,
        "dofs": model.n_dofs,
        "basis_size": red.basis_size,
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
    log.info(
        "3D receptance: %d DOFs (%d symmetric), %d shifts, basis %d, max midpoint error "
        "%s, factorisations %.1f s, reduction %.1f s",
        model.n_dofs,
        st.reduced_dofs,
        st.shifts,
        red.basis_size,
        st.max_error,
        st.factor_time_s,
        st.total_time_s,
    )
    # the first (track-on-ballast) resonance of the 3D model is flattened by radiation into
    # the continuum: log-prominence 0.09 on the 90 m mesh, below the 2D default of 0.1
    peaks = detect_peaks(freqs, np.abs(H), prominence=PEAK_PROMINENCE)
    return Receptance3D(
        freqs,
        H,
        peaks,
        x,
        point,
        model=ModelKind.THREE_D,
        extra=extra,
        track_model=model,
        reduced=red,
    )
