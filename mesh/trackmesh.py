"""Structured, graded hexahedral mesh of the 3D ballasted track (paper's Fig. 4).

Coordinates (m)
---------------
* ``x`` along the track, ``0 <= x <= length``; ``x = 0`` and ``x = length`` are
  mid-spans, sleeper ``b`` is centred at ``x = (b + 1/2) sleeper_spacing``.
* ``y`` vertical, up (the paper's Y); ``y = 0`` is the sleeper top surface
  (also the ballast top when the cribs are filled).
* ``z`` lateral, ``z = 0`` on the track centre line; ``(x, y, z)`` is
  right-handed, so looking in ``+x`` the ``+z`` side is on the right.

Layers, from the top: sleepers (``-h_s <= y <= 0``) with ballast cribs between
them and shoulders beyond their ends, the ballast bed (``h_b = 0.4 m`` under the
sleepers, Table 3) with 1:``slope`` side slopes, and the subgrade, a box of
``subgrade_depth`` by ``2 half_width`` whose outer faces are meant to carry
infinite elements. Sleepers share nodes with the ballast (perfect contact, as in
the paper).

Defaults and their sources
--------------------------
* Sleeper 2.6 m long (a usual monoblock high-speed sleeper length), underside
  width ``l_b = 0.3 m`` (Table 3), prismatic, with a height chosen so that its
  mass equals two half-sleeper masses of Table 3 at ``rho_s = 2400 kg/m^3``:
  ``h_s = 2 m_t / (rho_s L_s l_b) = 320 / (2400 * 2.6 * 0.3) = 0.1709 m``.
* Shoulder 0.5 m beyond the sleeper ends and side slopes 1:1.5 (vertical :
  horizontal), typical of ballasted high-speed lines (UIC Code 719R and the
  Spanish/European practice quote shoulders of 0.5-0.6 m and 1:1.5 slopes).
* Rails: standard gauge 1.435 m is measured 14 mm below the head top between the
  inner head faces; for a UIC60 head (72 mm wide) the rail centre distance is
  about 1.435 + 0.072 = 1.507 m, i.e. ~1.5 m, which matches the paper's half
  distance ``l = 0.75 m``. Rail centres are at ``z = -0.75`` (LEFT) and
  ``z = +0.75`` (RIGHT); the rail seat (railpad) is 0.15 m wide laterally (the
  UIC60 foot width) and spans the sleeper width lengthwise.
* Subgrade 3 m deep and 5 m half-width: at the first track resonance (74 Hz,
  Fig. 5b) the subgrade shear wavelength is ``c_s / f ~ 1.9 m``
  (``c_s = sqrt(E_f / (2 (1 + nu) rho_f)) ~ 139 m/s``), so the box is more than
  one wavelength deep and wide beyond the ballast toe; the remaining far field is
  left to the infinite elements of the outer faces, as in the paper.

Material ids
------------
Cells carry a :class:`MaterialId` (sleeper, ballast, subgrade) and a finer
:class:`Region`; what each material *is* (moduli, densities, damping) belongs
to the track model (:mod:`railvti.track.materials`), not to the mesh.
Geometry defaults are Table 3's (90 m, l_s = 0.6 m, l_b = 0.3 m, h_b = 0.4 m,
2 m_t = 320 kg at rho_s = 2400 kg/m^3); a run's mesh takes them from its track
parameters (:meth:`railvti.config.Track3DOptions.build_mesh`).

Mesh
----
Node planes in ``x`` at every sleeper edge, sleeper centre and mid-span (so at
least 4 elements per sleeper bay). The cross-section (``y, z``) is a structured
grid graded geometrically towards the outer boundaries; on the side slopes the
node columns between the sleeper end and the slope are moved onto the slope
(sloped node positions, structured topology).

The ``default`` preset spends its nodes where the receptance is sensitive
(measured with ``railvti convergence``, ``docs/receptance3d.md``):

* along x, 4 elements across a sleeper and 4 across a crib (0.075 m planes, rail
  nodes every 0.075 m): with 2 + 2 the pinned-pinned resonance sits 0.7 % high
  and the curve above 800 Hz differs from the refined mesh by up to 100 % on the
  flanks of that sharp peak; with 4 + 4 it is within 1 %;
* the subgrade coarser along x with depth, 0.15 / 0.3 / 0.3 / 0.6 / 0.6 m in its
  five layers (``subgrade_x_stride = (2, 4, 4, 8, 8)``, hanging nodes tied on
  the interfaces): the subgrade's shear waves (0.56 m at 250 Hz) do not need the
  rail supports' planes. Coarsening the top subgrade layer to 0.3 m moves the
  second resonance by +2 %, the layers below move nothing by more than 0.1 %;
* five subgrade layers graded from 0.23 m under the formation (with three, the
  top cell is 0.63 m deep and the first and second resonances moved by 8-11 % on
  refinement), one ballast layer and one element between the rail seat and the
  track centre.

Its cost on the 90 m model is 247 881 DOFs (40 050 of them tied), nnz(L) 78 M
for the HHT matrix, less than the extruded 2 + 2 mesh (92 M). ``fine`` splits
every ``default`` element in two in each direction
(:meth:`MeshResolution.refined`).
"""

from __future__ import annotations

import enum
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from railvti.fem.elements.hex8 import HEX8_FACES, HEX8_NODES_REF
from railvti.fem.errors import FemError

from .grading import geometric_nodes, join_segments, uniform_nodes

__all__ = [
    "MaterialId",
    "Region",
    "REGION_MATERIAL",
    "Boundary",
    "Rail",
    "Track3DGeometry",
    "MeshResolution",
    "MeshPreset",
    "preset_geometry",
    "preset_options",
    "TrackMesh3D",
    "build_track_mesh",
    "preset_mesh",
    "HEX_FACE_LOCAL_NODES",
]

logger = logging.getLogger(__name__)


class MaterialId(enum.IntEnum):
    """Material ids carried by the cells."""

    SLEEPER = 1
    BALLAST = 2
    SUBGRADE = 3


class Region(enum.IntEnum):
    """Region ids carried by the cells (finer than the materials)."""

    SLEEPER = 1
    #: ballast bed under the sleepers' lateral extent, below the sleeper bottom
    BALLAST = 2
    #: ballast between sleepers, from the sleeper bottom to the sleeper top
    CRIB = 3
    #: ballast beyond the sleeper ends (shoulder and side slope), full height
    SHOULDER = 4
    SUBGRADE = 5


#: material of each region
REGION_MATERIAL: Mapping[Region, MaterialId] = MappingProxyType(
    {
        Region.SLEEPER: MaterialId.SLEEPER,
        Region.BALLAST: MaterialId.BALLAST,
        Region.CRIB: MaterialId.BALLAST,
        Region.SHOULDER: MaterialId.BALLAST,
        Region.SUBGRADE: MaterialId.SUBGRADE,
    }
)


class Boundary(enum.Enum):
    """Outer faces of the model (candidates for infinite elements)."""

    LEFT_SIDE = "left_side"  # z = -half_width
    RIGHT_SIDE = "right_side"  # z = +half_width
    BOTTOM = "bottom"  # y = -(h_s + h_b + subgrade_depth)
    START_END = "start_end"  # x = 0
    FINISH_END = "finish_end"  # x = length


class Rail(enum.Enum):
    """The two rails; LEFT at ``z < 0``, RIGHT at ``z > 0``."""

    LEFT = -1
    RIGHT = 1


#: local node ids (VTK hexahedron order) of each boundary face, ordered so that
#: ``(p[b] - p[a]) x (p[d] - p[a])`` points out of the cell: the faces of
#: :data:`railvti.fem.elements.hex8.HEX8_FACES` that the mesh axes (x along the track,
#: y up, z lateral = the reference xi, eta, zeta) put on each boundary
HEX_FACE_LOCAL_NODES: Mapping[Boundary, tuple[int, ...]] = MappingProxyType(
    {
        b: tuple(int(i) for i in HEX8_FACES[k])
        for b, k in (
            (Boundary.LEFT_SIDE, 0),  # zeta = -1 face, normal -z
            (Boundary.RIGHT_SIDE, 1),  # zeta = +1, normal +z
            (Boundary.BOTTOM, 2),  # eta = -1, normal -y
            (Boundary.START_END, 5),  # xi = -1, normal -x
            (Boundary.FINISH_END, 3),
        )  # xi = +1, normal +x
    }
)


# --------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class Track3DGeometry:
    """Dimensions of the 3D ballasted track (m, kg, kg/m^3).

    Attributes
    ----------
    length : float
        Model length; an integer multiple of ``sleeper_spacing``.
    sleeper_spacing : float
        l_s (Table 3).
    sleeper_length : float
        Sleeper length across the track.
    sleeper_width : float
        Underside width l_b (Table 3); the sleeper is prismatic.
    sleeper_mass : float
        Mass of one whole sleeper (2 m_t of Table 3).
    sleeper_density : float
        rho_s (Table 3); with the mass it fixes :attr:`sleeper_height`.
    ballast_depth : float
        h_b, ballast thickness under the sleepers (Table 3).
    cribs : bool
        Fill the spaces between sleepers with ballast up to the sleeper top
        (default). Without cribs those cells are left out (void); the shoulders
        keep their full height.
    shoulder_width : float
        Ballast top beyond the sleeper ends.
    slope : float
        Side slope, horizontal run per unit rise (1:1.5 -> 1.5).
    subgrade_depth : float
        Subgrade thickness below the ballast.
    half_width : float
        Lateral extent of the subgrade from the track centre.
    rail_centre_distance : float
        Lateral distance of the two rail centres (2 l of the paper).
    rail_seat_width : float
        Lateral width of a rail seat (railpad), centred on the rail.
    """

    length: float = 90.0
    sleeper_spacing: float = 0.6
    sleeper_length: float = 2.6
    sleeper_width: float = 0.3
    sleeper_mass: float = 320.0
    sleeper_density: float = 2400.0
    ballast_depth: float = 0.40
    cribs: bool = True
    shoulder_width: float = 0.5
    slope: float = 1.5
    subgrade_depth: float = 3.0
    half_width: float = 5.0
    rail_centre_distance: float = 1.5
    rail_seat_width: float = 0.15

    def __post_init__(self) -> None:
        for name in (
            "length",
            "sleeper_spacing",
            "sleeper_length",
            "sleeper_width",
            "sleeper_mass",
            "sleeper_density",
            "ballast_depth",
            "shoulder_width",
            "subgrade_depth",
            "half_width",
            "rail_centre_distance",
            "rail_seat_width",
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise FemError(f"Track3DGeometry.{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.slope) and self.slope >= 0):
            raise FemError(f"Track3DGeometry.slope must be >= 0, got {self.slope!r}")
        nb = self.length / self.sleeper_spacing
        if abs(nb - round(nb)) > 1e-9 * max(nb, 1.0) or round(nb) < 1:
            raise FemError(
                f"length {self.length} m is not a whole number of sleeper spacings "
                f"({self.sleeper_spacing} m)"
            )
        if self.sleeper_width >= self.sleeper_spacing:
            raise FemError("sleeper_width must be smaller than sleeper_spacing")
        seat_out = 0.5 * (self.rail_centre_distance + self.rail_seat_width)
        seat_in = 0.5 * (self.rail_centre_distance - self.rail_seat_width)
        if not (0 < seat_in and seat_out < 0.5 * self.sleeper_length):
            raise FemError("rail seats must lie on the sleeper, clear of its centre and ends")
        if self.half_width <= self.toe_z:
            raise FemError(
                f"half_width {self.half_width} m must exceed the ballast toe at {self.toe_z:.3f} m"
            )

    @property
    def sleeper_height(self) -> float:
        """h_s = sleeper_mass / (rho_s sleeper_length sleeper_width) (m); 0.1709 m by default."""
        return self.sleeper_mass / (self.sleeper_density * self.sleeper_length * self.sleeper_width)

    @property
    def n_sleepers(self) -> int:
        """Number of sleepers (= number of sleeper bays)."""
        return int(round(self.length / self.sleeper_spacing))

    @property
    def formation_y(self) -> float:
        """y of the ballast/subgrade interface, -(h_s + h_b) (m)."""
        return -(self.sleeper_height + self.ballast_depth)

    @property
    def bottom_y(self) -> float:
        """y of the model bottom (m)."""
        return self.formation_y - self.subgrade_depth

    @property
    def toe_z(self) -> float:
        """|z| of the ballast slope toe on the formation (m)."""
        return (
            0.5 * self.sleeper_length
            + self.shoulder_width
            + self.slope * (self.sleeper_height + self.ballast_depth)
        )

    @property
    def rail_z(self) -> np.ndarray:
        """Lateral rail-centre positions ``[left, right]`` (m)."""
        h = 0.5 * self.rail_centre_distance
        return np.array([-h, h])

    @property
    def sleeper_x(self) -> np.ndarray:
        """Sleeper centre lines (m), shape (n_sleepers,)."""
        return (np.arange(self.n_sleepers) + 0.5) * self.sleeper_spacing

    @property
    def mid_span_x(self) -> np.ndarray:
        """Mid-spans between sleepers, including both model ends (m), shape (n_sleepers + 1,)."""
        return np.arange(self.n_sleepers + 1) * self.sleeper_spacing


_COUNT_FIELDS = (
    "nx_sleeper",
    "nx_crib",
    "nz_centre",
    "nz_seat",
    "nz_sleeper_end",
    "nz_shoulder",
    "nz_side",
    "ny_sleeper",
    "ny_ballast",
    "ny_subgrade",
)


@dataclass(frozen=True)
class MeshResolution:
    """Mesh density: numbers of elements per geometric segment.

    The field defaults are the plainest valid mesh (2 + 2 elements per sleeper bay,
    extruded along x), the base of the tests; the ``default`` preset is
    :func:`preset_options` ``("default")`` (4 + 4 per bay, subgrade coarsened
    along x with depth), and ``fine`` its :meth:`refined`.

    Attributes
    ----------
    nx_sleeper : int
        Elements across a sleeper's width (x); even, >= 2 (centre line is a node plane).
    nx_crib : int
        Elements across a crib (x); even, >= 2 (mid-span is a node plane).
    nz_centre : int
        Elements from the track centre to the inner rail-seat edge.
    nz_seat : int
        Elements across a rail seat; even, >= 2 (rail centre is a node column).
    nz_sleeper_end : int
        Elements from the outer rail-seat edge to the sleeper end.
    nz_shoulder : int
        Elements from the sleeper end to the side slope (columns follow the slope).
    nz_side : int
        Subgrade elements from the ballast toe to the lateral boundary.
    ny_sleeper : int
        Elements through the sleeper height (>= 2).
    ny_ballast : int
        Elements through the ballast bed under the sleepers.
    ny_subgrade : int
        Elements through the subgrade.
    growth : float
        Geometric growth ratio of element sizes away from the rails (>= 1).
    subgrade_growth : float or None
        Growth ratio of the subgrade layer heights, downwards from the formation
        (>= 1); ``None`` takes ``growth``.
    subgrade_x_stride : tuple of int
        Coarsening along x of the subgrade layers, from the formation down:
        a cell of layer ``k`` spans ``subgrade_x_stride[k]`` x-intervals of the
        node planes (empty: 1 everywhere, the extruded mesh). Each entry
        divides the next (coarser with depth); the length must be
        ``ny_subgrade`` (or 0). Where a layer is coarser than the one above, the
        nodes of the finer layer in between are *hanging*: tied to the
        linear interpolation of their two neighbours along x
        (:attr:`TrackMesh3D.hanging`), which keeps the displacement continuous.
    """

    nx_sleeper: int = 2
    nx_crib: int = 2
    nz_centre: int = 1
    nz_seat: int = 2
    nz_sleeper_end: int = 1
    nz_shoulder: int = 1
    nz_side: int = 2
    ny_sleeper: int = 2
    ny_ballast: int = 1
    ny_subgrade: int = 5
    growth: float = 1.5
    subgrade_x_stride: tuple[int, ...] = ()
    subgrade_growth: float | None = None

    def refined(self) -> MeshResolution:
        """Every element split in two in each direction (a nested refinement).

        All counts are doubled and the growth ratio is replaced by its square
        root, so that each graded cell of ``self`` is split into two cells of
        the new grading: the node set of ``self`` is a subset of the new one.
        The x-strides of the subgrade are kept per (split) layer: counted in
        the doubled node planes, a coarse cell is split in two along x too.
        """
        kw = {f: 2 * getattr(self, f) for f in _COUNT_FIELDS}
        stride = tuple(s for s in self.subgrade_x_stride for _ in range(2))
        sg = None if self.subgrade_growth is None else math.sqrt(self.subgrade_growth)
        return MeshResolution(
            growth=math.sqrt(self.growth), subgrade_x_stride=stride, subgrade_growth=sg, **kw
        )

    @property
    def subgrade_ratio(self) -> float:
        """Growth ratio of the subgrade layer heights (``subgrade_growth`` or ``growth``)."""
        return self.growth if self.subgrade_growth is None else self.subgrade_growth

    @property
    def layer_x_stride(self) -> tuple[int, ...]:
        """x-stride of every subgrade layer, from the formation down (length ``ny_subgrade``)."""
        return self.subgrade_x_stride or (1,) * self.ny_subgrade

    def __post_init__(self) -> None:
        for name in _COUNT_FIELDS:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise FemError(f"MeshResolution.{name} must be an integer >= 1, got {v!r}")
        for name in ("nx_sleeper", "nx_crib", "nz_seat"):
            if getattr(self, name) % 2:
                raise FemError(f"MeshResolution.{name} must be even, got {getattr(self, name)}")
        if self.ny_sleeper < 2 or self.nx_sleeper < 2:
            raise FemError("need at least 2 elements across and through the sleeper")
        if not (math.isfinite(self.growth) and self.growth >= 1.0):
            raise FemError(f"MeshResolution.growth must be >= 1, got {self.growth!r}")
        sg = self.subgrade_growth
        if sg is not None and not (
            isinstance(sg, (int, float)) and math.isfinite(sg) and sg >= 1.0
        ):
            raise FemError(f"MeshResolution.subgrade_growth must be None or >= 1, got {sg!r}")
        st = tuple(self.subgrade_x_stride)
        object.__setattr__(self, "subgrade_x_stride", st)
        if st and len(st) != self.ny_subgrade:
            raise FemError(
                f"MeshResolution.subgrade_x_stride needs {self.ny_subgrade} "
                f"entries (one per subgrade layer) or none, got {st!r}"
            )
        if any(isinstance(v, bool) or not isinstance(v, int) or v < 1 for v in st):
            raise FemError(f"MeshResolution.subgrade_x_stride must hold integers >= 1, got {st!r}")
        if any(b % a for a, b in zip(st[:-1], st[1:], strict=False)):
            raise FemError(
                f"MeshResolution.subgrade_x_stride: each stride must divide the "
                f"next one down (coarser with depth), got {st!r}"
            )


class MeshPreset(enum.Enum):
    """Named mesh densities."""

    COARSE = "coarse"  # tests: 12 m, < 20k DOFs
    DEFAULT = "default"  # production: 90 m, ~2e5 DOFs
    FINE = "fine"  # convergence studies


#: the ``default`` preset: 4 + 4 elements per sleeper bay along x (0.075 m) in the rails'
#: supports, sleepers and ballast; the subgrade 0.15 m along x in its top layer, then
#: 0.3 m and 0.6 m below (hanging-node interfaces)
_DEFAULT_OPTIONS = MeshResolution(nx_sleeper=4, nx_crib=4, subgrade_x_stride=(2, 4, 4, 8, 8))

_PRESET_OPTIONS = {
    MeshPreset.COARSE: MeshResolution(
        nx_sleeper=2,
        nx_crib=2,
        nz_centre=1,
        nz_seat=2,
        nz_sleeper_end=1,
        nz_shoulder=1,
        nz_side=1,
        ny_sleeper=2,
        ny_ballast=1,
        ny_subgrade=2,
        growth=1.5,
    ),
    MeshPreset.DEFAULT: _DEFAULT_OPTIONS,
    # the default with every element split in two in each direction
    MeshPreset.FINE: _DEFAULT_OPTIONS.refined(),
}

_PRESET_LENGTH = {MeshPreset.COARSE: 12.0, MeshPreset.DEFAULT: 90.0, MeshPreset.FINE: 90.0}


def preset_options(preset: MeshPreset | str) -> MeshResolution:
    """Mesh options of a named preset (``coarse``, ``default``, ``fine``)."""
    return _PRESET_OPTIONS[_as_preset(preset)]


def preset_geometry(preset: MeshPreset | str, **overrides) -> Track3DGeometry:
    """Default geometry with the preset's length (coarse: 12 m, else 90 m)."""
    kw: dict[str, Any] = {"length": _PRESET_LENGTH[_as_preset(preset)]}
    kw.update({k: v for k, v in overrides.items() if v is not None})
    return Track3DGeometry(**kw)


def _as_preset(preset: MeshPreset | str) -> MeshPreset:
    try:
        return MeshPreset(preset) if not isinstance(preset, MeshPreset) else preset
    except ValueError:
        raise FemError(
            f"unknown mesh preset {preset!r}; expected one of {[p.value for p in MeshPreset]}"
        ) from None


# --------------------------------------------------------------------------- mesh


@dataclass(frozen=True, eq=False)
class TrackMesh3D:
    """Hexahedral mesh of the 3D track; the single source for solver and writers.

    Attributes
    ----------
    geometry : Track3DGeometry
    options : MeshResolution
    points : ndarray, shape (N, 3)
        Node coordinates (x, y, z) (m).
    cells : ndarray, shape (E, 8)
        Node ids in VTK_HEXAHEDRON order; local (xi, eta, zeta) = (x, y, z), so
        every Jacobian is positive.
    material : ndarray, shape (E,)
        :class:`MaterialId` value per cell.
    region : ndarray, shape (E,)
        :class:`Region` value per cell.
    x_planes : ndarray, shape (nx,)
        x of the node planes (m); a subgrade layer coarsened along x uses every
        ``subgrade_x_stride[k]``-th plane.
    boundary_faces : Mapping[Boundary, ndarray (F, 4)]
        Node ids of the outer faces; each face ``(a, b, c, d)`` is ordered
        counter-clockwise seen from outside, so ``(p_b - p_a) x (p_d - p_a)`` is
        the outward normal.
    boundary_face_cells : Mapping[Boundary, ndarray (F,)]
        Cell owning each boundary face (e.g. to pick its material).
    hanging : ndarray of int, shape (H,)
        Hanging nodes (where a subgrade layer is coarser along x than the layer
        above, :attr:`MeshResolution.subgrade_x_stride`); empty for an
        extruded mesh.
    hanging_masters : ndarray of int, shape (H, 2)
        The two nodes along x on either side of each hanging node.
    hanging_weights : ndarray, shape (H, 2)
        Linear interpolation weights: ``u[hanging] = sum_k w[:, k] u[masters[:, k]]``.
    """

    geometry: Track3DGeometry
    options: MeshResolution
    points: np.ndarray
    cells: np.ndarray
    material: np.ndarray
    region: np.ndarray
    x_planes: np.ndarray
    boundary_faces: Mapping[Boundary, np.ndarray]
    boundary_face_cells: Mapping[Boundary, np.ndarray]
    hanging: np.ndarray
    hanging_masters: np.ndarray
    hanging_weights: np.ndarray
    _rail_seats: np.ndarray = field(repr=False)

    @property
    def n_nodes(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    @property
    def n_dofs(self) -> int:
        """3 displacement DOFs per node."""
        return 3 * self.n_nodes

    @property
    def sleeper_x(self) -> np.ndarray:
        """Sleeper centre lines (m), all node planes."""
        return self.geometry.sleeper_x

    @property
    def mid_span_x(self) -> np.ndarray:
        """Mid-spans including both ends (m), all node planes."""
        return self.geometry.mid_span_x

    @property
    def rail_z(self) -> np.ndarray:
        """Rail-centre lateral positions ``[LEFT, RIGHT]`` (m)."""
        return self.geometry.rail_z

    def rail_seats(self, rail: Rail) -> np.ndarray:
        """Rail-seat node ids of every sleeper under one rail, shape (n_sleepers, n_seat).

        Row ``i`` is :meth:`rail_seat_nodes` ``(i, rail)``.
        """
        return self._rail_seats[:, 0 if Rail(rail) is Rail.LEFT else 1]

    def rail_seat_nodes(self, sleeper_index: int, rail: Rail) -> np.ndarray:
        """Node ids on the sleeper top under one rail seat (the railpad footprint).

        Parameters
        ----------
        sleeper_index : int
            0 <= sleeper_index < n_sleepers, sleeper at ``sleeper_x[sleeper_index]``.
        rail : Rail

        Returns
        -------
        ndarray of int, shape ((nx_sleeper + 1) (nz_seat + 1),)
            Sorted node ids with ``y = 0``, ``|x - x_s| <= l_b / 2`` and
            ``|z - z_rail| <= rail_seat_width / 2``.
        """
        n = self.geometry.n_sleepers
        if not (0 <= int(sleeper_index) < n):
            raise FemError(f"sleeper index {sleeper_index} out of range [0, {n})")
        return self._rail_seats[int(sleeper_index), 0 if Rail(rail) is Rail.LEFT else 1]

    def cell_data(self) -> dict[str, np.ndarray]:
        """Cell arrays for the VTK writer (dimensionless ids)."""
        return {"material_id": self.material, "region_id": self.region}

    def summary(self) -> dict[str, object]:
        """Counts for reports: nodes, cells, DOFs, hanging nodes, faces per boundary."""
        return {
            "nodes": self.n_nodes,
            "cells": self.n_cells,
            "dofs": self.n_dofs,
            "hanging_nodes": int(self.hanging.size),
            "boundary_faces": {b.value: int(f.shape[0]) for b, f in self.boundary_faces.items()},
        }


def _x_planes(g: Track3DGeometry, o: MeshResolution) -> tuple[np.ndarray, np.ndarray]:
    """Node planes along x and a per-cell flag 'inside a sleeper'."""
    s, w = g.sleeper_spacing, g.sleeper_width
    c = 0.5 * (s - w)
    bay = join_segments(
        uniform_nodes(0.0, c, o.nx_crib // 2),
        uniform_nodes(c, c + w, o.nx_sleeper),
        uniform_nodes(c + w, s, o.nx_crib // 2),
    )[:-1]
    nb = g.n_sleepers
    x = np.concatenate([(bay[None, :] + s * np.arange(nb)[:, None]).ravel(), [g.length]])
    in_bay = np.zeros(bay.size, dtype=bool)
    in_bay[o.nx_crib // 2 : o.nx_crib // 2 + o.nx_sleeper] = True
    return x, np.tile(in_bay, nb)


def _cross_section(g: Track3DGeometry, o: MeshResolution):
    """Structured (y, z) node grid of the cross-section and index landmarks."""
    q = o.growth
    zr, a, half_l = 0.5 * g.rail_centre_distance, g.rail_seat_width, 0.5 * g.sleeper_length
    z_half = join_segments(
        geometric_nodes(zr - 0.5 * a, 0.0, o.nz_centre, q)[::-1],
        uniform_nodes(zr - 0.5 * a, zr + 0.5 * a, o.nz_seat),
        geometric_nodes(zr + 0.5 * a, half_l, o.nz_sleeper_end, q),
        uniform_nodes(half_l, g.toe_z, o.nz_shoulder),
        geometric_nodes(g.toe_z, g.half_width, o.nz_side, q),
    )
    k_seat = o.nz_centre
    k_end = k_seat + o.nz_seat + o.nz_sleeper_end
    k_toe = k_end + o.nz_shoulder
    hs, yf = g.sleeper_height, g.formation_y
    # subgrade layers graded geometrically by subgrade_ratio, thinnest at the formation
    y = join_segments(
        geometric_nodes(yf, g.bottom_y, o.ny_subgrade, o.subgrade_ratio)[::-1],
        uniform_nodes(yf, -hs, o.ny_ballast),
        uniform_nodes(-hs, 0.0, o.ny_sleeper),
    )
    j_f = o.ny_subgrade
    j_sb = j_f + o.ny_ballast
    m = z_half.size - 1  # full column index of z = 0
    z = np.concatenate([-z_half[:0:-1], z_half])
    Y = np.broadcast_to(y[:, None], (y.size, z.size)).copy()
    Z = np.broadcast_to(z[None, :], (y.size, z.size)).copy()
    # sloped node positions: columns between sleeper end and toe follow the slope
    az = np.abs(z)
    cols = (az > half_l) & (az <= g.toe_z + 1e-12)
    frac = (az[cols] - half_l) / (g.toe_z - half_l)
    z_slope = half_l + g.shoulder_width + g.slope * (0.0 - y[j_f:])  # (rows above formation,)
    Z[j_f:, cols] = np.sign(z[cols]) * (half_l + frac[None, :] * (z_slope[:, None] - half_l))
    # half column index of each full cell column
    cz = np.arange(z.size - 1)
    hc = np.where(cz >= m, cz - m, m - 1 - cz)
    return Y, Z, hc, (k_seat, k_end, k_toe, m), (j_f, j_sb)


def build_track_mesh(
    geometry: Track3DGeometry | None = None, options: MeshResolution | None = None
) -> TrackMesh3D:
    """Generate the structured hexahedral mesh of the 3D track.

    Parameters
    ----------
    geometry : Track3DGeometry, optional
        Dimensions; default 90 m track of Table 3.
    options : MeshResolution, optional
        Mesh density; default :data:`MeshPreset.DEFAULT`.

    Returns
    -------
    TrackMesh3D
    """
    g = geometry if geometry is not None else Track3DGeometry()
    o = options if options is not None else _DEFAULT_OPTIONS
    x, cell_in_sleeper = _x_planes(g, o)
    Y, Z, hc, (k_seat, k_end, k_toe, m), (j_f, j_sb) = _cross_section(g, o)
    grid = _NodeGrid(x.size, *Y.shape)
    region, stride = _classify_cells(g, o, grid, cell_in_sleeper, hc, (k_end, k_toe), (j_f, j_sb))
    I, J, K = np.nonzero(region)
    S = stride[J]
    reg = region[I, J, K].astype(np.int32)
    cells, new_id, used = _hexahedra(grid, I, J, K, S)
    gi, gj, gk = np.unravel_index(np.flatnonzero(used), grid.shape)
    points = np.column_stack([x[gi], Y[gj, gk], Z[gj, gk]])
    h, hanging_masters, hanging_weights = _hanging_nodes(grid, x, stride, gi, gj, gk, new_id, used)
    faces, face_cells = _boundary_faces(grid, cells, I, J, K, S)
    mesh = TrackMesh3D(
        geometry=g,
        options=o,
        points=points,
        cells=cells,
        material=_material_of(reg),
        region=reg,
        x_planes=x,
        boundary_faces=MappingProxyType(faces),
        boundary_face_cells=MappingProxyType(face_cells),
        hanging=h.astype(np.int64),
        hanging_masters=hanging_masters,
        hanging_weights=hanging_weights,
        _rail_seats=_rail_seats(g, o, grid, new_id, k_seat, m),
    )
    logger.info(
        "3D track mesh: %d nodes (%d hanging), %d cells, %d DOFs",
        mesh.n_nodes,
        h.size,
        mesh.n_cells,
        mesh.n_dofs,
    )
    return mesh


@dataclass(frozen=True)
class _NodeGrid:
    """The full structured node grid (nx, ny, nz) before unused nodes are dropped."""

    nx: int
    ny: int
    nz: int

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.nx, self.ny, self.nz

    def nid(self, i, j, k):
        """Flat index of node ``(i, j, k)`` (arrays broadcast)."""
        return (i * self.ny + j) * self.nz + k


def _classify_cells(g, o, grid, cell_in_sleeper, hc, columns, rows):
    """Region of every cell of the full (nx-1, ny-1, nz-1) grid, 0 where there is none
    (outside the section, or covered by a coarse subgrade cell), and the x-stride of
    every cell layer (subgrade layers counted from the formation down), shape (ny-1,)."""
    nx, ny, nz = grid.shape
    k_end, k_toe = columns
    j_f, j_sb = rows
    jc = np.arange(ny - 1)[None, :, None]
    col = hc[None, None, :]
    under = col < k_end
    shoulder = (col >= k_end) & (col < k_toe)
    sl_layer = jc >= j_sb
    bed = (jc >= j_f) & ~sl_layer
    in_sl = cell_in_sleeper[:, None, None]
    crib = Region.CRIB if g.cribs else 0
    region = np.select(
        [
            jc < j_f,
            bed & under,
            (bed | sl_layer) & shoulder,
            sl_layer & under & in_sl,
            sl_layer & under,
        ],
        [Region.SUBGRADE, Region.BALLAST, Region.SHOULDER, Region.SLEEPER, crib],
        default=0,
    ).astype(np.int8)
    stride = np.ones(ny - 1, dtype=np.int64)
    stride[:j_f] = o.layer_x_stride[::-1]
    if (nx - 1) % stride.max():
        raise FemError(
            f"{nx - 1} x-intervals are not a multiple of the largest subgrade "
            f"x-stride {stride.max()}; change the length or "
            "subgrade_x_stride"
        )
    region = np.array(np.broadcast_to(region, (nx - 1, ny - 1, nz - 1)))
    region[np.arange(nx - 1)[:, None] % stride[None, :] != 0, :] = 0  # covered by coarse cells
    return region, stride


#: the hexahedron's corners in VTK order (:data:`HEX8_NODES_REF`), as (i, j, k) offsets on
#: the node grid
_HEX_CORNERS = tuple(tuple(int(c) for c in row) for row in (HEX8_NODES_REF + 1) // 2)


def _hexahedra(grid, I, J, K, S):
    """Cells of origin ``(I, J, K)`` and x-stride ``S`` on the full grid, compacted to the
    used nodes: the connectivity (n_cells, 8), each grid node's new index and the mask
    of used grid nodes."""
    full = np.stack([grid.nid(I + di * S, J + dj, K + dk) for di, dj, dk in _HEX_CORNERS], axis=1)
    used = np.zeros(grid.nx * grid.ny * grid.nz, dtype=bool)
    used[full] = True
    new_id = np.cumsum(used) - 1
    return new_id[full].astype(np.int64), new_id, used


def _hanging_nodes(grid, x, stride, gi, gj, gk, new_id, used):
    """Nodes on a row whose layer below is coarser, off that layer's planes: their
    indices, their two masters along x (n, 2) and the linear weights (n, 2)."""
    s_below = np.where(gj > 0, stride[np.maximum(gj - 1, 0)], 1)
    h = np.flatnonzero(gi % s_below)
    i0 = gi[h] - gi[h] % s_below[h]
    i1 = i0 + s_below[h]
    t = (x[gi[h]] - x[i0]) / (x[i1] - x[i0])
    lo, hi = grid.nid(i0, gj[h], gk[h]), grid.nid(i1, gj[h], gk[h])
    if not (used[lo].all() and used[hi].all()):
        raise FemError("a hanging node has no master node (internal mesh error)")
    masters = np.stack([new_id[lo], new_id[hi]], axis=1).astype(np.int64)
    return h, masters, np.stack([1.0 - t, t], axis=1)


def _material_of(reg: np.ndarray) -> np.ndarray:
    """Material id of every cell from its region (:data:`REGION_MATERIAL`)."""
    lut = np.zeros(max(Region) + 1, dtype=np.int32)
    for r, mid in REGION_MATERIAL.items():
        lut[r] = mid
    return lut[reg]


def _boundary_faces(grid, cells, I, J, K, S):
    """The faces (n_faces, 4) and their cells of each :class:`Boundary`."""
    on = {
        Boundary.LEFT_SIDE: K == 0,
        Boundary.RIGHT_SIDE: K == grid.nz - 2,
        Boundary.BOTTOM: J == 0,
        Boundary.START_END: I == 0,
        Boundary.FINISH_END: I + S == grid.nx - 1,
    }
    faces, face_cells = {}, {}
    for b, mask in on.items():
        idx = np.flatnonzero(mask)
        face_cells[b] = idx
        faces[b] = cells[idx][:, list(HEX_FACE_LOCAL_NODES[b])]
    return faces, face_cells


def _rail_seats(g, o, grid, new_id, k_seat, m):
    """Sleeper-top nodes under each rail seat, sorted, table (n_sleepers, 2, n)."""
    per_bay = o.nx_crib + o.nx_sleeper
    i0 = np.arange(g.n_sleepers) * per_bay + o.nx_crib // 2
    ii = i0[:, None] + np.arange(o.nx_sleeper + 1)[None, :]  # (ns, nxs+1)
    kr = m + k_seat + np.arange(o.nz_seat + 1)
    kl = m - k_seat - np.arange(o.nz_seat + 1)
    kk = np.stack([kl, kr])  # (2, nzs+1)
    seats = new_id[grid.nid(ii[:, None, :, None], grid.ny - 1, kk[None, :, None, :])]
    return np.sort(seats.reshape(g.n_sleepers, 2, -1), axis=-1)


def preset_mesh(
    preset: MeshPreset | str = MeshPreset.DEFAULT, length: float | None = None, **geometry_overrides
) -> TrackMesh3D:
    """Mesh of a named preset, optionally with another length (m) or geometry fields."""
    p = _as_preset(preset)
    return build_track_mesh(
        preset_geometry(p, length=length, **geometry_overrides), preset_options(p)
    )
