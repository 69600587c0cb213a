"""``railvti modes``: natural frequencies of the vehicle with the wheelsets fixed."""

from __future__ import annotations

import argparse
import json

from ._common import add_config_options, config_from_args

__all__ = ["register", "run"]


def register(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("modes", help="vehicle natural frequencies (wheelset fixed)",
                       description="Natural frequencies of the vehicle model with the "
                       "wheelsets fixed (the Hertz spring excluded), cf. Table 1.")
    add_config_options(p)
    p.add_argument("--vehicle", choices=["2d"], default="2d",
                   help="vehicle model: 2d is the 1/8 car of Eq. 1")
    p.add_argument("--json", action="store_true", help="JSON output")
    return p


def run(args) -> int:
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
