"""``railvti compare DIR``: the 2D-vs-3D report of a sweep."""

from __future__ import annotations

import argparse

from ..choices import MODEL_PAIRS

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "compare",
        help="2D-vs-3D report of a sweep (report.md, report.html)",
        description="Compare the 2D and 3D pairs of a sweep folder (railvti envelope --pairs 2d 3d "
        "--out DIR) point by point, next to the paper's findings; with all four "
        "vehicle/track pairs (--pairs all) split each difference into a vehicle and a "
        "track part. Writes DIR/report.md, DIR/report.html (figures embedded) and "
        "DIR/report_ratios.png.",
    )
    p.add_argument("folder", metavar="DIR", help="sweep folder")
    p.add_argument(
        "--base",
        default="2d",
        choices=MODEL_PAIRS,
        help="the pair in the denominator of the ratios (default 2d)",
    )
    p.add_argument(
        "--against",
        default="3d",
        choices=MODEL_PAIRS,
        help="the pair compared with it (default 3d)",
    )
    return p


def run(args) -> int:
    from ..sweep_report import compare_sweep

    for path in compare_sweep(args.folder, a=args.base, b=args.against):
        print(f"  wrote {path}")
    return 0
