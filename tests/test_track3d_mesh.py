"""Structured hexahedral mesh of the 3D ballasted track (mesh/trackmesh.py)."""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from railvti.fem.errors import FemError
from railvti.mesh.trackmesh import (
    REGION_MATERIAL,
    Boundary,
    MaterialId,
    MeshPreset,
    MeshResolution,
    Rail,
    Region,
    Track3DGeometry,
    build_track_mesh,
    preset_geometry,
    preset_mesh,
    preset_options,
)

from railvti.track.materials import Materials
from railvti.track.params import NGUYEN2014_TRACK

# geometric tolerance: coordinates are sums of a few float64 numbers of O(10 m)
TOL = 1e-9

# VTK hexahedron reference coordinates (independent of the generator's tables)
_REF = np.array(
    [
        [-1, -1, -1],
        [1, -1, -1],
        [1, 1, -1],
        [-1, 1, -1],
        [-1, -1, 1],
        [1, -1, 1],
        [1, 1, 1],
        [-1, 1, 1],
    ],
    dtype=float,
)


def _jacobian_dets(points, cells, xi):
    """det(dX/dxi) of trilinear hexahedra at reference points ``xi`` (P, 3) -> (E, P)."""
    X = points[cells]  # (E, 8, 3)
    out = []
    for p in xi:
        f = 1.0 + _REF * p  # (8, 3) factors (1 + xi_a xi) etc.
        dN = np.empty((8, 3))
        dN[:, 0] = _REF[:, 0] * f[:, 1] * f[:, 2] / 8
        dN[:, 1] = f[:, 0] * _REF[:, 1] * f[:, 2] / 8
        dN[:, 2] = f[:, 0] * f[:, 1] * _REF[:, 2] / 8
        J = np.einsum("eai,aj->eij", X, dN)
        out.append(np.linalg.det(J))
    return np.stack(out, axis=1)


def _volumes(points, cells):
    """Cell volumes by 2x2x2 Gauss quadrature (exact for trilinear hexahedra)."""
    g = 1.0 / np.sqrt(3.0)
    gp = np.array([[a, b, c] for a in (-g, g) for b in (-g, g) for c in (-g, g)])
    return _jacobian_dets(points, cells, gp).sum(axis=1)


@pytest.fixture(scope="module")
def coarse():
    return preset_mesh(MeshPreset.COARSE)


@pytest.fixture(scope="module")
def default_mesh():
    t0 = time.perf_counter()
    m = preset_mesh(MeshPreset.DEFAULT)
    dt = time.perf_counter() - t0
    print(
        f"\n[default 90 m mesh: {m.n_nodes} nodes, {m.n_cells} cells, {m.n_dofs} DOFs, "
        f"generated in {dt:.3f} s]"
    )
    return m


def test_sleeper_height_from_table3_mass():
    g = Track3DGeometry()
    # h = 2 m_t / (rho_s * 2.6 * 0.3) with Table 3 values; exact arithmetic up to rounding
    assert g.sleeper_height == pytest.approx(320.0 / (2400.0 * 2.6 * 0.3), rel=1e-12)
    assert g.sleeper_height == pytest.approx(0.1709, abs=1e-4)  # stated rounded value


def test_dof_counts_of_presets(coarse, default_mesh):
    assert coarse.n_dofs == 3 * coarse.n_nodes
    assert coarse.n_dofs < 20_000  # test preset budget
    # performance target of the default 90 m model (factorisation < 30 s here)
    assert 100_000 <= default_mesh.n_dofs <= 250_000
    assert default_mesh.geometry.length == 90.0
    fine_opts = preset_options("fine")
    fine = build_track_mesh(preset_geometry("fine", length=6.0), fine_opts)
    assert fine.n_dofs > 3 * coarse.n_dofs * 6.0 / 12.0  # finer per metre than coarse


@pytest.mark.parametrize("mesh_name", ["coarse", "default_mesh"])
def test_nodes_used_once_and_distinct(mesh_name, request):
    m = request.getfixturevalue(mesh_name)
    assert np.array_equal(np.unique(m.cells), np.arange(m.n_nodes))  # no orphan nodes
    # no two nodes at the same place (a duplicate would split the continuum)
    key = np.round(m.points / TOL).astype(np.int64)
    assert np.unique(key, axis=0).shape[0] == m.n_nodes


@pytest.mark.parametrize(
    "geometry",
    [
        preset_geometry("coarse"),
        preset_geometry("coarse", cribs=False, slope=2.0, shoulder_width=0.3),
        preset_geometry("coarse", length=3.0, slope=0.0),
    ],
)
def test_jacobians_positive_at_all_corners(geometry):
    m = build_track_mesh(geometry, preset_options("coarse"))
    dets = _jacobian_dets(m.points, m.cells, _REF)
    assert dets.shape == (m.n_cells, 8)
    assert dets.min() > 0.0


def test_total_volume_matches_cross_section(coarse):
    g = coarse.geometry
    H = g.sleeper_height + g.ballast_depth
    half_top = 0.5 * g.sleeper_length + g.shoulder_width
    half_toe = half_top + g.slope * H
    area = 2 * g.half_width * g.subgrade_depth + H * (half_top + half_toe)  # trapezoid, both sides
    vol = _volumes(coarse.points, coarse.cells)
    # sloped faces are planar, so trilinear cells reproduce the trapezoid exactly (round-off)
    assert vol.sum() == pytest.approx(area * g.length, rel=1e-10)


def test_sleeper_mass_per_sleeper(coarse):
    g = coarse.geometry
    sl = coarse.region == Region.SLEEPER
    vol = _volumes(coarse.points, coarse.cells[sl])
    xc = coarse.points[coarse.cells[sl], 0].mean(axis=1)
    which = np.floor(xc / g.sleeper_spacing).astype(int)
    mass = np.bincount(which, weights=vol * NGUYEN2014_TRACK.sleeper_density)
    assert mass.size == g.n_sleepers
    # issue: 2 m_t = 320 kg per sleeper within 1 %
    np.testing.assert_allclose(mass, 2 * NGUYEN2014_TRACK.half_sleeper_mass, rtol=0.01)


def test_node_planes_at_sleepers_edges_and_mid_spans(coarse):
    g = coarse.geometry
    xs = np.unique(np.round(coarse.points[:, 0], 9))
    wanted = np.concatenate(
        [
            g.sleeper_x,
            g.mid_span_x,
            g.sleeper_x - g.sleeper_width / 2,
            g.sleeper_x + g.sleeper_width / 2,
        ]
    )
    dist = np.abs(wanted[:, None] - xs[None, :]).min(axis=1)
    assert dist.max() < TOL
    assert g.mid_span_x[0] == 0.0 and g.mid_span_x[-1] == pytest.approx(g.length, abs=TOL)


@pytest.mark.parametrize("mesh_name", ["coarse", "default_mesh"])
def test_sleeper_resolution_and_bounds(mesh_name, request):
    m = request.getfixturevalue(mesh_name)
    g = m.geometry
    sl = m.region == Region.SLEEPER
    P = m.points[m.cells[sl]]  # (Es, 8, 3)
    lo, hi = P.min(axis=1), P.max(axis=1)
    assert np.all(lo[:, 1] >= -g.sleeper_height - TOL) and np.all(hi[:, 1] <= TOL)
    assert np.all(np.abs(P[..., 2]) <= g.sleeper_length / 2 + TOL)
    first = np.abs(P[..., 0].mean(axis=1) - g.sleeper_x[0]) < g.sleeper_width / 2
    x_edges = np.unique(np.round(P[first][..., 0], 9))
    y_edges = np.unique(np.round(P[first][..., 1], 9))
    assert x_edges.size - 1 >= 2  # >= 2 elements across the width
    assert y_edges.size - 1 >= 2  # >= 2 elements through the height
    assert x_edges[0] == pytest.approx(g.sleeper_x[0] - g.sleeper_width / 2, abs=TOL)
    assert x_edges[-1] == pytest.approx(g.sleeper_x[0] + g.sleeper_width / 2, abs=TOL)


_OUTWARD = {
    Boundary.LEFT_SIDE: (2, -1.0),
    Boundary.RIGHT_SIDE: (2, 1.0),
    Boundary.BOTTOM: (1, -1.0),
    Boundary.START_END: (0, -1.0),
    Boundary.FINISH_END: (0, 1.0),
}


def test_boundary_faces_outward_and_on_bounding_surfaces(coarse):
    g = coarse.geometry
    plane = {
        Boundary.LEFT_SIDE: -g.half_width,
        Boundary.RIGHT_SIDE: g.half_width,
        Boundary.BOTTOM: g.bottom_y,
        Boundary.START_END: 0.0,
        Boundary.FINISH_END: g.length,
    }
    H = g.sleeper_height + g.ballast_depth
    half_top = 0.5 * g.sleeper_length + g.shoulder_width
    section = 2 * g.half_width * g.subgrade_depth + H * (2 * half_top + g.slope * H)
    area_expected = {
        Boundary.LEFT_SIDE: g.length * g.subgrade_depth,
        Boundary.RIGHT_SIDE: g.length * g.subgrade_depth,
        Boundary.BOTTOM: g.length * 2 * g.half_width,
        Boundary.START_END: section,
        Boundary.FINISH_END: section,
    }
    assert set(coarse.boundary_faces) == set(Boundary)
    for b, faces in coarse.boundary_faces.items():
        axis, sign = _OUTWARD[b]
        P = coarse.points[faces]  # (F, 4, 3)
        assert faces.shape[1] == 4 and faces.shape[0] > 0
        assert np.abs(P[..., axis] - plane[b]).max() < TOL, b
        n = np.cross(P[:, 1] - P[:, 0], P[:, 3] - P[:, 0])
        assert np.all(sign * n[:, axis] > 0), b
        # the normal points away from the owning cell
        cc = coarse.points[coarse.cells[coarse.boundary_face_cells[b]]].mean(axis=1)
        assert np.all(np.einsum("fi,fi->f", n, P.mean(axis=1) - cc) > 0), b
        # faces are planar quads: area = |n1| / 2 + |n2| / 2 over the two triangles
        n2 = np.cross(P[:, 3] - P[:, 2], P[:, 1] - P[:, 2])
        area = 0.5 * (np.linalg.norm(n, axis=1) + np.linalg.norm(n2, axis=1))
        # faces tile the bounding surface exactly (round-off only)
        assert area.sum() == pytest.approx(area_expected[b], rel=1e-10), b


def test_material_ids_consistent_with_regions(coarse):
    g = coarse.geometry
    for r, mat in REGION_MATERIAL.items():
        sel = coarse.region == r
        assert sel.any(), r
        assert np.all(coarse.material[sel] == mat), r
    c = coarse.points[coarse.cells].mean(axis=1)
    sub = coarse.material == MaterialId.SUBGRADE
    assert np.all(c[sub, 1] < g.formation_y) and np.all(c[~sub, 1] > g.formation_y)
    crib = coarse.region == Region.CRIB
    assert np.all(c[crib, 1] > -g.sleeper_height)
    dist_to_sleeper = np.abs(c[crib, 0, None] - g.sleeper_x[None, :]).min(axis=1)
    assert np.all(dist_to_sleeper > g.sleeper_width / 2)
    assert np.all(np.abs(c[coarse.region == Region.SHOULDER, 2]) > g.sleeper_length / 2)


def test_without_cribs_the_crib_volume_is_void():
    with_c = build_track_mesh(preset_geometry("coarse"), preset_options("coarse"))
    no_c = build_track_mesh(preset_geometry("coarse", cribs=False), preset_options("coarse"))
    g = with_c.geometry
    assert not np.any(no_c.region == Region.CRIB)
    crib_vol = (
        g.n_sleepers * (g.sleeper_spacing - g.sleeper_width) * g.sleeper_length * (g.sleeper_height)
    )
    dv = _volumes(with_c.points, with_c.cells).sum() - _volumes(no_c.points, no_c.cells).sum()
    assert dv == pytest.approx(crib_vol, rel=1e-10)  # round-off only


def test_rail_seat_nodes(coarse):
    g = coarse.geometry
    for s in (0, g.n_sleepers - 1):
        for rail, zr in zip((Rail.LEFT, Rail.RIGHT), coarse.rail_z, strict=True):
            nodes = coarse.rail_seat_nodes(s, rail)
            p = coarse.points
            brute = np.flatnonzero(
                (np.abs(p[:, 1]) < TOL)
                & (np.abs(p[:, 0] - g.sleeper_x[s]) <= g.sleeper_width / 2 + TOL)
                & (np.abs(p[:, 2] - zr) <= g.rail_seat_width / 2 + TOL)
            )
            assert np.array_equal(nodes, brute)
            assert np.array_equal(coarse.rail_seats(rail)[s], nodes)
            assert nodes.size >= 9  # at least 3 x 3 nodes under a seat
            centre = np.abs(p[nodes] - [g.sleeper_x[s], 0.0, zr]).sum(axis=1).min()
            assert centre < TOL  # a node right under the rail centre
    assert np.allclose(coarse.rail_z, [-0.75, 0.75])  # paper's l = 0.75 m
    with pytest.raises(FemError):
        coarse.rail_seat_nodes(g.n_sleepers, Rail.LEFT)


def test_materials_table():
    p = NGUYEN2014_TRACK
    mats = Materials.from_params()
    assert mats[MaterialId.SLEEPER].solid.E == p.sleeper_modulus
    assert mats[MaterialId.BALLAST].solid.E == p.ballast_modulus
    assert mats[MaterialId.SUBGRADE].solid.density == p.subgrade_density
    assert not mats[MaterialId.SLEEPER].damped
    assert mats[MaterialId.BALLAST].damping.alpha == p.rayleigh_alpha == 23.445
    assert mats[MaterialId.SUBGRADE].damping.beta == p.rayleigh_beta == 9.9502e-5
    pc = mats.per_cell(np.array([1, 2, 3, 2]))
    assert np.array_equal(
        pc["density"], [p.sleeper_density, p.ballast_density, p.subgrade_density, p.ballast_density]
    )
    with pytest.raises(FemError):
        mats.per_cell(np.array([4]))


def test_invalid_inputs_raise():
    with pytest.raises(FemError):
        Track3DGeometry(length=10.0)  # not a whole number of 0.6 m bays
    with pytest.raises(FemError):
        MeshResolution(nx_crib=3)  # mid-span would not be a node plane
    with pytest.raises(FemError):
        MeshResolution(ny_sleeper=1)
    with pytest.raises(FemError):
        Track3DGeometry(half_width=2.0)  # inside the ballast toe
    with pytest.raises(FemError):
        preset_mesh("huge")


def test_cli_mesh_writes_vtu(tmp_path, capsys):
    import json

    import meshio

    from railvti.cli import main

    rc = main(["mesh", "--preset", "coarse", "--length", "3.6", "--out", str(tmp_path), "--json"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    ref = preset_mesh("coarse", length=3.6)
    assert summary["dofs"] == ref.n_dofs == 3 * ref.n_nodes
    assert summary["boundary_faces"]["bottom"] == len(ref.boundary_faces[Boundary.BOTTOM])
    back = meshio.read(tmp_path / "mesh.vtu")
    np.testing.assert_array_equal(back.cell_data["material_id"][0], ref.material)
    assert (
        main(
            ["mesh", "--preset", "coarse", "--length", "1.0", "--out", str(tmp_path), "--overwrite"]
        )
        == 2
    )
    assert "length" in capsys.readouterr().err
    assert (tmp_path / "mesh.vtu").exists()  # a failed run leaves the earlier one
    # the box options of `static`/`receptance --model 3d` write the mesh those solve
    rc = main(
        [
            "mesh",
            "--preset",
            "coarse",
            "--length",
            "3.6",
            "--subgrade-depth",
            "1.5",
            "--half-width",
            "4",
            "--out",
            str(tmp_path),
            "--json",
            "--overwrite",
        ]
    )
    assert rc == 0
    box = preset_mesh("coarse", length=3.6, subgrade_depth=1.5, half_width=4.0)
    assert json.loads(capsys.readouterr().out)["dofs"] == box.n_dofs
    pts = meshio.read(tmp_path / "mesh.vtu").points
    np.testing.assert_allclose(
        [pts[:, 1].min(), pts[:, 2].max()], [box.points[:, 1].min(), 4.0], atol=1e-12
    )
    assert box.points[:, 1].min() > ref.points[:, 1].min() + 1.0  # 1.5 m shallower


def test_grading_helpers():
    from railvti.mesh.grading import geometric_nodes, growth_for_first_size, join_segments

    x = geometric_nodes(0.0, 7.0, 3, 2.0)  # sizes 1, 2, 4
    np.testing.assert_allclose(x, [0.0, 1.0, 3.0, 7.0], rtol=0, atol=1e-14)  # round-off
    y = geometric_nodes(0.0, -7.0, 3, 2.0)  # decreasing coordinates
    np.testing.assert_allclose(y, -x, rtol=0, atol=1e-14)
    q = growth_for_first_size(7.0, 3, 1.0)
    assert q == pytest.approx(2.0, rel=1e-10)  # root of 1 + q + q^2 = 7, solver tolerance
    assert growth_for_first_size(3.0, 3, 1.0) == 1.0
    z = join_segments(np.array([0.0, 0.5, 1.0]), np.array([1.0, 2.0]))
    np.testing.assert_array_equal(z, [0.0, 0.5, 1.0, 2.0])
    with pytest.raises(FemError):
        join_segments(np.array([0.0, 1.0]), np.array([1.5, 2.0]))
    with pytest.raises(FemError):
        geometric_nodes(0.0, 1.0, 0)


def test_sleepers_share_nodes_with_ballast(coarse):
    g = coarse.geometry
    sl_nodes = np.unique(coarse.cells[coarse.region == Region.SLEEPER])
    bottom = sl_nodes[np.abs(coarse.points[sl_nodes, 1] + g.sleeper_height) < TOL]
    bed_nodes = np.unique(coarse.cells[coarse.region == Region.BALLAST])
    crib_nodes = np.unique(coarse.cells[coarse.region == Region.CRIB])
    assert bottom.size > 0 and np.isin(bottom, bed_nodes).all()  # perfect contact underneath
    side = sl_nodes[np.abs(coarse.points[sl_nodes, 1]) > TOL]  # sleeper side faces touch cribs
    assert np.isin(sl_nodes, crib_nodes).any() and side.size > 0


def test_fine_preset_is_a_nested_refinement_of_default():
    # every default node is a fine node: the fine mesh splits each default element in
    # two in each direction (graded ones included), so default -> fine is a refinement
    from scipy.spatial import cKDTree

    d = preset_mesh("default", length=1.2)
    f = preset_mesh("fine", length=1.2)
    assert f.n_cells == 8 * d.n_cells
    dist, _ = cKDTree(f.points).query(d.points)
    assert dist.max() < 1e-9  # coordinates from the same formulas: round-off only


def test_subgrade_growth_grades_the_layers_on_its_own():
    # layer heights grow downwards by subgrade_growth, the cross-section keeps growth
    o = dataclasses.replace(preset_options("coarse"), ny_subgrade=4, subgrade_growth=1.2)
    m = build_track_mesh(preset_geometry("coarse", length=1.2), o)
    g = m.geometry
    y = np.unique(np.round(m.points[m.points[:, 1] <= g.formation_y + 1e-9, 1], 9))[::-1]
    h = -np.diff(y)
    np.testing.assert_allclose(h[1:] / h[:-1], 1.2, rtol=1e-7)  # y rounded to 1e-9 m above
    assert h.sum() == pytest.approx(g.subgrade_depth, rel=1e-12)
    assert o.refined().subgrade_growth == pytest.approx(np.sqrt(1.2), rel=1e-15)
    with pytest.raises(FemError, match="subgrade_growth"):
        dataclasses.replace(o, subgrade_growth=0.9)


def test_seat_weights_are_tributary_areas(coarse):
    """The railpad spread: each seat node carries the seat area around it (sum 1 per seat),
    so the pad's resultant acts at the seat centre; checked against a hand-computed grid."""
    from railvti.track.track3d import _seat_weights

    seats = coarse.rail_seats(Rail.LEFT)
    w = _seat_weights(coarse.points, seats)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=1e-14)
    p = coarse.points[seats]
    centre = np.column_stack(
        [coarse.sleeper_x, np.zeros(len(seats)), np.full(len(seats), coarse.rail_z[0])]
    )
    np.testing.assert_allclose(np.einsum("sn,snk->sk", w, p), centre, atol=1e-12)
    # a 3 x 3 grid of unit spacing: corners 1/16, edges 1/8, centre 1/4
    g = np.array([[x, 0.0, z] for x in (0.0, 1.0, 2.0) for z in (0.0, 1.0, 2.0)])
    wg = _seat_weights(g, np.arange(9)[None, :])[0].reshape(3, 3)
    np.testing.assert_allclose(wg, np.outer([1, 2, 1], [1, 2, 1]) / 16, rtol=1e-14)
