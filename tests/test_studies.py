"""The speed x profile study through the one engine, railvti.sweep.run_sweep: its
cases, its envelopes against separate runs, batches and files."""

import dataclasses
import json

import numpy as np
import pytest

import railvti
from railvti.cli import main
from railvti.config import RunConfig
from railvti.signals import amplitude_spectrum
from railvti.sweep import Study, SweepOptions, envelope_from_cases, run_sweep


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
    study = Study(RunConfig(), SweepOptions(speeds_kmh=(200.0, 300.0), profiles=("D11", "D12")))
    assert [(c.config.irregularity, c.config.speed_kmh) for c in study.cases()] == [
        ("D11", 200.0),
        ("D11", 300.0),
        ("D12", 200.0),
        ("D12", 300.0),
    ]
    assert all(c.config.track == RunConfig().track for c in study.cases())


def _sweep(tmp_path, base, speeds, profiles, **options):
    study = Study(base, SweepOptions(speeds_kmh=tuple(speeds), profiles=tuple(profiles), **options))
    return run_sweep(study, tmp_path, scheduler="serial").studies["2d"]


def test_envelope_is_the_maximum_of_separate_single_runs(tmp_path):
    """The sweep's DAFs are those of the same cases run one by one through the
    public entry point. Its spectra pass through spectra.csv, 9 significant digits
    of frequency and amplitude, and are then interpolated on the map's grid, where
    the steepest slopes turn the frequency's rounding (5e-10 relative) into up to
    1.7e-7 of the spectrum's maximum (measured): 1e-6 of the maximum is asked."""
    base = short_config()
    speeds, profiles = [250.0, 330.0], ["D11", "smooth"]
    study = _sweep(tmp_path / "sweep", base, speeds, profiles)
    assert study.contact_daf.shape == study.pad_daf.shape == (2, 2)
    runs = {
        (p, v): railvti.run(base.replace(speed_kmh=v, irregularity=p))
        for p in profiles
        for v in speeds
    }
    single = {k: r.summary() for k, r in runs.items()}
    for key, study_daf, envelope in (
        ("contact_force_daf_max", study.contact_daf, study.contact_envelope),
        ("pad_force_daf_max", study.pad_daf, study.pad_envelope),
    ):
        daf = np.array([[single[p, v][key] for v in speeds] for p in profiles])
        assert np.all(daf > 0.5), key  # a DAF around 1: the wheels pass the monitored pads
        # row i, column j is the single run of (profiles[i], speeds[j]): runs are pure
        np.testing.assert_allclose(study_daf, daf, rtol=1e-12, atol=0, err_msg=key)
        # the envelope is, per speed, the largest single-run DAF over the profiles
        assert envelope.shape == (len(speeds),)
        np.testing.assert_allclose(
            envelope,
            [max(single[p, v][key] for p in profiles) for v in speeds],
            rtol=1e-12,
            atol=0,
            err_msg=key,
        )
        assert np.all(envelope >= daf), key
    # irregularities amplify more than the smooth track's sleeper passing alone, so
    # the contact envelope is D11's row and lies above the smooth track's DAFs
    daf = np.array([[single[p, v]["contact_force_daf_max"] for v in speeds] for p in profiles])
    assert np.all(daf[0] > daf[1])
    assert np.all(study.contact_envelope > daf[1])
    # the spectrum maps are the single runs' leading-wheel spectra
    ref = envelope_from_cases(
        np.asarray(speeds),
        profiles,
        {k: (0.0, 0.0, 0.0) for k in runs},
        {k: amplitude_spectrum(r.contact_force[:, 0], r.dt) for k, r in runs.items()},
        sleeper_spacing=base.track.sleeper_spacing,
    )
    for p in profiles:
        amp = ref.spectra[p][1]
        np.testing.assert_allclose(study.spectra[p][1], amp, rtol=0, atol=1e-6 * amp.max())
    paths = study.to_dir(tmp_path / "to_dir")
    names = {p.name for p in paths}
    assert {
        "envelope.csv",
        "envelope.json",
        "envelope_contact_force.png",
        "spectrum_map_D11.png",
        "rail_acceleration.png",
    } <= names
    data = json.loads((tmp_path / "to_dir" / "envelope.json").read_text())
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


def test_batched_envelope_equals_the_one_by_one_envelope(tmp_path, capsys):
    """Cases run together on one factor (--batch) give the same DAFs to round-off
    (1e-11 measured, tests/test_batch.py; 1e-9 asked)."""
    base = short_config()
    speeds, profiles = [250.0, 330.0], ["D11", "D12"]
    one = _sweep(tmp_path / "one", base, speeds, profiles, batch_size=1)
    together = _sweep(tmp_path / "three", base, speeds, profiles, batch_size=3)  # 3 and 1
    for a, b in (
        (one.contact_daf, together.contact_daf),
        (one.pad_daf, together.pad_daf),
        (one.rail_acceleration, together.rail_acceleration),
    ):
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=0)
    # a bad --batch is the command line's option, refused before any case runs
    with pytest.raises(SystemExit) as exc:
        main(["envelope", "--batch", "0", "--out", str(tmp_path / "never"), "--quiet"])
    assert exc.value.code == 2
    assert "argument --batch: expected a positive integer" in capsys.readouterr().err
    assert not (tmp_path / "never").exists()
