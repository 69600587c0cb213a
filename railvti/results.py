"""Run results: time histories, spectra, the summary, and writing them out.

A :class:`Result` holds arrays (SI) and writes ``summary.json``,
``history.csv``, ``spectra.csv`` and the PNG figures with :meth:`Result.to_dir`.
"""

from __future__ import annotations

import csv
import functools
import json
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .signals import amplitude_spectrum, low_pass, signal_stats

__all__ = ["Result"]

log = logging.getLogger(__name__)


@dataclass
class Result:
    """Outcome of one vehicle-track run.

    Attributes
    ----------
    config : dict
        The run's configuration as a plain mapping.
    time : ndarray, shape (n,)
        Time (s).
    position : ndarray, shape (n,)
        Position of the leading wheel (m).
    contact_force : ndarray, shape (n, nw)
        Wheel-rail contact force per wheel (N, compression positive).
    pad_force : ndarray, shape (n, np)
        Railpad forces under the monitored sleepers (N, compression positive).
    pad_x : ndarray, shape (np,)
        Positions of the monitored sleepers (m).
    rail_acceleration : ndarray, shape (n,)
        Vertical rail acceleration at ``rail_x`` (m/s^2).
    rail_x : float
        Monitored rail point (m).
    acceleration_band_hz : float
        Band (Hz) of the reported peak rail acceleration.
    snapshots : dict or None
        Track geometry and displacement history for ``track.pvd``
        (``output.vtk_every``).
    bogie_displacement, bogie_acceleration : ndarray, shape (n,)
        Vertical displacement (m, from the unloaded state) and acceleration
        (m/s^2) of the leading bogie.
    static_wheel_load : float
        Static contact force (N).
    static_pad_force : float
        Pad force under a sleeper carrying the static wheel load alone (N).
    contact_losses : ndarray of int, shape (nw,)
        Number of contact-loss events per wheel.
    dofs, steps : int
    runtime_s : float
        Wall time of the time integration (s).
    extra : dict
        Model-specific figures (e.g. solver statistics).
    """

    config: dict
    time: np.ndarray
    position: np.ndarray
    contact_force: np.ndarray
    pad_force: np.ndarray
    pad_x: np.ndarray
    rail_acceleration: np.ndarray
    rail_x: float
    bogie_displacement: np.ndarray
    bogie_acceleration: np.ndarray
    static_wheel_load: float
    static_pad_force: float
    contact_losses: np.ndarray
    dofs: int
    steps: int
    runtime_s: float
    extra: dict = field(default_factory=dict)
    acceleration_band_hz: float = 500.0
    snapshots: dict | None = None

    @property
    def dt(self) -> float:
        return float(self.time[1] - self.time[0])

    @functools.cached_property
    def rail_acceleration_band(self) -> np.ndarray:
        """Rail acceleration low-passed at :attr:`acceleration_band_hz` (m/s^2), computed once."""
        return low_pass(self.rail_acceleration, self.dt, self.acceleration_band_hz)

    def summary(self) -> dict:
        """The numbers an engineer reads, as a JSON-ready mapping (SI)."""
        nw = self.contact_force.shape[1]
        return {
            "contact_force_N": {
                f"wheel_{j + 1}": signal_stats(self.contact_force[:, j], self.static_wheel_load)
                for j in range(nw)
            },
            "contact_force_daf_max": float(self.contact_force.max() / self.static_wheel_load),
            "pad_force_N": {
                f"sleeper_at_{x:.2f}m": signal_stats(self.pad_force[:, i], self.static_pad_force)
                for i, x in enumerate(self.pad_x)
            },
            "pad_force_daf_max": float(self.pad_force.max() / self.static_pad_force),
            "rail_acceleration_peak_m_s2": float(np.max(np.abs(self.rail_acceleration_band))),
            "rail_acceleration_band_hz": float(self.acceleration_band_hz),
            "rail_acceleration_peak_unfiltered_m_s2": float(
                np.max(np.abs(self.rail_acceleration))
            ),
            "rail_acceleration_x_m": float(self.rail_x),
            "bogie_displacement_m": signal_stats(self.bogie_displacement),
            "bogie_acceleration_peak_m_s2": float(np.max(np.abs(self.bogie_acceleration))),
            "static_wheel_load_N": float(self.static_wheel_load),
            "static_pad_force_N": float(self.static_pad_force),
            "contact_losses": [int(c) for c in self.contact_losses],
            "dofs": int(self.dofs),
            "steps": int(self.steps),
            "runtime_s": float(self.runtime_s),
            **self.extra,
        }

    def history_columns(self) -> dict[str, np.ndarray]:
        cols = {"time_s": self.time, "position_m": self.position}
        for j in range(self.contact_force.shape[1]):
            cols[f"contact_force_w{j + 1}_N"] = self.contact_force[:, j]
        mid = self.pad_force.shape[1] // 2
        cols["pad_force_N"] = self.pad_force[:, mid]
        cols["rail_acceleration_m_s2"] = self.rail_acceleration
        cols["rail_acceleration_band_m_s2"] = self.rail_acceleration_band
        cols["bogie_displacement_m"] = self.bogie_displacement
        cols["bogie_acceleration_m_s2"] = self.bogie_acceleration
        return cols

    def spectra(self) -> dict[str, np.ndarray]:
        """Amplitude spectra of the history's signals (columns as :meth:`history_columns`)."""
        cols = self.history_columns()
        out = {}
        for name, x in cols.items():
            if name in ("time_s", "position_m"):
                continue
            f, a = amplitude_spectrum(x, self.dt)
            out.setdefault("frequency_Hz", f)
            out[name] = a
        return out

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        """Write summary.json, history.csv, spectra.csv (and PNGs); returns the paths."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / "summary.json", out / "history.csv", out / "spectra.csv"]
        with open(paths[0], "w") as fh:
            json.dump({"summary": self.summary(), "config": self.config}, fh, indent=2)
        _write_csv(paths[1], self.history_columns())
        _write_csv(paths[2], self.spectra())
        if self.snapshots is not None:
            paths.append(_write_pvd_series(out / "track.pvd", self.snapshots))
        if plots:
            from .output.plots import plot_result

            paths += plot_result(self, out)
        log.info("wrote %d files to %s", len(paths), out)
        return paths


def _write_pvd_series(path: Path, snaps: dict) -> Path:
    """ParaView time series of the track (rail, pads, ballast drawn as lines)."""
    from railvti.mesh.vtkio import PVDWriter

    with PVDWriter(path, snaps["points"], [("line", snaps["lines"])],
                   cell_data={"part_id": [snaps["part"]]}) as w:
        for t, d in zip(snaps["time"], snaps["displacement"]):
            w.write(float(t), point_data={"displacement_m": d})
    return path


def _write_csv(path: Path, cols: dict[str, np.ndarray]) -> None:
    names = list(cols)
    data = np.column_stack([cols[n] for n in names])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(np.char.mod("%.9g", data).tolist())
