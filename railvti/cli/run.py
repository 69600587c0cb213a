"""``railvti run``: one vehicle passage; writes summary, histories, spectra and figures."""

from __future__ import annotations

import argparse
import dataclasses

from ..choices import MODEL_KINDS
from ._common import (
    add_case_options,
    add_config_options,
    add_model_option,
    add_track3d_options,
    case_overrides,
    config_from_args,
    non_negative_int,
)
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "run",
        help="simulate a vehicle passage",
        description="Simulate one vehicle passage and write summary.json, history.csv, "
        "spectra.csv and PNG figures to --out.",
    )
    add_config_options(p)
    add_model_option(p)
    p.add_argument("--vehicle", choices=MODEL_KINDS,
                   help="vehicle apart from --model: 2d the 1/8 cars, 3d the 27-DOF vehicle")
    p.add_argument("--track", choices=MODEL_KINDS,
                   help="track apart from --model: 2d (one under each rail for the 3d "
                   "vehicle) or 3d")
    add_track3d_options(p)
    add_case_options(p, smooth=True)
    p.add_argument("--seed", type=non_negative_int, help="override the irregularity seed")
    add_out_option(p)
    p.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    p.add_argument("--vtk-every", type=non_negative_int, metavar="N",
                   help="write the track's displacement to track.pvd every N steps")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def run(args) -> int:
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from ..analysis.transient import run as run_simulation
    from ..config import ModelKind

    over = case_overrides(args)
    if args.vehicle:
        over["vehicle_model"] = ModelKind(args.vehicle)
    if args.track:
        over["track_model"] = ModelKind(args.track)
    if args.seed is not None:
        over["seed"] = args.seed
    cfg = config_from_args(args, **over)
    if args.vtk_every is not None:
        cfg = cfg.replace(output=dataclasses.replace(cfg.output, vtk_every=args.vtk_every))
    with output_folder(args.out, args.overwrite) as folder:
        result = run_simulation(cfg, out=folder.path, progress=not args.quiet)
        paths = [folder.shown(p) for p in result.to_dir(folder.path, plots=not args.no_plots)]
    s = result.summary()
    pad = s["pad_force_daf_max"]
    print(
        f"{cfg.vehicle_kind.value} vehicle on the {cfg.track_kind.value} track, "
        f"{cfg.speed_kmh:g} km/h, {cfg.irregularity}: "
        f"{s['dofs']} DOFs, {s['steps']} steps in {s['runtime_s']:.2f} s; "
        f"contact-force DAF {s['contact_force_daf_max']:.3f}"
        + ("" if pad is None else f", railpad DAF {pad:.3f}")
    )
    for p in paths:
        print(f"  wrote {p}")
    return 0
