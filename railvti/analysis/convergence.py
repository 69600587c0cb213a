"""Mesh convergence of the 3D track receptance: the resonances of Fig. 5b per mesh density.

The same track (config, length, faces with infinite elements) is solved with
several mesh presets by :func:`railvti.analysis.receptance.receptance3d`, and in
each of the three resonance bands of Fig. 5b the most prominent peak of
``log |H|`` is taken (:func:`railvti.signals.band_peaks`):

* ``first`` (40-150 Hz): rail and sleepers on the ballast (paper: 74 Hz);
* ``second`` (150-600 Hz): rail on the pads over the sleepers (paper: 273 Hz);
* ``pinned_pinned`` (800-1400 Hz): rail bending between the sleepers (1050 Hz).

Taking the most prominent maximum per band, rather than every maximum above a
threshold, keeps the weak first resonance of the 3D model (radiation into the
continuum flattens it) and ignores the small ripples around it, so that the
same resonance is compared on every mesh. The change of each resonance from
one mesh to the finest is the convergence measure of the issue (< 2 % from
``default`` to ``fine``).

A 90 m ``fine`` model has 1.6e6 DOFs; the study therefore runs a shorter
track (default 30 m) with infinite elements on all five faces. The rails still
end freely, so their bending waves reflect from the ends; at 30 m this leaves a
ripple of a few per cent on the curve above ~700 Hz but does not move the three
resonances of the 90 m model by more than 0.8 % (measured, ``docs/receptance3d.md``).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railvti.analysis.receptance import receptance3d
from railvti.analysis.static import LoadPoint
from railvti.mesh.trackmesh import Boundary, MeshPreset
from railvti.output.tables import null_nan
from railvti.signals import RESONANCE_BANDS, band_peaks
from railvti.track.track3d import DEFAULT_INFINITE_BOUNDARIES

from ..config import RunConfig
from ..configio import member
from ..errors import ConfigError
from ..output.tables import write_json

__all__ = [
    "ConvergenceStudy",
    "receptance_convergence",
]

log = logging.getLogger(__name__)


@dataclass
class ConvergenceStudy:
    """Receptance resonances of one track on several meshes.

    Attributes
    ----------
    meshes : tuple of str
        Mesh presets, coarsest first.
    length : float
        Track length (m).
    frequency : ndarray, shape (nf,)
        Frequencies (Hz).
    amplitude : ndarray, shape (n_meshes, nf)
        ``|H|`` (m/N) per mesh.
    peaks : list of dict
        :func:`band_peaks` per mesh (Hz).
    info : list of dict
        ``extra`` of each :class:`~railvti.analysis.receptance.Receptance3D` (DOFs, timings).
    """

    meshes: tuple[str, ...]
    length: float
    frequency: np.ndarray
    amplitude: np.ndarray
    peaks: list[dict[str, float]]
    info: list[dict] = field(default_factory=list)

    def changes(self) -> list[dict[str, float]]:
        """Signed relative move of each resonance from every mesh to the finest (last) one,
        ``(f_finest - f_mesh) / f_mesh``."""
        ref = self.peaks[-1]
        return [{k: (ref[k] - p[k]) / p[k] for k in ref} for p in self.peaks[:-1]]

    def curve_changes(self) -> list[dict[str, float]]:
        """Largest relative difference of ``|H|`` between every mesh and the finest one, per
        band (``max |H_mesh / H_finest - 1|``, relative to the finest curve, unsigned): how
        much the whole curve, not only its maximum, still moves. :meth:`changes` instead
        gives the signed move of each maximum relative to the coarser mesh."""
        ref = self.amplitude[-1]
        out = []
        for amp in self.amplitude[:-1]:
            d = {}
            for k, (lo, hi) in RESONANCE_BANDS.items():
                sel = (self.frequency >= lo) & (self.frequency < hi)
                d[k] = float(np.max(np.abs(amp[sel] / ref[sel] - 1.0))) if sel.any() else np.nan
            out.append(d)
        return out

    def summary(self) -> dict:
        """JSON-ready results (a missing resonance is ``null``)."""
        return null_nan(
            {
                "meshes": list(self.meshes),
                "length_m": self.length,
                "peaks_hz": {m: p for m, p in zip(self.meshes, self.peaks, strict=True)},
                "change_to_finest": {
                    m: c for m, c in zip(self.meshes, self.changes(), strict=False)
                },
                "receptance_change_to_finest": {
                    m: c for m, c in zip(self.meshes, self.curve_changes(), strict=False)
                },
                "bands_hz": {k: list(v) for k, v in RESONANCE_BANDS.items()},
                "runs": {m: i for m, i in zip(self.meshes, self.info, strict=True)},
            }
        )

    def markdown_table(self) -> str:
        """The convergence table: peak per mesh and the change to the finest mesh."""
        names = list(self.peaks[0])
        head = "| resonance | " + " | ".join(f"{m} (Hz)" for m in self.meshes)
        head += "".join(f" | {m} → {self.meshes[-1]}" for m in self.meshes[:-1]) + " |"
        lines = [head, "|---" * (1 + 2 * len(self.meshes) - 1) + "|"]
        ch = self.changes()
        for k in names:
            row = [f"{p[k]:.1f}" for p in self.peaks] + [f"{c[k]:+.1%}" for c in ch]
            lines.append(f"| {k} | " + " | ".join(row) + " |")
        blank = [""] * len(self.meshes)
        curves = self.curve_changes()
        for k in names:
            cells = blank + [f"{c[k]:.1%}" for c in curves]
            lines.append(
                f"| max \\|H / H_{self.meshes[-1]} − 1\\| ({k} band) | " + " | ".join(cells) + " |"
            )
        dofs = [str(i.get("dofs", "")) for i in self.info]
        lines.append("| DOFs | " + " | ".join(dofs + [""] * len(ch)) + " |")
        return "\n".join(lines) + "\n"

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        """Write ``convergence.json``, ``convergence.csv`` (|H| per mesh), ``convergence.md``
        and ``convergence.png``."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "convergence.json", out / "convergence.csv", out / "convergence.md"]
        write_json(paths[0], self.summary())
        header = ",".join(["frequency_hz", *(f"receptance_{m}_m_per_n" for m in self.meshes)])
        np.savetxt(
            paths[1],
            np.column_stack([self.frequency, self.amplitude.T]),
            delimiter=",",
            header=header,
            comments="",
            fmt="%.9g",
        )
        paths[2].write_text(self.markdown_table())
        if plots:
            from ..output.plots import plot_convergence

            paths.append(plot_convergence(self, out / "convergence.png"))
        return paths


def _warn_replaced(config: RunConfig, length: float, faces: tuple[Boundary, ...]) -> None:
    """Log what ``config`` sets that the study replaces: a length, or faces other than
    the default ones."""
    replaced = []
    if config.track.length is not None and config.track.length != length:
        replaced.append(f"track.length = {config.track.length:g} m by {length:g} m")
    given = config.track3d.infinite_boundaries
    if given != DEFAULT_INFINITE_BOUNDARIES and set(given) != set(faces):
        replaced.append(
            f"track3d.infinite_boundaries = {[b.value for b in given]} by "
            f"{[b.value for b in faces]}"
        )
    if replaced:
        log.warning("convergence study: replaces the configuration's %s", "; ".join(replaced))


def receptance_convergence(
    config: RunConfig | None = None,
    meshes: Sequence[MeshPreset | str] = (MeshPreset.DEFAULT, MeshPreset.FINE),
    length: float = 30.0,
    frequencies=None,
    tol: float = 2e-3,
    boundaries: Sequence[Boundary] = tuple(Boundary),
) -> ConvergenceStudy:
    """Receptance of the same 3D track on several meshes, and its resonances.

    Parameters
    ----------
    config : RunConfig, optional
        Track parameters; its ``track.length``, ``track3d.mesh`` and
        ``track3d.infinite_boundaries`` are replaced by ``length``, ``meshes`` and
        ``boundaries`` (a warning is logged where it set other ones).
    meshes : sequence of MeshPreset or str
        Mesh presets, coarsest first (at least two).
    length : float
        Track length (m), whole sleeper bays.
    frequencies : array_like, optional
        Default 20-1400 Hz every 0.5 Hz (the three bands of :data:`RESONANCE_BANDS`).
    tol : float
        Output error of each reduced model (:func:`~railvti.analysis.receptance.reduced_model`).
    boundaries : sequence of Boundary
        Faces with infinite elements (default all five: a short model needs its ends).

    Returns
    -------
    ConvergenceStudy
    """
    config = RunConfig() if config is None else config
    presets = tuple(member(MeshPreset, m, "argument 'meshes'") for m in meshes)
    faces = tuple(member(Boundary, b, "argument 'boundaries'") for b in boundaries)
    _warn_replaced(config, float(length), faces)
    if len(presets) < 2:
        raise ConfigError(f"a convergence study needs at least two meshes, got {len(presets)}")
    freqs = (
        np.arange(20.0, 1400.0 + 0.25, 0.5)
        if frequencies is None
        else np.asarray(frequencies, dtype=float)
    )
    amps, peaks, info = [], [], []
    for p in presets:
        case = config.replace(
            track=dataclasses.replace(config.track, length=float(length)),
            track3d=dataclasses.replace(config.track3d, mesh=p, infinite_boundaries=faces),
        )
        res = receptance3d(case, point=LoadPoint.MIDSPAN, frequencies=freqs, tol=tol)
        amps.append(res.amplitude)
        peaks.append(band_peaks(freqs, res.amplitude))
        info.append(res.extra)
        log.info("convergence: mesh %s, %d DOFs, peaks %s", p.value, res.extra["dofs"], peaks[-1])
        del res
    return ConvergenceStudy(
        tuple(p.value for p in presets), float(length), freqs, np.vstack(amps), peaks, info
    )
