"""Parameter studies: DAF envelopes over speeds and irregularity profiles (Fig. 13, 17, 18).

Each case is an independent, pure run of a configuration derived from a base one,
so a study can be distributed case by case. Here the cases run in the calling
process, in batches that share the track and its HHT factor
(:func:`railvti.analysis.transient.simulate_many`; equal to separate runs to
round-off): on the 3D track a batch of nine costs under three solves per step
instead of nine; on the 2D track a solve is too cheap for batching to matter, and the
cases run one by one.
"""

from __future__ import annotations

import csv
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railvti.signals import amplitude_spectrum

from .analysis.transient import simulate_many
from .config import ModelKind, RunConfig
from .errors import ConfigError
from .model import build_models
from .output.tables import write_json

__all__ = [
    "EnvelopeStudy",
    "daf_envelope",
    "envelope_from_cases",
    "study_cases",
    "DEFAULT_BATCH_3D",
    "SPECTRUM_GRID_HZ",
]

log = logging.getLogger(__name__)

#: largest batch on the 3D track: the paper's 27 cases of one model (9 speeds, 3 profiles)
DEFAULT_BATCH_3D = 27


def study_cases(
    base: RunConfig, speeds_kmh: Sequence[float], profiles: Sequence[str]
) -> list[RunConfig]:
    """The independent configurations of a speed x profile study."""
    return [base.replace(speed_kmh=float(v), irregularity=p) for p in profiles for v in speeds_kmh]


def _nanmax(a: np.ndarray) -> np.ndarray:
    """Column maxima ignoring NaN (a failed case), NaN where a whole column is."""
    ok = ~np.all(np.isnan(a), axis=0)
    out = np.full(a.shape[1], np.nan)
    out[ok] = np.nanmax(a[:, ok], axis=0)
    return out


@dataclass
class EnvelopeStudy:
    """DAFs per profile and speed, and their envelope.

    Attributes
    ----------
    speeds_kmh : ndarray, shape (ns,)
    profiles : list of str, length np
    contact_daf, pad_daf : ndarray, shape (np, ns)
        Maximum DAF over the wheels / monitored pads (Eq. 16).
    rail_acceleration : ndarray, shape (np, ns)
        Peak band-limited rail acceleration (m/s^2).
    spectra : dict
        ``{profile: (frequency (nf,), amplitude (ns, nf))}`` of the leading
        wheel's contact force (cf. Fig. 13).
    sleeper_spacing : float
        Of the track (m): the sleeper-passing frequency is V / spacing.
    """

    speeds_kmh: np.ndarray
    profiles: list
    contact_daf: np.ndarray
    pad_daf: np.ndarray
    rail_acceleration: np.ndarray
    spectra: dict = field(default_factory=dict)
    sleeper_spacing: float = 0.6

    @property
    def contact_envelope(self) -> np.ndarray:
        """Maximum over the profiles (NaN where no profile's case succeeded)."""
        return _nanmax(self.contact_daf)

    @property
    def pad_envelope(self) -> np.ndarray:
        return _nanmax(self.pad_daf)

    @property
    def rail_acceleration_envelope(self) -> np.ndarray:
        """Peak rail acceleration, maximum over the profiles (m/s^2), shape (ns,)."""
        return _nanmax(self.rail_acceleration)

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        """Write ``envelope.csv``, ``envelope.json`` and the figures."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "envelope.csv", out / "envelope.json"]
        with open(paths[0], "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(
                [
                    "profile",
                    "speed_kmh",
                    "contact_force_daf",
                    "pad_force_daf",
                    "rail_acceleration_peak_m_s2",
                ]
            )
            for i, p in enumerate(self.profiles):
                for j, v in enumerate(self.speeds_kmh):
                    w.writerow(
                        [
                            p,
                            f"{v:g}",
                            f"{self.contact_daf[i, j]:.6f}",
                            f"{self.pad_daf[i, j]:.6f}",
                            f"{self.rail_acceleration[i, j]:.4f}",
                        ]
                    )
        write_json(
            paths[1],
            {
                "speeds_kmh": self.speeds_kmh.tolist(),
                "profiles": list(self.profiles),
                "contact_force_daf": self.contact_daf.tolist(),
                "pad_force_daf": self.pad_daf.tolist(),
                "contact_force_daf_envelope": self.contact_envelope.tolist(),
                "pad_force_daf_envelope": self.pad_envelope.tolist(),
                "rail_acceleration_peak_m_s2": self.rail_acceleration.tolist(),
            },
        )
        if plots:
            from .output.plots import plot_envelope, plot_rail_acceleration, plot_spectrum_map

            paths += plot_envelope(self, out)
            paths += plot_rail_acceleration(self, out)
            paths += plot_spectrum_map(self, out)
        return paths


def daf_envelope(
    base: RunConfig | None = None,
    speeds_kmh: Sequence[float] = tuple(range(200, 361, 20)),
    profiles: Sequence[str] = ("D11", "D12", "D13"),
    *,
    progress: bool = False,
    batch_size: int | None = None,
) -> EnvelopeStudy:
    """Run every speed x profile case and collect the DAFs (Fig. 17-18).

    Parameters
    ----------
    base : RunConfig, optional
        Configuration of every case but speed and profile (default: the paper's).
    speeds_kmh : sequence of float
        Speeds (km/h).
    profiles : sequence of str
        Irregularity presets.
    progress : bool
        Progress bar over the cases on stderr.
    batch_size : int, optional
        Cases run together on one factor (:func:`~railvti.analysis.transient.simulate_many`);
        default: up to :data:`DEFAULT_BATCH_3D` on the 3D track, one on the 2D track.
    """
    from tqdm import tqdm

    base = RunConfig() if base is None else base
    speeds = np.asarray(speeds_kmh, dtype=float)
    cases = study_cases(base, speeds.tolist(), profiles)
    if batch_size is None:
        batch_size = DEFAULT_BATCH_3D if base.track_kind is ModelKind.THREE_D else 1
    if batch_size < 1:
        raise ConfigError(f"batch_size: expected a positive number of cases, got {batch_size}")
    models = build_models(cases)  # one track for all the cases
    results = []
    with tqdm(total=len(cases), disable=not progress, unit="case", desc="envelope") as bar:
        for b in range(0, len(models), batch_size):
            results += simulate_many(models[b : b + batch_size])
            bar.update(len(results) - bar.n)
    figures, spectra = {}, {}
    for cfg, r in zip(cases, results):
        s = r.summary()
        key = (cfg.irregularity, cfg.speed_kmh)
        figures[key] = (
            s["contact_force_daf_max"],
            s["pad_force_daf_max"],
            s["rail_acceleration_peak_m_s2"],
        )
        spectra[key] = amplitude_spectrum(r.contact_force[:, 0], r.dt)
        log.info(
            "%s %g km/h: contact DAF %.3f, pad DAF %.3f",
            cfg.irregularity,
            cfg.speed_kmh,
            *figures[key][:2],
        )
    return envelope_from_cases(
        speeds, list(profiles), figures, spectra, sleeper_spacing=base.track.sleeper_spacing
    )


#: frequencies (Hz) of the spectrum maps: the records of different speeds have
#: different lengths, so their spectra are resampled on one grid
SPECTRUM_GRID_HZ = np.linspace(0.0, 500.0, 1001)


def envelope_from_cases(
    speeds_kmh: np.ndarray,
    profiles: Sequence[str],
    figures: dict,
    spectra: dict,
    *,
    sleeper_spacing: float,
) -> EnvelopeStudy:
    """Collect the cases' figures into an :class:`EnvelopeStudy`.

    Parameters
    ----------
    speeds_kmh : ndarray, shape (ns,)
    profiles : sequence of str, length np
    figures : dict
        ``{(profile, speed_kmh): (contact DAF, pad DAF, peak rail acceleration)}``;
        a missing case (or a None figure) is NaN.
    spectra : dict
        ``{(profile, speed_kmh): (frequency (nf,), amplitude (nf,))}`` of the leading
        wheel's contact force (Hz, N).
    sleeper_spacing : float
        (m)
    """
    speeds = np.asarray(speeds_kmh, dtype=float)
    shape = (len(profiles), speeds.size)
    cdaf, pdaf, acc = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    maps = {}
    for i, p in enumerate(profiles):
        amp = np.full((speeds.size, SPECTRUM_GRID_HZ.size), np.nan)
        for j, v in enumerate(speeds):
            fig = figures.get((p, float(v)))
            if fig is None:
                continue
            cdaf[i, j], pdaf[i, j], acc[i, j] = (np.nan if x is None else x for x in fig)
            f, a = spectra[(p, float(v))]
            amp[j] = np.interp(SPECTRUM_GRID_HZ, f, a)
        maps[p] = (SPECTRUM_GRID_HZ, amp)
    return EnvelopeStudy(
        speeds, list(profiles), cdaf, pdaf, acc, maps, sleeper_spacing=sleeper_spacing
    )
