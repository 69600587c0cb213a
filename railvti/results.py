"""Run results with named channels: time histories, statistics, spectra, files.

A :class:`Result` holds one column per :class:`Channel` (contact force of a
wheel, force of a railpad, rail displacement or acceleration at a point,
displacement or acceleration of a vehicle body), in SI units, and writes
``summary.json``, ``history.csv``, ``spectra.csv`` and the PNG figures with
:meth:`Result.to_dir`. Statistics (maxima, DAF) are taken from sample
:attr:`Result.stats_start` on: the lead-in of the run (the start from static
equilibrium) is in the histories but not in the figures an engineer reads.
"""

from __future__ import annotations

import enum
import functools
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .signals import amplitude_spectrum, low_pass, signal_stats

__all__ = ["Quantity", "Channel", "Result"]

log = logging.getLogger(__name__)


class Quantity(enum.Enum):
    """What a channel measures."""

    CONTACT_FORCE = "contact_force"
    PAD_FORCE = "pad_force"
    RAIL_DISPLACEMENT = "rail_displacement"
    RAIL_ACCELERATION = "rail_acceleration"
    BODY_DISPLACEMENT = "body_displacement"
    BODY_ACCELERATION = "body_acceleration"
    BODY_ROLL = "body_roll"

    @property
    def unit(self) -> str:
        """SI unit as written in column names (``m_s2`` for m/s^2)."""
        return _UNITS[self]


_UNITS = {
    Quantity.CONTACT_FORCE: "N",
    Quantity.PAD_FORCE: "N",
    Quantity.RAIL_DISPLACEMENT: "m",
    Quantity.RAIL_ACCELERATION: "m_s2",
    Quantity.BODY_DISPLACEMENT: "m",
    Quantity.BODY_ACCELERATION: "m_s2",
    Quantity.BODY_ROLL: "rad",
}

#: column stem of each quantity; ``{}`` takes the channel's tag
_STEMS = {
    Quantity.CONTACT_FORCE: "contact_force_{}",
    Quantity.PAD_FORCE: "pad_force_{}",
    Quantity.RAIL_DISPLACEMENT: "rail_displacement_{}",
    Quantity.RAIL_ACCELERATION: "rail_acceleration_{}",
    Quantity.BODY_DISPLACEMENT: "{}_displacement",
    Quantity.BODY_ACCELERATION: "{}_acceleration",
    Quantity.BODY_ROLL: "{}_roll",
}


@dataclass(frozen=True)
class Channel:
    """One output signal.

    Attributes
    ----------
    quantity : Quantity
    name : str
        Its key in ``summary.json`` within its quantity (``wheel_1``,
        ``sleeper_at_45.30m``, ``left``, ``bogie``); empty for a single rail.
    tag : str
        Its part of the column name (``w1`` -> ``contact_force_w1_N``).
    static : float or None
        Static reference of the DAF (Eq. 16), in the channel's unit.
    x : float or None
        Track position of the measurement (m).
    """

    quantity: Quantity
    name: str
    tag: str
    static: float | None = None
    x: float | None = None

    @property
    def label(self) -> str:
        """Legend text: ``wheel 1``, ``left sleeper at 45.30m``, ``bogie``."""
        return self.name.replace("_", " ") or self.quantity.value.replace("_", " ")

    def column(self, stem_suffix: str = "") -> str:
        """CSV column name, e.g. ``contact_force_w1_N``; ``stem_suffix`` is inserted after
        the quantity (``_band`` -> ``rail_acceleration_band_m_s2``)."""
        stem = _STEMS[self.quantity]
        if stem_suffix:
            stem = stem.replace("{}", stem_suffix.strip("_") + "_{}", 1)
        stem = stem.format(self.tag).strip("_").replace("__", "_")
        return f"{stem}_{self.quantity.unit}"


@dataclass
class Result:
    """Outcome of one transient run.

    Attributes
    ----------
    config : dict
        The run's configuration as a plain mapping.
    time : ndarray, shape (n,)
        Time (s).
    position : ndarray, shape (n,)
        Position of the leading wheel (or load) (m).
    channels : tuple of Channel, length m
    data : ndarray, shape (n, m)
        One column per channel (SI).
    contact_losses : ndarray of int, shape (nw,)
        Number of contact-loss events per wheel.
    dofs, steps : int
    runtime_s : float
        Wall time of the time integration (s).
    stats_start : int
        First sample of the statistics (the lead-in is left out).
    extra : dict
        Model-specific figures (solver statistics, ...), JSON-ready.
    acceleration_band_hz : float
        Band (Hz) of the reported peak rail acceleration.
    files : list of Path
        Files the run wrote while it went (``track.pvd`` and its frames).
    """

    config: dict
    time: np.ndarray
    position: np.ndarray
    channels: tuple[Channel, ...]
    data: np.ndarray
    contact_losses: np.ndarray
    dofs: int
    steps: int
    runtime_s: float
    stats_start: int = 0
    extra: dict = field(default_factory=dict)
    acceleration_band_hz: float = 500.0
    files: list = field(default_factory=list)

    # ------------------------------------------------------------------ access
    @property
    def dt(self) -> float:
        return float(self.time[1] - self.time[0])

    def indices(self, quantity: Quantity) -> list[int]:
        """Columns of ``quantity``, in channel order."""
        return [i for i, c in enumerate(self.channels) if c.quantity is quantity]

    def of(self, quantity: Quantity) -> np.ndarray:
        """The histories of ``quantity``, shape (n, k)."""
        return self.data[:, self.indices(quantity)]

    def channel(self, column: str) -> np.ndarray:
        """The history of the channel with CSV column name ``column``, shape (n,)."""
        for i, c in enumerate(self.channels):
            if c.column() == column:
                return self.data[:, i]
        raise KeyError(f"no channel {column!r}; columns are {[c.column() for c in self.channels]}")

    def _body(self, quantity: Quantity, name: str) -> np.ndarray | None:
        for i in self.indices(quantity):
            if self.channels[i].name == name:
                return self.data[:, i]
        return None

    @property
    def contact_force(self) -> np.ndarray:
        """Contact force per wheel (N, compression positive), shape (n, nw)."""
        return self.of(Quantity.CONTACT_FORCE)

    @property
    def pad_force(self) -> np.ndarray:
        """Forces of the monitored railpads (N, compression positive), shape (n, np)."""
        return self.of(Quantity.PAD_FORCE)

    @property
    def contact_force_labels(self) -> list[str]:
        """Legend texts of :attr:`contact_force`'s columns (``wheel 1``, ...)."""
        return [self.channels[i].label for i in self.indices(Quantity.CONTACT_FORCE)]

    @property
    def pad_force_labels(self) -> list[str]:
        """Legend texts of :attr:`pad_force`'s columns (``sleeper at 45.30m``, ...)."""
        return [self.channels[i].label for i in self.indices(Quantity.PAD_FORCE)]

    @property
    def pad_x(self) -> np.ndarray:
        """Positions of the monitored sleepers (m), shape (np,)."""
        return np.array([self.channels[i].x for i in self.indices(Quantity.PAD_FORCE)])

    @property
    def rail_acceleration(self) -> np.ndarray:
        """Vertical acceleration of the (first) rail at :attr:`rail_x` (m/s^2), shape (n,)."""
        return self.data[:, self.indices(Quantity.RAIL_ACCELERATION)[0]]

    @property
    def rail_x(self) -> float:
        """The monitored rail point (m)."""
        x = self.channels[self.indices(Quantity.RAIL_ACCELERATION)[0]].x
        assert x is not None  # a rail channel has its position
        return float(x)

    @functools.cached_property
    def rail_acceleration_bands(self) -> np.ndarray:
        """Rail accelerations low-passed at :attr:`acceleration_band_hz` (m/s^2),
        shape (n, k), computed once."""
        return low_pass(self.of(Quantity.RAIL_ACCELERATION), self.dt, self.acceleration_band_hz)

    @property
    def rail_acceleration_band(self) -> np.ndarray:
        """:attr:`rail_acceleration` low-passed at :attr:`acceleration_band_hz`, shape (n,)."""
        return self.rail_acceleration_bands[:, 0]

    @property
    def bogie_displacement(self) -> np.ndarray | None:
        """Vertical displacement of the leading bogie (m, from the unloaded state);
        None without a vehicle."""
        return self._body(Quantity.BODY_DISPLACEMENT, "bogie")

    @property
    def bogie_acceleration(self) -> np.ndarray | None:
        """Vertical acceleration of the leading bogie (m/s^2); None without a vehicle."""
        return self._body(Quantity.BODY_ACCELERATION, "bogie")

    @property
    def static_wheel_load(self) -> float:
        """Mean static contact force of the wheels (N)."""
        s = [self.channels[i].static for i in self.indices(Quantity.CONTACT_FORCE)]
        return float(np.mean(np.asarray(s, dtype=float))) if s else float("nan")

    @property
    def static_pad_force(self) -> float:
        """Static force of the middle monitored pad of the first rail (N)."""
        idx = self.indices(Quantity.PAD_FORCE)
        if not idx:
            return float("nan")
        rail = self.channels[idx[0]].tag.rsplit("at_", 1)[0]
        first = [i for i in idx if self.channels[i].tag.rsplit("at_", 1)[0] == rail]
        c = self.channels[first[len(first) // 2]].static
        return float("nan") if c is None else float(c)

    # ------------------------------------------------------------------ figures
    def _stats(self, i: int) -> dict:
        c = self.channels[i]
        return signal_stats(self.data[self.stats_start :, i], c.static)

    def _daf_max(self, quantity: Quantity) -> float | None:
        dafs = [self._stats(i)["daf"] for i in self.indices(quantity) if self.channels[i].static]
        return max(dafs) if dafs else None

    def summary(self) -> dict:
        """The numbers an engineer reads, as a JSON-ready mapping (SI)."""
        s0 = self.stats_start
        out: dict = {
            "contact_force_N": {
                self.channels[i].name: self._stats(i) for i in self.indices(Quantity.CONTACT_FORCE)
            },
            "contact_force_daf_max": self._daf_max(Quantity.CONTACT_FORCE),
            "pad_force_N": {
                self.channels[i].name: self._stats(i) for i in self.indices(Quantity.PAD_FORCE)
            },
            "pad_force_daf_max": self._daf_max(Quantity.PAD_FORCE),
        }
        if self.indices(Quantity.RAIL_ACCELERATION):
            acc = self.of(Quantity.RAIL_ACCELERATION)[s0:]
            # on two rails: the larger of the two (per rail in the histories)
            out.update(
                {
                    "rail_acceleration_peak_m_s2": float(
                        np.max(np.abs(self.rail_acceleration_bands[s0:]))
                    ),
                    "rail_acceleration_band_hz": float(self.acceleration_band_hz),
                    "rail_acceleration_peak_unfiltered_m_s2": float(np.max(np.abs(acc))),
                    "rail_acceleration_x_m": self.rail_x,
                }
            )
        out["rail_displacement_m"] = {
            self.channels[i].name or "rail": self._stats(i)
            for i in self.indices(Quantity.RAIL_DISPLACEMENT)
        }
        for i in self.indices(Quantity.BODY_DISPLACEMENT):
            out[f"{self.channels[i].name}_displacement_m"] = self._stats(i)
        for i in self.indices(Quantity.BODY_ACCELERATION):
            out[f"{self.channels[i].name}_acceleration_peak_m_s2"] = float(
                np.max(np.abs(self.data[s0:, i]))
            )
        for i in self.indices(Quantity.BODY_ROLL):
            out[f"{self.channels[i].name}_roll_rad"] = self._stats(i)
        out.update(
            {
                "static_wheel_load_N": self.static_wheel_load,
                "static_pad_force_N": self.static_pad_force,
                "contact_losses": [int(c) for c in self.contact_losses],
                "statistics_from_s": float(self.time[s0]),
                "dofs": int(self.dofs),
                "steps": int(self.steps),
                "runtime_s": float(self.runtime_s),
                **self.extra,
            }
        )
        return out

    def history_columns(self) -> dict[str, np.ndarray]:
        """``time_s``, ``position_m`` and one column per channel (after each rail
        acceleration its band-limited version)."""
        cols = {"time_s": self.time, "position_m": self.position}
        bands = (
            iter(self.rail_acceleration_bands.T)
            if self.indices(Quantity.RAIL_ACCELERATION)
            else iter(())
        )
        for i, c in enumerate(self.channels):
            cols[c.column()] = self.data[:, i]
            if c.quantity is Quantity.RAIL_ACCELERATION:
                cols[c.column("_band")] = next(bands)
        return cols

    def spectra(self) -> dict[str, np.ndarray]:
        """Amplitude spectra of the history's signals (columns as :meth:`history_columns`)."""
        cols = self.history_columns()
        names = [n for n in cols if n not in ("time_s", "position_m")]
        f, amp = amplitude_spectrum(np.column_stack([cols[n] for n in names]), self.dt)
        return {"frequency_Hz": f, **{n: amp[:, j] for j, n in enumerate(names)}}

    def to_dir(self, out: str | Path, *, plots: bool = True) -> list[Path]:
        """Write summary.json, history.csv, spectra.csv (and PNGs); returns the paths,
        including the files written during the run (:attr:`files`)."""
        from .output.tables import write_columns, write_json

        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        paths = [
            write_json(out / "summary.json", {"summary": self.summary(), "config": self.config}),
            write_columns(out / "history.csv", self.history_columns()),
            write_columns(out / "spectra.csv", self.spectra()),
        ]
        paths += [Path(p) for p in self.files]
        if plots:
            from .output.plots import plot_result

            paths += plot_result(self, out)
        log.info("wrote %d files to %s", len(paths), out)
        return paths
