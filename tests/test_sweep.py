"""Sweeps on disk (railvti.sweep): cases, study files, resume, failures, real kills."""

import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from railvti.fem.errors import ConvergenceError
from railvti.mesh.trackmesh import MeshPreset
from test_studies import short_config

from railvti.cli import main
from railvti.config import ModelKind, RunConfig, Track3DOptions
from railvti.errors import ConfigError
from railvti.sweep import (
    Study,
    SweepOptions,
    case_digest,
    load_study,
    plan_batches,
    run_sweep,
)
from railvti.track.params import TrackParams

#: columns that differ run to run: wall times, ratios of wall times, and the process
#: that ran the case
TIMINGS = {
    "task_s",
    "runtime_s",
    "factor_time_s",
    "solve_time_s",
    "one_solve_s",
    "cache_fill_s",
    "stepping_s",
    "solve_ratio",
    "worker",
}


def small_study(**sweep) -> Study:
    opts = {"pairs": ("2d",), "speeds_kmh": (250.0, 330.0), "profiles": ("D11", "D12"), **sweep}
    return Study(short_config(), SweepOptions(**opts))


def read_rows(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def without_timings(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMINGS} for r in rows]


def _number(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


def assert_same_rows(rows: list[dict], ref: list[dict]) -> None:
    """Rows of cases.csv (or SweepResult.rows) equal but for :data:`TIMINGS`. Figures of
    equal histories may differ in the last bit in another process: numpy's SIMD sums
    (a mean) depend on the array's memory alignment; 1e-13 relative is asked."""
    rows, ref = without_timings(rows), without_timings(ref)
    assert [list(r) for r in rows] == [list(r) for r in ref]
    for r, q in zip(rows, ref):
        for k in q:
            x, y = _number(r[k]), _number(q[k])
            if x is None or y is None:
                assert r[k] == q[k], (q["case"], k)
            else:
                assert x == pytest.approx(y, rel=1e-13, abs=0, nan_ok=True), (q["case"], k)


def test_cases_cover_pairs_varied_values_profiles_and_speeds():
    study = Study(
        short_config(),
        SweepOptions(pairs=("2d", "3d-on-2d"), speeds_kmh=(250.0,), profiles=("D11", "smooth")),
        vary=(("track.pad_stiffness", (100e6, 200e6)),),
    )
    cases = study.cases()
    assert len(cases) == 2 * 2 * 2 * 1
    assert len({c.name for c in cases}) == len(cases)
    kinds = {(c.pair, c.config.vehicle_kind, c.config.track_kind) for c in cases}
    assert kinds == {
        ("2d", ModelKind.TWO_D, ModelKind.TWO_D),
        ("3d-on-2d", ModelKind.THREE_D, ModelKind.TWO_D),
    }
    assert {c.config.track.pad_stiffness for c in cases} == {100e6, 200e6}
    assert {c.group for c in cases} == {
        "2d_pad_stiffness=1e+08",
        "2d_pad_stiffness=2e+08",
        "3d-on-2d_pad_stiffness=1e+08",
        "3d-on-2d_pad_stiffness=2e+08",
    }
    # the digest is the configuration's: equal configurations, equal digests
    assert case_digest(cases[0].config) == case_digest(dataclasses.replace(cases[0].config))
    assert len({c.digest for c in cases}) == len(cases)


def test_the_code_version_covers_the_numerics_not_the_presentation():
    from railvti.provenance import code_version, source_files

    names = {f.relative_to(f.parents[1]).as_posix() for f in source_files()}
    for module in (
        "fem/hht.py",
        "contact/hertz.py",
        "railvti/model.py",
        "railvti/results.py",
        "output/tables.py",
        "sweep/study.py",
        "sweep/plan.py",
        "sweep/execute.py",
        "sweep/store.py",
        "sweep/run.py",
        "railvti/atomic.py",
        "railvti/paper_case.py",
    ):
        assert module in names, module
    for module in (
        "railvti/sweep_report.py",
        "cli/envelope.py",
        "output/plots.py",
        "sweep/envelope.py",
    ):
        assert module not in names, module
    assert code_version().startswith("0.") and len(code_version().split("+")[1]) == 12


def test_batches_share_a_system_all_on_the_3d_track_one_on_the_2d_track():
    study = Study(
        RunConfig(track=TrackParams(length=36.0), track3d=Track3DOptions(mesh=MeshPreset.COARSE)),
        SweepOptions(pairs=("3d", "2d"), speeds_kmh=tuple(range(200, 361, 20))),
    )
    batches = plan_batches(study.cases())
    sizes = [(b[0].pair, len(b)) for b in batches]
    assert sizes == [("3d", 27)] + [("2d", 1)] * 27
    assert [c.name for c in batches[0]] == [c.name for c in study.cases() if c.pair == "3d"]
    # cases of one system but another dt go to batches of their own
    dt = [
        c
        if c.config.irregularity != "D12"
        else dataclasses.replace(
            c, config=c.config.replace(simulation=dataclasses.replace(c.config.simulation, dt=1e-4))
        )
        for c in study.cases()
        if c.pair == "3d"
    ]
    assert [len(b) for b in plan_batches(dt, 4)] == [3, 3, 4, 4, 4, 3, 3, 3]
    for b in plan_batches(dt, 4):
        assert len({c.config.simulation.dt for c in b}) == 1


def test_batches_are_dealt_to_the_workers_by_their_steps():
    study = Study(
        RunConfig(track=TrackParams(length=36.0), track3d=Track3DOptions(mesh=MeshPreset.COARSE)),
        SweepOptions(pairs=("3d",), speeds_kmh=tuple(range(200, 361, 20))),
    )
    cases = study.cases()
    batches = plan_batches(cases, parallel=2)
    assert sorted(len(b) for b in batches) == [13, 14]
    assert sorted(c.name for b in batches for c in b) == sorted(c.name for c in cases)
    # steps go as 1 / speed on one track: the two batches' sums within one case's
    steps = [sum(1.0 / c.config.speed_kmh for c in b) for b in batches]
    assert abs(steps[0] - steps[1]) <= 1.0 / 200
    # each batch holds the slowest speed (its length) and keeps the study's order
    order = {c.name: i for i, c in enumerate(cases)}
    for b in batches:
        assert min(c.config.speed_kmh for c in b) == 200
        assert [order[c.name] for c in b] == sorted(order[c.name] for c in b)
    # never more batches than cases, nor larger than the cap
    assert [len(b) for b in plan_batches(cases[:1], parallel=4)] == [1]
    assert [len(b) for b in plan_batches(cases, 5, parallel=2)] == [5, 5, 5, 4, 4, 4]


def test_groups_are_split_only_while_workers_would_idle():
    """Two 3D groups (another dt) fill two workers as they are; more workers split the
    group with the most cases per batch; 2D cases do not count."""
    cases = [
        c
        if c.config.irregularity != "D12"
        else dataclasses.replace(
            c, config=c.config.replace(simulation=dataclasses.replace(c.config.simulation, dt=1e-4))
        )
        for c in Study(
            RunConfig(
                track=TrackParams(length=36.0), track3d=Track3DOptions(mesh=MeshPreset.COARSE)
            ),
            SweepOptions(pairs=("3d",)),
        ).cases()
    ]
    assert [len(b) for b in plan_batches(cases, parallel=2)] == [18, 9]
    assert [len(b) for b in plan_batches(cases, parallel=3)] == [9, 9, 9]
    assert sorted(len(b) for b in plan_batches(cases, parallel=4)) == [6, 6, 6, 9]
    # the paper's sweep, 2D and 3D: 27 quick 2D cases do not keep two workers busy,
    # the 3D cases are split over both
    both = Study(
        RunConfig(track=TrackParams(length=36.0), track3d=Track3DOptions(mesh=MeshPreset.COARSE)),
        SweepOptions(pairs=("2d", "3d")),
    ).cases()
    sizes = [(b[0].pair, len(b)) for b in plan_batches(both, parallel=2)]
    assert sizes[:27] == [("2d", 1)] * 27 and sorted(sizes[27:]) == [("3d", 13), ("3d", 14)]
    with pytest.raises(ConfigError, match="batch_size: expected a positive"):
        plan_batches(cases, 0)


def test_default_local_workers_follow_the_cpus_and_the_memory(monkeypatch):
    from railvti.sweep import plan

    cases3 = Study(
        RunConfig(track=TrackParams(length=36.0), track3d=Track3DOptions(mesh=MeshPreset.COARSE)),
        SweepOptions(pairs=("3d",), profiles=("D11",)),
    ).cases()
    cases2 = Study(RunConfig(), SweepOptions(pairs=("2d",), profiles=("D11",))).cases()
    assert plan._available_memory() > 0 and plan._cpus() >= 1  # this machine's
    monkeypatch.setattr(plan, "_cpus", lambda: 8)
    monkeypatch.setattr(plan, "_available_memory", lambda: 25e9)
    assert plan.local_workers(cases2) == 8  # the 2D track: every CPU
    assert plan.local_workers(cases3) == 2  # two 10 GB batches fit in 25 GB
    monkeypatch.setattr(plan, "_available_memory", lambda: 4e9)
    assert plan.local_workers(cases3) == 1  # at least one, whatever the memory


def test_every_scheduler_is_an_executor_with_its_batches_at_once(monkeypatch):
    from concurrent.futures import Executor

    from railvti.sweep import execute

    class Cluster:  # what open_pool asks of a distributed.Client
        def nthreads(self):
            return {"tcp://a:1": 2, "tcp://b:1": 1}

        def get_executor(self):
            return execute.InProcessExecutor()

    with execute.open_pool(execute.Scheduler.SERIAL) as pool:
        assert isinstance(pool.executor, Executor) and (pool.parallel, pool.ahead) == (1, 0)
    with execute.open_pool(execute.Scheduler.PROCESSES, 3) as pool:
        assert isinstance(pool.executor, Executor) and pool.parallel == 3
    # worker processes, not threads: CHOLMOD holds the GIL
    with execute.open_pool(Cluster()) as pool:
        assert isinstance(pool.executor, Executor) and pool.parallel == 2
    # the one submit-and-collect path: every batch once, a task's failure its cases'
    calls = []

    def run_batch(configs, progress):
        calls.append(len(configs))
        if len(configs) == 2:
            raise RuntimeError("lost worker")
        return [execute.Outcome(c, None, 0.0) for c in configs]

    monkeypatch.setattr(execute, "run_batch", run_batch)
    cases = small_study().cases()
    batches = [cases[:1], cases[1:3], cases[3:]]
    with execute.open_pool(execute.Scheduler.SERIAL) as pool:
        got = dict(execute.run_batches(pool, batches))
    assert sorted(calls) == [1, 1, 2] and sorted(got) == [0, 1, 2]
    assert [o.result for o in got[0]] == [cases[0].config]
    assert [o.error for o in got[1]] == ["RuntimeError: lost worker"] * 2
    with pytest.raises(ConfigError, match="workers: a number of processes"):
        execute.resolve_scheduler("serial", 2)


def test_study_file_and_its_errors(tmp_path):
    f = tmp_path / "study.toml"
    f.write_text(
        "seed = 7\n[track]\nlength = 50.4\n"
        '[sweep]\npairs = ["2d", "3d"]\nspeeds_kmh = [200, 300]\nprofiles = ["D11"]\n'
        '[sweep.vary]\n"track.pad_stiffness" = [1e8, 2e8]\n'
    )
    study = load_study(f)
    assert study.base.track.length == 50.4 and study.base.seed == 7
    assert study.sweep.pairs == ("2d", "3d") and study.sweep.speeds_kmh == (200.0, 300.0)
    assert study.vary == (("track.pad_stiffness", (1e8, 2e8)),)
    assert len(study.cases()) == 2 * 2 * 2
    assert SweepOptions(profiles=("d11", "SMOOTH")).profiles == ("D11", "smooth")
    bad = {
        "[sweep]\nspeds_kmh = [200]\n": "speeds_kmh",  # typo: a suggestion
        '[sweep]\npairs = ["4d"]\n': "sweep.pairs",
        '[sweep]\nmodels = ["2d"]\n': "key 'sweep.models' is now 'sweep.pairs'",
        "[sweep]\nspeeds_kmh = [-5]\n": "sweep.speeds_kmh",
        "[sweep]\nspeeds_kmh = []\n": "sweep.speeds_kmh",
        '[sweep]\nprofiles = ["D99"]\n': "sweep.profiles",
        "[sweep]\nbatch_size = 0\n": "sweep.batch_size",
        '[sweep.vary]\n"track.pad_stifness" = [1e8]\n': "sweep.vary.track.pad_stifness",
        '[sweep.vary]\n"speed_kmh" = [100]\n': "sweep.vary.speed_kmh",
        '[sweep.vary]\n"track.pad_stiffness" = 1e8\n': "sweep.vary.track.pad_stiffness",
        '[sweep.vary]\n"track.pad_stiffness" = ["stiff"]\n': "track.pad_stiffness",
        "speed_kmh = 300\n": "sweep.speeds_kmh",  # swept, not a base key
        'irregularity = "D12"\n': "sweep.profiles",
        'model = "3d"\n': "sweep.pairs",
        '[sweep]\nprofiles = ["d11", "D11"]\n': "distinct",
    }
    for text, key in bad.items():
        f.write_text(text)
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            load_study(f)


def test_sweep_writes_its_files_and_local_processes_give_the_serial_figures(tmp_path):
    """The envelopes against separate runs: tests/test_studies.py."""
    study = small_study()
    res = run_sweep(study, tmp_path, scheduler="serial")
    s = res.studies["2d"]
    names = {p.name for p in res.paths}
    assert {
        "cases.csv",
        "envelope.csv",
        "sweep.json",
        "envelope_models.png",
        "rail_acceleration_models.png",
    } <= names
    for c in res.cases:
        folder = tmp_path / "cases" / c.name
        assert {"summary.json", "history.csv", "spectra.csv", "case.json"} <= {
            p.name for p in folder.iterdir()
        }
    assert (tmp_path / "2d" / "envelope.csv").exists()
    rows = read_rows(tmp_path / "cases.csv")
    assert [r["case"] for r in rows] == [c.name for c in res.cases]
    assert all(r["status"] == "ok" and r["pair"] == "2d" for r in rows)
    assert float(rows[0]["contact_force_daf_max"]) == s.contact_daf[0, 0]
    env = read_rows(tmp_path / "envelope.csv")
    assert [(r["group"], float(r["speed_kmh"])) for r in env] == [("2d", 250.0), ("2d", 330.0)]
    np.testing.assert_allclose(
        [float(r["contact_force_daf_envelope"]) for r in env], s.contact_envelope, rtol=1e-6
    )  # written with 6 decimals
    # local processes give the same figures (one BLAS thread per process)
    other = run_sweep(study, tmp_path / "p", scheduler="processes", workers=2, plots=False)
    np.testing.assert_allclose(other.studies["2d"].contact_daf, s.contact_daf, rtol=1e-12)
    assert_same_rows(other.rows, res.rows)


def test_resume_skips_complete_cases_and_reruns_changed_or_missing_ones(tmp_path):
    study = small_study(speeds_kmh=(300.0,))
    first = run_sweep(study, tmp_path, scheduler="serial", plots=False)
    assert first.skipped == 0
    again = run_sweep(study, tmp_path, scheduler="serial", plots=False)
    assert again.skipped == 2
    assert_same_rows(again.rows, first.rows)
    # nothing left to run: the tables are rewritten without reaching a scheduler
    idle = run_sweep(study, tmp_path, scheduler="tcp://127.0.0.1:1", plots=False)
    assert idle.skipped == 2
    assert_same_rows(idle.rows, first.rows)
    a, b = (tmp_path / "cases" / c.name for c in first.cases)
    meta = json.loads((a / "case.json").read_text())
    meta["digest"] = "another configuration or code"
    (a / "case.json").write_text(json.dumps(meta))
    history = (b / "history.csv").read_bytes()
    import shutil

    shutil.rmtree(b)
    (tmp_path / "cases" / ".left_by_a_kill.tmp").mkdir()
    third = run_sweep(study, tmp_path, scheduler="serial", plots=False)
    assert third.skipped == 0
    assert (b / "history.csv").read_bytes() == history
    assert json.loads((a / "case.json").read_text())["digest"] == first.cases[0].digest
    assert not list((tmp_path / "cases").glob(".*"))


def test_varied_keys_make_groups_with_their_own_envelopes(tmp_path):
    study = Study(
        short_config(),
        SweepOptions(speeds_kmh=(300.0,), profiles=("D11",)),
        vary=(("track.pad_stiffness", (100e6, 400e6)),),
    )
    res = run_sweep(study, tmp_path, scheduler="serial")
    groups = ["2d_pad_stiffness=1e+08", "2d_pad_stiffness=4e+08"]
    assert list(res.studies) == groups
    for g in groups:
        assert (tmp_path / g / "envelope.csv").exists()
    rows = read_rows(tmp_path / "cases.csv")
    assert [float(r["vary.track.pad_stiffness"]) for r in rows] == [100e6, 400e6]
    for r in rows:  # each case ran with its own pad stiffness
        config = json.loads((tmp_path / "cases" / r["case"] / "summary.json").read_text())
        assert config["config"]["track"]["pad_stiffness"] == float(r["vary.track.pad_stiffness"])
    # a stiffer pad carries more of the load dynamically: the groups differ
    soft, stiff = (res.studies[g].pad_daf[0, 0] for g in groups)
    assert soft != stiff
    env = read_rows(tmp_path / "envelope.csv")
    assert [r["group"] for r in env] == groups


def test_cleanup_after_a_kill_between_the_two_renames(tmp_path):
    """A case rewritten for a new digest goes aside as .<case>.old before the new one
    is renamed in: a kill in between leaves the old folder, which is whole and is
    put back; a kill after the second rename leaves a stale .old, which goes."""
    study = small_study(speeds_kmh=(300.0,), profiles=("D11",))
    run_sweep(study, tmp_path, scheduler="serial", plots=False)
    cases = tmp_path / "cases"
    name = study.cases()[0].name
    history = (cases / name / "history.csv").read_bytes()
    os.rename(cases / name, cases / f".{name}.old")  # killed between the renames
    again = run_sweep(study, tmp_path, scheduler="serial", plots=False)
    assert again.skipped == 1 and (cases / name / "history.csv").read_bytes() == history
    (cases / f".{name}.old").mkdir()  # killed after the second rename
    run_sweep(study, tmp_path, scheduler="serial", plots=False)
    assert not list(cases.glob(".*"))


def _failing_for(speed_kmh, monkeypatch):
    import railvti.analysis.transient as transient

    real = transient.simulate_many

    def simulate_many(models, **kw):
        if any(m.config.speed_kmh == speed_kmh for m in models):
            raise ConvergenceError("no convergence (injected)")
        return real(models, **kw)

    monkeypatch.setattr(transient, "simulate_many", simulate_many)


def test_a_failed_case_is_recorded_and_the_others_go_on(tmp_path, monkeypatch, capsys):
    _failing_for(330.0, monkeypatch)
    study = small_study(batch_size=2)  # a failing batch is rerun case by case
    res = run_sweep(study, tmp_path, scheduler="serial", plots=False)
    status = {r["case"]: r["status"] for r in res.rows}
    assert status == {
        "2d_D11_250kmh": "ok",
        "2d_D11_330kmh": "failed",
        "2d_D12_250kmh": "ok",
        "2d_D12_330kmh": "failed",
    }
    assert "ConvergenceError: no convergence (injected)" in res.failed[0]["error"]
    assert not (tmp_path / "cases" / "2d_D11_330kmh").exists()
    assert np.isnan(res.studies["2d"].contact_envelope[1])
    assert np.isfinite(res.studies["2d"].contact_envelope[0])
    sweep = json.loads((tmp_path / "sweep.json").read_text())
    assert [f["case"] for f in sweep["failed"]] == ["2d_D11_330kmh", "2d_D12_330kmh"]
    rc = main(
        [
            "envelope",
            "--speeds",
            "250",
            "330",
            "--profiles",
            "D11",
            "--scheduler",
            "serial",
            "--out",
            str(tmp_path / "cli"),
            "--quiet",
        ]
    )
    assert rc == 1
    assert "case 2d_D11_330kmh failed: ConvergenceError" in capsys.readouterr().err
    monkeypatch.undo()  # the fault is gone: the resumed sweep runs only the failed cases
    res = run_sweep(study, tmp_path, scheduler="serial", plots=False)
    assert res.skipped == 2 and not res.failed


def test_cli_sweep_and_bad_options(tmp_path, capsys):
    f = tmp_path / "study.toml"
    f.write_text(
        "[track]\nlength = 50.4\n[simulation]\nend_margin = 4.0\n"
        "[output]\nmonitor_x = 24.3\nn_pads = 1\nlead_in = 0.0\n"
        '[sweep]\nspeeds_kmh = [300]\nprofiles = ["smooth", "D11"]\n'
    )
    assert (
        main(
            [
                "envelope",
                "--config",
                str(f),
                "--pairs",
                "2d",
                "--out",
                str(tmp_path / "s"),
                "--quiet",
                "--workers",
                "2",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "2 cases: 2 run, 0 complete before, 0 failed" in out
    assert main(["envelope", "--config", str(f), "--out", str(tmp_path / "s"), "--quiet"]) == 0
    assert "0 run, 2 complete before" in capsys.readouterr().out
    for args, key in (
        (["--scheduler", "nowhere"], "scheduler"),
        (["--workers", "0"], "workers"),
        (["--workers", "2", "--scheduler", "serial"], "workers"),
        (["--batch", "0"], "argument --batch"),
        (["--speeds", "0"], "--speeds"),
    ):
        out = tmp_path / "never"
        try:
            rc = main(["envelope", "--config", str(f), "--out", str(out), *args])
        except SystemExit as exc:  # argparse refuses a bad number itself
            rc = exc.code
        assert rc == 2
        assert key in capsys.readouterr().err
        assert not out.exists()


@pytest.mark.slow
def test_a_sweep_killed_and_started_again_ends_as_an_uninterrupted_one(tmp_path):
    """A real SIGKILL of the CLI once some cases are written (at a random point of
    the next one: running, or writing its folder); the restart completes the sweep.
    Every case's history.csv is then byte for byte the uninterrupted sweep's, and
    cases.csv and envelope.csv agree apart from wall times."""
    f = tmp_path / "study.toml"
    f.write_text(
        "[track]\nlength = 50.4\n[simulation]\nend_margin = 4.0\n"
        "[output]\nmonitor_x = 24.3\nn_pads = 1\nlead_in = 0.0\n"
        '[sweep]\nspeeds_kmh = [220, 280, 340]\nprofiles = ["D11", "D13"]\n'
    )
    cmd = [
        sys.executable,
        "-c",
        "import sys; from railvti.cli import main; sys.exit(main())",
        "envelope",
        "--config",
        str(f),
        "--scheduler",
        "serial",
        "--quiet",
    ]
    ref, killed = tmp_path / "ref", tmp_path / "killed"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, capture_output=True)
    proc = subprocess.Popen(
        [*cmd, "--out", str(killed)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    seed = int(time.time())
    print(f"kill delay seed {seed}")  # shown by pytest on a failure, to reproduce it
    rng = np.random.default_rng(seed)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        done = [p for p in (killed / "cases").glob("[!.]*")] if (killed / "cases").exists() else []
        if len(done) >= 2:
            time.sleep(rng.uniform(0.0, 2.0))
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (killed / "cases.csv").exists()
    n_before = len(list((killed / "cases").glob("[!.]*")))
    assert 2 <= n_before < 6
    out = subprocess.run(
        [*cmd, "--out", str(killed)], check=True, env=env, capture_output=True, text=True
    ).stdout
    assert f"{6 - n_before} run, {n_before} complete before, 0 failed" in out
    for case in (ref / "cases").iterdir():
        assert (killed / "cases" / case.name / "history.csv").read_bytes() == (
            case / "history.csv"
        ).read_bytes(), case.name
    assert_same_rows(read_rows(killed / "cases.csv"), read_rows(ref / "cases.csv"))
    assert (killed / "envelope.csv").read_bytes() == (ref / "envelope.csv").read_bytes()
    assert not list((killed / "cases").glob(".*"))


def test_envelope_out_resumes_a_sweep_and_replaces_only_with_overwrite(
    tmp_path, capsys, monkeypatch
):
    """railvti envelope's --out: a sweep folder goes on (its cases kept) or, with
    --overwrite, starts afresh; another command's folder is replaced only with
    --overwrite; a folder of other files, a file and the current folder never."""
    from railvti.cli._outdir import MARKER

    f = tmp_path / "study.toml"
    f.write_text(
        "[track]\nlength = 50.4\n[simulation]\nend_margin = 4.0\n"
        "[output]\nmonitor_x = 24.3\nn_pads = 1\nlead_in = 0.0\n"
        '[sweep]\nspeeds_kmh = [300]\nprofiles = ["smooth"]\n'
    )

    def envelope(out, *extra):
        rc = main(
            ["envelope", "--config", str(f), "--scheduler", "serial", "--quiet", "--out", str(out)]
            + list(extra)
        )
        return rc, capsys.readouterr()

    out = tmp_path / "sweep"
    assert envelope(out)[0] == 0
    (out / "left-over.txt").write_text("from an earlier sweep")
    rc, std = envelope(out)
    assert rc == 0 and "1 cases: 0 run, 1 complete before" in std.out
    assert (out / "left-over.txt").exists()
    rc, std = envelope(out, "--overwrite")
    assert rc == 0 and "1 cases: 1 run, 0 complete before" in std.out
    assert not (out / "left-over.txt").exists() and (out / MARKER).exists()
    # another command's folder
    irr = tmp_path / "irr"
    assert main(["irregularity", "--profile", "D12", "--out", str(irr)]) == 0
    capsys.readouterr()
    rc, std = envelope(irr)
    assert rc == 2 and "another railvti command's output; give --overwrite" in std.err
    assert (irr / "irregularity.csv").exists()
    rc, std = envelope(irr, "--overwrite")
    assert rc == 0 and not (irr / "irregularity.csv").exists() and (irr / "cases.csv").exists()
    # never: other programs' files, a file, the current folder
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    for extra in ((), ("--overwrite",)):
        rc, std = envelope(foreign, *extra)
        assert rc == 2 and "holds files that no railvti command wrote" in std.err
        assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]
    rc, std = envelope(f)
    assert rc == 2 and "expected a folder for the sweep, got a file" in std.err
    monkeypatch.chdir(out)
    rc, std = envelope(out, "--overwrite")
    assert rc == 2 and "is the current folder or holds it" in std.err
    assert (out / "cases.csv").exists()


def test_the_api_envelope_resolves_the_clis_study(tmp_path, monkeypatch):
    """railvti.envelope and railvti envelope hand run_sweep the same study and
    options: with their defaults, and with a study file and options."""
    import railvti
    import railvti.sweep
    import railvti.sweep.run
    from railvti.sweep.execute import resolve_scheduler

    class Stop(Exception):
        pass

    seen = []

    def run_sweep(study, out, **options):
        seen.append((study, options))
        raise Stop

    monkeypatch.setattr(railvti.sweep.run, "run_sweep", run_sweep)
    monkeypatch.setattr(railvti.sweep, "run_sweep", run_sweep)
    f = tmp_path / "study.toml"
    f.write_text('seed = 3\n[sweep]\npairs = ["3d"]\nprofiles = ["D12"]\n')
    calls = [
        ({}, []),
        (
            {"study": f, "pairs": ["all"], "speeds_kmh": [250, 300], "batch_size": 4},
            ["--config", str(f), "--pairs", "all", "--speeds", "250", "300", "--batch", "4"],
        ),
    ]
    for api, cli in calls:
        seen.clear()
        with pytest.raises(Stop):
            railvti.envelope(out=tmp_path / "api", **api)
        with pytest.raises(Stop):
            main(["envelope", "--out", str(tmp_path / "cli"), *cli])
        (a, a_opts), (c, c_opts) = seen
        assert a == c
        assert [x.name for x in a.cases()] == [x.name for x in c.cases()]
        assert [x.digest for x in a.cases()] == [x.digest for x in c.cases()]
        for key in ("scheduler", "workers", "overwrite"):
            if key == "scheduler":
                assert resolve_scheduler(a_opts[key]) is resolve_scheduler(c_opts[key])
            else:
                assert a_opts[key] == c_opts[key], key
    assert a.sweep.pairs == ("2d", "3d", "3d-on-2d", "2d-on-3d") and a.base.seed == 3
    with pytest.raises(ConfigError, match="'all' stands for the four pairs, alone"):
        railvti.envelope(out=tmp_path / "api", pairs=["all", "2d"])
    assert a.sweep.speeds_kmh == (250.0, 300.0) and a.sweep.profiles == ("D12",)
