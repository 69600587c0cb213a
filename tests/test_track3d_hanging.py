"""Subgrade coarsened along x (``subgrade_x_stride``): hanging nodes tied by interpolation.

Checks: the mesh geometry (same volume and bounding faces as the extruded mesh,
hanging nodes on the segment between their masters), a patch test across the
non-conforming interfaces (a linear field leaves no residual at interior nodes,
which fails without the ties), the tied model against the extruded one in
statics, and nested refinement.
"""

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
from railvti.fem.assembly import ElementGroup, GroupMatrices, assemble_system
from railvti.fem.constraints import tie_matrix
from railvti.fem.dofs import DofMap
from railvti.fem.elements.hex8 import Hex8Formulation, hex8_stiffness
from railvti.fem.errors import FemError
from railvti.fem.materials import isotropic_D
from railvti.fem.solvers import factorize
from railvti.mesh.trackmesh import (
    Boundary,
    MeshResolution,
    Rail,
    build_track_mesh,
    preset_geometry,
)

from railvti.model import assemble_track
from railvti.track.track3d import build_track3d

STRIDE = (2, 2, 4, 4, 8)  # the five subgrade layers, formation down


def _assembled(mesh):
    dm = DofMap()
    return assemble_track(build_track3d(dm, mesh), dm)


def _options(stride=STRIDE, **kw) -> MeshResolution:
    """The extruded mesh of 2 + 2 elements per bay (0.15 m planes), subgrade coarsened."""
    return dataclasses.replace(MeshResolution(), subgrade_x_stride=stride, **kw)


@pytest.fixture(scope="module")
def pair():
    """Extruded and x-coarsened meshes of the same 4.8 m track."""
    g = preset_geometry("default", length=4.8)
    return build_track_mesh(g, _options(())), build_track_mesh(g, _options())


def _volumes(mesh):
    X = mesh.points[mesh.cells]
    # hex volume by the divergence theorem on the 8-point Gauss rule would do too; the
    # cells are extruded along x, so volume = dx * (area of the (y, z) quadrilateral)
    dx = X[:, 1, 0] - X[:, 0, 0]
    y, z = X[:, [0, 3, 7, 4], 1], X[:, [0, 3, 7, 4], 2]
    area = 0.5 * np.abs(np.sum(y * np.roll(z, -1, axis=1) - np.roll(y, -1, axis=1) * z, axis=1))
    return dx * area


def test_coarsened_mesh_covers_the_same_volume(pair):
    full, coarse = pair
    assert coarse.n_nodes < full.n_nodes and coarse.n_cells < full.n_cells
    # both tile the same solid: volumes equal to round-off
    assert _volumes(coarse).sum() == pytest.approx(_volumes(full).sum(), rel=1e-12)
    assert np.all(_volumes(coarse) > 0)
    # subgrade cell lengths along x follow the strides (0.15 m planes)
    X = coarse.points[coarse.cells]
    dx = X[:, 1, 0] - X[:, 0, 0]
    assert set(np.round(np.unique(dx), 9)) == {0.15, 0.3, 0.6, 1.2}
    # the outer faces cover the same areas (the bottom: length x full width)
    g = coarse.geometry
    for b in Boundary:
        Xf = coarse.points[coarse.boundary_faces[b]]
        a = 0.5 * np.linalg.norm(np.cross(Xf[:, 2] - Xf[:, 0], Xf[:, 3] - Xf[:, 1]), axis=1)
        Xr = full.points[full.boundary_faces[b]]
        ar = 0.5 * np.linalg.norm(np.cross(Xr[:, 2] - Xr[:, 0], Xr[:, 3] - Xr[:, 1]), axis=1)
        assert a.sum() == pytest.approx(ar.sum(), rel=1e-12), b
    bottom = coarse.points[coarse.boundary_faces[Boundary.BOTTOM]]
    assert np.allclose(bottom[:, :, 1], g.bottom_y)


def test_hanging_nodes_lie_between_their_masters(pair):
    _, m = pair
    h, ms, w = m.hanging, m.hanging_masters, m.hanging_weights
    assert h.size > 0 and ms.shape == (h.size, 2) and w.shape == (h.size, 2)
    assert not np.isin(ms, h).any()  # no chains of ties
    p = m.points
    assert np.allclose(w.sum(axis=1), 1.0) and np.all((w > 0) & (w < 1))
    np.testing.assert_allclose(w[:, :1] * p[ms[:, 0]] + w[:, 1:] * p[ms[:, 1]], p[h], atol=1e-12)
    # hanging nodes sit on the interfaces where the stride grows (formation, 2 -> 4, 4 -> 8)
    g = m.geometry
    assert np.isclose(p[h, 1].max(), g.formation_y)
    assert np.unique(np.round(p[h, 1], 9)).size == 3


def _soil_stiffness(mesh, formulation):
    """K of the continuum alone, one material (so a linear field is an exact solution)."""
    X = mesh.points[mesh.cells]
    D = isotropic_D(np.full(mesh.n_cells, 1.0e8), np.full(mesh.n_cells, 0.3))
    Ke = hex8_stiffness(X, D, formulation)
    dofs = (3 * mesh.cells[:, :, None] + np.arange(3)).reshape(-1, 24)
    _, _, K, _ = assemble_system(mesh.n_dofs, [GroupMatrices(ElementGroup(dofs, "hex"), K=Ke)])
    return K


@pytest.mark.parametrize("formulation", list(Hex8Formulation))
def test_patch_test_across_hanging_interfaces(pair, formulation):
    # u = A x + c is reproduced by the ties exactly (they interpolate linearly along x) and
    # gives zero residual Q^T K Q u at every node off the outer surface. Without the ties
    # the coarse cells' faces do not see the hanging nodes and the residual is O(1).
    full, m = pair
    K = _soil_stiffness(m, formulation)
    A = np.array([[1.0, 0.3, -0.2], [0.5, -0.7, 0.1], [0.2, 0.4, 0.9]]) * 1e-3
    u = (m.points @ A.T + np.array([1e-3, -2e-3, 5e-4])).ravel()
    dof = 3 * m.hanging[:, None] + np.arange(3)  # (H, 3): continuum-only numbering
    mdof = 3 * m.hanging_masters[:, None, :] + np.arange(3)[None, :, None]  # (H, 3, 2)
    Q = tie_matrix(
        m.n_dofs, dof.ravel(), mdof.reshape(-1, 2), np.repeat(m.hanging_weights, 3, axis=0)
    )
    np.testing.assert_allclose(Q @ u, u, atol=1e-15)
    inner = ~_on_surface(m.points, full)
    inner[m.hanging] = False  # their equations are carried by the masters
    scale = np.abs(K @ u).max()
    r = (Q.T @ (K @ (Q @ u))).reshape(-1, 3)
    assert np.abs(r[inner]).max() < 1e-9 * scale  # round-off of the assembly
    r_untied = (K @ u).reshape(-1, 3)
    hm = np.zeros(m.n_nodes, dtype=bool)
    hm[m.hanging_masters.ravel()] = True
    assert np.abs(r_untied[inner & hm]).max() > 1e-3 * scale  # the ties are needed


def _on_surface(points, conforming):
    """Points on the outer surface of the solid, found from its conforming (extruded) mesh."""
    from railvti.fem.elements.hex8 import hex8_boundary_faces
    from scipy.spatial import cKDTree

    nodes = np.unique(hex8_boundary_faces(conforming.cells)[0])
    dist, _ = cKDTree(conforming.points[nodes]).query(points)
    return dist < 1e-9


def test_tied_model_decouples_hanging_dofs_and_fills_them_in():
    m = build_track_mesh(preset_geometry("default", length=2.4), _options())
    tr = _assembled(m)
    hd = tr.track.soil.dofs(m.hanging).ravel()
    for A in (tr.M, tr.C):
        assert sp.csc_matrix(A)[:, hd].nnz == 0
    Kh = sp.csc_matrix(tr.K)[:, hd]
    coo = Kh.tocoo()
    assert Kh.nnz == hd.size and np.all(coo.data > 0)  # a positive diagonal, nothing else
    assert np.all(coo.row == hd[coo.col])
    u = np.random.default_rng(1).standard_normal(tr.n_dofs)
    ud = tr.track.soil_displacement(u)
    w, ms = m.hanging_weights, m.hanging_masters
    np.testing.assert_allclose(ud[m.hanging], w[:, :1] * ud[ms[:, 0]] + w[:, 1:] * ud[ms[:, 1]])


def test_static_deflection_close_to_extruded_mesh():
    # 85 kN on each rail at the centre mid-span, 12 m track. The coarser subgrade
    # (0.3-1.2 m along x instead of 0.15 m) is slightly stiffer; measured: -0.27 %.
    # 1 % bounds it with margin and would catch a broken tie (a free face: softer by
    # tens of per cent) or a locked one.
    g = preset_geometry("default", length=12.0)
    out = []
    for stride in ((), STRIDE):
        tr = _assembled(build_track_mesh(g, _options(stride)))
        f = np.zeros(tr.n_dofs)
        i = tr.track.rail_node(Rail.LEFT, 6.0)
        for rail in Rail:
            f[tr.track.rail_block(rail).dof(i, "uy")] = -85e3
        u = factorize(tr.K).solve(f)
        out.append(-u[tr.track.rail_block(Rail.LEFT).dof(i, "uy")])
    assert out[1] == pytest.approx(out[0], rel=0.01)
    assert out[1] < out[0]  # fewer DOFs in the subgrade: stiffer


def test_refined_keeps_strides_and_is_nested():
    from scipy.spatial import cKDTree

    g = preset_geometry("default", length=2.4)
    o = _options()
    r = o.refined()
    assert r.subgrade_x_stride == (2, 2, 2, 2, 4, 4, 4, 4, 8, 8)
    d, f = build_track_mesh(g, o), build_track_mesh(g, r)
    assert f.n_cells == 8 * d.n_cells
    dist, _ = cKDTree(f.points).query(d.points)
    assert dist.max() < 1e-9


def test_tie_matrix_rejects_chains_and_double_ties():
    with pytest.raises(FemError, match="chain"):
        tie_matrix(4, [1, 2], [[0, 2], [0, 3]], [[0.5, 0.5], [0.5, 0.5]])
    with pytest.raises(FemError, match="tied twice"):
        tie_matrix(4, [1, 1], [[0, 2], [0, 3]], [[0.5, 0.5], [0.5, 0.5]])


def test_invalid_strides_raise():
    with pytest.raises(FemError, match="one per subgrade layer"):
        _options((2, 4))
    with pytest.raises(FemError, match="divide the next"):
        _options((2, 3, 6, 6, 6))
    with pytest.raises(FemError, match="integers >= 1"):
        _options((0, 1, 1, 1, 1))
    with pytest.raises(FemError, match="multiple of the largest subgrade x-stride"):
        build_track_mesh(preset_geometry("default", length=0.6), _options())


def test_symmetric_subspace_leaves_out_tied_dofs_and_stays_exact():
    import scipy.sparse.linalg as spla

    from railvti.analysis.static import LoadPoint, axle_load

    tr = _assembled(build_track_mesh(preset_geometry("default", length=2.4), _options()))
    T = tr.track.symmetric_basis()
    hd = tr.track.soil.dofs(tr.track.mesh.hanging).ravel()
    assert sp.csr_matrix(T)[hd].nnz == 0
    assert abs(T.T @ T - sp.eye(T.shape[1])).max() < 1e-12
    f, _, d = axle_load(tr, LoadPoint.MIDSPAN, -1.0)
    w = 2 * np.pi * 273.0
    A = (tr.K - w * w * tr.M + 1j * w * tr.C).tocsc()
    us = T @ spla.spsolve((T.T @ A @ T).tocsc(), T.T @ f.astype(complex))
    u = spla.spsolve(A, f.astype(complex))
    # an exact restriction: round-off of two direct solves
    assert abs(us[d] - u[d]) < 1e-9 * abs(u[d])
    np.testing.assert_allclose(
        tr.track.soil_displacement(us), tr.track.soil_displacement(u), atol=1e-9 * np.abs(u).max()
    )


def test_the_rayleigh_split_of_a_tied_mesh_gives_its_damping(pair):
    # railvti.model.assemble: the rest (sleepers, rails, pads, far field) assembled apart
    # and tied like the whole; C = aR (M - M0) + bR (K - K0) + C0, and K0 keeps K's
    # diagonal on the tied DOFs (K - K0 is zero there)
    from railvti.fem.hht import HHT

    mesh = pair[1]
    model = _assembled(mesh)
    split = model.system.rayleigh
    assert split is not None and (split.alpha, split.beta) == (23.445, 9.9502e-5)
    M, C, K = model.M, model.C, model.K
    x = np.random.default_rng(3).standard_normal(M.shape[0])
    cx = split.alpha * (M @ x - split.M0 @ x) + split.beta * (K @ x - split.K0 @ x) + split.C0 @ x
    # two assemblies of the same element matrices in another order: round-off
    assert np.max(np.abs(cx - C @ x)) <= 1e-12 * np.max(np.abs(C) @ np.abs(x))
    tied = model.track.ties.dofs
    assert tied.size and np.array_equal(split.K0.diagonal()[tied], K.diagonal()[tied])
    # the rest is a minority of the damped system's nonzeros
    assert split.K0.nnz < 0.5 * K.nnz
    HHT(M, C, K, 2e-4, rayleigh=split)  # the integrator's check accepts it
