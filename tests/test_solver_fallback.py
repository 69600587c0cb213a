"""SuperLU standing in for CHOLMOD: a warning with the cost and the cure, and the solver
a run used in its summary.

scikit-sparse is taken away twice over: in-process by setting
``railvti.fem.solvers._cholmod`` to None (what a failed import leaves), and in a
subprocess by ``sys.modules["sksparse"] = None`` before railvti is imported, so that
the import itself fails as it does where scikit-sparse is not installed.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.fem import solvers
from railvti.fem.errors import SolverError
from railvti.fem.solvers import Backend, factorize

import railvti
from railvti.config import RunConfig

#: the command line with the scikit-sparse import made to fail
NO_CHOLMOD = [
    sys.executable,
    "-c",
    "import sys; sys.modules['sksparse'] = None; from railvti.cli import main; sys.exit(main())",
]


@pytest.fixture()
def no_cholmod(monkeypatch):
    """scikit-sparse missing, and the once-per-process warning not yet given."""
    monkeypatch.setattr(solvers, "_cholmod", None)
    solvers._log_fallback.cache_clear()
    yield
    solvers._log_fallback.cache_clear()


def _spd(n: int = 30) -> sp.csc_matrix:
    return sp.diags([-np.ones(n - 1), 4 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")


def test_fallback_is_superlu_and_warns_once_with_cost_and_cure(no_cholmod, caplog):
    caplog.set_level(logging.WARNING, logger=solvers.__name__)
    A = _spd()
    factors = [factorize(A), factorize(A)]
    assert [f.backend for f in factors] == [Backend.SUPERLU] * 2
    assert not solvers.cholmod_available()
    (record,) = caplog.records  # once per process, not once per factorisation
    assert record.levelno == logging.WARNING
    message = record.getMessage()
    assert solvers.SUPERLU_COST in message and "railvti[cholmod]" in message
    b = np.arange(A.shape[0], dtype=float)
    np.testing.assert_allclose(A @ factors[0].solve(b), b, rtol=1e-12)


def test_explicit_cholmod_without_scikit_sparse_is_refused(no_cholmod):
    with pytest.raises(SolverError, match="scikit-sparse"):
        factorize(_spd(), Backend.CHOLMOD)


def _short_config() -> RunConfig:
    base = RunConfig()
    return base.replace(
        track=dataclasses.replace(base.track, length=50.4),
        simulation=dataclasses.replace(base.simulation, end_margin=4.0),
        output=dataclasses.replace(base.output, monitor_x=24.3, n_pads=1, lead_in=0.0),
    )


def test_summary_records_the_superlu_fallback(no_cholmod):
    assert railvti.run(_short_config()).summary()["solver"] == Backend.SUPERLU.value


def test_summary_records_cholmod():
    if not solvers.cholmod_available():
        pytest.skip("scikit-sparse is not installed here")
    assert railvti.run(_short_config()).summary()["solver"] == Backend.CHOLMOD.value


def test_3d_model_on_superlu_warns_on_stderr(tmp_path):
    """Through the command's logging, end to end: the 3D coarse mesh's static deflection."""
    out = tmp_path / "s"
    argv = ["static", "--model", "3d", "--mesh", "coarse", "--out", str(out)]
    proc = subprocess.run([*NO_CHOLMOD, *argv], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    warnings = [line for line in proc.stderr.splitlines() if line.startswith("WARNING")]
    assert len(warnings) == 1, proc.stderr
    assert solvers.SUPERLU_COST in warnings[0] and solvers.CHOLMOD_INSTALL in warnings[0]
    assert json.loads((out / "summary.json").read_text())["solver"] == Backend.SUPERLU.value
