"""The paper's 2D case end to end: 90 m track, 300 km/h, dt = 0.2 ms, D11, four wheels.

``python -m benchmarks.bench_2d [--small] [--out DIR]``; ``--small`` shortens
the track to 60 m (end margins 5 m, no lead-in) for a smoke run.

Besides the run in this process, the case runs once more as the command
``railvti run --out DIR`` in a child process (imports, model, run,
``summary.json``, CSVs and the five PNGs): ``process_cpu_s`` is its user +
system CPU time and ``process_cpu_ratio`` that over the baseline workload timed
here.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from railvti.analysis.transient import run
from railvti.config import RunConfig
from railvti.model import track_length

from . import RESULTS_DIR, baseline_seconds, machine_info, write_json

__all__ = ["main"]

NAME = "2d"


def main(argv=None, small: bool = False) -> dict:
    """Time one 2D run; returns the result mapping (also written to ``<out>/2d.json``)."""
    ap = argparse.ArgumentParser(prog="benchmarks.bench_2d", description=__doc__)
    ap.add_argument("--small", action="store_true", help="fast smoke run")
    ap.add_argument("--out", default=str(RESULTS_DIR), help="output directory")
    args = ap.parse_args([] if argv is None else argv)
    small = small or args.small
    config = _config(small)
    base = baseline_seconds(repeat=2 if small else 5)
    t0 = time.perf_counter()
    r = run(config)
    wall = time.perf_counter() - t0
    cpu = _process_cpu(small)
    ex = r.extra
    out = {
        "benchmark": NAME,
        "small": small,
        "case": {
            "length_m": track_length(config),
            "speed_kmh": config.speed_kmh,
            "dt_s": config.simulation.dt,
            "irregularity": config.irregularity,
            "wheels": int(r.contact_force.shape[1]),
        },
        "dofs": int(r.dofs),
        "steps": int(r.steps),
        "wall_s": wall,
        "integration_s": r.runtime_s,
        "s_per_step": r.runtime_s / r.steps,
        "factor_s": ex["factor_time_s"],
        "solve_s": ex["solve_time_s"],
        "solve_share": (ex["factor_time_s"] + ex["solve_time_s"]) / r.runtime_s,
        "solves_per_step": ex["solves_per_step"],
        "newton_iterations_mean": ex["newton_iterations_mean"],
        "baseline_s": base,
        "wall_ratio": wall / base,
        "step_ratio": r.runtime_s / r.steps / base,
        "process_cpu_s": cpu,
        "process_cpu_ratio": cpu / base,
        "contact_force_daf_max": float(r.contact_force.max() / r.static_wheel_load),
        "machine": machine_info(),
    }
    write_json(f"{args.out}/{NAME}.json", out)
    return out


def _config(small: bool) -> RunConfig:
    config = RunConfig()
    if small:
        config = config.replace(
            track=dataclasses.replace(config.track, length=60.0),
            simulation=dataclasses.replace(config.simulation, end_margin=5.0),
            # no lead-in, so that every wheel passes the mid-track pads of this short run
            output=dataclasses.replace(config.output, lead_in=0.0),
        )
    return config


#: the small case as a ``railvti run --config`` file
_SMALL_TOML = "[track]\nlength = 60.0\n[simulation]\nend_margin = 5.0\n[output]\nlead_in = 0.0\n"


def _process_cpu(small: bool) -> float:
    """User + system CPU (s) of ``railvti run`` on the case as a child process."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [
            sys.executable,
            "-c",
            "import sys; from railvti.cli import main; sys.exit(main(sys.argv[1:]))",
            "run",
            "--model",
            "2d",
            "--speed",
            "300",
            "--profile",
            "D11",
            "--out",
            f"{tmp}/out",
            "--quiet",
        ]
        if small:
            Path(tmp, "small.toml").write_text(_SMALL_TOML)
            cmd += ["--config", f"{tmp}/small.toml"]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(
            cmd, check=True, stdout=subprocess.DEVNULL, env={**os.environ, "MPLBACKEND": "Agg"}
        )
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


if __name__ == "__main__":  # pragma: no cover
    main(__import__("sys").argv[1:])
