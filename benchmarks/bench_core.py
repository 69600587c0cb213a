"""Core solver costs of the 2D model: factorisation and solves of the HHT
effective matrix, and the cost of one HHT step with the wheel-rail coupling.

``python -m benchmarks.bench_core [--small] [--out DIR]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from railvti.fem.hht import HHT, HHTParameters, effective_matrix
from railvti.fem.solvers import factorize
from railvti.fem.static import solve_static

from railvti.config import RunConfig
from railvti.model import build_model

from . import RESULTS_DIR, baseline_seconds, best_time, machine_info, write_json

__all__ = ["main"]

NAME = "core"


def main(argv=None, small: bool = False) -> dict:
    """Time factorisation, solves and HHT steps of the paper's 2D model.

    Returns the result mapping (also written to ``<out>/core.json``).
    """
    ap = argparse.ArgumentParser(prog="benchmarks.bench_core", description=__doc__)
    ap.add_argument("--small", action="store_true", help="fast smoke run")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    args = ap.parse_args([] if argv is None else argv)
    small = small or args.small
    repeat = 2 if small else 5
    n_steps = 20 if small else 500

    config = RunConfig()
    base = baseline_seconds(repeat=2 if small else 5)
    t0 = time.perf_counter()
    m = build_model(config)
    t_build = time.perf_counter() - t0
    sim = config.simulation
    p = HHTParameters(sim.hht_alpha)
    A = effective_matrix(m.M, m.C, m.K, sim.dt, p)
    t_factor = best_time(lambda: factorize(A), repeat)
    fac = factorize(A)
    b = np.random.default_rng(0).standard_normal(A.shape[0])
    n_solve = 20 if small else 200
    t_solve = best_time(lambda: [fac.solve(b) for _ in range(n_solve)], repeat) / n_solve

    static = solve_static(m.K, m.gravity, m.coupling)
    integ = HHT(m.M, m.C, m.K, sim.dt, p, m.coupling, newton_tol=sim.newton_tol)
    s = integ.initial_state(static.u, a0=np.zeros(m.n_dofs), load=m.gravity)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        s = integ.step(s, m.gravity)
    t_steps = time.perf_counter() - t0
    step = t_steps / n_steps
    out = {
        "benchmark": NAME,
        "small": small,
        "dofs": int(m.n_dofs),
        "nnz_A": int(A.nnz),
        "nnz_factor": int(fac.nnz_factor()),
        "backend": fac.backend.value,
        "build_s": t_build,
        "factor_s": t_factor,
        "solve_s": t_solve,
        "hht_steps": n_steps,
        "hht_step_s": step,
        "hht_solves_per_step": integ.factor.n_solves / n_steps,
        "baseline_s": base,
        "factor_ratio": t_factor / base,
        "solve_ratio": t_solve / base,
        "hht_step_ratio": step / base,
        "machine": machine_info(),
    }
    write_json(f"{args.out}/{NAME}.json", out)
    return out


if __name__ == "__main__":  # pragma: no cover
    main(__import__("sys").argv[1:])
