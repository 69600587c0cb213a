"""Smoke test of the benchmark code: ``python -m benchmarks --small`` only.

The benchmarks themselves (``make bench``) are not part of the test suite: here
every benchmark runs once in its small mode (a few seconds in all), and the test
checks the files and keys it writes, not its timings. A guard refuses the 3D
presets of the full run (minutes each) should the small mode get lost.
"""

import importlib
import inspect
import json

import pytest

import benchmarks
from benchmarks import __main__ as bench_cli
from benchmarks import bench_3d, bench_core
from railvti.config import RunConfig
from railvti.model import track_length

COMMON = {"benchmark", "small", "dofs", "baseline_s", "machine"}

#: keys of each benchmark's JSON besides COMMON
KEYS = {
    "bench_core": {
        "nnz_A",
        "factor_s",
        "solve_s",
        "hht_steps",
        "hht_step_s",
        "hht_solves_per_step",
        "factor_ratio",
        "solve_ratio",
        "hht_step_ratio",
    },
    "bench_2d": {
        "steps",
        "wall_s",
        "s_per_step",
        "factor_s",
        "solve_s",
        "solve_share",
        "solves_per_step",
        "wall_ratio",
        "step_ratio",
        "case",
    },
    "bench_3d": {
        "presets",
        "targets",
        "targets_preset",
        "factor_s",
        "solve_s",
        "dt_s",
        "hht_alpha",
    },
    "bench_passage3d": {
        "steps",
        "wall_s",
        "s_per_step",
        "factor_s",
        "one_solve_s",
        "solve_ratio",
        "solves_per_step",
        "peak_rss_gb",
        "targets",
        "wall_ratio",
        "step_ratio",
        "build_s",
        "stepping_s",
        "mesh",
        "length_m",
        "contact_force_daf_max",
        "factors",
    },
    "bench_batch": {
        "cases",
        "speeds_kmh",
        "steps",
        "steps_per_case",
        "build_s",
        "batched_s",
        "one_by_one_s",
        "speedup",
        "batched_solve_ratio",
        "max_contact_force_difference_N",
        "peak_rss_gb",
        "target_speedup",
        "wall_ratio",
        "mesh",
    },
    "bench_widths": {
        "mesh",
        "widths",
        "solve_s",
        "width_solve_s",
        "width_solve_s_per_rhs",
        "solve_fit_s",
        "steps_per_case",
        "one_by_one_solve_s",
        "batched_solve_s",
        "solve_bound_speedup",
        "sweep_cases",
        "sweep_solve_bound_s",
        "factor_s",
    },
}

PRESET_KEYS = {
    "dofs",
    "nnz_K",
    "nnz_L",
    "mesh_s",
    "assembly_s",
    "factor_s",
    "solve_s",
    "solve9_s",
    "peak_rss_gb",
    "factor_ratio",
    "solve_ratio",
    "solve_residual",
}


@pytest.fixture
def small_3d_only(monkeypatch):
    """Fail at once if bench_3d starts a preset other than ``coarse``."""
    run = bench_3d._run_in_subprocess

    def guarded(preset, length):
        assert (preset, length) == ("coarse", None), f"full 3D benchmark {preset} in the tests"
        return run(preset, length)

    monkeypatch.setattr(bench_3d, "_run_in_subprocess", guarded)


def test_every_benchmark_is_a_module_with_main():
    assert set(benchmarks.BENCHMARKS) == set(KEYS)
    for name in benchmarks.BENCHMARKS:
        mod = importlib.import_module(f"benchmarks.{name}")
        assert callable(mod.main) and isinstance(mod.NAME, str)
        params = inspect.signature(mod.main).parameters
        assert list(params)[:2] == ["argv", "small"] and params["small"].default is False


def test_small_run_of_every_benchmark_writes_json_and_summary(tmp_path, small_3d_only):
    res = bench_cli.main(["--small", "--out", str(tmp_path)])
    assert list(res) == list(benchmarks.BENCHMARKS)
    for name, out in res.items():
        mod = importlib.import_module(f"benchmarks.{name}")
        data = json.loads((tmp_path / f"{mod.NAME}.json").read_text())
        assert COMMON | KEYS[name] <= set(data), name
        assert data["small"] is True and data["benchmark"] == mod.NAME
        assert set(out) == set(data)
        assert data["dofs"] > 0 and data["baseline_s"] > 0

    # the small modes are small
    assert res["bench_core"]["hht_steps"] < 100
    assert res["bench_2d"]["case"]["length_m"] < track_length(RunConfig())
    r3 = res["bench_3d"]
    assert set(r3["presets"]) == {"coarse"} and r3["targets_preset"] == "coarse"
    r = r3["presets"]["coarse"]
    assert PRESET_KEYS <= set(r)
    # the worker subprocess measured its own peak: a positive, finite size
    assert 0 < r["peak_rss_gb"] < 1e3
    # CHOLMOD solve of the HHT matrix (SPD, well conditioned at dt = 0.2 ms): round-off
    assert r["solve_residual"] < 1e-10
    assert r["nnz_L"] >= r["dofs"]  # L holds at least its diagonal
    assert set(r3["targets"]) == set(bench_3d.TARGETS)
    rp = res["bench_passage3d"]
    assert rp["mesh"] == "coarse" and rp["length_m"] < 90.0 and rp["steps"] < 500
    # the ratio's floor is 1 (a step is at least its solve) and it is finite
    assert 1.0 <= rp["solve_ratio"] < 1e3 and 0 < rp["peak_rss_gb"] < 1e3
    fac = rp["factors"]
    assert set(fac) == {"full", "halves", "ratios"}
    # the halves of the 30 m coarse track fill less than the whole (0.89 measured; 0.59
    # on the 90 m default track, whose cross-section is larger): a property of the
    # orderings, not a timing
    assert 0 < fac["ratios"]["nnz_L"] < 0.95
    rb = res["bench_batch"]
    assert rb["mesh"] == "coarse" and rb["cases"] == 2 and rb["steps"] < 500
    # batched and one by one are the same runs (round-off; tests/test_batch.py)
    assert rb["max_contact_force_difference_N"] < 1e-3
    assert rb["speedup"] > 0 and rb["target_speedup"]["limit"] == 3.0

    rw = res["bench_widths"]
    assert rw["mesh"] == "coarse" and rw["widths"] == [1, 2, 3, 4]
    assert all(t > 0 for t in rw["width_solve_s"]) and rw["sweep_cases"] == 4
    assert set(rw["sweep_solve_bound_s"]) == {"1", "2"}
    # a sane range, not a timing: a k-column solve costs at least one column (so the
    # bound is at most the cases' count; 1.5x room for a shared machine's noise)
    assert 0 < rw["solve_bound_speedup"] <= len(rw["steps_per_case"]) * 1.5

    md = (tmp_path / "summary.md").read_text()
    lines = md.splitlines()
    assert lines[0].startswith("| benchmark |")
    n = len(benchmarks.BENCHMARKS)
    assert [ln.split(" |")[0] for ln in lines[2 : 2 + n]] == [
        f"| {b}" for b in benchmarks.BENCHMARKS
    ]
    assert "## 3D track (bench_3d)" in md and "| coarse |" in md
    md3 = (tmp_path / "3d.md").read_text()
    assert md3.startswith("| preset |") and "| coarse |" in md3


def test_small_flag_of_a_module_cli(tmp_path):
    out = bench_core.main(["--small", "--out", str(tmp_path)])
    assert out["small"] is True
    assert json.loads((tmp_path / "core.json").read_text())["small"] is True
