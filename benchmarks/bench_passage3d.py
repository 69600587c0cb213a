"""The paper's 3D passage: the 27-DOF vehicle on the 3D track, ``default`` mesh, 90 m,
300 km/h, dt = 0.2 ms, profile D11 (``railvti run --model 3d``).

``python -m benchmarks.bench_passage3d [--small] [--out DIR]``

Records the wall time (model build, static start, factorisation, stepping), the
steps, seconds per step, the peak resident memory and the **solve ratio**: the
mean wall time of a whole step (solve, products, contact Newton, new cached
columns, outputs) over the time of one triangular solve of the same factor,
measured in the same process (``summary.json``'s ``solve_ratio``). The steps'
mean leaves out the set-up before them, as the factorisation, so the cache's
warm-up (the columns of the rail under the train at the start) is recorded apart
as ``cache_fill_s``; the wall time includes both. The run
goes in a subprocess (``--worker``) so that its peak memory (``ru_maxrss``,
CHOLMOD's allocations included) is its own. A second subprocess factorises the
case's HHT matrix whole and as its two mirror halves (``factors``: nonzeros, times
and their ratios, :func:`compare_factors`), since the run uses the halves.
``--small``: the ``coarse`` mesh on a 30 m track (2 m of travel), for the smoke test.

The solve ratio divides by one solve of the factor the run uses. Since the run
factorises A as its mirror halves (session 14), that yardstick is about 30 % cheaper
than the full factor's, so ratios from before and after are not comparable; the
``step_ratio`` (a step against the in-process numpy baseline) is.

Targets of issue 11 on 2 cores: solve ratio <= 1.5, wall < 10 min, peak memory
< 12 GB (aims: ratio <= 1.1, wall < 4 min).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

from . import RESULTS_DIR, baseline_seconds, machine_info, write_json

__all__ = ["main", "run_case", "compare_factors", "TARGETS"]

NAME = "passage3d"

#: key -> (limit, unit) for the full case
TARGETS = {"solve_ratio": (1.5, ""), "wall_s": (600.0, "s"), "peak_rss_gb": (12.0, "GB")}


def run_case(small: bool) -> dict:
    """Run the passage in this process; returns its figures (SI units)."""
    from railvti.analysis.transient import simulate
    from railvti.model import build_model, track_length

    cfg = _config(small)
    t3 = cfg.track3d
    t0 = time.perf_counter()
    model = build_model(cfg)
    t_build = time.perf_counter() - t0
    result = simulate(model)
    wall = time.perf_counter() - t0
    s = result.summary()
    rss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {
        "mesh": t3.mesh.value,
        "length_m": track_length(cfg),
        "dofs": int(model.n_dofs),
        "steps": int(model.n_steps),
        "build_s": t_build,
        "wall_s": wall,
        "stepping_s": float(s["runtime_s"]),
        "s_per_step": float(s["runtime_s"]) / max(model.n_steps, 1),
        "factor_s": float(s["factor_time_s"]),
        # the columns of the rail under the train at the start, before the first step
        "cache_fill_s": float(s["cache_fill_s"]),
        "one_solve_s": float(s["one_solve_s"]),
        "solve_ratio": float(s["solve_ratio"]),
        "solves_per_step": float(s["solves_per_step"]),
        "contact_force_daf_max": s["contact_force_daf_max"],
        "peak_rss_gb": rss_kb * 1024 / 1e9,
    }


def compare_factors(small: bool) -> dict:
    """The HHT matrix of the case factorised whole and as its two mirror halves, in this
    process: nonzeros of L, factorisation time, the best of five one-column solves and
    a block of 64 unit columns (:mod:`railvti.fem.mirror`), with one BLAS thread as the
    steps run. Solve times are ratios within one process, so a shared machine's noise
    cancels."""
    from functools import partial

    import numpy as np
    from railvti.fem.hht import HHTParameters, effective_matrix
    from railvti.fem.mirror import factorize_mirrored
    from railvti.fem.solvers import factorize
    from threadpoolctl import threadpool_limits

    from railvti.model import build_model

    from . import best_time

    cfg = _config(small)
    model = build_model(cfg)
    A = effective_matrix(
        model.M, model.C, model.K, cfg.simulation.dt, HHTParameters(cfg.simulation.hht_alpha)
    )
    mirror = model.mirror()
    b = np.random.default_rng(0).standard_normal(A.shape[0])
    # 32 rail nodes' vertical displacements and rotations (the DOF after a vertical
    # one): the columns a batch of the look-ahead solves
    v = model.track.rails[0].v_dofs[:32]
    unit = np.r_[v, model.track.rails[0].r_dofs[:32]]
    out = {}
    for name, make in (
        ("full", lambda: factorize(A)),
        ("halves", lambda: factorize_mirrored(A, mirror)),
    ):
        fac = make()
        with threadpool_limits(limits=1, user_api="blas"):
            out[name] = {
                "nnz_L": fac.nnz_factor(),
                "factor_s": fac.factor_time,
                "one_solve_s": best_time(partial(fac.solve, b), 5),
                "unit64_s": best_time(partial(fac.unit_columns, unit), 2),
            }
        fac = None  # the next factor is made without this one in memory
    out["ratios"] = {k: out["halves"][k] / out["full"][k] for k in out["full"]}
    return out


def _config(small: bool):
    from railvti.mesh.trackmesh import MeshPreset

    from railvti.config import ModelKind, RunConfig, Track3DOptions
    from railvti.track.params import TrackParams

    cfg = RunConfig(model=ModelKind.THREE_D, speed_kmh=300.0, irregularity="D11")
    if small:
        cfg = cfg.replace(
            track=TrackParams(length=30.0),
            track3d=Track3DOptions(mesh=MeshPreset.COARSE),
            simulation=dataclasses.replace(cfg.simulation, end_margin=4.0),
            output=dataclasses.replace(cfg.output, n_pads=0, lead_in=0.01),
        )
    return cfg


def main(argv=None, small: bool = False) -> dict:
    """Benchmark the 3D passage; returns the result mapping (also ``<out>/passage3d.json``)."""
    ap = argparse.ArgumentParser(prog="benchmarks.bench_passage3d", description=__doc__)
    ap.add_argument("--small", action="store_true", help="coarse mesh, 30 m")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    ap.add_argument("--worker", choices=("run", "factors"), help=argparse.SUPPRESS)
    args = ap.parse_args([] if argv is None else argv)
    small = small or args.small
    if args.worker:
        res = run_case(small) if args.worker == "run" else compare_factors(small)
        sys.stdout.write(json.dumps(res) + "\n")
        return res
    base = baseline_seconds(repeat=2 if small else 5)
    root = Path(__file__).resolve().parent.parent

    def worker(kind: str) -> dict:
        cmd = [sys.executable, "-m", "benchmarks.bench_passage3d", "--worker", kind]
        cmd += ["--small"] if small else []
        proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise RuntimeError(f"bench_passage3d {kind} worker failed:\n{proc.stderr[-2000:]}")
        return json.loads(proc.stdout.strip().splitlines()[-1])

    res = worker("run")
    out = {
        "benchmark": NAME,
        "small": small,
        **res,
        # the run's own peak memory is measured without the full factor of the comparison
        "factors": worker("factors"),
        "baseline_s": base,
        "wall_ratio": res["wall_s"] / base,
        "step_ratio": res["s_per_step"] / base,
        "targets": {
            k: {"measured": res[k], "limit": lim, "unit": unit, "met": bool(res[k] <= lim)}
            for k, (lim, unit) in TARGETS.items()
        },
        "machine": machine_info(),
    }
    write_json(f"{args.out}/{NAME}.json", out)
    return out


if __name__ == "__main__":  # pragma: no cover
    main(sys.argv[1:])
