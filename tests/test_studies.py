"""The speed x profile study: cases, envelopes and files."""

import json

import numpy as np

from railvti.analysis.transient import run
from railvti.cli import main
from railvti.config import RunConfig
from railvti.studies import daf_envelope, study_cases


def test_cases_are_independent_configs():
    cases = study_cases(RunConfig(), [200, 300], ["D11", "D12"])
    assert [(c.irregularity, c.speed_kmh) for c in cases] == [
        ("D11", 200.0), ("D11", 300.0), ("D12", 200.0), ("D12", 300.0)]
    assert all(c.track == RunConfig().track for c in cases)


def test_envelope_equals_single_runs_and_bounds_every_profile(tmp_path):
    study = daf_envelope(RunConfig(), [250, 330], ["D11", "smooth"])
    assert study.contact_daf.shape == (2, 2)
    # each entry is exactly the single run of that case (runs are pure functions)
    single = run(RunConfig(speed_kmh=330, irregularity="smooth")).summary()
    assert study.contact_daf[1, 1] == single["contact_force_daf_max"]
    np.testing.assert_array_equal(study.contact_envelope, study.contact_daf.max(axis=0))
    # irregularities amplify more than the smooth track's sleeper passing alone
    assert np.all(study.contact_daf[0] > study.contact_daf[1])
    paths = study.to_dir(tmp_path)
    names = {p.name for p in paths}
    assert {"envelope.csv", "envelope.json", "envelope_contact_force.png",
            "spectrum_map_D11.png"} <= names
    data = json.loads((tmp_path / "envelope.json").read_text())
    assert data["speeds_kmh"] == [250.0, 330.0]


def test_envelope_cli(tmp_path, capsys):
    assert main(["envelope", "--speeds", "300", "--profiles", "smooth", "--out",
                 str(tmp_path), "--quiet"]) == 0
    assert "contact DAF" in capsys.readouterr().out
    assert (tmp_path / "envelope.csv").exists()
