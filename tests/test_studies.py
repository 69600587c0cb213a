"""The speed x profile study: cases, envelopes and files."""

import dataclasses
import json

import numpy as np

import railvti
from railvti.cli import main
from railvti.config import RunConfig
from railvti.studies import daf_envelope, study_cases


def short_config() -> RunConfig:
    """A 50.4 m track with 4 m end margins and no lead-in (a few hundred steps per case).

    The rear wheel ends at 26.5 m and the front wheel starts at 23.9 m, so every
    wheel passes the one monitored pad at 24.3 m (the run refuses pads that not
    every wheel passes).
    """
    base = RunConfig()
    return RunConfig(
        track=dataclasses.replace(base.track, length=50.4),
        simulation=dataclasses.replace(base.simulation, end_margin=4.0),
        output=dataclasses.replace(base.output, monitor_x=24.3, n_pads=1, lead_in=0.0),
    )


def test_cases_are_independent_configs():
    cases = study_cases(RunConfig(), [200, 300], ["D11", "D12"])
    assert [(c.irregularity, c.speed_kmh) for c in cases] == [
        ("D11", 200.0),
        ("D11", 300.0),
        ("D12", 200.0),
        ("D12", 300.0),
    ]
    assert all(c.track == RunConfig().track for c in cases)


def test_envelope_is_the_maximum_of_separate_single_runs(tmp_path):
    base = short_config()
    speeds, profiles = [250.0, 330.0], ["D11", "smooth"]
    study = daf_envelope(base, speeds, profiles)
    assert study.contact_daf.shape == study.pad_daf.shape == (2, 2)
    # the same cases, each run on its own through the public entry point
    single = {
        (p, v): railvti.run(base.replace(speed_kmh=v, irregularity=p)).summary()
        for p in profiles
        for v in speeds
    }
    for key, study_daf, envelope in (
        ("contact_force_daf_max", study.contact_daf, study.contact_envelope),
        ("pad_force_daf_max", study.pad_daf, study.pad_envelope),
    ):
        runs = np.array([[single[p, v][key] for v in speeds] for p in profiles])
        assert np.all(runs > 0.5), key  # a DAF around 1: the wheels pass the monitored pads
        # row i, column j is the single run of (profiles[i], speeds[j]): runs are pure
        np.testing.assert_allclose(study_daf, runs, rtol=1e-12, atol=0, err_msg=key)
        # the envelope is, per speed, the largest single-run DAF over the profiles
        assert envelope.shape == (len(speeds),)
        np.testing.assert_allclose(
            envelope,
            [max(single[p, v][key] for p in profiles) for v in speeds],
            rtol=1e-12,
            atol=0,
            err_msg=key,
        )
        assert np.all(envelope >= runs), key
    # irregularities amplify more than the smooth track's sleeper passing alone, so
    # the contact envelope is D11's row and lies above the smooth track's DAFs
    runs = np.array([[single[p, v]["contact_force_daf_max"] for v in speeds] for p in profiles])
    assert np.all(runs[0] > runs[1])
    assert np.all(study.contact_envelope > runs[1])
    paths = study.to_dir(tmp_path)
    names = {p.name for p in paths}
    assert {
        "envelope.csv",
        "envelope.json",
        "envelope_contact_force.png",
        "spectrum_map_D11.png",
        "rail_acceleration.png",
    } <= names
    data = json.loads((tmp_path / "envelope.json").read_text())
    assert data["speeds_kmh"] == speeds
    np.testing.assert_allclose(data["contact_force_daf_envelope"], study.contact_envelope)


def test_envelope_cli(tmp_path, capsys):
    assert (
        main(
            [
                "envelope",
                "--speeds",
                "300",
                "--profiles",
                "smooth",
                "--out",
                str(tmp_path),
                "--quiet",
            ]
        )
        == 0
    )
    assert "contact DAF" in capsys.readouterr().out
    assert (tmp_path / "envelope.csv").exists()


def test_batched_envelope_equals_the_one_by_one_envelope(capsys):
    """Cases run together on one factor (--batch) give the same DAFs to round-off
    (1e-11 measured, tests/test_batch.py; 1e-9 asked)."""
    base = short_config()
    speeds, profiles = [250.0, 330.0], ["D11", "D12"]
    one = daf_envelope(base, speeds, profiles, batch_size=1)
    together = daf_envelope(base, speeds, profiles, batch_size=3)  # batches of 3 and 1
    for a, b in (
        (one.contact_daf, together.contact_daf),
        (one.pad_daf, together.pad_daf),
        (one.rail_acceleration, together.rail_acceleration),
    ):
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=0)
    assert (
        main(
            [
                "envelope",
                "--speeds",
                "300",
                "--profiles",
                "smooth",
                "--batch",
                "0",
                "--out",
                "unused",
                "--quiet",
            ]
        )
        == 2
    )
    assert "batch_size" in capsys.readouterr().err
