"""``railvti modes``: natural frequencies of the vehicle with the wheelsets fixed."""

from __future__ import annotations

import argparse
import json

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
        choices=["2d", "3d"],
        default="2d",
        help="vehicle model: 2d is the 1/8 car of Eq. 1, 3d the 27-DOF rigid "
        "vehicle (wheelsets held by the rails, compared with Table 2)",
    )
    p.add_argument("--json", action="store_true", help="JSON output")
    return p


def run(args) -> int:
    if args.vehicle == "3d":
        return _run3d(args)
    from railvti.vehicle.eighth_car import EighthCar

    cfg = config_from_args(args)
    f = EighthCar(cfg.vehicle).fixed_wheel_frequencies()
    names = ["vertical movement of 1/8 car body", "vertical movement of 1/4 bogie"]
    if args.json:
        print(json.dumps({n: float(v) for n, v in zip(names, f)}, indent=2))
    else:
        print("1/8-car vehicle, wheelset fixed (Table 1: 0.79107 Hz, 5.59980 Hz)")
        for n, v in zip(names, f):
            print(f"  {v:10.5f} Hz  {n}")
    return 0


def _run3d(args) -> int:
    from railvti.presets import TABLE2_MODES, table2_counterparts
    from railvti.vehicle.rigid27 import RigidVehicle

    cfg = config_from_args(args)
    modes = RigidVehicle(cfg.vehicle).modes()
    paper = {
        i: row for row, i in zip(TABLE2_MODES, table2_counterparts(modes).values(), strict=True)
    }
    if args.json:
        print(
            json.dumps(
                [
                    {
                        "frequency_hz": m.frequency_hz,
                        "dominant": m.dominant,
                        "description": m.description,
                        "table2": None
                        if i not in paper
                        else {
                            "mode": paper[i][0],
                            "frequency_hz": paper[i][1],
                            "description": paper[i][2],
                        },
                    }
                    for i, m in enumerate(modes)
                ],
                indent=2,
            )
        )
        return 0
    print("27-DOF vehicle, wheelsets held by the rails (no Hertz spring), against Table 2")
    print(f"  {'mode':>4} {'Hz':>10}  {'dominant DOF':<18} {'description':<44} Table 2")
    for i, m in enumerate(modes):
        ref = ""
        if i in paper:
            n, f, d, _ = paper[i]
            ref = f"#{n} {f:.5f} Hz ({100 * (m.frequency_hz / f - 1):+.1f} %) {d}"
        print(f"  {i + 1:>4} {m.frequency_hz:10.5f}  {m.dominant:<18} {m.description:<44} {ref}")
    return 0
