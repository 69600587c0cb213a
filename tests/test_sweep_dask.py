"""Sweeps through a real Dask scheduler (dask.distributed.LocalCluster, two worker
processes): the results equal the serial ones, also when a worker is killed."""

import os
import signal

import pytest
from dask.base import tokenize
from dask.utils import funcname
from distributed import Client, LocalCluster
from test_sweep import assert_same_rows, read_rows, small_study

from railvti.cli import main
from railvti.sweep import plan_batches, run_batch, run_sweep

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    study = small_study(speeds_kmh=(230.0, 290.0, 350.0))
    out = tmp_path_factory.mktemp("serial")
    return study, run_sweep(study, out, scheduler="serial", plots=False), out


@pytest.fixture
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as c:
        yield c


def _same_cases(out_a, out_b):
    for case in (out_a / "cases").iterdir():
        assert (out_b / "cases" / case.name / "history.csv").read_bytes() == (
            case / "history.csv"
        ).read_bytes(), case.name


def test_sweep_through_the_scheduler_equals_the_serial_one(serial, cluster, tmp_path, capsys):
    study, ref, ref_out = serial
    res = run_sweep(study, tmp_path, scheduler=cluster.scheduler_address, plots=False)
    assert not res.failed and res.skipped == 0
    assert_same_rows(res.rows, ref.rows)
    _same_cases(ref_out, tmp_path)
    # the CLI's --scheduler, into a fresh folder
    out = tmp_path / "cli"
    assert (
        main(
            [
                "envelope",
                "--speeds",
                "230",
                "290",
                "350",
                "--profiles",
                "D11",
                "D12",
                "--scheduler",
                cluster.scheduler_address,
                "--out",
                str(out),
                "--quiet",
                "--config",
                str(_study_file(tmp_path)),
            ]
        )
        == 0
    )
    assert "6 cases: 6 run" in capsys.readouterr().out
    assert_same_rows(read_rows(out / "cases.csv"), read_rows(ref_out / "cases.csv"))
    _same_cases(ref_out, out)


def _study_file(tmp_path):
    f = tmp_path / "study.toml"
    f.write_text(
        "[track]\nlength = 50.4\n[simulation]\nend_margin = 4.0\n"
        "[output]\nmonitor_x = 24.3\nn_pads = 1\nlead_in = 0.0\n"
    )
    return f


def _dask_key(batch) -> str:
    """The key Dask gives the task of a batch: the sweep submits ``run_batch(configs,
    False)`` to ``Client.get_executor()``, whose tasks are pure (keyed by a hash of
    the function and its arguments), so a batch is one key on any client."""
    return f"{funcname(run_batch)}-{tokenize(run_batch, {}, [c.config for c in batch], False)}"


def test_a_worker_killed_mid_sweep_costs_only_a_rerun(serial, cluster, tmp_path):
    """SIGKILL of a worker process that is running a batch, once the first case is
    in: the scheduler gives its batch to the other (or the restarted) worker, the
    client writes every case once, and the results are the serial ones."""
    study, ref, ref_out = serial
    killed = []
    with Client(cluster) as client:

        def kill_a_busy_worker(row):
            if killed:
                return
            busy = [(w, keys) for w, keys in client.processing().items() if keys]
            if not busy:
                return
            address, keys = busy[0]
            pid = client.run(os.getpid, workers=[address])[address]
            os.kill(pid, signal.SIGKILL)
            killed.append((pid, set(keys)))

        res = run_sweep(study, tmp_path, scheduler=client, plots=False, on_case=kill_a_busy_worker)
    assert killed, "no worker was busy when the first case came in"
    pid, keys = killed[0]
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)
    assert not res.failed
    # the batches the killed worker held were run again, by another process
    lost = {c.name for b in plan_batches(study.cases()) if _dask_key(b) in keys for c in b}
    assert lost
    workers = {r["case"]: r["worker"] for r in res.rows}
    assert all(not workers[n].endswith(f":{pid}") for n in lost), (pid, workers)
    assert_same_rows(res.rows, ref.rows)
    _same_cases(ref_out, tmp_path)
