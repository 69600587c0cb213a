"""``railvti receptance``: track receptance from 1 to 2000 Hz (Fig. 5b)."""

from __future__ import annotations

import argparse

from ..choices import LOAD_POINTS
from ._common import (
    add_config_options,
    add_frequency_options,
    add_model_option,
    add_track3d_options,
    config_from_args,
    frequencies_from_args,
)
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "receptance",
        help="track receptance by frequency sweep",
        description="Harmonic unit load on the rail at the track centre; "
        "writes receptance.csv, summary.json (peaks_hz) and receptance.png.",
    )
    add_config_options(p)
    add_model_option(p)
    add_track3d_options(p)
    p.add_argument("--point", choices=LOAD_POINTS, default="midspan")
    add_frequency_options(p, fmin=1.0, fmax=2000.0, df=1.0)
    add_out_option(p)
    return p


def run(args) -> int:
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from railvti.analysis.receptance import Receptance, receptance2d, receptance3d
    from railvti.analysis.static import LoadPoint

    from ..config import ModelKind

    cfg = config_from_args(args)
    freqs = frequencies_from_args(args)
    point = LoadPoint(args.point)
    res: Receptance
    with output_folder(args.out, args.overwrite) as folder:
        if cfg.model is ModelKind.THREE_D:
            res = receptance3d(cfg, point=point, frequencies=freqs)
        else:
            res = receptance2d(cfg, point=point, frequencies=freqs)
        paths = [folder.shown(p) for p in res.to_dir(folder.path)]
    peaks = ", ".join(f"{p:.0f}" for p in res.peaks_hz)
    print(
        f"{res.model.value} receptance at x = {res.load_x:.2f} m ({point.value}): peaks {peaks} Hz"
    )
    bands = ", ".join(f"{k.replace('_', '-')} {v:.1f}" for k, v in res.resonances_hz.items())
    print(f"  resonances (most prominent peak per band): {bands} Hz")
    for p in paths:
        print(f"  wrote {p}")
    return 0
