"""Costs of the 3D track model per mesh preset: mesh generation, assembly,
CHOLMOD factorisation of the HHT effective matrix and its solves, peak memory.

``python -m benchmarks.bench_3d [--small] [--out DIR]``

Presets: ``coarse`` (12 m) and ``default`` (90 m) at their own lengths;
``fine`` only at :data:`FINE_LENGTH` = 12 m (about as many DOFs as the 90 m
``default``; the 90 m ``fine`` mesh, ~1.6e6 DOFs, does not fit the time budget
of a benchmark run). ``--small`` runs ``coarse`` only.

Every preset runs in its own subprocess (``--worker``), so that the peak
resident memory (``ru_maxrss``) is that preset's own: ``tracemalloc`` would
miss the C allocations of CHOLMOD. The effective matrix is the one the HHT
integrator factorises, ``A = M / (beta dt^2) + (1 + alpha) gamma / (beta dt) C
+ (1 + alpha) K`` with ``dt = 0.2 ms`` and ``alpha = -0.05``.

Times are also given as ratios to :func:`benchmarks.baseline_seconds`,
measured in the parent process.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from . import RESULTS_DIR, baseline_seconds, best_time, machine_info, write_json

__all__ = ["main", "run_preset", "markdown_table", "TARGETS", "FINE_LENGTH"]

NAME = "3d"

#: length (m) at which the ``fine`` preset is benchmarked
FINE_LENGTH = 12.0

#: HHT parameters of the effective matrix
DT = 2e-4
ALPHA = -0.05

#: targets of the issue for the ``default`` preset: key -> (limit, unit)
TARGETS = {
    "mesh_and_assembly_s": (10.0, "s"),
    "factor_s": (30.0, "s"),
    "solve_s": (0.15, "s"),
    "peak_rss_gb": (8.0, "GB"),
}


def run_preset(
    preset: str, length: float | None = None, repeat: int = 3, backend: str = "auto"
) -> dict:
    """Benchmark one mesh preset in this process with the solver ``backend``
    (:class:`railvti.fem.solvers.Backend`); returns the figures (SI units)."""
    from railvti.fem.dofs import DofMap
    from railvti.fem.hht import HHTParameters, effective_matrix
    from railvti.fem.solvers import factorize
    from railvti.mesh.trackmesh import preset_mesh

    from railvti.model import assemble_track
    from railvti.track.track3d import build_track3d

    t0 = time.perf_counter()
    mesh = preset_mesh(preset, length=length)
    t_mesh = time.perf_counter() - t0
    t0 = time.perf_counter()
    dm = DofMap()
    model = assemble_track(build_track3d(dm, mesh), dm)
    t_asm = time.perf_counter() - t0

    A = effective_matrix(model.M, model.C, model.K, DT, HHTParameters(ALPHA))
    # one factorisation is timed (the 90 m meshes take seconds each; repeats
    # would only trim the noise of a shared machine)
    t0 = time.perf_counter()
    fac = factorize(A, backend)
    t_fac = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    b1 = rng.standard_normal(A.shape[0])
    b9 = rng.standard_normal((A.shape[0], 9))
    t_solve = best_time(lambda: fac.solve(b1), repeat)
    t_solve9 = best_time(lambda: fac.solve(b9), repeat)
    x = fac.solve(b1)
    resid = float(np.linalg.norm(A @ x - b1) / np.linalg.norm(b1))
    rss_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {
        "preset": str(preset),
        "length_m": float(mesh.geometry.length),
        "nodes": int(mesh.n_nodes),
        "cells": int(mesh.n_cells),
        "dofs": int(model.n_dofs),
        "nnz_K": int(model.K.nnz),
        "nnz_A": int(A.nnz),
        "nnz_L": int(fac.nnz_factor()),
        "backend": fac.backend.value,
        "mesh_s": t_mesh,
        "assembly_s": t_asm,
        "assembly_timings": {k: float(v) for k, v in model.track.timings.items()},
        "mesh_and_assembly_s": t_mesh + t_asm,
        "factor_s": t_fac,
        "solve_s": t_solve,
        "solve9_s": t_solve9,
        "solve_residual": resid,
        "peak_rss_gb": rss_kb * 1024 / 1e9,
    }


def _run_in_subprocess(preset: str, length: float | None) -> dict:
    cmd = [sys.executable, "-m", "benchmarks.bench_3d", "--worker", preset]
    if length is not None:
        cmd += ["--length", repr(float(length))]
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"bench_3d worker {preset} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


#: (key, header, format) of the per-preset table
PRESET_COLUMNS = (
    ("length_m", "length (m)", "{:.0f}"),
    ("dofs", "DOFs", "{:d}"),
    ("nnz_K", "nnz(K)", "{:.3g}"),
    ("nnz_L", "nnz(L)", "{:.3g}"),
    ("mesh_s", "mesh (s)", "{:.2f}"),
    ("assembly_s", "assembly (s)", "{:.2f}"),
    ("factor_s", "factor (s)", "{:.2f}"),
    ("solve_s", "solve (s)", "{:.3f}"),
    ("solve9_s", "9-RHS solve (s)", "{:.3f}"),
    ("peak_rss_gb", "peak RSS (GB)", "{:.2f}"),
    ("factor_ratio", "factor / baseline", "{:.0f}"),
    ("solve_ratio", "solve / baseline", "{:.1f}"),
)


def markdown_table(result: dict) -> str:
    """Per-preset Markdown table and the target check of a :func:`main` result."""
    lines = [
        "| preset | " + " | ".join(h for _, h, _ in PRESET_COLUMNS) + " |",
        "|---" * (len(PRESET_COLUMNS) + 1) + "|",
    ]
    for name, r in result["presets"].items():
        cells = [fmt.format(r[k]) if k in r else "-" for k, _, fmt in PRESET_COLUMNS]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Targets ({result['targets_preset']} preset):",
        "",
        "| quantity | measured | target | met |",
        "|---|---|---|---|",
    ]
    for k, t in result["targets"].items():
        lines.append(
            f"| {k} | {t['measured']:.3g} {t['unit']} | < {t['limit']:g} {t['unit']} "
            f"| {'yes' if t['met'] else 'NO'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv=None, small: bool = False) -> dict:
    """Benchmark the 3D presets; returns the result mapping (also ``<out>/3d.json``
    and the table ``<out>/3d.md``)."""
    ap = argparse.ArgumentParser(prog="benchmarks.bench_3d", description=__doc__)
    ap.add_argument("--small", action="store_true", help="coarse preset only")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--length", type=float, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args([] if argv is None else argv)
    if args.worker:
        res = run_preset(args.worker, args.length)
        sys.stdout.write(json.dumps(res) + "\n")
        return res
    small = small or args.small

    base = baseline_seconds(repeat=2 if small else 5)
    cases = (
        [("coarse", None)]
        if small
        else [("coarse", None), ("default", None), ("fine", FINE_LENGTH)]
    )
    presets = {}
    for preset, length in cases:
        r = _run_in_subprocess(preset, length)
        for k in ("mesh_and_assembly_s", "factor_s", "solve_s", "solve9_s"):
            r[k[:-2] + "_ratio"] = r[k] / base
        key = preset if length is None else f"{preset}@{length:g}m"
        presets[key] = r
    tkey = "coarse" if small else "default"
    ref = presets[tkey]
    targets = {
        k: {"measured": ref[k], "limit": lim, "unit": unit, "met": bool(ref[k] < lim)}
        for k, (lim, unit) in TARGETS.items()
    }
    out = {
        "benchmark": NAME,
        "small": small,
        "dt_s": DT,
        "hht_alpha": ALPHA,
        "fine_length_m": FINE_LENGTH,
        "presets": presets,
        "targets_preset": tkey,
        "targets": targets,
        # summary-table columns (python -m benchmarks), from the targets preset
        "dofs": ref["dofs"],
        "factor_s": ref["factor_s"],
        "solve_s": ref["solve_s"],
        "baseline_s": base,
        "machine": machine_info(),
    }
    write_json(f"{args.out}/{NAME}.json", out)
    Path(args.out, f"{NAME}.md").write_text(markdown_table(out))
    return out


if __name__ == "__main__":  # pragma: no cover
    main(sys.argv[1:])
