"""VTK output: ``.vtu`` files (meshio), ``.pvd`` time series, off-screen PNG.

Field names carry their SI unit after an underscore, e.g. ``displacement_m``,
``velocity_m_s``, ``stress_Pa``; dimensionless ids have no unit
(``material_id``, ``region_id``). :func:`field_name` builds such names.

Cells are given either as one ``(E, 8)`` array of hexahedra (VTK node order)
or as a list of blocks ``(cell_type, (E_i, k) array)`` with meshio type names,
e.g. ``[("hexahedron", hexes), ("line", rail_segments)]``. Cell data then holds
one array per block (a single array is accepted when there is one block).
"""

from __future__ import annotations

import logging
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from railvti.fem.errors import FemError

from railvti.atomic import atomic_file

__all__ = [
    "field_name",
    "cell_blocks",
    "write_vtu",
    "PVDWriter",
    "render_mesh_png",
    "render_deformed_png",
    "render_frames_png",
]

logger = logging.getLogger(__name__)

#: nodes per cell of the supported meshio cell types
_NODES_PER_CELL = {
    "vertex": 1,
    "line": 2,
    "triangle": 3,
    "quad": 4,
    "tetra": 4,
    "hexahedron": 8,
    "wedge": 6,
}

CellsLike = np.ndarray | Sequence[tuple[str, np.ndarray]]


def field_name(quantity: str, unit: str | None = None) -> str:
    """``quantity_unit`` with ``/`` in the unit replaced by ``_`` (``m/s`` -> ``m_s``)."""
    if unit is None or unit == "":
        return quantity
    return f"{quantity}_{unit.replace('/', '_').replace(' ', '')}"


def cell_blocks(cells: CellsLike) -> list[tuple[str, np.ndarray]]:
    """Normalise ``cells`` to a list of ``(meshio type, int array (E_i, k))`` blocks."""
    if isinstance(cells, np.ndarray):
        blocks = [("hexahedron", cells)]
    else:
        blocks = list(cells)
    out = []
    for item in blocks:
        try:
            ctype, data = item
        except (TypeError, ValueError):
            raise FemError(f"cell block must be (type, array), got {item!r}") from None
        if ctype not in _NODES_PER_CELL:
            raise FemError(f"unsupported cell type {ctype!r}; use one of {sorted(_NODES_PER_CELL)}")
        data = np.asarray(data)
        k = _NODES_PER_CELL[ctype]
        if data.ndim != 2 or data.shape[1] != k or not np.issubdtype(data.dtype, np.integer):
            raise FemError(f"{ctype} block needs an integer (E, {k}) array, got {data.shape}")
        out.append((ctype, data.astype(np.int64, copy=False)))
    if not out:
        raise FemError("no cell blocks")
    return out


def _cell_data_lists(
    cell_data: Mapping[str, np.ndarray | Sequence[np.ndarray]] | None,
    blocks: list[tuple[str, np.ndarray]],
) -> dict[str, list[np.ndarray]]:
    out: dict[str, list[np.ndarray]] = {}
    for name, value in (cell_data or {}).items():
        arrays = [value] if len(blocks) == 1 and isinstance(value, np.ndarray) else list(value)
        if len(arrays) != len(blocks):
            raise FemError(f"cell data {name!r}: need one array per cell block ({len(blocks)})")
        arrays = [np.asarray(a) for a in arrays]
        for a, (ctype, c) in zip(arrays, blocks, strict=True):
            if a.shape[0] != c.shape[0]:
                raise FemError(
                    f"cell data {name!r}: {a.shape[0]} values for {c.shape[0]} {ctype} cells"
                )
        out[name] = arrays
    return out


def _mesh(points, cells, cell_data, point_data):
    import meshio

    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise FemError(f"points must be (N, 3), got {points.shape}")
    blocks = cell_blocks(cells)
    n = points.shape[0]
    for ctype, c in blocks:
        if c.size and (c.min() < 0 or c.max() >= n):
            raise FemError(f"{ctype} cells refer to nodes outside [0, {n})")
    pdata = {}
    for name, value in (point_data or {}).items():
        a = np.asarray(value)
        if a.shape[0] != n:
            raise FemError(f"point data {name!r}: {a.shape[0]} values for {n} points")
        pdata[name] = a
    return meshio.Mesh(
        points,
        [meshio.CellBlock(t, c) for t, c in blocks],
        point_data=pdata,
        cell_data=_cell_data_lists(cell_data, blocks),
    )


def write_vtu(
    path: str | os.PathLike,
    points: np.ndarray,
    cells: CellsLike,
    cell_data: Mapping[str, np.ndarray | Sequence[np.ndarray]] | None = None,
    point_data: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Write an unstructured grid to a binary, zlib-compressed ``.vtu`` file.

    Parameters
    ----------
    path : path-like
        Output file; parent directories are created.
    points : ndarray, shape (N, 3)
        Node coordinates (m).
    cells : ndarray (E, 8) or list of (str, ndarray)
        Hexahedra, or blocks such as ``[("hexahedron", H), ("line", L)]``.
    cell_data : mapping, optional
        Name -> array (one block) or list of arrays, one per block, each with a
        leading axis of that block's cell count.
    point_data : mapping, optional
        Name -> array with leading axis N (e.g. ``displacement_m`` of shape (N, 3)).

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh = _mesh(points, cells, cell_data, point_data)
    mesh.write(path, file_format="vtu", binary=True, compression="zlib")
    logger.debug("wrote %s (%d points)", path, mesh.points.shape[0])
    return path


class PVDWriter:
    """Time series as a ParaView ``.pvd`` collection of ``.vtu`` files.

    The mesh (points, cells, static cell data) is fixed at construction; each
    :meth:`write` adds one step ``<stem>_<step>.vtu`` beside the ``.pvd``. The
    collection file is rewritten after every step, so an interrupted run leaves
    a readable series.

    Parameters
    ----------
    path : path-like
        The ``.pvd`` file; its stem names the step files.
    points, cells, cell_data :
        As for :func:`write_vtu`; ``cell_data`` is written with every step.

    Examples
    --------
    >>> with PVDWriter(out / "run.pvd", mesh.points, mesh.cells) as w:  # doctest: +SKIP
    ...     w.write(0.0, point_data={"displacement_m": u})
    """

    def __init__(
        self,
        path: str | os.PathLike,
        points: np.ndarray,
        cells: CellsLike,
        cell_data: Mapping[str, np.ndarray | Sequence[np.ndarray]] | None = None,
    ) -> None:
        self.path = Path(path)
        if self.path.suffix != ".pvd":
            raise FemError(f"PVD file name must end in .pvd, got {self.path.name}")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._points = np.asarray(points, dtype=float)
        self._cells = cell_blocks(cells)
        self._cell_data = dict(cell_data or {})
        self.steps: list[tuple[float, str]] = []

    def write(
        self,
        time: float,
        point_data: Mapping[str, np.ndarray] | None = None,
        cell_data: Mapping[str, np.ndarray | Sequence[np.ndarray]] | None = None,
    ) -> Path:
        """Write one step at ``time`` (s); returns the ``.vtu`` path."""
        time = float(time)
        if not math.isfinite(time):
            raise FemError(f"time must be finite, got {time}")
        if self.steps and time <= self.steps[-1][0]:
            raise FemError(f"times must increase: {time} after {self.steps[-1][0]}")
        name = f"{self.path.stem}_{len(self.steps):06d}.vtu"
        data = dict(self._cell_data)
        data.update(cell_data or {})
        out = write_vtu(self.path.parent / name, self._points, self._cells, data, point_data)
        self.steps.append((time, name))
        self._write_collection()
        return out

    def _write_collection(self) -> None:
        root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
        coll = ET.SubElement(root, "Collection")
        for t, name in self.steps:
            ET.SubElement(coll, "DataSet", timestep=repr(t), group="", part="0", file=name)
        ET.indent(root)
        # rewritten at every frame: a reader (ParaView, a resumed run) and a kill
        # find the previous collection or the new one, whole
        with atomic_file(self.path, "wb") as fh:
            ET.ElementTree(root).write(fh, encoding="utf-8", xml_declaration=True)

    def close(self) -> None:
        """Write the collection (also for an empty series)."""
        self._write_collection()

    def __enter__(self) -> PVDWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _pyvista():
    """Import pyvista, asking VTK for EGL when there is no X display (see render_mesh_png)."""
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    return pv


def _hex_grid(pv, points, cells):
    """pyvista UnstructuredGrid of hexahedra (VTK node order)."""
    cells = np.asarray(cells, dtype=np.int64)
    if cells.ndim != 2 or cells.shape[1] != 8:
        raise FemError(f"cells must be an (E, 8) hexahedron array, got {cells.shape}")
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise FemError(f"points must be (N, 3), got {points.shape}")
    if cells.size and (cells.min() < 0 or cells.max() >= points.shape[0]):
        raise FemError(f"cells refer to nodes outside [0, {points.shape[0]})")
    conn = np.hstack([np.full((cells.shape[0], 1), 8), cells]).ravel()
    ctype = np.full(cells.shape[0], pv.CellType.HEXAHEDRON, dtype=np.uint8)
    return pv.UnstructuredGrid(conn, ctype, points)


def _render(path: str | os.PathLike, window_size: tuple[int, int], meshes: Sequence) -> Path:
    """Draw ``meshes``, each ``(grid, arguments of add_mesh)``, off screen and write the
    PNG ``path`` (its folder created); the plotter is closed whatever happens."""
    pv = _pyvista()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    try:
        for grid, kw in meshes:
            plotter.add_mesh(grid, **kw)
        # y is up in the track frame; look from the start end, above the right side
        plotter.view_vector((-1.0, 0.9, 1.4), viewup=(0.0, 1.0, 0.0))
        plotter.reset_camera()
        plotter.camera.zoom(1.2)
        plotter.screenshot(str(path))
    finally:
        plotter.close()
    return path


def render_mesh_png(
    mesh,
    path: str | os.PathLike,
    scalars: str = "material_id",
    window_size: tuple[int, int] = (1600, 900),
    show_edges: bool = True,
) -> Path:
    """Render a mesh off-screen to a PNG with pyvista.

    Parameters
    ----------
    mesh : TrackMesh3D or object with ``points``, ``cells`` and ``cell_data()``
    path : path-like
        PNG file to write.
    scalars : str
        Cell array to colour by (``material_id`` or ``region_id``).
    window_size : (int, int)
        Image size in pixels.
    show_edges : bool
        Draw element edges.

    Returns
    -------
    Path

    Notes
    -----
    Off-screen rendering needs an OpenGL context without a display. The VTK
    wheels (>= 9.4) fall back to EGL (Mesa, surfaceless) when there is no X
    server; without ``DISPLAY`` this function asks for EGL directly
    (``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``) to skip the failing X
    attempt. With an older, X-only VTK start an X server first, e.g.
    ``pyvista.start_xvfb()``.
    """
    grid = _hex_grid(_pyvista(), mesh.points, mesh.cells)
    for name, arr in mesh.cell_data().items():
        grid.cell_data[name] = np.asarray(arr)
    style = dict(
        scalars=scalars,
        show_edges=show_edges,
        cmap="viridis",
        categories=True,
        show_scalar_bar=True,
    )
    return _render(path, window_size, [(grid, style)])


def _displacement_fields(
    points: np.ndarray, displacement
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The real part of ``displacement`` (N, 3) and its point arrays (magnitude and
    components, m); refused unless finite and shaped as ``points``."""
    u = np.real(np.asarray(displacement))
    if u.shape != points.shape:
        raise FemError(f"displacement must have the shape of points {points.shape}, got {u.shape}")
    if not np.all(np.isfinite(u)):
        raise FemError("displacement must be finite")
    return u, {
        "displacement_magnitude_m": np.linalg.norm(u, axis=1),
        "displacement_x_m": u[:, 0],
        "displacement_y_m": u[:, 1],
        "displacement_z_m": u[:, 2],
    }


def _magnification(points: np.ndarray, magnitude: np.ndarray, scale: float | None) -> float:
    """``scale``, or by default the factor that draws the largest displacement as 10 %
    of the bounding box's diagonal (1 for a zero field); refused unless finite."""
    if scale is None:
        umax = float(magnitude.max(initial=0.0))
        diag = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))
        scale = 0.1 * diag / umax if umax > 0 else 1.0
    scale = float(scale)
    if not math.isfinite(scale):
        raise FemError(f"scale must be finite, got {scale}")
    return scale


def render_deformed_png(
    points: np.ndarray,
    cells: np.ndarray,
    displacement: np.ndarray,
    path: str | os.PathLike,
    scale: float | None = None,
    scalars: str = "displacement_magnitude_m",
    window_size: tuple[int, int] = (1600, 900),
    show_undeformed: bool = True,
) -> tuple[Path, float]:
    """Render the deformed shape of a hexahedral mesh off-screen to a PNG.

    The nodes are drawn at ``points + scale * displacement``, coloured by the
    displacement magnitude (or one component); the undeformed mesh is drawn
    as a wireframe underneath.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        Node coordinates (m).
    cells : ndarray of int, shape (E, 8)
        Hexahedra, VTK node order.
    displacement : ndarray, shape (N, 3)
        Nodal displacements (m); complex amplitudes are drawn by their real part.
    path : path-like
        PNG file to write.
    scale : float, optional
        Magnification factor. Default: the largest displacement is drawn as
        10 % of the mesh's bounding-box diagonal (1 when the field is zero).
    scalars : {"displacement_magnitude_m", "displacement_x_m", "displacement_y_m",
        "displacement_z_m"}
        Point array to colour by.
    window_size : (int, int)
        Image size in pixels.
    show_undeformed : bool
        Draw the undeformed mesh as a grey wireframe.

    Returns
    -------
    path : Path
        The written file.
    scale : float
        The magnification used.

    Notes
    -----
    Needs pyvista (extra ``viz``); off-screen context as for :func:`render_mesh_png`.
    """
    points = np.asarray(points, dtype=float)
    u, fields = _displacement_fields(points, displacement)
    if scalars not in fields:
        raise FemError(f"unknown scalars {scalars!r}; use one of {sorted(fields)}")
    scale = _magnification(points, fields["displacement_magnitude_m"], scale)
    pv = _pyvista()
    grid = _hex_grid(pv, points + scale * u, cells)
    for name, arr in fields.items():
        grid.point_data[name] = arr
    meshes = []
    if show_undeformed:
        wireframe = dict(style="wireframe", color="grey", opacity=0.4)
        meshes.append((_hex_grid(pv, points, cells), wireframe))
    bar = {"title": f"{scalars} (x{scale:.3g})"}
    meshes.append(
        (grid, dict(scalars=scalars, cmap="viridis", show_edges=True, scalar_bar_args=bar))
    )
    path = _render(path, window_size, meshes)
    logger.debug("rendered %s (scale %.3g)", path, scale)
    return path, scale


def render_frames_png(
    vtus,
    path: str | os.PathLike,
    field: str = "displacement_m",
    window_size: tuple[int, int] = (1600, 900),
) -> Path:
    """Render ``.vtu`` frames of one instant together, off screen, to a PNG.

    Each file is drawn at its points plus its point field ``field`` at true scale
    (a vehicle's boxes then stand where they have travelled to), coloured by the
    vertical component of ``field``; see :func:`render_mesh_png` for the
    off-screen set-up.

    Parameters
    ----------
    vtus : sequence of path-like
        ``.vtu`` files (e.g. ``track_000010.vtu`` and ``vehicle_000010.vtu``).
    path : path-like
        PNG file to write.
    field : str
        Point field of displacements (m), shape (N, 3).
    window_size : (int, int)
        Image size in pixels.
    """
    pv = _pyvista()
    style = dict(scalars="vertical_m", cmap="viridis", show_edges=False, show_scalar_bar=False)
    meshes = []
    for vtu in vtus:
        grid = pv.read(str(vtu))
        d = np.asarray(grid.point_data[field])
        grid.points = np.asarray(grid.points) + d
        grid.point_data["vertical_m"] = d[:, 1]
        meshes.append((grid, style))
    return _render(path, window_size, meshes)
