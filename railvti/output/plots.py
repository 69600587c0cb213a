"""Figures in the style of the paper: each time history next to its spectrum.

matplotlib is imported inside the functions (Agg backend, no screen needed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railvti.signals import amplitude_spectrum

__all__ = [
    "plot_result", "plot_receptance", "plot_static", "plot_history_and_spectrum",
    "plot_envelope", "plot_spectrum_map", "plot_convergence",
]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_history_and_spectrum(t, signals, labels, dt, ylabel, title, path, *,
                              fmax: float = 500.0, scale: float = 1.0) -> Path:
    """Two panels: time history (left) and single-sided amplitude spectrum (right)."""
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for s, lab in zip(signals, labels):
        a1.plot(t, np.asarray(s) * scale, lw=0.8, label=lab)
        f, amp = amplitude_spectrum(np.asarray(s) * scale, dt)
        keep = f <= fmax
        a2.plot(f[keep], amp[keep], lw=0.8, label=lab)
    a1.set_xlabel("time (s)")
    a1.set_ylabel(ylabel)
    a2.set_xlabel("frequency (Hz)")
    a2.set_ylabel(f"amplitude of {ylabel}")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    if len(labels) > 1:
        a1.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_result(r, out: Path) -> list[Path]:
    """The run's figures (cf. the paper's Fig. 9-12, 14, 15); returns the PNG paths."""
    out = Path(out)
    t, dt = r.time, r.dt
    v = r.config.get("speed_kmh", "")
    irr = r.config.get("irregularity", "")
    tag = f"{v} km/h, {irr}"
    nw = r.contact_force.shape[1]
    paths = [
        plot_history_and_spectrum(
            t, [r.bogie_displacement], ["bogie"], dt, "bogie displacement (mm)",
            f"Vertical displacement of the leading bogie ({tag})", out / "bogie_displacement.png",
            fmax=50.0, scale=1e3,
        ),
        plot_history_and_spectrum(
            t, [r.bogie_acceleration], ["bogie"], dt, "bogie acceleration (m/s²)",
            f"Vertical acceleration of the leading bogie ({tag})",
            out / "bogie_acceleration.png", fmax=100.0,
        ),
        plot_history_and_spectrum(
            t, [r.contact_force[:, j] for j in range(nw)], [f"wheel {j + 1}" for j in range(nw)],
            dt, "contact force (kN)", f"Wheel-rail contact force ({tag})",
            out / "contact_force.png", scale=1e-3,
        ),
        plot_history_and_spectrum(
            t, [r.pad_force[:, i] for i in range(r.pad_force.shape[1])],
            [f"sleeper at {x:.1f} m" for x in r.pad_x], dt, "railpad force (kN)",
            f"Force transmitted by railpads ({tag})", out / "pad_force.png", scale=1e-3,
        ),
        plot_history_and_spectrum(
            t, [r.rail_acceleration, r.rail_acceleration_band],
            ["unfiltered", f"0-{r.acceleration_band_hz:g} Hz"], dt, "rail acceleration (m/s²)",
            f"Vertical rail acceleration at x = {r.rail_x:.2f} m ({tag})",
            out / "rail_acceleration.png",
        ),
    ]
    return paths


def plot_receptance(curves, path) -> Path:
    """Log-log receptance |u/F| with the detected peaks marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for c in curves:
        ax.loglog(c.frequency, c.amplitude, lw=1.0, label=f"{c.model.value}, {c.point.value}")
        for p in c.peaks_hz:
            i = int(np.argmin(np.abs(c.frequency - p)))
            ax.annotate(f"{p:.0f} Hz", (p, c.amplitude[i]), textcoords="offset points",
                        xytext=(4, 6), fontsize=8)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("receptance (m/N)")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("Track receptance")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_convergence(study, path) -> Path:
    """Receptance of each mesh of a :class:`~railvti.analysis.convergence.ConvergenceStudy`,
    with the resonance picked in each band marked."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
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
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_static(s, path) -> Path:
    """Rail deflection line under the static load (Fig. 5a)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.8))
    keep = np.abs(s.x - s.load_x) <= 6.0
    ax.plot(s.x[keep] - s.load_x, s.deflection[keep] * 1e3)
    ax.set_xlabel("distance from the load (m)")
    ax.set_ylabel("rail deflection (mm)")
    ax.set_title(f"Static deflection under {s.load / 1e3:.0f} kN ({s.model.value})")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_envelope(study, out: Path) -> list[Path]:
    """DAF per profile against speed with the envelope (cf. Fig. 17 and 18)."""
    plt = _pyplot()
    paths = []
    for name, data, env, label in (
        ("envelope_contact_force.png", study.contact_daf, study.contact_envelope,
         "DAF of the wheel-rail contact force"),
        ("envelope_pad_force.png", study.pad_daf, study.pad_envelope,
         "DAF of the railpad force"),
    ):
        fig, ax = plt.subplots(figsize=(7, 4.2))
        for i, p in enumerate(study.profiles):
            ax.plot(study.speeds_kmh, data[i], "o-", lw=1, ms=4, label=p)
        ax.plot(study.speeds_kmh, env, "k--", lw=1.8, label="envelope")
        ax.set_xlabel("speed (km/h)")
        ax.set_ylabel("dynamic amplification factor (-)")
        ax.set_title(label)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(Path(out) / name, dpi=110)
        plt.close(fig)
        paths.append(Path(out) / name)
    return paths


def plot_spectrum_map(study, out: Path) -> list[Path]:
    """Contact-force amplitude over frequency and speed, one map per profile (cf. Fig. 13)."""
    plt = _pyplot()
    paths = []
    for p, (f, amp) in study.spectra.items():
        fig, ax = plt.subplots(figsize=(7, 4.2))
        m = ax.pcolormesh(f, study.speeds_kmh, amp * 1e-3, shading="nearest", cmap="viridis")
        fig.colorbar(m, ax=ax, label="amplitude (kN)")
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("speed (km/h)")
        ax.set_title(f"Frequency content of the contact force, profile {p}")
        fig.tight_layout()
        path = Path(out) / f"spectrum_map_{p}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
