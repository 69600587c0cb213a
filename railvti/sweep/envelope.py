"""A sweep's envelopes: DAFs per profile and speed and their maxima (Figs. 13, 15-18).

Drawn from the case folders on every sweep (and left out of the code version,
:data:`railvti.provenance.PRESENTATION_SOURCES`, so that editing them runs no
case again): :func:`group_envelopes` collects each group's figures and spectra
into an :class:`EnvelopeStudy` (:func:`envelope_from_cases`), which writes its
``envelope.csv``, ``envelope.json`` and figures; :func:`write_envelope_table`
writes the sweep's ``envelope.csv`` of every group.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..output.tables import write_json
from .store import CaseStatus, CaseStore, write_csv
from .study import Case, SweepOptions

__all__ = [
    "EnvelopeStudy",
    "envelope_from_cases",
    "group_envelopes",
    "write_envelope_table",
    "SPECTRUM_GRID_HZ",
]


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
        with atomic_file(paths[0], newline="") as fh:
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
            from ..output.plots import plot_envelope, plot_rail_acceleration, plot_spectrum_map

            paths += plot_envelope(self, out)
            paths += plot_rail_acceleration(self, out)
            paths += plot_spectrum_map(self, out)
        return paths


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


def group_envelopes(
    store: CaseStore, cases: Sequence[Case], rows: Sequence[dict], sweep: SweepOptions
) -> dict[str, EnvelopeStudy]:
    """``{group: EnvelopeStudy}`` of the cases (in their order) and their rows of
    ``cases.csv``; a failed case is NaN."""
    studies = {}
    for group in dict.fromkeys(c.group for c in cases):
        members = [(c, r) for c, r in zip(cases, rows) if c.group == group]
        figures, spectra = {}, {}
        for c, r in members:
            if r["status"] != CaseStatus.OK.value:
                continue
            k = (c.config.irregularity, c.config.speed_kmh)
            figures[k] = (
                r.get("contact_force_daf_max"),
                r.get("pad_force_daf_max"),
                r.get("rail_acceleration_peak_m_s2"),
            )
            spectra[k] = store.leading_spectrum(c)
        studies[group] = envelope_from_cases(
            np.asarray(sweep.speeds_kmh, dtype=float),
            list(sweep.profiles),
            figures,
            spectra,
            sleeper_spacing=members[0][0].config.track.sleeper_spacing,
        )
    return studies


def write_envelope_table(path: Path, studies: dict[str, EnvelopeStudy]) -> Path:
    """The sweep's ``envelope.csv``: per group and speed, the envelopes over the profiles."""
    rows = []
    for g, s in studies.items():
        for j, v in enumerate(s.speeds_kmh):
            rows.append(
                {
                    "group": g,
                    "speed_kmh": f"{v:g}",
                    "contact_force_daf_envelope": f"{s.contact_envelope[j]:.6f}",
                    "pad_force_daf_envelope": f"{s.pad_envelope[j]:.6f}",
                    "rail_acceleration_peak_max_m_s2": f"{s.rail_acceleration_envelope[j]:.4f}",
                }
            )
    return write_csv(path, rows, first=())
