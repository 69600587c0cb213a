"""CSV and PNG report of a track irregularity profile.

:func:`write_irregularity` writes ``irregularity.csv`` (the profile on its
sampling grid) and ``irregularity.png`` (vertical profile, cross-level and
rail profiles along the track, and the Welch PSD estimates of the generated
profile overlaid on Eq. 8 and on the cross-level PSD from Eq. 9);
:func:`generate_irregularity` generates a named profile and writes them
(``railvti irregularity``).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from railvti.contact.irregularity import (
    IrregularityError,
    Profile,
    cross_level_psd,
    estimate_psd,
    profile_from_name,
    vertical_psd,
)

from .errors import ConfigError

__all__ = ["write_irregularity", "generate_irregularity", "CSV_NAME", "PNG_NAME", "CSV_COLUMNS"]

log = logging.getLogger(__name__)

CSV_NAME = "irregularity.csv"
PNG_NAME = "irregularity.png"
CSV_COLUMNS = ("x_m", "vertical_m", "cross_level_m", "left_m", "right_m")


def _write_csv(profile: Profile, path: Path) -> None:
    x = profile.x
    table = np.column_stack(
        [x, profile.vertical(x), profile.cross_level(x), profile.left(x), profile.right(x)]
    )
    np.savetxt(
        path,
        table,
        delimiter=",",
        header=",".join(CSV_COLUMNS),
        comments="",
        fmt=["%.4f", "%.9e", "%.9e", "%.9e", "%.9e"],
    )


def _write_png(profile: Profile, path: Path) -> None:
    # the object-oriented part of matplotlib only: no pyplot import, no backend switch
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    x = profile.x
    mm = 1e3
    fig = Figure(figsize=(11.0, 7.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 2)
    ax = axes[0, 0]
    ax.plot(x, profile.left(x) * mm, lw=0.6, label="left rail")
    ax.plot(x, profile.right(x) * mm, lw=0.6, label="right rail")
    ax.plot(x, profile.vertical(x) * mm, lw=1.0, color="k", label="vertical profile")
    ax.set_xlabel("x along the track (m)")
    ax.set_ylabel("irregularity (mm)")
    ax.set_title("(a) vertical profile and rail profiles")
    ax.legend(fontsize="small")
    ax = axes[0, 1]
    ax.plot(x, profile.cross_level(x) * mm, lw=0.8, color="C3")
    ax.set_xlabel("x along the track (m)")
    ax.set_ylabel("cross-level z_left - z_right (mm)")
    ax.set_title("(b) cross-level")

    spec = profile.spec
    psd_axes = (axes[1, 0], axes[1, 1])
    if spec is None or profile.x.size < 16:
        for ax in psd_axes:
            ax.text(
                0.5,
                0.5,
                "smooth track: no irregularity",
                ha="center",
                va="center",
                transform=ax.transAxes,
            )
            ax.set_axis_off()
    else:
        lo, hi = spec.wavelength_band
        w_lo, w_hi = 2.0 * np.pi / hi, 2.0 * np.pi / lo
        w_model = np.geomspace(0.5 * w_lo, 2.0 * w_hi, 400)
        panels = (
            (profile.vertical_samples, vertical_psd, "(c) PSD of the vertical profile", "Eq. 8"),
            (
                profile.cross_level_samples,
                cross_level_psd,
                "(d) PSD of the cross-level",
                "Eq. 9 × (2l)²",
            ),
        )
        for ax, (samples, model, title, label) in zip(psd_axes, panels, strict=True):
            w, phi = estimate_psd(samples, profile.dx)
            keep = (w >= 0.5 * w_lo) & (w <= 2.0 * w_hi) & (phi > 0.0)
            ax.loglog(w[keep], phi[keep], "o-", ms=3, lw=0.8, label="generated (Welch)")
            ax.loglog(w_model, model(w_model, spec.psd), "k-", lw=1.2, label=label)
            ax.axvspan(w_lo, w_hi, color="0.9", zorder=0, label=f"band {lo:g}-{hi:g} m")
            model_vals = model(w_model, spec.psd)
            ax.set_ylim(model_vals.min() / 100.0, model_vals.max() * 10.0)
            ax.xaxis.set_minor_formatter(NullFormatter())
            ax.set_xlabel("spatial frequency Ω (rad/m)")
            ax.set_ylabel("PSD (m²/(rad/m))")
            ax.set_title(title)
            ax.legend(fontsize="small")
    fig.suptitle(f"Track irregularity {profile.name or ''}".strip())
    fig.savefig(path, dpi=120)


def write_irregularity(profile: Profile, out_dir: str | Path) -> list[Path]:
    """Write ``irregularity.csv`` and ``irregularity.png`` for ``profile``.

    Parameters
    ----------
    profile : contact.irregularity.Profile
        Generated (or smooth) profile.
    out_dir : str or Path
        Output directory, created if missing.

    Returns
    -------
    list of Path
        The files written: ``[csv, png]``. The CSV holds the profile on its
        sampling grid with columns :data:`CSV_COLUMNS` (m).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / CSV_NAME
    png_path = out / PNG_NAME
    _write_csv(profile, csv_path)
    _write_png(profile, png_path)
    log.info("wrote %s and %s", csv_path, png_path)
    return [csv_path, png_path]


def generate_irregularity(
    out_dir: str | Path,
    profile: str = "D11",
    *,
    length: float = 120.0,
    seed: int | None = None,
) -> list[Path]:
    """Generate the preset profile ``profile`` and write its report (:func:`write_irregularity`).

    Parameters
    ----------
    out_dir : str or Path
        Output directory, created if missing.
    profile : str
        A preset of :func:`railvti.contact.irregularity.preset_names` (spectral
        representation of Eqs. 8-9, 3-25 m, N = 901), or ``"smooth"``.
    length : float
        Track length covered, m.
    seed : int, optional
        Override of the preset's fixed random seed.

    Returns
    -------
    list of Path
        ``[irregularity.csv, irregularity.png]``.

    Raises
    ------
    ConfigError
        Unknown preset (the message lists the valid names) or invalid values.
    """
    try:
        generated = profile_from_name(profile, length=length, seed=seed)
    except IrregularityError as exc:
        raise ConfigError(str(exc)) from exc
    return write_irregularity(generated, out_dir)
