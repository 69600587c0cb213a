"""Figures in the style of the paper: each time history next to its spectrum.

matplotlib is imported on first use, and only its object-oriented part: a
:class:`matplotlib.figure.Figure` drawn by the Agg canvas. pyplot's figure
manager, ``matplotlib.use`` and a screen are not needed, and a caller's pyplot
state and backend are left alone.

Cost of the five figures of ``railvti run`` (see :func:`plot_result`):

* the history/spectrum figures have a fixed layout (:data:`HISTORY_LAYOUT`, in
  inches) instead of ``tight_layout``, which measures every text of the figure
  in an extra layout pass; ``tight_layout`` is still used when a y tick label
  is longer than :data:`MAX_TICK_LABEL_CHARS`, the width the fixed margins
  leave room for;
* the five figures are drawn on one Figure whose two Axes are emptied and
  reused, instead of building Axes and their tick artists five times (the
  PNGs are the same, pixel for pixel, as from fresh figures);
* lines with far more points than the figure has pixel columns are decimated
  for drawing (:func:`decimate_minmax`, which keeps every peak).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from railvti.signals import amplitude_spectrum

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "plot_result",
    "plot_receptance",
    "plot_static",
    "plot_history_and_spectrum",
    "plot_envelope",
    "plot_rail_acceleration",
    "plot_model_envelopes",
    "plot_ratios",
    "plot_spectrum_map",
    "plot_convergence",
    "plot_overlay",
    "decimate_minmax",
    "case_tag",
    "HISTORY_FIGSIZE",
    "HISTORY_LAYOUT",
    "MAX_TICK_LABEL_CHARS",
    "DPI",
]

#: resolution of every PNG (dots per inch)
DPI = 110

#: size (inches) of a history/spectrum figure: 1210 x 418 pixels at :data:`DPI`
HISTORY_FIGSIZE = (11.0, 3.8)

#: margins of a history/spectrum figure, inches: room for the y label and tick
#: labels of up to :data:`MAX_TICK_LABEL_CHARS` characters left of each axes, for
#: the x label below, and for the title (and an offset text such as ``1e-5``) above
HISTORY_LAYOUT = {"left": 0.9, "right": 0.15, "bottom": 0.6, "top": 0.5, "gap": 0.95}

#: longest y tick label (characters, e.g. ``−0.025`` or ``1000.0``) the fixed layout fits
MAX_TICK_LABEL_CHARS = 6

#: a line is decimated for drawing when it has more than this many points per
#: pixel column of its figure
_POINTS_PER_COLUMN = 4


def _new_figure(figsize, dpi: float | None = None) -> Figure:
    """An empty Figure with an Agg canvas (matplotlib imported here, not pyplot).

    ``dpi`` is the figure's own resolution (default ``rcParams["figure.dpi"]``, as
    pyplot's); the PNGs are saved at :data:`DPI` whatever it is.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def decimate_minmax(x: np.ndarray, y: np.ndarray, columns: int) -> tuple[np.ndarray, np.ndarray]:
    """The samples of the line ``(x, y)`` worth drawing ``columns`` pixels wide.

    The rule (M4 aggregation): the x range is cut into ``columns`` equal bins
    and each bin keeps its first, last, smallest and largest sample, in the
    original order. Every maximum and minimum survives, so peaks are drawn at
    their true height; when each bin is no wider than a pixel column, each
    column spans the same values and the drawn line is the full one's to within
    antialiasing. Lines of at most ``4 * columns`` points are returned unchanged.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Increasing abscissae (time or frequency).
    y : ndarray, shape (n,)
    columns : int
        Number of bins, at least the number of pixel columns the line spans.

    Returns
    -------
    x, y : ndarray
        The kept samples (views of the input when nothing is dropped).
    """
    x = np.asarray(x)
    y = np.asarray(y)
    n = x.shape[0]
    if columns < 1 or n <= _POINTS_PER_COLUMN * columns or not x[-1] > x[0]:
        return x, y
    b = np.floor((x - x[0]) * (columns / (x[-1] - x[0]))).astype(np.intp)
    np.clip(b, 0, columns - 1, out=b)
    # samples sorted by bin, then by value: each bin's minimum comes first, maximum last
    order = np.lexsort((y, b))
    first = np.flatnonzero(np.r_[True, b[1:] != b[:-1]])  # x increasing: bins are runs
    last = np.r_[first[1:] - 1, n - 1]
    keep = np.zeros(n, dtype=bool)
    keep[first] = keep[last] = True
    keep[order[first]] = True  # smallest of each bin (order and b share the runs)
    keep[order[last]] = True  # largest
    return x[keep], y[keep]


class _HistoryFigure:
    """A history/spectrum figure (two Axes side by side), redrawn for each signal set.

    Emptying and reusing the Axes keeps their tick artists, whose construction
    is a good part of the cost of a small figure; the prop cycle, limits,
    legend, labels and layout are reset so that each PNG is the one a fresh
    figure would give.
    """

    def __init__(self) -> None:
        # at the PNG's resolution, so that fig.bbox is in the PNG's pixels
        self.fig = _new_figure(HISTORY_FIGSIZE, dpi=DPI)
        self.a1, self.a2 = self.fig.subplots(1, 2)
        for a in (self.a1, self.a2):
            a.grid(alpha=0.3)
        self._fresh = True

    def _reset(self) -> None:
        if self._fresh:
            self._fresh = False
            return
        for a in (self.a1, self.a2):
            for line in list(a.lines):
                line.remove()
            if a.get_legend() is not None:
                a.get_legend().remove()
            a.set_prop_cycle(None)
            a.relim()
            a.autoscale()

    def _layout(self) -> None:
        w, h = HISTORY_FIGSIZE
        lay = HISTORY_LAYOUT
        width = (w - lay["left"] - lay["right"] - lay["gap"]) / 2.0
        self.fig.subplots_adjust(
            left=lay["left"] / w,
            right=1.0 - lay["right"] / w,
            bottom=lay["bottom"] / h,
            top=1.0 - lay["top"] / h,
            wspace=lay["gap"] / width,
        )
        if max(_longest_ytick_label(self.a1), _longest_ytick_label(self.a2)) > MAX_TICK_LABEL_CHARS:
            self.fig.tight_layout()

    def draw(
        self, t, signals, labels, dt, ylabel, title, *, fmax: float = 500.0, scale: float = 1.0
    ) -> Figure:
        """Plot ``signals`` (time history left, amplitude spectrum up to ``fmax`` right)."""
        self._reset()
        a1, a2 = self.a1, self.a2
        # the figure's width in pixels: more bins than either axes has pixel columns
        columns = int(np.ceil(self.fig.bbox.width))
        t = np.asarray(t)
        for s, lab in zip(signals, labels):
            y = np.asarray(s) * scale
            a1.plot(*decimate_minmax(t, y, columns), lw=0.8, label=lab)
            f, amp = amplitude_spectrum(y, dt)
            n_keep = int(np.searchsorted(f, fmax, side="right"))  # f <= fmax (f increasing)
            a2.plot(*decimate_minmax(f[:n_keep], amp[:n_keep], columns), lw=0.8, label=lab)
        a1.set_xlabel("time (s)")
        a1.set_ylabel(ylabel)
        a2.set_xlabel("frequency (Hz)")
        a2.set_ylabel(f"amplitude of {ylabel}")
        if len(labels) > 1:
            a1.legend(fontsize=7)
        self.fig.suptitle(title)
        self._layout()
        return self.fig

    def save(self, path) -> Path:
        self.fig.savefig(path, dpi=DPI)
        return Path(path)


def _longest_ytick_label(ax: Axes) -> int:
    """Characters of the longest major tick label ``ax``'s y axis will draw."""
    lo, hi = sorted(ax.get_ylim())
    locs = [v for v in ax.yaxis.get_majorticklocs() if lo <= v <= hi]
    return max((len(s) for s in ax.yaxis.get_major_formatter().format_ticks(locs)), default=0)


def plot_history_and_spectrum(
    t, signals, labels, dt, ylabel, title, path, *, fmax: float = 500.0, scale: float = 1.0
) -> Path:
    """Two panels: time history (left) and single-sided amplitude spectrum (right)."""
    fig = _HistoryFigure()
    fig.draw(t, signals, labels, dt, ylabel, title, fmax=fmax, scale=scale)
    return fig.save(path)


def plot_overlay(
    series: Sequence[tuple[str, np.ndarray, np.ndarray, float]],
    ylabel: str,
    title: str,
    path,
    *,
    fmax: float = 500.0,
) -> Path:
    """Several runs' signals overlaid: time histories (left) and amplitude spectra up to
    ``fmax`` Hz (right).

    Parameters
    ----------
    series : sequence of (label, t, y, dt)
        Per run: legend text, times (s, shape (n,)), values (shape (n,), in the unit of
        ``ylabel``) and sampling interval (s); the runs may differ in length.
    ylabel, title : str
    path : path of the PNG
    fmax : float
        Highest frequency shown (Hz).
    """
    fig = _new_figure(HISTORY_FIGSIZE, dpi=DPI)
    a1, a2 = fig.subplots(1, 2)
    columns = int(np.ceil(fig.bbox.width))
    for label, t, y, dt in series:
        a1.plot(*decimate_minmax(np.asarray(t), np.asarray(y), columns), lw=0.8, label=label)
        f, amp = amplitude_spectrum(y, dt)
        keep = f <= fmax
        a2.plot(*decimate_minmax(f[keep], amp[keep], columns), lw=0.8, label=label)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.set_xlabel("time (s)")
    a1.set_ylabel(ylabel)
    a2.set_xlabel("frequency (Hz)")
    a2.set_ylabel(f"amplitude of {ylabel}")
    if series:
        a1.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return Path(path)


def case_tag(config: Mapping) -> str:
    """``<speed> km/h, <profile>`` of a run's configuration (``speed_kmh`` and
    ``irregularity``), the tag of its figures' titles; blank where a key is missing."""
    return f"{config.get('speed_kmh', '')} km/h, {config.get('irregularity', '')}"


def _history(r, signals: Sequence, labels: Sequence[str], ylabel: str, title: str, **kw) -> dict:
    """Arguments of :meth:`_HistoryFigure.draw` for ``signals`` of the run ``r``."""
    return dict(t=r.time, signals=signals, labels=labels, dt=r.dt, ylabel=ylabel, title=title, **kw)


def _bogie_figures(r, tag: str) -> list[tuple[str, dict]]:
    """The leading bogie's displacement and acceleration; none without a vehicle."""
    if r.bogie_displacement is None:
        return []
    return [
        (
            "bogie_displacement.png",
            _history(
                r,
                [r.bogie_displacement],
                ["bogie"],
                "bogie displacement (mm)",
                f"Vertical displacement of the leading bogie ({tag})",
                fmax=50.0,
                scale=1e3,
            ),
        ),
        (
            "bogie_acceleration.png",
            _history(
                r,
                [r.bogie_acceleration],
                ["bogie"],
                "bogie acceleration (m/s²)",
                f"Vertical acceleration of the leading bogie ({tag})",
                fmax=100.0,
            ),
        ),
    ]


def _force_figures(r, tag: str) -> list[tuple[str, dict]]:
    """The contact force of every wheel and the monitored railpads' forces, each figure
    only where the run has such channels."""
    forces = (
        (
            "contact_force.png",
            r.contact_force,
            r.contact_force_labels,
            "contact force (kN)",
            "Wheel-rail contact force",
        ),
        (
            "pad_force.png",
            r.pad_force,
            r.pad_force_labels,
            "railpad force (kN)",
            "Force transmitted by railpads",
        ),
    )
    return [
        (name, _history(r, list(F.T), labels, ylabel, f"{title} ({tag})", scale=1e-3))
        for name, F, labels, ylabel, title in forces
        if F.shape[1]
    ]


def _rail_figure(r, tag: str) -> tuple[str, dict]:
    """The rail's acceleration at the monitored point, unfiltered and band-limited."""
    return (
        "rail_acceleration.png",
        _history(
            r,
            [r.rail_acceleration, r.rail_acceleration_band],
            ["unfiltered", f"0-{r.acceleration_band_hz:g} Hz"],
            "rail acceleration (m/s²)",
            f"Vertical rail acceleration at x = {r.rail_x:.2f} m ({tag})",
        ),
    )


def _history_figures(r) -> list[tuple[str, dict]]:
    """The five figures of a run: ``(file name, arguments of _HistoryFigure.draw)``."""
    tag = case_tag(r.config)
    return [*_bogie_figures(r, tag), *_force_figures(r, tag), _rail_figure(r, tag)]


def plot_result(r, out: Path) -> list[Path]:
    """The run's figures (cf. the paper's Fig. 9-12, 14, 15); returns the PNG paths.

    Five PNGs, each a time history next to its amplitude spectrum: bogie
    displacement and acceleration, contact forces, railpad forces and the rail
    acceleration (unfiltered and band-limited); a run without a vehicle (moving
    loads) has no bogie and contact figures. They are drawn one after the
    other on one reused figure (see the module's notes on cost).
    """
    out = Path(out)
    fig = _HistoryFigure()
    paths = []
    for name, kw in _history_figures(r):
        fig.draw(**kw)
        paths.append(fig.save(out / name))
    return paths


def plot_receptance(curves, path) -> Path:
    """Log-log receptance |u/F| with the detected peaks marked."""
    fig = _new_figure((7, 4.5))
    ax = fig.subplots()
    for c in curves:
        ax.loglog(c.frequency, c.amplitude, lw=1.0, label=f"{c.model.value}, {c.point.value}")
        for p in c.peaks_hz:
            i = int(np.argmin(np.abs(c.frequency - p)))
            ax.annotate(
                f"{p:.0f} Hz",
                (p, c.amplitude[i]),
                textcoords="offset points",
                xytext=(4, 6),
                fontsize=8,
            )
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("receptance (m/N)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("Track receptance")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return Path(path)


def plot_convergence(study, path) -> Path:
    """Receptance of each mesh of a :class:`~railvti.analysis.convergence.ConvergenceStudy`,
    with the resonance picked in each band marked."""
    fig = _new_figure((7, 4.5))
    ax = fig.subplots()
    for mesh, amp, pk in zip(study.meshes, study.amplitude, study.peaks, strict=True):
        (line,) = ax.loglog(study.frequency, amp, lw=1.0, label=f"{mesh}")
        for f in pk.values():
            if np.isfinite(f):
                ax.plot(f, np.interp(f, study.frequency, amp), "o", ms=4, color=line.get_color())
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("receptance (m/N)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(title=f"mesh ({study.length:g} m track)")
    ax.set_title("3D receptance: mesh convergence")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return Path(path)


def plot_static(s, path) -> Path:
    """Rail deflection line under the static load (Fig. 5a)."""
    fig = _new_figure((7, 3.8))
    ax = fig.subplots()
    keep = np.abs(s.x - s.load_x) <= 6.0
    ax.plot(s.x[keep] - s.load_x, s.deflection[keep] * 1e3)
    ax.set_xlabel("distance from the load (m)")
    ax.set_ylabel("rail deflection (mm)")
    ax.set_title(f"Static deflection under {s.load / 1e3:.0f} kN ({s.model.value})")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return Path(path)


def plot_envelope(study, out: Path) -> list[Path]:
    """DAF per profile against speed with the envelope (cf. Fig. 17 and 18)."""
    paths = []
    for name, data, env, label in (
        (
            "envelope_contact_force.png",
            study.contact_daf,
            study.contact_envelope,
            "DAF of the wheel-rail contact force",
        ),
        ("envelope_pad_force.png", study.pad_daf, study.pad_envelope, "DAF of the railpad force"),
    ):
        fig = _new_figure((7, 4.2))
        ax = fig.subplots()
        for i, p in enumerate(study.profiles):
            ax.plot(study.speeds_kmh, data[i], "o-", lw=1, ms=4, label=p)
        ax.plot(study.speeds_kmh, env, "k--", lw=1.8, label="envelope")
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel("dynamic amplification factor (-)")
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(Path(out) / name, dpi=DPI)
        paths.append(Path(out) / name)
    return paths


def plot_rail_acceleration(study, out: Path) -> list[Path]:
    """Peak band-limited rail acceleration per profile against speed (cf. Figs. 15-16)."""
    lines = [
        (p, study.speeds_kmh, study.rail_acceleration[i], 1.0) for i, p in enumerate(study.profiles)
    ]
    return [_rail_acceleration_figure(lines, Path(out) / "rail_acceleration.png")]


def _rail_acceleration_figure(lines, path: Path) -> Path:
    """Peak rail acceleration against speed, ``lines`` of (label, speeds, peaks, width)."""
    fig = _new_figure((7, 4.2))
    ax = fig.subplots()
    for label, speeds, peaks, lw in lines:
        ax.plot(speeds, peaks, "o-", lw=lw, ms=4, label=label)
    ax.set_xlabel("speed (km/h)")
    ax.set_ylabel("peak rail acceleration (m/s²)")
    ax.set_title("Rail acceleration at mid-span")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return path


def plot_spectrum_map(study, out: Path) -> list[Path]:
    """Contact-force amplitude over frequency and speed, one map per profile (cf. Fig. 13)."""
    paths = []
    for p, (f, amp) in study.spectra.items():
        fig = _new_figure((7, 4.2))
        ax = fig.subplots()
        m = ax.pcolormesh(f, study.speeds_kmh, amp * 1e-3, shading="nearest", cmap="viridis")
        fig.colorbar(m, ax=ax, label="amplitude (kN)")
        # sleeper passing, V / spacing, and its second harmonic
        v = study.speeds_kmh / 3.6
        for h in (1, 2):
            ax.plot(h * v / study.sleeper_spacing, study.speeds_kmh, "w--", lw=1)
        ax.set_xlim(f[0], f[-1])
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("speed (km/h)")
        ax.set_title(f"Frequency content of the contact force, profile {p}")
        fig.tight_layout()
        path = Path(out) / f"spectrum_map_{p}.png"
        fig.savefig(path, dpi=DPI)
        paths.append(path)
    return paths


def plot_model_envelopes(studies: dict, out: Path) -> list[Path]:
    """The DAF envelopes (Figs. 17-18) and the peak rail acceleration (Figs. 15-16) of
    several groups of a sweep (models, varied values) against speed, one line each."""
    fig = _new_figure((10, 4.2))
    axes = fig.subplots(1, 2, sharey=True)
    for ax, attr, title in (
        (axes[0], "contact_envelope", "wheel-rail contact force"),
        (axes[1], "pad_envelope", "railpad force"),
    ):
        for g, s in studies.items():
            ax.plot(s.speeds_kmh, getattr(s, attr), "o-", lw=1.2, ms=4, label=g)
        ax.set_xlabel("speed (km/h)")
        ax.set_title(f"DAF envelope of the {title}")
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_ylabel("dynamic amplification factor (-)")
    fig.tight_layout()
    paths = [Path(out) / "envelope_models.png"]
    fig.savefig(paths[0], dpi=DPI)
    lines = [
        (f"{g} (max over {', '.join(s.profiles)})", s.speeds_kmh, s.rail_acceleration_envelope, 1.2)
        for g, s in studies.items()
    ]
    paths.append(_rail_acceleration_figure(lines, Path(out) / "rail_acceleration_models.png"))
    return paths


def plot_ratios(panels: Sequence[tuple[str, dict]], ylabel: str, path: Path) -> Path:
    """Ratios against speed, one panel per quantity and one line per label.

    Parameters
    ----------
    panels : sequence of (title, {label: (speeds_kmh, ratios)})
    ylabel : str
    path : Path
        The PNG written.
    """
    fig = _new_figure((3.4 * len(panels), 3.8))
    axes = np.atleast_1d(fig.subplots(1, len(panels), sharey=True))
    for ax, (title, lines) in zip(axes, panels):
        for label, (x, y) in lines.items():
            ax.plot(x, y, "o-", lw=1, ms=4, label=label)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("speed (km/h)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(ylabel)
    axes[-1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    return Path(path)
