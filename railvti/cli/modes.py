"""``railvti modes``: natural frequencies of the vehicle with the wheelsets fixed."""

from __future__ import annotations

import argparse
import json

from ..choices import MODEL_KINDS
from ._common import add_config_options, config_from_args

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "modes",
        help="vehicle natural frequencies (wheelset fixed)",
        description="Natural frequencies of the vehicle model with the "
        "wheelsets fixed (the Hertz spring excluded), cf. Table 1.",
    )
    add_config_options(p)
    p.add_argument(
        "--vehicle",
        choices=MODEL_KINDS,
        default=MODEL_KINDS[0],
        help="vehicle model: 2d is the 1/8 car of Eq. 1, 3d the 27-DOF rigid "
        "vehicle (wheelsets held by the rails, compared with Table 2)",
    )
    p.add_argument("--json", action="store_true", help="JSON output")
    return p


def run(args) -> int:
    from ..config import ModelKind
    from ..vehicle_modes import vehicle_modes

    modes = vehicle_modes(config_from_args(args), vehicle=args.vehicle)
    if ModelKind(args.vehicle) is ModelKind.TWO_D:
        _print2d(modes, args.json)
    else:
        _print3d(modes, args.json)
    return 0


def _print2d(modes, as_json: bool) -> None:
    if as_json:
        print(json.dumps({m.description: m.frequency_hz for m in modes}, indent=2))
        return
    table1 = ", ".join(f"{m.paper.frequency_hz:.5f} Hz" for m in modes)
    print(f"1/8-car vehicle, wheelset fixed (Table 1: {table1})")
    for m in modes:
        print(f"  {m.frequency_hz:10.5f} Hz  {m.description}")


def _print3d(modes, as_json: bool) -> None:
    if as_json:
        print(
            json.dumps(
                [
                    {
                        "frequency_hz": m.frequency_hz,
                        "dominant": m.dominant,
                        "description": m.description,
                        "table2": None
                        if m.paper is None
                        else {
                            "mode": m.paper.number,
                            "frequency_hz": m.paper.frequency_hz,
                            "description": m.paper.description,
                        },
                    }
                    for m in modes
                ],
                indent=2,
            )
        )
        return
    print("27-DOF vehicle, wheelsets held by the rails (no Hertz spring), against Table 2")
    print(f"  {'mode':>4} {'Hz':>10}  {'dominant DOF':<18} {'description':<44} Table 2")
    for i, m in enumerate(modes):
        ref = ""
        if m.paper is not None:
            n, f, d = m.paper.number, m.paper.frequency_hz, m.paper.description
            ref = f"#{n} {f:.5f} Hz ({100 * (m.frequency_hz / f - 1):+.1f} %) {d}"
        print(f"  {i + 1:>4} {m.frequency_hz:10.5f}  {m.dominant:<18} {m.description:<44} {ref}")
