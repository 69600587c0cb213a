"""``railvti irregularity``: generate a track irregularity profile and its report."""

from __future__ import annotations

import argparse

from ..choices import IRREGULARITY_PRESETS
from ._common import non_negative_int, positive
from ._outdir import add_out_option, check_out, output_folder

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``irregularity`` subcommand to ``subparsers`` and return its parser."""
    names = (*IRREGULARITY_PRESETS, "smooth")
    p = subparsers.add_parser(
        "irregularity",
        help="generate a track irregularity profile (CSV + PSD plot)",
        description=(
            "Generate the vertical profile and cross-level of a track from a PSD preset "
            "(spectral representation, 3-25 m, N = 901) and write irregularity.csv and "
            "irregularity.png to --out."
        ),
    )
    p.add_argument(
        "--profile", default="D11", metavar="NAME", help=f"preset: {', '.join(names)} (default D11)"
    )
    add_out_option(p)
    p.add_argument(
        "--length",
        type=positive,
        default=120.0,
        metavar="M",
        help="track length covered, m (default 120)",
    )
    p.add_argument(
        "--seed",
        type=non_negative_int,
        default=None,
        help="override the preset's fixed random seed",
    )
    return p


def run(args: argparse.Namespace) -> int:
    """Generate the profile and write the report; prints the files written."""
    check_out(args.out, args.overwrite)  # before the imports: a bad --out fails at once
    from ..irregularity_report import generate_irregularity

    with output_folder(args.out, args.overwrite) as folder:
        written = generate_irregularity(
            folder.path, args.profile, length=args.length, seed=args.seed
        )
        paths = [folder.shown(p) for p in written]
    for path in paths:
        print(path)
    return 0
