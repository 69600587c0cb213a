"""``examples/passage_convergence.py`` run small: the coarse mesh at dt = 1 ms and at half
that (the measured study on the default mesh is in docs/convergence3d.md)."""

from __future__ import annotations

import json

import pytest

from examples import passage_convergence


@pytest.mark.slow
def test_small_passage_convergence_writes_its_table_and_halving_dt_changes_little(tmp_path):
    # one variant: the study's other variants (mesh, box) run the same code on other
    # configurations, and their results are in docs/convergence3d.md (the full study)
    res = passage_convergence.main(["--small", "--variants", "dt/2", "--out", str(tmp_path)])
    assert set(res["cases"]) == {"base", "dt/2"}
    data = json.loads((tmp_path / "passage_convergence.json").read_text())
    assert data["changes"].keys() == {"dt/2"}
    md = (tmp_path / "passage_convergence.md").read_text().splitlines()
    assert len(md) == 2 + 2 and md[3].startswith("| dt/2 |")
    base = res["cases"]["base"]
    assert base["dofs"] > 0 and 1.0 < base["contact_force_daf"] < 3.0
    # dt = 1 ms resolves the bogie (5.6 Hz) and the contact forces' 0-50 Hz band (the
    # irregularities at 300 km/h) with 20+ steps per period; the peak contact force, set
    # by them, moves by a few per cent at most when dt is halved (measured ~1 %)
    assert abs(res["changes"]["dt/2"]["contact_force_peak_N"]) < 0.05
