"""The 27-DOF vehicle on the 3D track through the one driver (issue 11, first checks).

A 30 m ``coarse`` track at 20 km/h with dt = 2 ms (quasi-static: the wheels
cross a 0.6 m bay in 0.11 s, 54 steps): each wheel's mean contact force is its
static load, and with the same profile under both rails (smooth, or D11 without
cross-level) the left and right wheels carry the same force and nothing rolls.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.contact.irregularity import profile_from_name
from railvti.mesh.trackmesh import MeshPreset

from railvti.analysis.transient import simulate
from railvti.config import ModelKind, RunConfig, Track3DOptions
from railvti.model import build_model, track_length
from railvti.results import Quantity
from railvti.signals import amplitude_spectrum
from railvti.track.params import TrackParams


def _config(irregularity: str) -> RunConfig:
    cfg = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=20.0,
        irregularity=irregularity,
        track=TrackParams(length=30.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
    )
    return cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, dt=2e-3, end_margin=4.0),
        output=dataclasses.replace(cfg.output, n_pads=0),
    )


def _left_right(result):
    F = result.contact_force
    names = result.contact_force_labels
    assert names[:2] == ["wheel 1 left", "wheel 1 right"]
    return F[:, 0::2], F[:, 1::2]


@pytest.mark.slow
def test_smooth_low_speed_mean_contact_force_is_the_static_load_and_nothing_rolls():
    r = simulate(build_model(_config("smooth")))
    s0 = r.stats_start
    mean = r.contact_force[s0:].mean(axis=0)
    # 0.5 % (issue 11): the discrete supports modulate the force by ~0.1 % at 20 km/h
    np.testing.assert_allclose(mean, r.static_wheel_load, rtol=5e-3)
    left, right = _left_right(r)
    np.testing.assert_allclose(left, right, rtol=1e-9, atol=1e-6)  # N: mirror symmetry
    roll = r.of(Quantity.BODY_ROLL)
    assert roll.shape[1] == 2 and np.max(np.abs(roll)) < 1e-12  # rad


@pytest.mark.slow
def test_same_profile_under_both_rails_gives_equal_forces_and_no_roll():
    cfg = _config("D11")
    p = profile_from_name("D11", length=track_length(cfg))
    level = dataclasses.replace(p, cross_level_samples=np.zeros_like(p.cross_level_samples))
    r = simulate(build_model(cfg, profile=level))
    left, right = _left_right(r)
    assert np.ptp(left) > 1e3  # N: the profile excites the wheels
    np.testing.assert_allclose(left, right, rtol=1e-9, atol=1e-6)
    assert np.max(np.abs(r.of(Quantity.BODY_ROLL))) < 1e-12
    # with the cross-level, the rails differ and the car rolls
    r2 = simulate(build_model(cfg))
    l2, r2_ = _left_right(r2)
    assert np.max(np.abs(l2 - r2_)) > 1e2
    assert np.max(np.abs(r2.of(Quantity.BODY_ROLL))) > 1e-7


@pytest.mark.slow
def test_eighth_cars_on_the_3d_track_carry_their_static_load():
    """Four 1/8 cars per rail on the 3D track: the 2D vehicle joins the 3D track."""
    cfg = _config("smooth").replace(vehicle_model=ModelKind.TWO_D)
    r = simulate(build_model(cfg))
    assert r.contact_force.shape[1] == 8
    np.testing.assert_allclose(
        r.contact_force[r.stats_start :].mean(axis=0), r.static_wheel_load, rtol=5e-3
    )
    left, right = _left_right(r)
    np.testing.assert_allclose(left, right, rtol=1e-9, atol=1e-6)


@pytest.mark.slow
def test_track_ends_12_m_further_out_change_the_peak_contact_force_below_half_a_percent():
    """Issue 11: the track ends (free; infinite elements on the sides and the bottom) are
    far enough. The same rail surface (``Profile.shifted``) and the same travel at 300 km/h,
    on a 54 m ``coarse`` track with 4 m end margins (about the shortest on which every
    wheel passes the monitored pads, at 29.1 m, after the lead-in) and on one 24 m longer
    (16 m margins, the pads 12 m further on)."""
    base = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=300.0,
        irregularity="D11",
        track=TrackParams(length=54.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
    )
    base = base.replace(
        simulation=dataclasses.replace(base.simulation, end_margin=4.0),
        output=dataclasses.replace(base.output, n_pads=3, lead_in=0.05, monitor_x=29.1),
    )
    longer = base.replace(
        track=TrackParams(length=78.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
        simulation=dataclasses.replace(base.simulation, end_margin=16.0),
        output=dataclasses.replace(base.output, monitor_x=41.1),
    )
    p = profile_from_name("D11", length=54.0)
    ra = simulate(build_model(base, profile=p))
    rb = simulate(build_model(longer, profile=p.shifted(12.0, 78.0)))
    assert ra.steps == rb.steps
    np.testing.assert_allclose(rb.position - 12.0, ra.position, atol=1e-9)
    peak_a = ra.contact_force[ra.stats_start :].max()
    peak_b = rb.contact_force[rb.stats_start :].max()
    assert abs(peak_b / peak_a - 1.0) < 5e-3
    # and the railpads mid-track (DAF) move as little
    assert abs(rb.summary()["pad_force_daf_max"] / ra.summary()["pad_force_daf_max"] - 1) < 5e-3


@pytest.mark.slow
def test_local_rail_flexibility_removes_the_element_passing_ripple_in_3d():
    """Issue 11: the fix of the 2D element-passing artefact holds on the 3D track. On a
    smooth track the contact force ripples at the sleeper-passing frequency and its
    harmonics; without the rail element's local flexibility in series with the Hertz
    spring the wheel also sees the nodal interpolation's stiffness, which peaks at every
    rail node: a ripple at V / L_e (coarse: L_e = 0.15 m, 556 Hz at 300 km/h)."""
    cfg = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=300.0,
        irregularity="smooth",
        track=TrackParams(length=36.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
    )
    cfg = cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, end_margin=4.0),
        output=dataclasses.replace(cfg.output, n_pads=0, lead_in=0.02),
    )

    def ripple(flexible: bool) -> tuple[float, float]:
        m = build_model(cfg)
        m.coupling.local_flexibility = flexible
        r = simulate(m)
        F = r.contact_force[r.stats_start :, 0]
        f, amp = amplitude_spectrum(F, r.dt)
        le = float(np.diff(m.track.rails[0].x).max())
        fe = cfg.speed / le
        near = np.abs(f - fe) <= 2 * (f[1] - f[0])
        return float(amp[near].max()), float(np.ptp(F))

    with_fix, ptp_fix = ripple(True)
    without, ptp_raw = ripple(False)
    # measured: 342 N with the fix against 983 N without (peak-to-peak 6.8 against
    # 9.7 kN). What remains is support ripple: with 4 elements per bay, V / L_e is the
    # 4th harmonic of sleeper passing. Half bounds the fix's effect with a margin of 1.4
    assert with_fix < without / 2, (with_fix, without, ptp_fix, ptp_raw)
    assert ptp_fix < ptp_raw


def test_warming_the_cache_before_the_steps_changes_no_bit(monkeypatch):
    """The columns of the rail the train covers at the start are computed before the
    first step (``HHT.warm_cache``, outside the steps' mean); the steps then find them
    instead of computing them a look-ahead at a time, and every number is the same."""
    from railvti.fem.hht import HHT

    cfg = _config("D11")
    warmed = []
    warm_cache = HHT.warm_cache
    monkeypatch.setattr(
        HHT, "warm_cache", lambda self, c, t: warmed.append(warm_cache(self, c, t)) or warmed[-1]
    )
    warm = simulate(build_model(cfg))
    assert warmed and warmed[0] > 100  # the rail under the whole train, both rails
    monkeypatch.setattr(HHT, "warm_cache", lambda self, couplings, t: 0)
    cold = simulate(build_model(cfg))
    assert np.array_equal(warm.data, cold.data)
    # the whole rail under the train, of which these 54 steps (0.6 m) reach only the
    # look-ahead of each axle; the steps' own solves are fewer
    assert warm.extra["n_solves"] > cold.extra["n_solves"]
    assert warm.extra["solves_per_step"] < cold.extra["solves_per_step"]
