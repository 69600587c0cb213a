"""Batched cases on one factor against the same cases one by one (issue 12).

``python -m benchmarks.bench_batch [--small] [--speeds V ...] [--out DIR]``

The paper's 3D sweep at one profile: the 27-DOF vehicle on the ``default`` 90 m
track, D11, dt = 0.2 ms, at 200, 220, ..., 360 km/h. The models are built once
(:func:`railvti.model.build_models`: one track, one assembled system), then run

* batched: :func:`railvti.analysis.transient.simulate_many`, one factorisation,
  one multi-RHS solve per step, one cache of inverse columns;
* one by one: :func:`~railvti.analysis.transient.simulate` of each model (its
  own factorisation and cache), in the same process.

Records both wall times (static starts, factorisations and steps; the build
is common and reported apart), the speed-up, the peak memory of the process and
the largest difference between the two runs' contact forces. ``--small``: the
``coarse`` mesh on a 36 m track at dt = 1 ms, two speeds (the smoke test).

Target of issue 12: batched at least 3 times faster than one by one.
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import sys
import time

import numpy as np

from . import RESULTS_DIR, baseline_seconds, machine_info, write_json

__all__ = ["main", "run_cases", "configs", "SPEEDS_KMH", "TARGET_SPEEDUP"]

NAME = "batch"

#: the paper's speeds (km/h)
SPEEDS_KMH = tuple(range(200, 361, 20))
#: issue 12: batched at least this much faster than one by one
TARGET_SPEEDUP = 3.0


def configs(small: bool, speeds=None) -> list:
    """The cases: one per speed (km/h), D11, 3D ``default`` (``coarse`` if small)."""
    from railvti.mesh.trackmesh import MeshPreset

    from railvti.config import ModelKind, RunConfig, Track3DOptions
    from railvti.track.params import TrackParams

    if small:
        base = RunConfig(
            model=ModelKind.THREE_D,
            irregularity="D11",
            track=TrackParams(length=36.0),
            track3d=Track3DOptions(mesh=MeshPreset.COARSE),
        )
        base = base.replace(
            simulation=dataclasses.replace(base.simulation, dt=1e-3, end_margin=4.0),
            output=dataclasses.replace(base.output, n_pads=0, lead_in=0.01),
        )
        speeds = speeds or (250.0, 360.0)
    else:
        base = RunConfig(model=ModelKind.THREE_D, irregularity="D11")
        speeds = speeds or SPEEDS_KMH
    return [base.replace(speed_kmh=float(v)) for v in speeds]


def run_cases(cfgs: list) -> dict:
    """Run ``cfgs`` batched and one by one in this process; returns the figures (SI)."""
    from railvti.analysis.transient import simulate, simulate_many
    from railvti.model import build_models

    t0 = time.perf_counter()
    models = build_models(cfgs)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    batched = simulate_many(models)
    t_batched = time.perf_counter() - t0
    rss_batched = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9
    alone, t_alone = [], []
    for m in models:
        t0 = time.perf_counter()
        alone.append(simulate(m))
        t_alone.append(time.perf_counter() - t0)
    diff = max(
        float(np.max(np.abs(b.contact_force - a.contact_force))) for b, a in zip(batched, alone)
    )
    steps = [m.n_steps for m in models]
    return {
        "mesh": cfgs[0].track3d.mesh.value,
        "dofs": int(models[0].n_dofs),
        "cases": len(cfgs),
        "speeds_kmh": [c.speed_kmh for c in cfgs],
        "steps": int(max(steps)),  # of the batch: its longest case
        "steps_per_case": steps,
        "build_s": t_build,
        "batched_s": t_batched,
        "one_by_one_s": float(sum(t_alone)),
        "one_by_one_case_s": t_alone,
        "speedup": float(sum(t_alone)) / t_batched,
        "batched_s_per_step": batched[0].extra["stepping_s"] / max(steps),
        "one_solve_s": batched[0].extra["one_solve_s"],
        "batched_solve_ratio": batched[0].extra["solve_ratio"],
        "one_by_one_solve_ratio": [r.extra["solve_ratio"] for r in alone],
        "max_contact_force_difference_N": diff,
        "peak_rss_batched_gb": rss_batched,
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9,
    }


def main(argv=None, small: bool = False) -> dict:
    """Benchmark batched against one-by-one cases; returns the result (also
    ``<out>/batch.json``)."""
    ap = argparse.ArgumentParser(
        prog="benchmarks.bench_batch",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--small", action="store_true", help="coarse mesh, 36 m, 2 speeds")
    ap.add_argument("--speeds", type=float, nargs="+", help="speeds (km/h)")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    args = ap.parse_args([] if argv is None else argv)
    small = small or args.small
    base = baseline_seconds(repeat=2 if small else 5)
    res = run_cases(configs(small, args.speeds))
    out = {
        "benchmark": NAME,
        "small": small,
        **res,
        "baseline_s": base,
        "wall_ratio": res["batched_s"] / base,
        "target_speedup": {
            "measured": res["speedup"],
            "limit": TARGET_SPEEDUP,
            "met": bool(res["speedup"] >= TARGET_SPEEDUP),
        },
        "machine": machine_info(),
    }
    write_json(f"{args.out}/{NAME}.json", out)
    return out


if __name__ == "__main__":  # pragma: no cover
    main(sys.argv[1:])
