"""Batched cases: models sharing one system run in lockstep on one factor.

Issue 12: cases on the same track with the same dt and HHT parameters share the
effective matrix, whatever their speed or profile; stepped together (one
multi-RHS solve per step, one cache of inverse columns) they give each case's
own run to round-off, also when a faster case leaves the batch early.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.mesh.trackmesh import MeshPreset

from railvti.analysis.transient import simulate, simulate_many
from railvti.config import ModelKind, RunConfig, Track3DOptions
from railvti.errors import ConfigError
from railvti.model import build_model, build_models, system_key
from railvti.track.params import TrackParams


def _assert_same_runs(batched, alone):
    for rb, ra in zip(batched, alone, strict=True):
        assert rb.steps == ra.steps
        assert [c.name for c in rb.channels] == [c.name for c in ra.channels]
        acc = np.array(["acceleration" in c.quantity.value for c in ra.channels])
        diff = np.max(np.abs(rb.data - ra.data), axis=0)
        # forces and displacements: a multi-RHS solve rounds differently from single
        # ones; measured 1e-11 of each channel's largest value (1e-9 asked)
        scale = np.abs(ra.data).max(axis=0) + 1e-30
        assert np.all(diff[~acc] < 1e-9 * scale[~acc]), diff / scale
        # accelerations are c0 (u_{n+1} - u_p) with c0 = 1 / (beta dt^2) = 9.1e7 s^-2
        # (dt = 0.2 ms, alpha = -0.05): the ~2e-15 m by which the bodies' displacements
        # (~5 cm under their weight) drift apart over the run give the measured
        # 1.7e-7 m/s^2 (1e-6 asked, a millionth of what a user reads)
        assert np.all(diff[acc] < 1e-6), diff[acc]
        assert rb.summary()["contact_force_daf_max"] == pytest.approx(
            ra.summary()["contact_force_daf_max"], rel=1e-9
        )


def test_2d_cases_at_several_speeds_and_profiles_batched_equal_separate_runs():
    base = RunConfig()
    configs = [
        base.replace(speed_kmh=v, irregularity=p)
        for v, p in [(200.0, "D11"), (300.0, "D11"), (360.0, "D12"), (250.0, "smooth")]
    ]
    models = build_models(configs)
    assert len({id(m.system) for m in models}) == 1  # one track, assembled once
    assert len({m.n_steps for m in models}) == 4  # the faster cases leave the batch early
    batched = simulate_many(models)
    alone = [simulate(build_model(c)) for c in configs]
    _assert_same_runs(batched, alone)
    assert batched[0].extra["batch_size"] == 4


@pytest.mark.slow
def test_3d_coarse_cases_batched_equal_separate_runs():
    base = RunConfig(
        model=ModelKind.THREE_D,
        track=TrackParams(length=36.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
    )
    base = base.replace(
        simulation=dataclasses.replace(base.simulation, dt=5e-4, end_margin=4.0),
        output=dataclasses.replace(base.output, n_pads=0, lead_in=0.01),
    )
    configs = [base.replace(speed_kmh=300.0), base.replace(speed_kmh=250.0, irregularity="D12")]
    models = build_models(configs)
    batched = simulate_many(models)
    alone = [simulate(build_model(c)) for c in configs]
    _assert_same_runs(batched, alone)
    # both cases take their columns from one cache: the batch solves fewer than the
    # two runs together
    assert batched[0].extra["n_solves"] < sum(r.extra["n_solves"] for r in alone)


def test_models_that_do_not_share_a_system_or_a_time_step_are_refused():
    base = RunConfig()
    pads = 2 * base.track.pad_stiffness
    stiffer = base.replace(track=dataclasses.replace(base.track, pad_stiffness=pads))
    assert system_key(base) != system_key(stiffer)
    assert system_key(base) == system_key(base.replace(speed_kmh=200.0, irregularity="D13"))
    a, b = build_models([base, stiffer])
    assert a.system is not b.system
    with pytest.raises(ConfigError, match="do not share one system"):
        simulate_many([a, b])
    finer = base.replace(simulation=dataclasses.replace(base.simulation, dt=1e-4))
    a, b = build_models([base, finer])
    assert a.system is b.system
    with pytest.raises(ConfigError, match="simulation.dt"):
        simulate_many([a, b])


#: RunConfig's fields, sorted by whether the assembled system depends on them
IN_KEY = {"model", "vehicle_model", "track_model", "vehicle", "track", "rail", "track2d", "track3d"}
NOT_IN_KEY = {"speed_kmh", "irregularity", "seed", "hertz", "simulation", "output"}


def test_system_key_covers_what_the_matrices_depend_on():
    """Every field of RunConfig is either in the key or shown not to change M, C, K."""
    fields = {f.name for f in dataclasses.fields(RunConfig)}
    assert fields == IN_KEY | NOT_IN_KEY and not IN_KEY & NOT_IN_KEY
    base = RunConfig()
    other = base.replace(
        speed_kmh=200.0,
        irregularity="D13",
        seed=7,
        hertz=dataclasses.replace(base.hertz, wheel_radius=0.5),
        simulation=dataclasses.replace(
            base.simulation, dt=1e-4, hht_alpha=-0.1, end_margin=8.0, newton_tol=1e-10
        ),
        output=dataclasses.replace(base.output, n_pads=3, lead_in=0.2),
    )
    assert system_key(other) == system_key(base)
    a, b = build_model(base), build_model(other)  # built apart: nothing shared
    assert a.system is not b.system and a.dofmap.ndofs == b.dofmap.ndofs
    assert list(a.dofmap.blocks) == list(b.dofmap.blocks)
    for X, Y in ((a.M, b.M), (a.C, b.C), (a.K, b.K)):
        assert np.array_equal(X.indptr, Y.indptr) and np.array_equal(X.indices, Y.indices)
        assert np.array_equal(X.data, Y.data)
