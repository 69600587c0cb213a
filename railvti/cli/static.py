"""``railvti static``: rail deflection under an 85 kN point load (Fig. 5a)."""

from __future__ import annotations

import argparse
import contextlib

from ..choices import LOAD_POINTS
from ._common import (
    add_config_options,
    add_model_option,
    add_track3d_options,
    config_from_args,
    positive,
)
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "static",
        help="static deflection under a point load",
        description="Static rail deflection under a point load at the track "
        "centre (mid-span between sleepers by default).",
    )
    add_config_options(p)
    add_model_option(p)
    add_track3d_options(p)
    p.add_argument("--load", type=positive, default=85e3, help="load in N (default 85e3)")
    p.add_argument("--point", choices=LOAD_POINTS, default="midspan")
    add_out_option(
        p, required=False, help="output directory (summary.json, static.csv, static.png)"
    )
    return p


def run(args) -> int:
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from railvti.analysis.static import LoadPoint, StaticResponse, static2d, static3d

    from ..config import ModelKind

    cfg = config_from_args(args)
    point = LoadPoint(args.point)
    paths = []
    res: StaticResponse
    with (
        output_folder(args.out, args.overwrite) if args.out else contextlib.nullcontext() as folder
    ):
        if cfg.model is ModelKind.THREE_D:
            res = static3d(cfg, load=args.load, point=point)
        else:
            res = static2d(cfg, load=args.load, point=point)
        if folder is not None:
            paths = [folder.shown(p) for p in res.to_dir(folder.path)]
    # the 3D model carries an axle: the load on each rail, as the 2D model's one rail
    per_rail = " per rail" if cfg.model is ModelKind.THREE_D else ""
    print(
        f"{res.model.value}: deflection under {args.load / 1e3:g} kN{per_rail} at "
        f"x = {res.load_x:.2f} m ({point.value}): {res.max_deflection * 1e3:.4f} mm"
    )
    for k, v in res.extra.items():
        print(f"  {k}: {v}")
    for p in paths:
        print(f"  wrote {p}")
    return 0
