"""VTK writers (mesh/vtkio.py): .vtu round trip, .pvd collection, off-screen PNG."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from railvti.fem.errors import FemError
from railvti.mesh.trackmesh import preset_mesh
from railvti.mesh.vtkio import PVDWriter, field_name, render_mesh_png, write_vtu


@pytest.fixture(scope="module")
def coarse():
    return preset_mesh("coarse")


def _block(mesh: meshio.Mesh, ctype: str) -> tuple[int, np.ndarray]:
    for i, b in enumerate(mesh.cells):
        if b.type == ctype:
            return i, b.data
    raise AssertionError(f"no {ctype} block")


def test_field_name_carries_unit():
    assert field_name("displacement", "m") == "displacement_m"
    assert field_name("velocity", "m/s") == "velocity_m_s"
    assert field_name("material_id") == "material_id"


def test_vtu_round_trip_hex_and_lines(coarse, tmp_path):
    rng = np.random.default_rng(0)
    u = rng.standard_normal((coarse.n_nodes, 3))
    # rail line elements along the first rail-seat row, as a mixed block list
    rail_nodes = np.arange(10)
    lines = np.column_stack([rail_nodes[:-1], rail_nodes[1:]])
    stress = rng.standard_normal(coarse.n_cells)
    path = write_vtu(
        tmp_path / "sub" / "mesh.vtu",
        coarse.points,
        [("hexahedron", coarse.cells), ("line", lines)],
        cell_data={
            "material_id": [coarse.material, np.zeros(len(lines), dtype=np.int32)],
            "stress_Pa": [stress, np.ones(len(lines))],
        },
        point_data={"displacement_m": u},
    )
    back = meshio.read(path)
    # binary float64 storage: the round trip is bit exact
    np.testing.assert_array_equal(back.points, coarse.points)
    ih, hexes = _block(back, "hexahedron")
    il, lin = _block(back, "line")
    np.testing.assert_array_equal(hexes, coarse.cells)
    np.testing.assert_array_equal(lin, lines)
    np.testing.assert_array_equal(back.point_data["displacement_m"], u)
    np.testing.assert_array_equal(back.cell_data["material_id"][ih], coarse.material)
    np.testing.assert_array_equal(back.cell_data["stress_Pa"][ih], stress)
    np.testing.assert_array_equal(back.cell_data["stress_Pa"][il], np.ones(len(lines)))


def test_vtu_single_block_array_and_bad_input(coarse, tmp_path):
    p = write_vtu(tmp_path / "m.vtu", coarse.points, coarse.cells, coarse.cell_data())
    back = meshio.read(p)
    np.testing.assert_array_equal(back.cell_data["region_id"][0], coarse.region)
    with pytest.raises(FemError):
        write_vtu(tmp_path / "x.vtu", coarse.points, coarse.cells, {"a": np.zeros(3)})
    with pytest.raises(FemError):
        write_vtu(tmp_path / "x.vtu", coarse.points, [("hexahedron", coarse.cells[:, :4])])
    with pytest.raises(FemError):
        write_vtu(tmp_path / "x.vtu", coarse.points[:10], coarse.cells)


def test_pvd_time_series(coarse, tmp_path):
    times = [0.0, 1e-4, 2.5e-4]
    pvd = tmp_path / "out" / "run.pvd"
    with PVDWriter(pvd, coarse.points, coarse.cells, coarse.cell_data()) as w:
        for k, t in enumerate(times):
            w.write(t, point_data={"displacement_m": np.full((coarse.n_nodes, 3), float(k))})
        with pytest.raises(FemError):
            w.write(times[-1])  # times must increase
    root = ET.parse(pvd).getroot()
    assert root.tag == "VTKFile" and root.get("type") == "Collection"
    ds = root.find("Collection").findall("DataSet")
    assert [float(d.get("timestep")) for d in ds] == times  # repr() round-trips floats exactly
    for k, d in enumerate(ds):
        step = meshio.read(pvd.parent / d.get("file"))
        assert np.all(step.point_data["displacement_m"] == k)
        np.testing.assert_array_equal(step.cell_data["material_id"][0], coarse.material)


def test_render_png_is_not_blank(coarse, tmp_path):
    pytest.importorskip("pyvista", reason="pyvista (extra 'viz') not installed")
    import matplotlib.image as mpimg

    path = render_mesh_png(coarse, tmp_path / "mesh.png", window_size=(480, 320))
    img = mpimg.imread(path)
    assert img.shape[:2] == (320, 480)
    colours = np.unique((img[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    # a blank or failed render is one colour; material colours + shading give many
    assert colours.shape[0] > 10


def test_render_deformed_box_differs_from_undeformed(tmp_path):
    pytest.importorskip("pyvista", reason="pyvista (extra 'viz') not installed")
    import matplotlib.image as mpimg
    from boxmesh import box_mesh
    from railvti.mesh.vtkio import render_deformed_png

    nodes, conn = box_mesh(4, 2, 2, 2.0, 1.0, 1.0)
    # cantilever-like bending: vertical deflection growing with x^2
    u = np.zeros_like(nodes)
    u[:, 1] = -0.05 * nodes[:, 0] ** 2
    size = (320, 240)
    p0, s0 = render_deformed_png(
        nodes, conn, 0 * u, tmp_path / "u0.png", window_size=size, scalars="displacement_y_m"
    )
    p1, s1 = render_deformed_png(
        nodes, conn, u, tmp_path / "u1.png", window_size=size, scalars="displacement_y_m"
    )
    assert s0 == 1.0  # zero field: unit scale
    # automatic scale: max displacement drawn as 10 % of the box diagonal
    diag = np.linalg.norm(nodes.max(0) - nodes.min(0))
    assert s1 * np.abs(u).max() == pytest.approx(0.1 * diag, rel=1e-12)  # float round-off
    a0, a1 = (mpimg.imread(p)[..., :3] for p in (p0, p1))
    assert a0.shape[:2] == a1.shape[:2] == (size[1], size[0])
    for img in (a0, a1):
        # a blank or failed render is one colour; shading + colour map give many
        assert np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0).shape[0] > 10
    # the deformed shape moves pixels: a clear fraction of the image changes
    changed = np.any(np.abs(a1 - a0) > 0.1, axis=-1).mean()
    assert changed > 0.01
    with pytest.raises(FemError):
        render_deformed_png(nodes, conn, u[:-1], tmp_path / "bad.png")
