"""Sensitivity of the 3D track's second receptance peak to the assumed track properties.

The 3D track's mid-span receptance (left rail, unit force on each rail) has its
second maximum at 238.7 Hz on the 90 m ``default`` mesh, against 273 Hz in the
paper (-13 %), while the 2D model matches (289 vs 290 Hz)
(``docs/receptance3d.md``). Part of the 3D input is not given by the paper
(Poisson ratios, sleeper shape, how the railpad spring meets the sleeper), part
is given but derived (``E_b`` from Zhai's pyramid, Eq. 6). This study changes
one physically motivated assumption at a time and reports how far the second
maximum (150-600 Hz, :func:`railvti.signals.band_peaks`: most prominent
maximum of ``log |H|``, parabola-refined) and the first (40-150 Hz) move. It
fits nothing: every variant is a plausible alternative value, not a target.

Each variant's receptance comes from the same reduced model as
:func:`railvti.analysis.receptance.receptance3d` (symmetric quarter, adaptive
complex-shift rational Krylov, output error ``tol`` at the interval
midpoints), built for the swept band only. The model is built here rather than
from a :class:`~railvti.config.RunConfig` because two variants need options
that the configuration does not carry: the Poisson ratios
(:meth:`railvti.track.materials.Materials.from_params`) and the railpad
footprint (``pad_footprint`` of :func:`railvti.track.track3d.build_track3d`);
the baseline is the ``RunConfig()`` track exactly (tested).

Usage (the study of ``docs/receptance3d.md``)::

    nice -n 15 .venv/bin/python -m examples.second_peak_sensitivity \\
        --mesh default --length 30 --out out/second_peak

writes ``second_peak_sensitivity.json`` (peaks, changes, timings, the variant
definitions), ``second_peak_sensitivity.md`` (the table) and
``second_peak_sensitivity.csv`` (``|H|`` of every variant).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from railvti.fem.dofs import DofMap
from railvti.mesh.trackmesh import Boundary, MeshPreset

from railvti.analysis.receptance import reduced_model
from railvti.analysis.static import LoadPoint, axle_load
from railvti.config import RunConfig, Track3DOptions
from railvti.model import TrackModel, assemble_track
from railvti.output.tables import null_nan, write_json
from railvti.signals import RESONANCE_BANDS, band_peaks
from railvti.track.materials import Materials
from railvti.track.params import NGUYEN2014_TRACK, TrackParams
from railvti.track.track3d import build_track3d

__all__ = [
    "Variant",
    "VARIANTS",
    "BASELINE",
    "BANDS",
    "build_variant_model",
    "hump_range",
    "variant_receptance",
    "run_study",
    "markdown_table",
    "main",
]

log = logging.getLogger(__name__)

#: The two lower resonance bands of Fig. 5b (Hz): track on ballast, rail on pads.
BANDS = {k: RESONANCE_BANDS[k] for k in ("first", "second")}

#: Poisson ratios of :meth:`Materials.from_params` (the assumed defaults).
_DEFAULT_POISSON = {"nu_sleeper": 0.2, "nu_ballast": 0.2, "nu_subgrade": 0.3}

#: Height of a real monoblock sleeper under the rail seat (m): e.g. the B70 and the
#: Spanish AI-04/DW sleepers are 0.21-0.23 m there; the mesh's prismatic sleeper of
#: Table 3's mass and width is 0.171 m.
_TALL_SLEEPER_HEIGHT = 0.22


@dataclass(frozen=True, eq=False)
class Variant:
    """One change of the baseline 3D track.

    Attributes
    ----------
    name : str
        Key (``--variants``).
    description : str
        What changes and why it is plausible (the table's second column).
    scale : mapping str -> float
        :class:`TrackParams` fields multiplied by a factor.
    set_params : mapping str -> float
        :class:`TrackParams` fields set to a value.
    poisson : mapping str -> float
        Keywords of :meth:`Materials.from_params` (``nu_sleeper``, ``nu_ballast``,
        ``nu_subgrade``) set to a value.
    pad_footprint : (float, float) or None
        Railpad contact with the sleeper (length along x, width along z, m);
        ``None``: the whole rail seat (the model's default).
    """

    name: str
    description: str
    scale: Mapping[str, float] = field(default_factory=dict)
    set_params: Mapping[str, float] = field(default_factory=dict)
    poisson: Mapping[str, float] = field(default_factory=dict)
    pad_footprint: tuple[float, float] | None = None

    def params(self, base: TrackParams) -> TrackParams:
        """``base`` with :attr:`scale` and :attr:`set_params` applied."""
        kw = {k: getattr(base, k) * f for k, f in self.scale.items()}
        kw.update(self.set_params)
        return dataclasses.replace(base, **kw)

    def materials(self, params: TrackParams) -> Materials:
        """The continuum's materials: ``params`` and :attr:`poisson`."""
        return Materials.from_params(params, **{**_DEFAULT_POISSON, **self.poisson})

    def summary(self) -> dict:
        """JSON-ready definition."""
        return {
            "description": self.description,
            "scale": dict(self.scale),
            "set_params": dict(self.set_params),
            "poisson": dict(self.poisson),
            "pad_footprint_m": None if self.pad_footprint is None else list(self.pad_footprint),
        }


def _tall_sleeper_density(
    params: TrackParams = NGUYEN2014_TRACK,
    sleeper_length: float = 2.6,
    height: float = _TALL_SLEEPER_HEIGHT,
) -> float:
    """Density (kg/m^3) that makes the prismatic sleeper ``height`` tall at Table 3's mass
    ``2 m_t`` and width ``l_b`` (the mesh derives the height from mass and density)."""
    return 2.0 * params.half_sleeper_mass / (sleeper_length * params.sleeper_width * height)


BASELINE = Variant(
    "baseline",
    "Table 3; ν = 0.2 / 0.2 / 0.3 (sleeper / ballast / subgrade); "
    "pad over the whole rail seat (0.30 × 0.15 m)",
)

#: The study's variants by name, the baseline first.
VARIANTS: dict[str, Variant] = {
    v.name: v
    for v in (
        BASELINE,
        Variant(
            "pad_point",
            "pad on the seat's centre node only (one spring per node pair, "
            "a literal reading of ABAQUS spring elements)",
            pad_footprint=(0.0, 0.0),
        ),
        Variant(
            "pad_150mm",
            "pad footprint 0.15 × 0.15 m (a real pad's length along the rail) "
            "instead of the whole 0.30 m sleeper width",
            pad_footprint=(0.15, 0.15),
        ),
        Variant(
            "sleeper_E_x0.5",
            "sleeper modulus × 0.5 (cracked or softer concrete)",
            scale={"sleeper_modulus": 0.5},
        ),
        Variant(
            "sleeper_E_x2",
            "sleeper modulus × 2 (≈ the bending stiffness of a real, taller sleeper)",
            scale={"sleeper_modulus": 2.0},
        ),
        Variant(
            "sleeper_h_0.22",
            f"sleeper {_TALL_SLEEPER_HEIGHT} m tall instead of 0.171 m, same "
            "mass 320 kg (density lowered; EI × 2.1)",
            set_params={"sleeper_density": _tall_sleeper_density()},
        ),
        Variant(
            "ballast_nu_0.1", "ballast Poisson ratio 0.1 (assumed 0.2)", poisson={"nu_ballast": 0.1}
        ),
        Variant("ballast_nu_0.3", "ballast Poisson ratio 0.3", poisson={"nu_ballast": 0.3}),
        Variant(
            "ballast_nu_0.35",
            "ballast Poisson ratio 0.35 (the top of the 0.2-0.35 range)",
            poisson={"nu_ballast": 0.35},
        ),
        Variant("ballast_E_x0.7", "ballast modulus × 0.7", scale={"ballast_modulus": 0.7}),
        Variant("ballast_E_x1.3", "ballast modulus × 1.3", scale={"ballast_modulus": 1.3}),
        Variant(
            "ballast_rho_x0.7",
            "ballast density × 0.7 (less participating ballast mass)",
            scale={"ballast_density": 0.7},
        ),
        Variant("ballast_rho_x1.3", "ballast density × 1.3", scale={"ballast_density": 1.3}),
        Variant("subgrade_E_x0.7", "subgrade modulus × 0.7", scale={"subgrade_modulus": 0.7}),
        Variant("subgrade_E_x1.3", "subgrade modulus × 1.3", scale={"subgrade_modulus": 1.3}),
        Variant(
            "subgrade_nu_0.4",
            "subgrade Poisson ratio 0.4 (assumed 0.3)",
            poisson={"nu_subgrade": 0.4},
        ),
        Variant(
            "pad_k_x0.7",
            "pad stiffness × 0.7 (reference: given by Table 3)",
            scale={"pad_stiffness": 0.7},
        ),
        Variant("pad_k_x1.3", "pad stiffness × 1.3 (reference)", scale={"pad_stiffness": 1.3}),
    )
}


def build_variant_model(
    variant: Variant,
    mesh: MeshPreset | str = MeshPreset.DEFAULT,
    length: float | None = 30.0,
    config: RunConfig | None = None,
    boundaries: Sequence[Boundary] = tuple(Boundary),
) -> TrackModel:
    """The 3D track of ``config`` (default ``RunConfig()``) with ``variant`` applied, alone and
    assembled; mesh preset ``mesh``, ``length`` (m) and infinite elements on ``boundaries``
    (default all five faces, for a short track)."""
    config = RunConfig() if config is None else config
    track = config.track if length is None else dataclasses.replace(config.track, length=length)
    params = variant.params(track)
    opts = Track3DOptions(mesh=MeshPreset(mesh), infinite_boundaries=tuple(boundaries))
    dm = DofMap()
    track = build_track3d(
        dm,
        opts.build_mesh(params),
        params,
        config.rail,
        boundaries=opts.infinite_boundaries,
        materials=variant.materials(params),
        pad_footprint=variant.pad_footprint,
    )
    return assemble_track(track, dm)


def hump_range(frequencies, amplitude, peak_hz: float, level: float = 0.95) -> tuple[float, float]:
    """The contiguous frequency range around the sample nearest ``peak_hz`` where
    ``|H| >= level |H(peak)|`` (Hz): how flat the maximum is, i.e. how far a small change of
    the curve can move it (``(nan, nan)`` if ``peak_hz`` is nan)."""
    f = np.asarray(frequencies, dtype=float)
    h = np.asarray(amplitude, dtype=float)
    if not np.isfinite(peak_hz):
        return float("nan"), float("nan")
    i = int(np.abs(f - peak_hz).argmin())
    above = h >= level * h[i]
    lo = i
    while lo > 0 and above[lo - 1]:
        lo -= 1
    hi = i
    while hi < f.size - 1 and above[hi + 1]:
        hi += 1
    return float(f[lo]), float(f[hi])


def variant_receptance(
    variant: Variant,
    frequencies,
    *,
    mesh: MeshPreset | str = "default",
    length: float | None = 30.0,
    tol: float = 1e-3,
    config: RunConfig | None = None,
) -> dict:
    """Receptance of one variant and its first and second maxima.

    Returns
    -------
    dict
        ``amplitude`` (ndarray |H|, m/N), ``peaks_hz`` (``first``, ``second``: ``nan``
        where the band is not swept or has no maximum), ``peak_amplitude_m_n`` (|H| at
        the sample nearest each maximum), ``range_95_hz`` (:func:`hump_range` of each
        maximum at 95 %), ``dofs``, ``basis_size``, ``shifts``,
        ``max_midpoint_error``, ``wall_time_s``.
    """
    t0 = time.perf_counter()
    freqs = np.asarray(frequencies, dtype=float)
    model = build_variant_model(variant, mesh, length, config)
    f, _, d = axle_load(model, LoadPoint.MIDSPAN, -1.0)  # upward unit force: H = u/F
    red = reduced_model(
        model, f, fmin=float(freqs.min()), fmax=float(freqs.max()), tol=tol, output_dof=d
    )
    amp = np.abs(red.response(freqs, d))
    bands = {k: (lo, hi) for k, (lo, hi) in BANDS.items() if lo < freqs.max() and hi > freqs.min()}
    found = band_peaks(freqs, amp, bands)
    peaks = {k: found.get(k, float("nan")) for k in BANDS}
    peak_amp = {
        k: (float(amp[np.abs(freqs - p).argmin()]) if np.isfinite(p) else float("nan"))
        for k, p in peaks.items()
    }
    ranges = {k: list(hump_range(freqs, amp, p)) for k, p in peaks.items()}
    st = red.stats
    out = {
        "amplitude": amp,
        "peaks_hz": peaks,
        "peak_amplitude_m_n": peak_amp,
        "range_95_hz": ranges,
        "dofs": model.n_dofs,
        "basis_size": red.basis_size,
        "shifts": st.shifts,
        "max_midpoint_error": st.max_error,
        "wall_time_s": time.perf_counter() - t0,
    }
    log.info(
        "variant %s: second %.1f Hz, first %.1f Hz, %d DOFs, %d shifts, %.0f s",
        variant.name,
        peaks["second"],
        peaks["first"],
        model.n_dofs,
        st.shifts,
        out["wall_time_s"],
    )
    return out


def run_study(
    variants: Sequence[str] | None = None,
    *,
    mesh: MeshPreset | str = "default",
    length: float | None = 30.0,
    frequencies=None,
    tol: float = 1e-3,
    config: RunConfig | None = None,
) -> dict:
    """Receptance maxima of the baseline and of every variant, and their changes.

    Parameters
    ----------
    variants : sequence of str, optional
        Keys of :data:`VARIANTS` (default all); the baseline is added first if missing.
    mesh, length : mesh preset and track length (m)
    frequencies : array_like, optional
        Default 40-600 Hz every 0.5 Hz (the reduced model's sweep is cheap; the maxima
        are parabola-refined).
    tol : float
        Output error of each reduced model at its interval midpoints.

    Returns
    -------
    dict
        JSON-ready apart from ``frequency_hz`` and ``amplitude`` (ndarrays): ``mesh``,
        ``length_m``, ``variants`` (name -> definition, peaks, ``change`` relative to
        the baseline, run figures), ``wall_time_s``.
    """
    t0 = time.perf_counter()
    names = list(VARIANTS) if not variants else list(variants)
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        raise ValueError(f"unknown variants {unknown}; known: {list(VARIANTS)}")
    if BASELINE.name not in names:
        names.insert(0, BASELINE.name)
    names.remove(BASELINE.name)
    names.insert(0, BASELINE.name)
    freqs = (
        np.arange(40.0, 600.0 + 0.25, 0.5)
        if frequencies is None
        else np.asarray(frequencies, dtype=float)
    )
    mesh = MeshPreset(mesh).value
    runs, amps = {}, []
    for n in names:
        r = variant_receptance(VARIANTS[n], freqs, mesh=mesh, length=length, tol=tol, config=config)
        amps.append(r.pop("amplitude"))
        runs[n] = {**VARIANTS[n].summary(), **r}
    base = runs[BASELINE.name]["peaks_hz"]
    for r in runs.values():
        r["change"] = {k: (r["peaks_hz"][k] - base[k]) / base[k] for k in base}
    return {
        "mesh": mesh,
        "length_m": length,
        "tol": tol,
        "infinite_boundaries": "all five",
        "frequency_range_hz": [float(freqs[0]), float(freqs[-1])],
        "paper_hz": {"first": 74.0, "second": 273.0},
        "variants": runs,
        "wall_time_s": time.perf_counter() - t0,
        "frequency_hz": freqs,
        "amplitude": np.vstack(amps),
    }


def _fmt(v: float, spec: str) -> str:
    return "—" if v is None or not np.isfinite(v) else format(v, spec)


def markdown_table(study: dict) -> str:
    """The table of :func:`run_study`: per variant the second and first maxima (Hz), their
    change relative to the baseline, the range where |H| stays within 5 % of the second
    maximum and |H| there."""
    lines = [
        "| variant | change | 2nd (Hz) | Δ 2nd | \\|H\\| ≥ 95 % of max (Hz) "
        "| \\|H\\| at 2nd (m/N) | 1st (Hz) | Δ 1st |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, r in study["variants"].items():
        p, c = r["peaks_hz"], r["change"]
        lo, hi = r["range_95_hz"]["second"]
        lines.append(
            f"| `{name}` | {r['description']} | {_fmt(p['second'], '.1f')} | "
            f"{_fmt(c['second'], '+.1%')} | {_fmt(lo, '.0f')}–{_fmt(hi, '.0f')} | "
            f"{_fmt(r['peak_amplitude_m_n']['second'], '.3e')} | "
            f"{_fmt(p['first'], '.1f')} | {_fmt(c['first'], '+.1%')} |"
        )
    return "\n".join(lines) + "\n"


def write_study(study: dict, out: str | Path) -> list[Path]:
    """Write ``second_peak_sensitivity.{json,md,csv}`` to ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / f"second_peak_sensitivity.{e}" for e in ("json", "md", "csv")]
    write_json(
        paths[0],
        null_nan({k: v for k, v in study.items() if k not in ("frequency_hz", "amplitude")}),
    )
    paths[1].write_text(markdown_table(study))
    names = list(study["variants"])
    np.savetxt(
        paths[2],
        np.column_stack([study["frequency_hz"], study["amplitude"].T]),
        delimiter=",",
        header=",".join(["frequency_hz", *(f"{n}_m_per_n" for n in names)]),
        comments="",
        fmt="%.9g",
    )
    return paths


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m examples.second_peak_sensitivity", description=__doc__.split("\n\n")[0]
    )
    p.add_argument(
        "--mesh",
        default="default",
        choices=[m.value for m in MeshPreset],
        help="mesh preset (default: default)",
    )
    p.add_argument(
        "--length",
        type=float,
        default=30.0,
        help="track length in m, whole sleeper bays (default 30)",
    )
    p.add_argument("--out", default="out/second_peak_sensitivity", help="output directory")
    p.add_argument(
        "--variants",
        nargs="+",
        default=None,
        metavar="NAME",
        help=f"variants to run (default all): {', '.join(VARIANTS)}",
    )
    p.add_argument("--fmin", type=float, default=40.0, help="lowest frequency, Hz (default 40)")
    p.add_argument("--fmax", type=float, default=600.0, help="highest frequency, Hz (default 600)")
    p.add_argument("--df", type=float, default=0.5, help="frequency step, Hz (default 0.5)")
    p.add_argument(
        "--tol",
        type=float,
        default=1e-3,
        help="reduced-model output error at the interval midpoints (default 1e-3)",
    )
    p.add_argument(
        "--threads",
        type=int,
        default=1,
        help="BLAS threads (default 1: on a loaded machine SuperLU's threaded BLAS "
        "calls spin and one small factorisation took 0.5-70 s instead of "
        "0.06 s, measured)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> dict:
    """Run the study from command-line arguments and write its files.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``): ``--mesh``, ``--length``, ``--out``,
        ``--variants`` (names, space separated), ``--fmin``, ``--fmax``, ``--df``,
        ``--tol``, ``--threads`` (BLAS threads, default 1).

    Returns
    -------
    dict
        :func:`run_study`'s result plus ``paths`` (the files written).
    """
    from threadpoolctl import threadpool_limits

    a = _parser().parse_args(argv)
    freqs = np.arange(a.fmin, a.fmax + 0.5 * a.df, a.df)
    with threadpool_limits(limits=a.threads, user_api="blas"):
        study = run_study(a.variants, mesh=a.mesh, length=a.length, frequencies=freqs, tol=a.tol)
    study["paths"] = write_study(study, a.out)
    print(f"table: {study['paths'][1]} ({study['wall_time_s']:.0f} s)")
    return study


if __name__ == "__main__":
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    main()
