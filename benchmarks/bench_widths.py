"""The multi-RHS solve against its width, and the speed-up of batching it bounds (issue 12).

``python -m benchmarks.bench_widths [--small] [--out DIR]``

A batch of ``k`` cases takes one ``k``-column solve of the track's HHT factor per
step (:meth:`railvti.fem.hht.HHT.step_many`). This times that solve, best of five,
for every width up to the paper's 27 cases, on the factor the runs use (the 90 m
``default`` track, dt = 0.2 ms, its mirror halves) with one BLAS thread, as the steps
run it. From the widths it computes what batching can give at most, if every other
part of a step cost nothing:

* ``solve_bound_speedup``: the cases of ``bench_batch`` (the 9 speeds of one
  profile): the one-by-one runs' single solves, ``sum_c n_c t(1)``, against the
  batch's, ``sum_i t(k_i)`` with ``k_i`` the cases still running at step ``i``;
* ``sweep_solve_bound_s``: the solves alone of the paper's 3D sweep (those speeds on
  :data:`PROFILES`), in one batch (one worker) and dealt into two
  (:func:`railvti.sweep.plan_batches`; the longer batch's), as if two processes did
  not slow each other down (measured: a 9-case step 0.51 s beside another, 0.45 s
  alone).

``--small``: the ``coarse`` mesh on a 36 m track at dt = 1 ms, 2 speeds, 2 profiles,
widths up to 4.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from . import RESULTS_DIR, baseline_seconds, best_time, machine_info, write_json

__all__ = ["main", "solve_times", "batch_solve_time"]

NAME = "widths"

#: the paper's profiles (two with ``--small``)
PROFILES = ("D11", "D12", "D13")


def solve_times(factor, widths, repeat: int = 5) -> list[float]:
    """Best-of-``repeat`` wall time (s) of a solve of ``factor`` per width, one BLAS
    thread; a width of one is a vector (the single run's path)."""
    from threadpoolctl import threadpool_limits

    rng = np.random.default_rng(0)
    out = []
    with threadpool_limits(limits=1, user_api="blas"):
        for k in widths:
            B = np.asfortranarray(rng.standard_normal((factor.n, k)))
            b = B[:, 0] if k == 1 else B
            factor.solve(b)  # the first solve of a width sets up its workspace
            out.append(best_time(lambda b=b: factor.solve(b), repeat))
    return out


def batch_solve_time(steps, t) -> float:
    """Solve time (s) of a batch whose cases take ``steps`` steps: at step ``i`` the
    cases with ``steps >= i`` run, one solve of that width (``t[k - 1]``)."""
    s = np.sort(np.asarray(steps, dtype=np.int64))[::-1]
    # between the (j+1)-th and the j-th longest case's ends, j + 1 cases run
    spans = s - np.append(s[1:], 0)
    return float(sum(span * t[j] for j, span in enumerate(spans)))


def main(argv=None, small: bool = False) -> dict:
    """Time the solve per width; returns the result (also ``<out>/widths.json``)."""
    ap = argparse.ArgumentParser(
        prog="benchmarks.bench_widths",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("--small", action="store_true", help="coarse mesh, 36 m, widths to 4")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    args = ap.parse_args([] if argv is None else argv)
    small = small or args.small

    from railvti.fem.hht import HHT, HHTParameters

    from railvti.model import build_models
    from railvti.sweep import Study, SweepOptions, plan_batches

    from .bench_batch import configs

    base = baseline_seconds(repeat=2 if small else 5)
    cfgs = configs(small)  # the 9 speeds of bench_batch (2 when small)
    t0 = time.perf_counter()
    models = build_models(cfgs)
    t_build = time.perf_counter() - t0
    m, sim = models[0], cfgs[0].simulation
    t0 = time.perf_counter()
    integ = HHT(
        m.M,
        m.C,
        m.K,
        sim.dt,
        HHTParameters(sim.hht_alpha),
        rayleigh=m.system.rayleigh,
        mirror=m.mirror(),
    )
    t_factor = time.perf_counter() - t0
    steps = [mm.n_steps for mm in models]
    profiles = PROFILES[:2] if small else PROFILES
    widths = list(range(1, len(steps) * len(profiles) + 1))
    t = solve_times(integ.factor, widths)
    one_by_one = float(sum(steps)) * t[0]
    batched = batch_solve_time(steps, t)
    # the paper's sweep: every profile at these speeds (the same steps per speed)
    study = Study(
        cfgs[0],
        SweepOptions(pairs=("3d",), profiles=profiles, speeds_kmh=tuple(c.speed_kmh for c in cfgs)),
    )
    n_of = {c.speed_kmh: n for c, n in zip(cfgs, steps)}
    sweep = {}
    for workers in (1, 2):
        batches = plan_batches(study.cases(), len(study.cases()), parallel=workers)
        sweep[str(workers)] = max(
            batch_solve_time([n_of[c.config.speed_kmh] for c in b], t) for b in batches
        )
    marginal = np.polyfit(widths[len(widths) // 3 :], t[len(widths) // 3 :], 1)
    out = {
        "benchmark": NAME,
        "small": small,
        "mesh": cfgs[0].track3d.mesh.value,
        "dofs": int(m.n_dofs),
        "build_s": t_build,
        "factor_s": t_factor,
        "widths": widths,
        "solve_s": t[0],
        "width_solve_s": t,
        "width_solve_s_per_rhs": [x / k for x, k in zip(t, widths)],
        # t(k) ~ fixed + per_rhs k beyond the first widths (least squares)
        "solve_fit_s": {"fixed": float(marginal[1]), "per_rhs": float(marginal[0])},
        "speeds_kmh": [c.speed_kmh for c in cfgs],
        "steps_per_case": steps,
        "one_by_one_solve_s": one_by_one,
        "batched_solve_s": batched,
        "solve_bound_speedup": one_by_one / batched,
        "sweep_cases": len(study.cases()),
        "sweep_solve_bound_s": sweep,
        "baseline_s": base,
        "machine": machine_info(),
    }
    write_json(f"{args.out}/{NAME}.json", out)
    return out


if __name__ == "__main__":  # pragma: no cover
    main(sys.argv[1:])
