"""The 27-DOF rigid vehicle (vehicle/rigid27.py): element checks and Table 2's vertical modes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from railvti.vehicle.params import Vehicle3DGeometry, VehicleParams
from railvti.vehicle.rigid27 import RigidVehicle

P = VehicleParams()


def _vehicle(**geometry) -> RigidVehicle:
    return RigidVehicle(P, dataclasses.replace(Vehicle3DGeometry(), **geometry))


def _state(names, **by_dof):
    """A state vector from ``{"y": f(name), ...}`` per component name."""
    q = np.zeros(len(names))
    for i, n in enumerate(names):
        comp = n.split()[-1]
        if comp in by_dof:
            q[i] = by_dof[comp](n)
    return q


def test_free_vehicle_has_its_rigid_body_motions():
    """Without the lateral restraint: vertical and lateral translation and roll about the
    track's centre line (X axis at rail level) store no energy."""
    v = _vehicle(wheelset_lateral_stiffness=0.0)
    M, C, K, names = v.matrices()
    g = v.geometry
    height = {"car": g.car_cg_height, "bogie": g.bogie_cg_height, "wheelset": g.axle_height}
    scale = np.abs(K).max()
    for q in (
        _state(names, y=lambda n: 1.0),
        _state(names, z=lambda n: 1.0),
        _state(names, z=lambda n: height[n.split()[0]], rx=lambda n: 1.0),
    ):
        assert np.max(np.abs(K @ q)) < 1e-9 * scale * np.max(np.abs(q))
        assert np.max(np.abs(C @ q)) < 1e-9 * np.abs(C).max() * np.max(np.abs(q))
    # ... and nothing else: a pitch of the car alone is resisted
    assert np.linalg.matrix_rank(K, tol=1e-9 * scale) == K.shape[0] - 3


def test_matrices_are_symmetric_and_vertical_lateral_decouple():
    M, C, K, names = _vehicle().matrices()
    for A in (M, C, K):
        np.testing.assert_allclose(A, A.T, atol=1e-9 * np.abs(A).max())
    vert = [i for i, n in enumerate(names) if n.endswith((" y", " rz"))]
    lat = [i for i, n in enumerate(names) if n.endswith((" z", " rx", " ry"))]
    # the vehicle is symmetric about its vertical longitudinal plane
    assert np.abs(K[np.ix_(vert, lat)]).max() == 0.0
    assert np.abs(C[np.ix_(vert, lat)]).max() == 0.0
    np.testing.assert_allclose(np.diag(M)[:2], [P.car_mass] * 2)


def test_vertical_modes_are_table_2s():
    """Table 2, modes 2 and 7 (0.79106 and 5.59900 Hz): within 0.1 % (issue 11)."""
    modes = _vehicle().modes()
    assert len(modes) == 19  # 27 DOFs less the wheelsets' bounce and roll, held by the rails
    car = [m for m in modes if m.description == "vertical movement of car body"]
    bogie = [m for m in modes if m.description == "vertical movement of bogies (in phase)"]
    assert car[0].frequency_hz == pytest.approx(0.79106, rel=1e-3)
    assert bogie[0].frequency_hz == pytest.approx(5.59900, rel=1e-3)


def test_wheels_see_bounce_and_roll_of_their_wheelset():
    from railvti.fem.dofs import DofMap

    dm = DofMap()
    parts = _vehicle().add_to(dm, ("left", "right"))
    assert dm.ndofs == 27 and parts.n_wheels == 8
    assert parts.wheel_names[:2] == ("1_left", "1_right")
    q = np.zeros(27)
    ws = dm["wheelset"]
    q[ws.dof(0, "y")], q[ws.dof(0, "rx")] = -1e-3, 2e-4  # wheelset 1 down and rolled
    y = np.einsum("jk,jk->j", parts.wheel_coeffs, q[parts.wheel_dofs])
    # roll about X by +rx lifts the left (z = -l) wheel: u_y = -rx z
    np.testing.assert_allclose(y[:2], [-1e-3 + 0.75 * 2e-4, -1e-3 - 0.75 * 2e-4])
    np.testing.assert_allclose(parts.static_wheel_loads, P.static_wheel_load)
    # the weight is the whole vehicle's
    assert -parts.gravity(27).sum() == pytest.approx(8 * P.static_wheel_load, rel=1e-12)
