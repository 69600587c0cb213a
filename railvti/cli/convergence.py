"""``railvti convergence``: mesh convergence of the 3D receptance resonances."""

from __future__ import annotations

import argparse

from ..choices import MESH_PRESETS
from ._common import (
    add_box_options,
    add_config_options,
    add_frequency_options,
    config_from_args,
    frequencies_from_args,
    positive,
)
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "convergence",
        help="mesh convergence of the 3D receptance peaks",
        description="3D receptance of one track on several mesh presets; the most prominent "
        "peak in each resonance band (40-150, 150-600, 800-1400 Hz) and its change to the "
        "finest mesh. Writes convergence.json, convergence.csv, convergence.md and "
        "convergence.png. The study sets the track's length (--length) and puts infinite "
        "elements on all five faces: a --config's [track] length and [track3d] "
        "infinite_boundaries are replaced, with a warning.",
    )
    add_config_options(
        p,
        help="run configuration file (TOML) of the track; its [track] length and "
        "[track3d] infinite_boundaries are replaced (with a warning) by --length and all "
        "five faces",
    )
    p.add_argument(
        "--meshes",
        nargs="+",
        choices=MESH_PRESETS,
        default=["default", "fine"],
        help="mesh presets, coarsest first (default: default fine)",
    )
    p.add_argument(
        "--length",
        type=positive,
        default=30.0,
        metavar="M",
        help="track length in m (default 30, whatever --config says; infinite elements "
        "on all faces)",
    )
    add_box_options(p)
    add_frequency_options(p, fmin=20.0, fmax=1400.0, df=0.5)
    add_out_option(p)
    return p


def run(args) -> int:
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from railvti.mesh.trackmesh import Boundary

    from ..analysis.convergence import receptance_convergence

    freqs = frequencies_from_args(args)
    with output_folder(args.out, args.overwrite) as folder:
        study = receptance_convergence(
            config_from_args(args),
            args.meshes,
            length=args.length,
            frequencies=freqs,
            boundaries=tuple(Boundary),
        )
        paths = [folder.shown(p) for p in study.to_dir(folder.path)]
    print(study.markdown_table(), end="")
    for path in paths:
        print(f"  wrote {path}")
    return 0
