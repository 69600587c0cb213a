"""``railvti envelope``: DAF envelopes over speeds and profiles (Fig. 13, 17, 18)."""

from __future__ import annotations

import argparse

from ._common import add_config_options, add_model_option, config_from_args

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "envelope", help="DAF envelopes over speeds and irregularity profiles",
        description="Run every speed x profile case; write envelope.csv, envelope.json, "
        "envelope_contact_force.png, envelope_pad_force.png, rail_acceleration.png and "
        "spectrum_map_<profile>.png.",
    )
    add_config_options(p)
    add_model_option(p)
    p.add_argument("--speeds", type=float, nargs="+", default=list(range(200, 361, 20)),
                   metavar="KMH", help="speeds in km/h (default 200 220 ... 360)")
    p.add_argument("--profiles", nargs="+", default=["D11", "D12", "D13"],
                   help="irregularity presets (default D11 D12 D13)")
    p.add_argument("--batch", type=int, default=None, metavar="N",
                   help="cases run together on one factor (default: 9 on the 3D track, "
                   "1 on the 2D track)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def run(args) -> int:
    from ..studies import daf_envelope

    study = daf_envelope(config_from_args(args), args.speeds, args.profiles,
                         progress=not args.quiet, batch_size=args.batch)
    for v, c, p in zip(study.speeds_kmh, study.contact_envelope, study.pad_envelope):
        print(f"{v:6.0f} km/h  contact DAF {c:.3f}  railpad DAF {p:.3f}")
    for path in study.to_dir(args.out):
        print(f"  wrote {path}")
    return 0
