"""``--out``: checked before any work, written whole or not at all, replaced only with
``--overwrite``; Ctrl-C and SIGTERM end a run with one line; a killed run leaves nothing."""

import os
import signal
import subprocess
import sys
import time

import pytest

from railvti.cli import main
from railvti.cli._outdir import MARKER

#: the CLI in a child process, with SIGINT's default handler (a shell without job
#: control, nohup or CI may start the tests with SIGINT ignored, which a child inherits)
CMD = [
    sys.executable,
    "-c",
    "import signal, sys; signal.signal(signal.SIGINT, "
    "signal.default_int_handler); from railvti.cli import main; sys.exit(main())",
]


def test_bad_out_fails_at_once(tmp_path, capsys, monkeypatch):
    """Each fails before any model is built: building one fails the test (a timing
    would measure the machine's load as well)."""
    import railvti.analysis.transient as transient
    import railvti.model

    def no_model(*args, **kwargs):
        raise AssertionError("a model was built before --out was checked")

    monkeypatch.setattr(railvti.model, "build_model", no_model)
    monkeypatch.setattr(transient, "build_model", no_model)
    (tmp_path / "file").write_text("x")
    (tmp_path / "earlier").mkdir()
    (tmp_path / "earlier" / "summary.json").write_text("{}")
    ro = tmp_path / "read-only"
    ro.mkdir()
    ro.chmod(0o500)
    cases = {
        str(tmp_path / "file"): "expected a folder",
        str(tmp_path / "earlier"): "is not empty; give --overwrite",
        "/proc/no/such/place": "cannot create a folder",
    }
    if os.geteuid() != 0:  # root writes into read-only folders
        cases[str(ro / "out")] = "cannot create a folder"
    for out, message in cases.items():
        assert main(["run", "--out", out, "--quiet"]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err
    assert (tmp_path / "earlier" / "summary.json").read_text() == "{}"


def test_overwrite_replaces_the_folder_as_a_whole(tmp_path, capsys):
    out = tmp_path / "irr"
    assert main(["irregularity", "--profile", "D12", "--out", str(out)]) == 0
    (out / "left-over.png").write_text("from an earlier run")
    assert main(["irregularity", "--profile", "D12", "--out", str(out)]) == 2
    assert main(["irregularity", "--profile", "D12", "--out", str(out), "--overwrite"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "irregularity.csv", "irregularity.png"]
    assert str(out / "irregularity.csv") in capsys.readouterr().out  # the final path
    assert not list(tmp_path.glob(".*"))


def test_overwrite_replaces_only_what_railvti_wrote(tmp_path, capsys, monkeypatch):
    """Not a folder of other files, not the current folder or one above it; a
    symlinked --out is replaced where it points, the link kept."""
    mine = tmp_path / "thesis"
    mine.mkdir()
    (mine / "thesis.tex").write_text("years of work")
    assert main(["irregularity", "--out", str(mine), "--overwrite"]) == 2
    assert "holds files that no railvti run wrote" in capsys.readouterr().err
    monkeypatch.chdir(mine)
    (mine / MARKER).write_text("")
    for out in (".", str(tmp_path)):
        assert main(["irregularity", "--out", out, "--overwrite"]) == 2
        assert "is the current folder or holds it" in capsys.readouterr().err
    assert (mine / "thesis.tex").read_text() == "years of work"
    target = tmp_path / "scratch" / "run"
    assert main(["irregularity", "--out", str(target)]) == 0
    link = tmp_path / "link"
    link.symlink_to(target)
    assert main(["irregularity", "--profile", "D13", "--out", str(link), "--overwrite"]) == 0
    assert link.is_symlink() and (link / "irregularity.csv").exists()
    assert not list((tmp_path / "scratch").glob(".*")) and not list(tmp_path.glob(".*"))


def test_main_runs_in_a_thread_and_restores_the_sigterm_handler(capsys):
    import threading

    before = signal.getsignal(signal.SIGTERM)
    rc = []
    t = threading.Thread(target=lambda: rc.append(main(["params", "--json"])))
    t.start()
    t.join()
    assert rc == [0]
    assert main(["params", "--json"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


def _start(out):
    # without checkpoints (tests/test_checkpoint.py: what an interrupt keeps with them)
    proc = subprocess.Popen(
        [*CMD, "run", "--speed", "200", "--out", str(out), "--quiet", "--no-checkpoint"],
        env={**os.environ, "MPLBACKEND": "Agg"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not list(out.parent.glob(f".{out.name}.tmp-*")) and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    time.sleep(0.3)  # building or stepping: the files are not written yet
    assert proc.poll() is None, "the run ended before it could be interrupted"
    return proc


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_run_ends_with_one_line_and_leaves_nothing(tmp_path, sig, code):
    out = tmp_path / "run"
    proc = _start(out)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == code, stderr
    assert stderr.strip() == (
        f"railvti run: interrupted ({signal.Signals(sig).name}); nothing was written to --out"
    )
    assert not out.exists() and not list(tmp_path.glob(".*"))


def test_a_killed_run_leaves_nothing_at_out_and_the_next_run_cleans_up(tmp_path):
    out = tmp_path / "run"
    proc = _start(out)
    proc.kill()
    proc.communicate()
    assert not out.exists()
    assert len(list(tmp_path.glob(".run.tmp-*"))) == 1  # the dead run's folder
    assert main(["irregularity", "--out", str(out)]) == 0
    assert not list(tmp_path.glob(".*"))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["static", "--load", "nan"], "argument --load: expected a positive finite number"),
        (["static", "--load=-85e3"], "argument --load: expected a positive finite number"),
        (["run", "--speed", "inf", "--out", "x"], "argument --speed: expected a positive finite"),
        (["run", "--seed", "-1", "--out", "x"], "argument --seed: expected an integer >= 0"),
        (["run", "--vtk-every", "1.5", "--out", "x"], "argument --vtk-every: expected an integer"),
        (["receptance", "--length", "0", "--out", "x"], "argument --length: expected a positive"),
        (["receptance", "--fmin", "100", "--fmax", "50", "--out", "x"], "expected fmin < fmax"),
        (["receptance", "--df", "5000", "--out", "x"], "--df: expected a step within"),
        (["irregularity", "--length", "-3", "--out", "x"], "argument --length: expected a"),
        (["envelope", "--speeds", "300", "nan", "--out", "x"], "argument --speeds: expected a"),
    ],
)
def test_bad_numbers_on_the_command_line_exit_2_naming_the_option(
    argv, message, tmp_path, capsys, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own exit
        rc = exc.code
    assert rc == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
