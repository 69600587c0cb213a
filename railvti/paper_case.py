"""The paper's 2D-vs-3D comparison of one passage (cf. Figs. 9-12 and 14-16).

:func:`compare_runs` puts runs of the same case side by side: a Markdown table of
the numbers an engineer reads (``compare.md``) and overlay figures of the time
histories and spectra. :func:`paper_case` runs the paper's case (300 km/h on
D11) with both models and writes both runs and the comparison.

The bogie's dominant frequency (Fig. 9: 4.72 Hz in 2D, 5.55 Hz in 3D) needs a
record of at least 2 s to be resolved within 0.5 Hz (resolution ``1 / T``); the
90 m track gives 0.45 s of record after the 0.1 s lead-in at 300 km/h (2.2 Hz).
Taking the bogie's frequency, as the paper does, for the vehicle's on its
suspension, :func:`paper_case` also runs both vehicles on a long 2D track (cheap),
which resolves it, and reports the 3D-track runs' estimates with their coarser
resolution next to them.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .config import ModelKind, RunConfig
from .output.plots import case_tag
from .output.tables import figure_text
from .results import Quantity, Result
from .signals import amplitude_spectrum, dominant_frequency

__all__ = [
    "compare_runs",
    "comparison_rows",
    "case_figures",
    "paper_case",
    "PaperCase",
    "bogie_frequency",
    "PAPER_BOGIE_FREQUENCY_HZ",
    "FREQUENCY_RECORD_S",
    "CONTACT_FREQUENCY",
    "CONTACT_BAND_HZ",
]

log = logging.getLogger(__name__)

#: the paper's dominant bogie frequencies at 300 km/h on D11 (Fig. 9), Hz
PAPER_BOGIE_FREQUENCY_HZ = {"2d": 4.72, "3d": 5.55}

#: record length (s) of the long-track runs that resolve the bogie's frequency: 1/T <= 0.5 Hz
FREQUENCY_RECORD_S = 2.0

#: band (Hz) searched for the bogie's dominant frequency: the irregularities' excitation
#: at 300 km/h is 3.3-27.8 Hz and the bogie modes lie at 5-8 Hz (Table 2)
BOGIE_BAND_HZ = (2.0, 15.0)


def bogie_frequency(r: Result) -> tuple[float, float]:
    """Dominant frequency of the leading bogie's displacement after the lead-in
    (:func:`railvti.signals.dominant_frequency`) and the record's resolution, Hz."""
    x = r.bogie_displacement
    if x is None:
        return float("nan"), float("nan")
    return dominant_frequency(x[r.stats_start :], r.dt, BOGIE_BAND_HZ)


def _leading_wheelset(r: Result) -> np.ndarray | None:
    """Contact force of the leading wheelset (N), the mean of its wheels: on the 3D
    track the left and right rails run on the vertical profile plus and minus half
    the cross-level, the 2D track on the vertical profile alone; None without wheels."""
    idx = [i for i in r.indices(Quantity.CONTACT_FORCE) if r.channels[i].tag.split("_")[0] == "w1"]
    return r.data[:, idx].mean(axis=1) if idx else None


def _middle_pad(r: Result) -> np.ndarray | None:
    """Force of the middle monitored railpad (N), the mean over the rails; or None."""
    idx = r.indices(Quantity.PAD_FORCE)
    if not idx:
        return None
    by_rail: dict[str, list[int]] = {}
    for i in idx:
        by_rail.setdefault(r.channels[i].tag.rsplit("at_", 1)[0], []).append(i)
    middle = [cols[len(cols) // 2] for cols in by_rail.values()]
    return r.data[:, middle].mean(axis=1)


def _sleeper_passing_amplitude(r: Result, F: np.ndarray) -> float:
    """Largest amplitude of the spectrum of ``F`` (after the lead-in) within one bin of
    the sleeper-passing frequency ``V / spacing`` (N)."""
    f, amp = amplitude_spectrum(F[r.stats_start :], r.dt)
    fp = float(r.config["speed_kmh"]) / 3.6 / float(r.config["track"]["sleeper_spacing"])
    near = np.abs(f - fp) <= (f[1] - f[0])
    return float(np.max(amp[near])) if np.any(near) else float("nan")


#: band (Hz) of the contact force's dominant frequency: above the irregularities'
#: wavelengths at the paper's speeds (3-25 m: 2-33 Hz), the track's own response
#: (wheel-on-track resonance, sleeper passing)
CONTACT_BAND_HZ = (40.0, 500.0)
CONTACT_FREQUENCY = (
    f"contact force, leading wheelset, dominant frequency "
    f"{CONTACT_BAND_HZ[0]:g}-{CONTACT_BAND_HZ[1]:g} Hz (Hz)"
)

#: rows of compare.md whose ratio means nothing (a frequency read to one bin; the bins)
_NO_RATIO = ("bogie dominant frequency (Hz)", "spectral resolution 1/T (Hz)")


def case_figures(r: Result) -> dict[str, float]:
    """The compared figures of one run (after the lead-in), name with unit -> value
    (NaN where the run has no such signal)."""
    s0 = r.stats_start
    summ = r.summary()
    nan = float("nan")
    pad = _middle_pad(r)
    wheelset = _leading_wheelset(r)
    bogie_u, bogie_a = r.bogie_displacement, r.bogie_acceleration
    f_bogie, res = bogie_frequency(r)
    band = f"0-{r.acceleration_band_hz:g} Hz"

    def num(v) -> float:
        return nan if v is None else float(v)

    return {
        "contact force, leading wheelset, max (kN)": nan
        if wheelset is None
        else wheelset[s0:].max() / 1e3,
        "contact force, leading wheelset, min (kN)": nan
        if wheelset is None
        else wheelset[s0:].min() / 1e3,
        "contact-force DAF, all wheels": num(summ["contact_force_daf_max"]),
        CONTACT_FREQUENCY: nan
        if wheelset is None
        else dominant_frequency(wheelset[s0:], r.dt, CONTACT_BAND_HZ)[0],
        "contact force at sleeper passing, leading wheelset, amplitude (kN)": nan
        if wheelset is None
        else _sleeper_passing_amplitude(r, wheelset) / 1e3,
        "railpad force, middle pad, max (kN)": nan if pad is None else pad[s0:].max() / 1e3,
        "railpad DAF, monitored pads": num(summ["pad_force_daf_max"]),
        f"rail acceleration {band}, peak (m/s²)": num(summ.get("rail_acceleration_peak_m_s2")),
        "bogie displacement, range (mm)": nan if bogie_u is None else np.ptp(bogie_u[s0:]) * 1e3,
        "bogie acceleration, peak (m/s²)": nan
        if bogie_a is None
        else float(np.max(np.abs(bogie_a[s0:]))),
        _NO_RATIO[0]: f_bogie,
        _NO_RATIO[1]: res,
    }


def comparison_rows(runs: Mapping[str, Result]) -> list[tuple[str, list[float]]]:
    """The compared figures, one ``(name with unit, value per run)`` per row."""
    figs = [case_figures(r) for r in runs.values()]
    return [(name, [f[name] for f in figs]) for name in figs[0]]


class _Overlay(NamedTuple):
    """One overlay figure of :func:`compare_runs`: the signal of a run and its axes."""

    name: str
    signal: Callable[[Result], np.ndarray | None]
    ylabel: str
    title: str
    scale: float
    fmax: float


def _overlays(band_hz: float) -> tuple[_Overlay, ...]:
    """The overlay figures of :func:`compare_runs`; ``band_hz`` is the rail
    acceleration's band (Hz), the upper limit of its spectrum."""
    return (
        _Overlay(
            "bogie_displacement",
            lambda r: r.bogie_displacement,
            "bogie displacement (mm)",
            "Vertical displacement of the leading bogie",
            1e3,
            50.0,
        ),
        _Overlay(
            "bogie_acceleration",
            lambda r: r.bogie_acceleration,
            "bogie acceleration (m/s²)",
            "Vertical acceleration of the leading bogie",
            1.0,
            100.0,
        ),
        _Overlay(
            "contact_force",
            _leading_wheelset,
            "contact force (kN)",
            "Contact force of the leading wheelset (mean of its wheels)",
            1e-3,
            500.0,
        ),
        _Overlay(
            "pad_force",
            _middle_pad,
            "railpad force (kN)",
            "Force of the middle monitored railpad (mean over the rails)",
            1e-3,
            500.0,
        ),
        _Overlay(
            "rail_acceleration",
            lambda r: r.rail_acceleration_band,
            "rail acceleration (m/s²)",
            f"Rail acceleration at mid-track, 0-{band_hz:g} Hz",
            1.0,
            band_hz,
        ),
    )


def _overlay(runs: Mapping[str, Result], fig: _Overlay, tag: str, out: Path) -> Path:
    """Each run's signal after the lead-in, overlaid (:func:`plot_overlay`), written
    to ``out/compare_<name>.png``."""
    from .output.plots import plot_overlay

    series = []
    for label, r in runs.items():
        y = fig.signal(r)
        if y is not None:
            series.append(
                (label, r.time[r.stats_start :], np.asarray(y[r.stats_start :]) * fig.scale, r.dt)
            )
    return plot_overlay(
        series, fig.ylabel, f"{fig.title} ({tag})", out / f"compare_{fig.name}.png", fmax=fig.fmax
    )


def _figures_table(runs: Mapping[str, Result], title: str, tag: str) -> list[str]:
    """The heading of ``compare.md`` and its table of :func:`comparison_rows`, with the
    last run's value over the first's (none for the rows in ``_NO_RATIO``)."""
    labels = list(runs)
    lines = [
        f"# {title}: {tag}",
        "",
        "Statistics after the lead-in; the ratio is "
        f"{labels[-1]} / {labels[0]}. On two rails the wheelset's force and the "
        "pad force are the means over the rails (the rails run on the vertical "
        "profile plus and minus half the cross-level, the 2D track on the vertical "
        "profile alone).",
        "",
        "| quantity | " + " | ".join(labels) + " | ratio |",
        "|---" * (len(labels) + 2) + "|",
    ]
    for name, vals in comparison_rows(runs):
        ratio = vals[-1] / vals[0] if vals[0] and name not in _NO_RATIO else float("nan")
        lines.append(
            f"| {name} | " + " | ".join(figure_text(v) for v in vals) + f" | {figure_text(ratio)} |"
        )
    return lines


def _bogie_frequency_table(runs: Mapping[str, Result]) -> list[str]:
    """The section of ``compare.md`` on the bogie's dominant frequency: per run its
    record, resolution and estimate beside the paper's value for its vehicle model."""
    lines = [
        "",
        "## The bogie's dominant frequency",
        "",
        "Maximum of the amplitude spectrum of the leading bogie's displacement in "
        f"{BOGIE_BAND_HZ[0]:g}-{BOGIE_BAND_HZ[1]:g} Hz after the lead-in, between bins "
        "by a parabola (`railvti.signals.dominant_frequency`); two components "
        "closer than the resolution 1/T are not told apart. The long-track runs "
        "put each vehicle on the 2D track: their paper column is the paper's "
        "value for that vehicle's model, on the assumption (the paper's) that "
        "the bogie's frequency is the vehicle's.",
        "",
        "| run | record (s) | resolution (Hz) | dominant (Hz) | paper (Hz) |",
        "|---|---|---|---|---|",
    ]
    for label, r in runs.items():
        f, res = bogie_frequency(r)
        T = r.time[-1] - r.time[r.stats_start]
        kind = str(r.config.get("vehicle_model") or r.config.get("model", ""))
        paper = PAPER_BOGIE_FREQUENCY_HZ.get(kind.lower())
        lines.append(
            f"| {label} | {T:.2f} | {res:.2f} | {figure_text(f)} | "
            f"{'–' if paper is None else paper} |"
        )
    return lines


def compare_runs(
    runs: Mapping[str, Result],
    out: str | Path,
    *,
    frequency_runs: Mapping[str, Result] | None = None,
    title: str = "2D against 3D",
) -> list[Path]:
    """Write ``compare.md`` and the overlay PNGs of ``runs`` to ``out``.

    Parameters
    ----------
    runs : mapping label -> Result
        Runs of one case (e.g. ``{"2D": r2, "3D": r3}``); the ratio column is the
        last run's value over the first's.
    out : path
        Folder (created).
    frequency_runs : mapping label -> Result, optional
        Long-record runs whose bogie frequency is resolved within 0.5 Hz.
    title : str
        Heading of ``compare.md``.

    Returns
    -------
    list of Path
        ``compare.md`` and ``compare_<signal>.png``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    first = next(iter(runs.values()))
    tag = case_tag(first.config)
    paths = [_overlay(runs, fig, tag, out) for fig in _overlays(first.acceleration_band_hz)]
    lines = [
        *_figures_table(runs, title, tag),
        *_bogie_frequency_table(dict(runs) | dict(frequency_runs or {})),
        "",
        "## Figures",
        "",
        *(f"![{p.stem}]({p.name})" for p in paths),
    ]
    md = out / "compare.md"
    md.write_text("\n".join(lines) + "\n")
    return [md, *paths]


@dataclass(frozen=True)
class PaperCase:
    """What :func:`paper_case` ran and wrote.

    Attributes
    ----------
    runs : dict label -> Result
        The 2D and 3D runs of the case.
    frequency_runs : dict label -> Result
        Both vehicles on a long 2D track (bogie frequency resolved within 0.5 Hz).
    files : list of Path
    """

    runs: dict
    frequency_runs: dict
    files: list


def _long_2d_length(base: RunConfig, record_s: float) -> float:
    """A 2D track length (m, whole sleeper bays) whose travel lasts ``record_s`` after
    the lead-in: the vehicle's wheel base and both end margins plus that travel (at
    least as long as every wheel needs to pass the monitored pads after the lead-in)."""
    x = np.asarray(base.vehicle.wheel_positions(), dtype=float)
    # the monitored pads (and a bay of slack) mid-track, crossed by the front wheel after
    # the lead-in and by the rear wheel before the end
    pads = (base.output.n_pads + 1) * base.track.sleeper_spacing
    lead = base.speed * base.output.lead_in
    travel = lead + max(base.speed * record_s, np.ptp(x) + lead + pads)
    length = travel + np.ptp(x) + 2 * base.simulation.end_margin
    s = base.track.sleeper_spacing
    return round(float(np.ceil(length / s - 1e-9) * s), 9)


def paper_case(
    out: str | Path,
    base: RunConfig | None = None,
    *,
    record_s: float = FREQUENCY_RECORD_S,
    progress: bool = False,
) -> PaperCase:
    """The paper's case in 2D and in 3D, and their comparison.

    Writes ``out/2d`` and ``out/3d`` (each as ``railvti run``), the long-record
    runs ``out/frequency/2d`` and ``out/frequency/3d-vehicle-on-2d-track``, and
    ``out/compare.md`` with its overlay figures.

    Parameters
    ----------
    out : path
        Folder of everything written (created).
    base : RunConfig, optional
        The case: speed, irregularity, parameters and the 3D mesh
        (``base.track3d``); its ``model`` is ignored. Default: the paper's case,
        300 km/h on D11, ``default`` mesh, 90 m.
    record_s : float
        Record length (s) after the lead-in of the long-track runs (resolution
        ``1 / record_s``).
    progress : bool
        Progress bars on stderr.

    Returns
    -------
    PaperCase
        The runs and the files written.
    """
    from .analysis.transient import run

    out = Path(out)
    base = RunConfig() if base is None else base
    long_track = dataclasses.replace(base.track, length=_long_2d_length(base, record_s))
    long = base.as_model(ModelKind.TWO_D).replace(track=long_track)
    cases = (
        ("2D", base.as_model(ModelKind.TWO_D), out / "2d", False),
        ("3D", base.as_model(ModelKind.THREE_D), out / "3d", False),
        ("2D vehicle, long 2D track", long, out / "frequency" / "2d", True),
        (
            "3D vehicle, long 2D track",
            long.replace(vehicle_model=ModelKind.THREE_D),
            out / "frequency" / "3d-vehicle-on-2d-track",
            True,
        ),
    )
    runs: dict[str, Result] = {}
    freq: dict[str, Result] = {}
    files: list[Path] = []
    for label, cfg, folder, long_record in cases:
        log.info("paper case: %s", label)
        r = run(cfg, out=folder, progress=progress)
        files += r.to_dir(folder)
        (freq if long_record else runs)[label] = r
    files += compare_runs(runs, out, frequency_runs=freq)
    return PaperCase(runs, freq, files)
