"""``railvti paper``: the paper's case in 2D and 3D and their comparison (``make run``)."""

from __future__ import annotations

import argparse

from ._common import (
    add_case_options,
    add_config_options,
    add_track3d_options,
    case_overrides,
    config_from_args,
)
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "paper",
        help="the paper's case in 2D and 3D, compared",
        description="Run one case (default 300 km/h on D11) with the 2D model and the 3D "
        "model, and both vehicles on a long 2D track for the bogie's frequency; write "
        "OUT/2d, OUT/3d, OUT/frequency/ and OUT/compare.md with overlay figures.",
    )
    add_config_options(p)
    add_track3d_options(p)
    add_case_options(p, smooth=True)
    add_out_option(p)
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    return p


def run(args) -> int:
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from ..paper_case import paper_case

    with output_folder(args.out, args.overwrite) as folder:
        case = paper_case(
            folder.path, config_from_args(args, **case_overrides(args)), progress=not args.quiet
        )
    for label, r in {**case.runs, **case.frequency_runs}.items():
        s = r.summary()
        print(
            f"{label}: {s['dofs']} DOFs, {s['steps']} steps in {s['runtime_s']:.1f} s, "
            f"contact-force DAF {s['contact_force_daf_max']:.3f}"
        )
    print(f"comparison: {args.out}/compare.md ({len(case.files)} files written under {args.out})")
    return 0
