"""Track characterisation of Fig. 5: static deflection and receptance (2D).

The load acts on the rail alone, with no vehicle: at the mid-span between two
sleepers (the paper's case) or above a sleeper.
"""

from __future__ import annotations

import enum
import json
import logging
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
from scipy.signal import find_peaks

from railvti.fem.assembly import assemble_system
from railvti.fem.dofs import DofMap
from railvti.fem.frequency import frequency_response
from railvti.fem.solvers import factorize
from railvti.mesh.track2d import Track2D, build_track2d

from .config import ModelKind, RunConfig

__all__ = [
    "LoadPoint",
    "StaticResponse",
    "Receptance",
    "static2d",
    "receptance2d",
    "detect_peaks",
    "RESONANCE_BANDS",
    "band_peaks",
]

log = logging.getLogger(__name__)


class LoadPoint(enum.Enum):
    """Where the rail is loaded."""

    MIDSPAN = "midspan"
    SLEEPER = "sleeper"


def _track(config: RunConfig):
    dm = DofMap()
    track = build_track2d(dm, config.track, config.rail, config.track2d)
    M, C, K, _ = assemble_system(dm.ndofs, track.parts)
    return track, M, C, K


def _load_node(track: Track2D, point: LoadPoint) -> tuple[int, float]:
    centre = 0.5 * track.params.length
    x = track.midspan_x(centre) if point is LoadPoint.MIDSPAN else float(
        track.sleeper_x[track.nearest_sleeper(centre)]
    )
    return track.node_at(x), x


@dataclass
class StaticResponse:
    """Static rail deflection under a point load (Fig. 5a).

    Attributes
    ----------
    x : ndarray, shape (n,)
        Rail node positions (m).
    deflection : ndarray, shape (n,)
        Vertical rail displacement (m, upward positive).
    load : float
        Load (N, downward).
    load_x : float
        Load position (m).
    max_deflection : float
        Deflection under the load (m, positive downward).
    pad_forces : ndarray, shape (n_sleepers,)
        Railpad forces (N).
    sleeper_x : ndarray, shape (n_sleepers,)
        Sleeper positions (m).
    model : ModelKind
        The track model that computed it.
    extra : dict
        Model-specific figures for ``summary.json`` (JSON-ready values).
    """

    x: np.ndarray
    deflection: np.ndarray
    load: float
    load_x: float
    max_deflection: float
    pad_forces: np.ndarray
    sleeper_x: np.ndarray
    model: ModelKind = ModelKind.TWO_D
    extra: dict = field(default_factory=dict)

    def summary(self) -> dict:
        return {
            "model": self.model.value,
            "load_N": self.load,
            "load_x_m": self.load_x,
            "deflection_under_load_m": self.max_deflection,
            "max_pad_force_N": float(self.pad_forces.max()),
            **self.extra,
        }

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "summary.json", out / "static.csv"]
        paths[0].write_text(json.dumps(self.summary(), indent=2))
        np.savetxt(paths[1], np.column_stack([self.x, self.deflection]), delimiter=",",
                   header="x_m,deflection_m", comments="", fmt="%.9g")
        if plots:
            from .plots import plot_static

            paths.append(plot_static(self, out / "static.png"))
        return paths


def static2d(config: RunConfig | None = None, load: float = 85e3,
             point: LoadPoint = LoadPoint.MIDSPAN) -> StaticResponse:
    """Static deflection of the 2D track under ``load`` (N) at the centre of the track."""
    config = RunConfig() if config is None else config
    track, M, C, K = _track(config)
    node, x = _load_node(track, point)
    f = np.zeros(K.shape[0])
    f[track.rail.dof(node, "v")] = -load
    u = factorize(K).solve(f)
    w = u[track.rail.all("v")]
    return StaticResponse(track.x, w, load, x, float(-w[node]),
                          track.pad_forces(u, np.zeros_like(u)), track.sleeper_x)


def detect_peaks(frequencies: np.ndarray, amplitude: np.ndarray,
                 prominence: float = 0.1) -> np.ndarray:
    """Resonance peaks of a receptance curve (Hz).

    A peak is a local maximum of ``log |H|`` with at least ``prominence``
    (natural-log units; 0.1 is a 10 % rise above the surrounding minima),
    which ignores the ripple of the discrete support.
    """
    idx, _ = find_peaks(np.log(amplitude), prominence=prominence)
    return np.asarray(frequencies)[idx]


#: resonance name -> frequency band (Hz) searched for its most prominent peak: rail and
#: sleepers on the ballast (paper 74 Hz), rail on the pads over the sleepers (290/273 Hz),
#: rail bending between sleepers (pinned-pinned, 1065/1050 Hz)
RESONANCE_BANDS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"first": (40.0, 150.0), "second": (150.0, 600.0), "pinned_pinned": (800.0, 1400.0)}
)


def band_peaks(frequencies, amplitude,
               bands: Mapping[str, tuple[float, float]] = RESONANCE_BANDS) -> dict[str, float]:
    """Most prominent local maximum of ``log |H|`` in each band.

    Parameters
    ----------
    frequencies : array_like, shape (nf,)
        Increasing frequencies (Hz).
    amplitude : array_like, shape (nf,)
        ``|H|`` (m/N), positive.
    bands : mapping name -> (f_low, f_high)
        Bands (Hz); a peak at ``f_low <= f < f_high`` belongs to the band.

    Returns
    -------
    dict name -> float
        Peak frequency (Hz), refined by a parabola through the three samples
        around the maximum of ``log |H|``; ``nan`` if the band has no local maximum.
    """
    f = np.asarray(frequencies, dtype=float)
    y = np.log(np.asarray(amplitude, dtype=float))
    idx, props = find_peaks(y, prominence=0.0)
    out = {}
    for name, (lo, hi) in bands.items():
        sel = (f[idx] >= lo) & (f[idx] < hi)
        if not np.any(sel):
            out[name] = float("nan")
            continue
        i = int(idx[sel][np.argmax(props["prominences"][sel])])
        out[name] = float(_parabolic_peak(f[i - 1 : i + 2], y[i - 1 : i + 2]))
    return out


def _parabolic_peak(f3: np.ndarray, y3: np.ndarray) -> float:
    """Vertex of the parabola through three points (the middle one a maximum)."""
    (f0, f1, f2), (y0, y1, y2) = f3, y3
    den = (f0 - f1) * (f0 - f2) * (f1 - f2)
    a = (f2 * (y1 - y0) + f1 * (y0 - y2) + f0 * (y2 - y1)) / den
    b = (f2**2 * (y0 - y1) + f1**2 * (y2 - y0) + f0**2 * (y1 - y2)) / den
    return f1 if a >= 0 else -b / (2 * a)


def _null_nan(obj):
    """``obj`` with every float NaN replaced by None (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {k: _null_nan(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_null_nan(v) for v in obj]
    if isinstance(obj, float) and np.isnan(obj):
        return None
    return obj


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
            "resonances_hz": _null_nan(self.resonances_hz),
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
            from .plots import plot_receptance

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
    track, M, C, K = _track(config)
    node, x = _load_node(track, point)
    d = track.rail.dof(node, "v")
    f = np.zeros(K.shape[0])
    f[d] = 1.0
    H = frequency_response(M, C, K, f, freqs, [d])[:, 0]
    return Receptance(freqs, H, detect_peaks(freqs, np.abs(H)), x, point)
