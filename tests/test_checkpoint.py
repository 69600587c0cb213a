"""Checkpoints: a stopped run (SIGKILL at a random step, SIGINT, SIGTERM) goes on with
``railvti run --resume`` and ends with the outputs of an uninterrupted run, byte for
byte but for timings and solve counts; a corrupt checkpoint, another configuration or
another code version is refused with one line.

The kill tests draw their steps from a seeded generator (:func:`kill_rng`): the seed
is logged, attached to the test's report and named in their assertion messages;
``RAILVTI_TEST_SEED=<seed>`` repeats a failed draw."""

from __future__ import annotations

import json
import logging
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.fem.coupling import InverseColumns
from railvti.fem.solvers import factorize
from threadpoolctl import threadpool_limits

from railvti.analysis import transient
from railvti.analysis.transient import resume, run
from railvti.checkpoint import (
    CHECKPOINT_FILE,
    Checkpointing,
    checkpoint_step,
    config_differences,
    read_checkpoint,
    write_checkpoint,
)
from railvti.cli import main
from railvti.config import RunConfig
from railvti.errors import CheckpointError, ConfigError

#: the CLI in a child process, with SIGINT's default handler (a shell without job
#: control, nohup or CI may start the tests with SIGINT ignored, which a child inherits)
CMD = [
    sys.executable,
    "-c",
    "import signal, sys; signal.signal(signal.SIGINT, "
    "signal.default_int_handler); from railvti.cli import main; sys.exit(main())",
]

#: environment variable that fixes the kill tests' random seed (to repeat a failure)
SEED_ENV = "RAILVTI_TEST_SEED"

log = logging.getLogger(__name__)

#: what describes the computation rather than its answer: wall times, and the solve
#: counts (a resumed run solves the columns of A^-1 its checkpoint does not hold again)
WORK = {
    "runtime_s",
    "factor_time_s",
    "solve_time_s",
    "one_solve_s",
    "stepping_s",
    "cache_fill_s",
    "solve_ratio",
    "n_solves",
    "solves_per_step",
    "mirrored_columns",
}


def _summary(folder: Path) -> dict:
    s = json.loads((folder / "summary.json").read_text())
    return {**s, "summary": {k: v for k, v in s["summary"].items() if k not in WORK}}


def _assert_same_outputs(a: Path, b: Path) -> None:
    """history.csv and spectra.csv byte-identical, summary.json equal but for :data:`WORK`."""
    for name in ("history.csv", "spectra.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert _summary(a) == _summary(b)


# --------------------------------------------------------------------------- columns
def _laplacian_3d(m: int) -> sp.csc_matrix:
    """A 3D grid Laplacian plus a mass term: SPD, with supernodes wide enough for
    CHOLMOD's block solves."""
    one = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(m, m))
    eye = sp.identity(m)
    lap = (
        sp.kron(sp.kron(one, eye), eye)
        + sp.kron(sp.kron(eye, one), eye)
        + sp.kron(sp.kron(eye, eye), one)
    )
    return sp.csc_matrix(lap + 0.05 * sp.identity(m**3))


def test_a_column_of_the_inverse_has_the_same_bits_whatever_was_solved_before_or_with_it():
    """A resumed run starts with an empty cache and asks for other column sets than the
    uninterrupted run did; its columns must be the same numbers, not just close ones."""
    A = _laplacian_3d(18)
    fac = factorize(A)
    rng = np.random.default_rng(1)
    d = rng.choice(A.shape[0], 31, replace=False)
    with threadpool_limits(limits=1, user_api="blas"):  # as the run's steps
        ref = InverseColumns(fac, max_bytes=1e9)
        ref.prefetch(d)  # all at once (an odd number)
        for trial in range(4):
            cache = InverseColumns(fac, max_bytes=1e9)
            order = rng.permutation(d)
            cuts = np.sort(rng.choice(np.arange(1, d.size), 5 - trial % 2, replace=False))
            for part in np.split(order, cuts):  # blocks of odd and even widths
                cache.prefetch(part)
            for x in d.tolist():
                assert np.array_equal(cache._cols[(0, x)], ref._cols[(0, x)])


# --------------------------------------------------------------------------- API
def _stop_at(monkeypatch, step: int, exc: type[BaseException]):
    """Raise ``exc`` when the run reaches ``step`` (inside the step loop, as a signal
    would)."""
    guard = transient._guard

    def stop(model, i, st, u0):
        if i == step:
            raise exc("stopped by the test")
        return guard(model, i, st, u0)

    monkeypatch.setattr(transient, "_guard", stop)


def test_an_interrupted_run_resumes_to_the_uninterrupted_outputs(tmp_path, monkeypatch):
    cfg = RunConfig(speed_kmh=340.0, irregularity="D13")
    run(cfg, out=tmp_path / "ref").to_dir(tmp_path / "ref", plots=False)
    assert not (tmp_path / "ref" / CHECKPOINT_FILE).exists()  # a complete run keeps none
    _stop_at(monkeypatch, 1234, KeyboardInterrupt)
    with pytest.raises(KeyboardInterrupt):
        run(cfg, out=tmp_path / "b", checkpointing=Checkpointing(every_steps=500))
    ckpt = read_checkpoint(tmp_path / "b")
    assert ckpt.step == 1233  # the interrupt's checkpoint: the last completed step
    monkeypatch.undo()
    # the configuration it was started with is accepted, another one refused
    with pytest.raises(CheckpointError, match="keys irregularity, speed_kmh differ"):
        resume(tmp_path / "b", config=RunConfig())
    r = resume(tmp_path / "b", config=cfg)
    r.to_dir(tmp_path / "b", plots=False)
    _assert_same_outputs(tmp_path / "ref", tmp_path / "b")
    assert not (tmp_path / "b" / CHECKPOINT_FILE).exists()


def test_an_error_keeps_the_last_periodic_checkpoint(tmp_path, monkeypatch):
    """An error (here a ConvergenceError-like failure) is not an interrupt: the state
    it left is not one to go on from, the last periodic checkpoint stays."""
    _stop_at(monkeypatch, 777, RuntimeError)
    with pytest.raises(RuntimeError):
        run(RunConfig(), out=tmp_path, checkpointing=Checkpointing(every_steps=300))
    assert read_checkpoint(tmp_path).step == 600


def test_a_second_ctrl_c_waits_until_the_checkpoint_is_written(checkpointed, monkeypatch):
    """SIGINT while the checkpoint is written is held until it is complete."""
    import railvti.checkpoint as module

    ckpt = read_checkpoint(checkpointed)
    savez = np.savez

    def interrupted_savez(fh, **arrays):
        os.kill(os.getpid(), signal.SIGINT)  # the second Ctrl-C, in the middle
        savez(fh, **arrays)

    monkeypatch.setattr(module.np, "savez", interrupted_savez)
    # Python's own handler, whatever the tests were started with (SIGINT may be ignored)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    ckpt.step, ckpt.state.step = ckpt.step - 1, ckpt.step - 1
    ckpt.iterations = ckpt.iterations[:-1]
    try:
        with pytest.raises(KeyboardInterrupt):
            write_checkpoint(checkpointed, ckpt)
    finally:
        signal.signal(signal.SIGINT, previous)
    monkeypatch.undo()
    assert read_checkpoint(checkpointed).step == ckpt.step  # the new one, whole
    assert not list(checkpointed.glob(".*.tmp"))


def test_a_checkpoint_that_cannot_be_written_does_not_stop_the_run(tmp_path, monkeypatch, caplog):
    import railvti.checkpoint as module

    def full_disk(fh, **arrays):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(module.np, "savez", full_disk)
    with caplog.at_level(logging.WARNING, logger="railvti.analysis.transient"):
        r = run(RunConfig(), out=tmp_path, checkpointing=Checkpointing(every_steps=1000))
    # one attempt per 1000 steps, not one per step after the first failure
    warned = caplog.text.count("(No space left on device); the previous checkpoint stays")
    assert r.steps == 2768 and warned == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["probes.npy"]


def test_checkpointing_options_are_checked():
    assert Checkpointing(every_steps=10).due(10, 0.0) and not Checkpointing().due(10**6, 1e6)
    assert Checkpointing(every_seconds=5.0).due(1, 5.0)
    with pytest.raises(ConfigError, match="'checkpoint.every_seconds'"):
        Checkpointing(every_seconds=float("nan"))
    with pytest.raises(ConfigError, match="'checkpoint.every_steps': expected a value >= 0"):
        Checkpointing(every_steps=-1)


def test_config_differences_name_dotted_keys():
    a = RunConfig().to_mapping()
    b = RunConfig().replace(speed_kmh=200.0).to_mapping()
    b["simulation"]["dt"] = 1e-4
    assert config_differences(a, b) == ["simulation.dt", "speed_kmh"]


# --------------------------------------------------------------------------- corrupt
@pytest.fixture
def checkpointed(tmp_path, monkeypatch) -> Path:
    """A folder holding a checkpoint of a stopped 2D run."""
    _stop_at(monkeypatch, 400, KeyboardInterrupt)
    with pytest.raises(KeyboardInterrupt):
        run(RunConfig(), out=tmp_path)
    monkeypatch.undo()
    return tmp_path


@pytest.mark.parametrize("damage", ["truncate", "garbage", "empty"])
def test_a_damaged_checkpoint_is_refused_naming_the_file(checkpointed, damage):
    path = checkpointed / CHECKPOINT_FILE
    data = path.read_bytes()
    path.write_bytes(
        {"truncate": data[: len(data) // 2], "garbage": os.urandom(len(data)), "empty": b""}[damage]
    )
    with pytest.raises(CheckpointError, match=r"checkpoint\.npz: not a readable checkpoint"):
        resume(checkpointed)


def test_a_checkpoint_of_other_code_or_missing_channels_is_refused(checkpointed):
    ckpt = read_checkpoint(checkpointed)
    mine = ckpt.code_version
    ckpt.code_version = "0.0.1+000000000000"
    write_checkpoint(checkpointed, ckpt)
    with pytest.raises(CheckpointError, match="written by railvti 0.0.1"):
        resume(checkpointed)
    ckpt.code_version = mine
    write_checkpoint(checkpointed, ckpt)
    (checkpointed / "probes.npy").write_bytes(b"\x93NUMPY")  # truncated
    with pytest.raises(CheckpointError, match="probes.npy: the channels recorded"):
        resume(checkpointed)


def test_an_inconsistent_checkpoint_is_refused(checkpointed):
    ckpt = read_checkpoint(checkpointed)
    ckpt.iterations = ckpt.iterations[:-5]
    write_checkpoint(checkpointed, ckpt)
    with pytest.raises(CheckpointError, match="inconsistent checkpoint"):
        read_checkpoint(checkpointed)


# --------------------------------------------------------------------------- CLI, real signals
def _start(args: list[str]) -> subprocess.Popen:
    return subprocess.Popen(
        [*CMD, "run", "--quiet", "--no-plots", *args],
        env={**os.environ, "MPLBACKEND": "Agg"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _stopped_folder(proc: subprocess.Popen, out: Path, timeout: float = 300) -> Path:
    """The run's temporary folder once it holds a checkpoint."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        found = list(out.parent.glob(f".{out.name}.tmp-*/{CHECKPOINT_FILE}"))
        if found:
            return found[0].parent
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    raise AssertionError("no checkpoint was written")


def _checkpointed(out: Path) -> tuple[Path, int, int] | None:
    """(folder, step, steps) of the checkpoint beside ``out``, if one can be read (a
    resumed run renames the folder it took over)."""
    for f in out.parent.glob(f".{out.name}.tmp-*/{CHECKPOINT_FILE}"):
        at = checkpoint_step(f.parent)
        if at is not None:
            return f.parent, *at
    return None


class SeededRandom(random.Random):
    """A random generator that knows its seed and how to draw the same numbers again."""

    def __init__(self, seed: int):
        super().__init__(seed)
        self.seed_value = seed

    def __str__(self) -> str:
        return f"random seed {self.seed_value}; repeat with {SEED_ENV}={self.seed_value}"


@pytest.fixture
def kill_rng(request) -> SeededRandom:
    """The kill tests' generator: seeded from ``$RAILVTI_TEST_SEED`` if set, else afresh;
    the seed is logged and shown in the report of a failed test."""
    given = os.environ.get(SEED_ENV)
    rng = SeededRandom(int(given) if given else random.SystemRandom().randrange(2**63))
    log.warning("%s: %s", request.node.name, rng)
    request.node.add_report_section("setup", "random seed", str(rng))
    return rng


def _kill_at_a_random_step(proc: subprocess.Popen, out: Path, after: int, rng: SeededRandom) -> int:
    """SIGKILL the run once it has checkpointed a random step beyond ``after`` (before
    the last fifth of its steps); returns that step."""
    target = None
    while True:
        assert proc.poll() is None, f"the run ended before the kill ({rng}): {proc.communicate()}"
        found = _checkpointed(out)
        if found is not None and target is None:
            target = rng.randint(after + 1, max(after + 1, int(0.8 * found[2])))
        if found is not None and found[1] >= target:
            break
        time.sleep(0.01)  # a poll reads the checkpoint's header: keep it light
    time.sleep(rng.uniform(0.0, 0.1))  # anywhere before the next checkpoint, or in it
    proc.kill()
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL, f"the run ended before the kill ({rng})"
    assert _checkpointed(out) is not None and not out.exists(), str(rng)
    return found[1]


def _kill_and_resume(
    tmp_path: Path, args: list[str], every: int, kills: int, rng: SeededRandom
) -> Path:
    """Run ``railvti run`` with a checkpoint every ``every`` steps, SIGKILL it at a
    random step, resume it (``kills - 1`` times killing the resumed run again at a later
    random step) to its end; returns its --out."""
    out = tmp_path / "killed"
    proc = _start([*args, "--checkpoint-every", str(every), "--out", str(out)])
    step = _kill_at_a_random_step(proc, out, 0, rng)
    # a new run into the same --out is refused: the stopped one would be lost
    assert main(["run", "--out", str(out), "--quiet"]) == 2, str(rng)
    for _ in range(kills - 1):
        proc = _start(["--resume", str(out)])  # the stopped run's policy: every `every`
        step = _kill_at_a_random_step(proc, out, step, rng)
    resumed = subprocess.run(
        [*CMD, "run", "--quiet", "--no-plots", "--resume", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert resumed.returncode == 0, f"{rng}: {resumed.stderr}"
    assert not list(tmp_path.glob(".*")), str(rng)  # the temporary folder became --out
    assert not (out / CHECKPOINT_FILE).exists(), str(rng)
    return out


def _assert_same_files(ref: Path, out: Path, why: object = "") -> None:
    """Every file equal byte for byte (the VTK series, the channels, the tables), and
    summary.json but for :data:`WORK`; ``why`` ends each assertion's message."""
    names = sorted(p.name for p in ref.iterdir())
    assert sorted(p.name for p in out.iterdir()) == names, str(why)
    for name in names:
        if name != "summary.json":
            assert (ref / name).read_bytes() == (out / name).read_bytes(), f"{name} ({why})"
    assert _summary(ref) == _summary(out), str(why)


@pytest.mark.slow  # three runs as subprocesses, two killed: ~40 s
def test_a_2d_run_killed_twice_at_random_steps_resumes_to_the_same_files(tmp_path, kill_rng):
    args = ["--speed", "200", "--profile", "D12", "--vtk-every", "100"]
    ref = tmp_path / "ref"
    assert main(["run", *args, "--out", str(ref), "--quiet", "--no-plots"]) == 0
    out = _kill_and_resume(tmp_path, args, every=250, kills=2, rng=kill_rng)
    _assert_same_files(ref, out, kill_rng)
    assert len(list(out.glob("track_*.vtu"))) == 4152 // 100 + 1


@pytest.mark.slow
def test_a_3d_coarse_run_killed_at_a_random_step_resumes_to_the_same_files(tmp_path, kill_rng):
    config = tmp_path / "coarse.toml"
    config.write_text(
        'model = "3d"\nspeed_kmh = 300.0\n[track]\nlength = 36.0\n[track3d]\nmesh = "coarse"\n'
        "[simulation]\nend_margin = 4.0\n"
        "[output]\nn_pads = 0\nlead_in = 0.02\n"
    )
    args = ["--config", str(config)]
    ref = tmp_path / "ref"
    assert main(["run", *args, "--out", str(ref), "--quiet", "--no-plots"]) == 0
    out = _kill_and_resume(tmp_path, args, every=40, kills=1, rng=kill_rng)
    _assert_same_files(ref, out, kill_rng)


@pytest.mark.slow  # a run as a subprocess, interrupted, and a run to the end: 10-13 s each
@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupt_writes_a_checkpoint_and_says_how_to_resume(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = _start(["--speed", "200", "--checkpoint-every", "100", "--out", str(out)])
    tmp = _stopped_folder(proc, out)
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == code, stderr
    step, n = read_checkpoint(tmp).step, read_checkpoint(tmp).n_steps
    assert stderr.strip() == (
        f"railvti run: interrupted ({signal.Signals(sig).name}); the "
        f"run is checkpointed at step {step} of {n}: go on with "
        f"railvti run --resume {out}"
    )
    assert 100 <= step < n and not out.exists()
    # --overwrite starts afresh and discards the stopped run
    assert (
        main(["run", "--speed", "200", "--out", str(out), "--overwrite", "--quiet", "--no-plots"])
        == 0
    )
    assert not list(tmp_path.glob(".*")) and (out / "summary.json").is_file()


def test_resume_refuses_nothing_to_resume_and_another_configuration(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["run", "--resume", str(out), "--quiet"]) == 2
    assert "has no stopped run to go on from" in capsys.readouterr().err
    assert main(["run", "--quiet"]) == 2
    assert "give --out DIR for a new run, or --resume DIR" in capsys.readouterr().err
    _stop_at(monkeypatch, 300, KeyboardInterrupt)
    assert main(["run", "--out", str(out), "--quiet", "--no-plots"]) == 130
    assert "go on with railvti run --resume" in capsys.readouterr().err
    monkeypatch.undo()
    # --seed 0 is an option given (0 is not "not given"): the preset's seed is 3
    for option, key in [(["--speed", "250"], "speed_kmh"), (["--seed", "0"], "seed")]:
        assert main(["run", "--resume", str(out), *option, "--quiet"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"keys {key} differ" in err[0]
        assert "is kept: railvti run --resume" in err[0]
    # the same options as the stopped run's are accepted
    assert main(["run", "--resume", str(out), "--speed", "300", "--quiet", "--no-plots"]) == 0
    assert (out / "summary.json").is_file() and not list(tmp_path.glob(".*"))


def test_a_run_started_with_overwrite_resumes_over_the_earlier_folder(
    tmp_path, capsys, monkeypatch
):
    out = tmp_path / "run"
    assert main(["run", "--smooth", "--out", str(out), "--quiet", "--no-plots"]) == 0
    _stop_at(monkeypatch, 300, KeyboardInterrupt)
    assert main(["run", "--out", str(out), "--overwrite", "--quiet", "--no-plots"]) == 130
    monkeypatch.undo()
    assert json.loads((out / "summary.json").read_text())["config"]["irregularity"] == "smooth"
    capsys.readouterr()
    assert main(["run", "--resume", str(out), "--quiet", "--no-plots"]) == 0, (
        capsys.readouterr().err
    )
    assert json.loads((out / "summary.json").read_text())["config"]["irregularity"] == "D11"
    assert not list(tmp_path.glob(".*"))
