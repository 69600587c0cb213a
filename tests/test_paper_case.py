"""The 2D-vs-3D comparison of one passage (``railvti paper``, ``make run``), run small."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.mesh.trackmesh import MeshPreset

from railvti.config import RunConfig, Track3DOptions
from railvti.paper_case import _long_2d_length, paper_case
from railvti.signals import dominant_frequency
from railvti.track.params import TrackParams


def test_dominant_frequency_of_a_damped_oscillation_within_half_a_bin():
    # a bogie-like oscillation on a drift, 2 s at 5 kHz: bins 0.5 Hz apart. The parabola
    # through three bins of a rectangular-window spectrum is biased by up to ~0.25 bin
    # (largest for a sinusoid halfway between bins); half a bin, 0.25 Hz, bounds it and
    # is the 0.5 Hz resolution the comparison needs
    dt, T = 2e-4, 2.0
    t = np.arange(0.0, T, dt)
    for f0 in (4.72, 5.0, 5.55):
        x = 1e-3 * np.exp(-0.3 * t) * np.sin(2 * np.pi * f0 * t) + 2e-4 * t
        f, res = dominant_frequency(x, dt, (2.0, 15.0))
        assert res == pytest.approx(1.0 / T)
        assert abs(f - f0) < 0.5 * res


def test_long_track_gives_the_record_asked_for():
    from railvti.config import ModelKind
    from railvti.model import build_model

    base = RunConfig()
    long = base.as_model(ModelKind.TWO_D).replace(
        track=dataclasses.replace(base.track, length=_long_2d_length(base, 2.0))
    )
    model = build_model(long)  # refuses a track whose monitored pads not every wheel passes
    record = model.n_steps * base.simulation.dt - base.output.lead_in
    # at least the 2 s asked for, at most a sleeper bay (0.6 m at 83 m/s: 7 ms) more
    assert 2.0 - base.simulation.dt <= record <= 2.0 + base.track.sleeper_spacing / base.speed


@pytest.mark.slow
def test_paper_case_writes_both_runs_and_the_comparison(tmp_path):
    cfg = RunConfig(
        speed_kmh=100.0,
        track=TrackParams(length=54.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
    )
    cfg = cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, dt=1e-3, end_margin=4.0),
        output=dataclasses.replace(cfg.output, lead_in=0.05),
    )
    case = paper_case(tmp_path, cfg, record_s=0.3)
    assert set(case.runs) == {"2D", "3D"}
    assert case.runs["3D"].contact_force.shape[1] == 8
    assert case.runs["2D"].contact_force.shape[1] == 4
    for folder in ("2d", "3d", "frequency/2d", "frequency/3d-vehicle-on-2d-track"):
        assert (tmp_path / folder / "summary.json").is_file()
    md = (tmp_path / "compare.md").read_text()
    for png in (
        "bogie_displacement",
        "bogie_acceleration",
        "contact_force",
        "pad_force",
        "rail_acceleration",
    ):
        assert (tmp_path / f"compare_{png}.png").stat().st_size > 10_000  # bytes: not blank
        assert f"compare_{png}.png" in md
    row = next(line for line in md.splitlines() if line.startswith("| contact force, leading"))
    two, three = (float(c) for c in row.split("|")[2:4])
    # the same wheel load and vertical profile on both tracks: the leading wheelset's
    # maxima agree to 1.2 % on the default mesh at 300 km/h (compare.md of make run);
    # 10 % leaves room for the coarse mesh, whose track is softer
    assert three == pytest.approx(two, rel=0.1)
    # the long-track runs record at least the 0.3 s asked for; resolution 1 / record
    lines = [line for line in md.splitlines() if "long 2D track" in line]
    assert len(lines) == 2
    for line in lines:
        record, res, dominant = (float(c) for c in line.split("|")[2:5])
        assert record >= 0.3 and res == pytest.approx(1.0 / record, rel=0.02)
        # a peak at the band's first or last bin lies within half a bin of it
        assert 2.0 - res / 2 <= dominant <= 15.0 + res / 2
