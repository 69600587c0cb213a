"""The coupled model (railvti.model): references, checks and the track's basis with other blocks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.fem.dofs import DofMap
from railvti.mesh.trackmesh import Boundary, MeshPreset, preset_mesh

from railvti.analysis.static import LoadPoint, static3d
from railvti.config import ModelKind, RunConfig, Track3DOptions
from railvti.errors import ConfigError
from railvti.model import MovingLoad, build_model
from railvti.track.params import TrackParams
from railvti.track.track3d import build_track3d

FACES = tuple(Boundary)


def test_pad_daf_reference_on_the_3d_track_is_the_axle_standing_on_the_sleeper():
    cfg = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=5.0,
        irregularity="smooth",
        track3d=Track3DOptions(mesh=MeshPreset.COARSE, infinite_boundaries=FACES),
    )
    cfg = cfg.replace(simulation=dataclasses.replace(cfg.simulation, dt=1e-2, end_margin=3.0))
    m = build_model(cfg, loads=(MovingLoad(85e3, 3.0, 0), MovingLoad(85e3, 3.0, 1)))
    # independent path: the static axle load above the centre sleeper (analysis.static)
    st = static3d(cfg, load=85e3, point=LoadPoint.SLEEPER, out_fields=False)
    s = int(np.argmin(np.abs(st.sleeper_x - st.load_x)))
    for rail in (0, 1):  # symmetric: both rails' pads carry the same
        assert m.static_pad_force(rail, s, 85e3) == pytest.approx(st.pad_forces[s], rel=1e-9)


def test_moving_start_needs_one_step_of_rail_behind_the_rear_wheel():
    cfg = RunConfig()
    cfg = cfg.replace(simulation=dataclasses.replace(cfg.simulation, end_margin=0.0))
    with pytest.raises(ConfigError, match=r"simulation\.end_margin.*V dt = 0\.01667 m"):
        build_model(cfg)


def test_monitored_pads_every_wheel_does_not_pass_are_refused():
    cfg = RunConfig()
    cfg = cfg.replace(output=dataclasses.replace(cfg.output, monitor_x=30.0))
    with pytest.raises(ConfigError, match=r"output\.monitor_x"):
        build_model(cfg)


def test_symmetric_basis_leaves_other_blocks_out():
    dm = DofMap()
    track = build_track3d(dm, preset_mesh("coarse", length=3.6))
    n_track = dm.ndofs
    dm.add("vehicle", 4, ("car", "bogie", "wheel"))  # a vehicle after the track's blocks
    T = track.symmetric_basis()
    assert T.shape[0] == dm.ndofs
    assert abs(T[n_track:]).sum() == 0.0
    np.testing.assert_allclose((T.T @ T).toarray(), np.eye(T.shape[1]), atol=1e-12)


def test_the_27_dof_vehicle_on_the_3d_track_is_mirror_symmetric_and_eighth_cars_are_not():
    """``CoupledModel.mirror``: the signed permutation Q of z -> -z with Q K Q^T = K (and M,
    C), which lets the HHT cache map the right rail's columns from the left's."""
    import scipy.sparse as sp

    cfg = RunConfig(
        model=ModelKind.THREE_D,
        speed_kmh=20.0,
        irregularity="D11",
        track=TrackParams(length=30.0),
        track3d=Track3DOptions(mesh=MeshPreset.COARSE),
    )
    cfg = cfg.replace(
        simulation=dataclasses.replace(cfg.simulation, end_margin=4.0),
        output=dataclasses.replace(cfg.output, n_pads=0),
    )
    m = build_model(cfg)
    p, s = m.mirror()
    n = m.n_dofs
    assert np.array_equal(p[p], np.arange(n)) and set(np.unique(s)) <= {-1.0, 1.0}
    Q = sp.csr_matrix((s, (np.arange(n), p)), shape=(n, n))
    for X in (m.M, m.C, m.K):
        D = Q @ X @ Q.T - X
        # assembled from mirrored elements: equal up to round-off of the element integrals
        assert abs(D).max() <= 1e-12 * abs(X).max()
    # the vehicle's lateral DOFs change sign and the left and right rails swap
    veh = m.dofmap["car"]
    assert s[veh.dof(0, "z")] == -1.0 and s[veh.dof(0, "y")] == 1.0
    # 1/8 cars have no mirror of their own: none is claimed
    m8 = build_model(cfg.replace(vehicle_model=ModelKind.TWO_D))
    assert m8.mirror() is None
