"""``railvti envelope``: a sweep over models, speeds and profiles (Figs. 13, 15-18)."""

from __future__ import annotations

import argparse
import sys

from ..choices import ALL_PAIRS, MODEL_PAIRS
from ._common import (
    add_config_options,
    add_track3d_options,
    config_from_args,
    positive,
    positive_int,
)
from ._outdir import add_out_option

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "envelope",
        help="sweep vehicle/track pairs x speeds x profiles: DAF envelopes, resumable",
        description="Run every case of a sweep, each into DIR/cases/<case>/ (summary.json, "
        "history.csv, spectra.csv, case.json); write cases.csv, envelope.csv, sweep.json, "
        "envelope_models.png, rail_acceleration_models.png and, per group (the pair and any "
        "varied values), DIR/<group>/envelope.csv, envelope.json and the Fig. 13/15-18 PNGs. "
        "Cases already complete in DIR for the same configuration and code are not run "
        "again. Exit code 1 if a case failed.",
    )
    add_config_options(
        p,
        help="study file (TOML): run-configuration keys and an optional "
        "[sweep] table (pairs, speeds_kmh, profiles, batch_size, vary)",
    )
    p.add_argument(
        "--pairs",
        nargs="+",
        choices=(*MODEL_PAIRS, ALL_PAIRS),
        metavar="PAIR",
        help=f"vehicle/track pairs: {', '.join(MODEL_PAIRS)}, or {ALL_PAIRS} (the four, "
        "for the vehicle/track split of railvti compare); default: the study's, 2d",
    )
    add_track3d_options(p)
    p.add_argument(
        "--speeds",
        type=positive,
        nargs="+",
        metavar="KMH",
        help="speeds in km/h (default: the study's, 200 220 ... 360)",
    )
    p.add_argument(
        "--profiles", nargs="+", help="irregularity presets (default: the study's, D11 D12 D13)"
    )
    p.add_argument(
        "--batch",
        type=positive_int,
        default=None,
        metavar="N",
        help="largest number of cases run together on one factor (default: 27 on "
        "the 3D track, 1 on the 2D track)",
    )
    p.add_argument(
        "--scheduler",
        default="processes",
        metavar="WHERE",
        help="serial, processes (default: local processes) or a Dask scheduler "
        "address tcp://HOST:PORT",
    )
    p.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="local processes (default: the CPUs this process may use; on the 3D "
        "track no more than fit in the available memory, 10 GB each)",
    )
    p.add_argument(
        "--case-plots",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="write each case's PNGs too (default: the study's, no); cases "
        "already complete are not drawn again",
    )
    add_out_option(
        p,
        help="the sweep's folder: a sweep started there before goes on (its complete "
        "cases are kept); --overwrite empties it first",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def study_from_args(args):
    """The :class:`~railvti.sweep.Study` of ``--config`` (a run configuration with an
    optional ``[sweep]`` table, or the default preset's) with the options given."""
    from ..sweep import Study, resolve_study

    study = resolve_study(
        args.config,
        pairs=args.pairs,
        speeds_kmh=args.speeds,
        profiles=args.profiles,
        batch_size=args.batch,
        case_plots=args.case_plots,
    )
    return Study(config_from_args(args, base=study.base), study.sweep, study.vary)


def run(args) -> int:
    from ..sweep import run_sweep

    study = study_from_args(args)
    result = run_sweep(
        study,
        args.out,
        scheduler=args.scheduler,
        workers=args.workers,
        overwrite=args.overwrite,
        progress=not args.quiet,
    )
    for group, s in result.studies.items():
        for v, c, p in zip(s.speeds_kmh, s.contact_envelope, s.pad_envelope):
            print(f"{group:>10} {v:6.0f} km/h  contact DAF {c:.3f}  railpad DAF {p:.3f}")
    print(
        f"{len(result.cases)} cases: {len(result.cases) - result.skipped - len(result.failed)}"
        f" run, {result.skipped} complete before, {len(result.failed)} failed "
        f"({result.wall_s:.1f} s)"
    )
    for path in result.paths:
        print(f"  wrote {path}")
    print(
        f"  wrote {result.out / 'cases'}/<case>/ and the <group>/ folders "
        f"{', '.join(result.studies)}"
    )
    for r in result.failed:
        print(f"railvti envelope: case {r['case']} failed: {r['error']}", file=sys.stderr)
    return 1 if result.failed else 0
