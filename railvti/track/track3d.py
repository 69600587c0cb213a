"""The 3D track model (paper's Fig. 4): continuum, infinite elements, rails, pads, as parts.

Components
----------
* **Continuum**: hex8 bricks of :class:`railvti.mesh.trackmesh.TrackMesh3D`, Wilson
  incompatible-modes stiffness (:attr:`Hex8Formulation.INCOMPATIBLE`),
  consistent mass, materials of :meth:`Materials.from_params` (Table 3 moduli
  and densities, assumed Poisson ratios). Rayleigh damping
  ``C_e = alpha M_e + beta K_e`` (``TrackParams.rayleigh_alpha``/``rayleigh_beta``,
  the paper's 23.445 1/s and 9.9502e-5 s) on ballast and subgrade cells only; the concrete
  sleepers are undamped.
* **Far field**: decaying infinite elements (:mod:`railvti.fem.elements.infinite`) on
  the LEFT_SIDE, RIGHT_SIDE and BOTTOM faces (the ends ``x = 0, L`` are left
  free by default; pass ``boundaries=`` to add them). Their stiffness ``K``
  and Lysmer--Kuhlemeyer dashpots ``C`` are assembled; their mass is *not*
  (ABAQUS practice, see the module docstring of :mod:`railvti.fem.elements.infinite`:
  the mass term makes the boundary reflect increasingly at high frequency).
  Decay length ``L`` = distance from the track centre line at the surface to
  the face (``half_width`` for the sides, the depth of the bottom face), and
  half the track length on the end faces (the distance from the centre of the
  track, where the receptance and static loads act, to an end).
  With ``infinite=False`` only the LK dashpots are used and, so that statics
  stays non-singular, the BOTTOM face nodes are held by a stiff penalty spring
  (``1e6`` times the largest diagonal entry of the continuum stiffness).
* **Rails**: two UIC60 3D Timoshenko beams (:func:`railvti.fem.elements.beam3d.timoshenko3d`),
  one node at every mesh x-plane, axis at ``z = -0.75`` (LEFT) and ``+0.75``
  (RIGHT) and at height ``rail_y = 0.01 + 0.081 = 0.091 m`` above the sleeper
  top (10 mm railpad plus the UIC60 neutral-axis height of ~81 mm above the
  rail foot). Orientation ``y' = +y`` (vertical), so ``Iz = I_vertical =
  3055 cm^4`` with ``kappa_y = 0.4`` governs vertical bending and ``Iy =
  I_lateral = 513 cm^4`` lateral bending (the same shear coefficient 0.4 is
  assumed laterally, it hardly matters: lateral shear deformation of a rail at
  the 0.6 m sleeper spacing is small). The local frame equals the global one,
  so the DOFs ``uy, rz`` of a rail node are the vertical deflection and slope.
* **Railpads** at every sleeper and rail, all acting between the rail node
  above the sleeper centre and the rail-seat nodes of the sleeper top
  (:meth:`TrackMesh3D.rail_seat_nodes`), spread with *area weights* (the
  tributary area of each seat node on the tensor grid of the seat, i.e. the
  nodal weights of a uniform pressure), via
  :func:`railvti.fem.elements.discrete.distributing_spring`:

  - vertical: ``k_p = 100 MN/m``, ``c_p = 15 kN s/m`` (Table 3);
  - lateral (z) and longitudinal (x): ``k_p / 2 = 50 MN/m`` each, damping
    ``c_p / 2``. Assumed: fastening systems are usually quoted with lateral
    and longitudinal stiffnesses of a few tens of MN/m, a fraction of the
    vertical one; these springs only remove the rigid-body modes of the rails
    and barely affect the vertical response;
  - roll (rotation about x): ``k_theta = k_p b^2 / 12 = 1.875e5 N m/rad``,
    the rotational stiffness of a uniform elastic pad of width
    ``b = 0.15 m`` (the rail foot width, rail seat width of the mesh) and
    vertical stiffness ``k_p``; it couples the rail roll ``rx`` with the
    roll of the seat measured by the seat nodes' vertical displacements
    (weighted least-squares slope ``theta = -sum w_i dz_i u_i / sum w_i dz_i^2``).

DOF blocks (:class:`railvti.fem.dofs.DofMap`): ``"soil"`` (``ux, uy, uz`` per mesh
node, mesh node order), ``"rail_left"`` and ``"rail_right"`` (``ux, uy, uz,
rx, ry, rz`` per rail node, rail node ``i`` at ``mesh.x_planes[i]``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from railvti.fem.assembly import ElementGroup, GroupMatrices
from railvti.fem.congruence import unique_elements
from railvti.fem.dofs import Block, DofMap
from railvti.fem.elements.beam3d import timoshenko3d
from railvti.fem.elements.discrete import distributing_spring
from railvti.fem.elements.hex8 import Hex8Formulation, hex8_mass, hex8_stiffness, hex8_stress
from railvti.fem.elements.infinite import infinite_stiffness, lysmer_damping
from railvti.fem.errors import FemError
from railvti.fem.materials import isotropic_D
from railvti.mesh.trackmesh import (
    Boundary,
    Rail,
    TrackMesh3D,
)

from .materials import Materials
from .params import NGUYEN2014_TRACK, UIC60, RailSection, TrackParams
from .parts import Frames, Ties
from .rail import Pads, TimoshenkoRail

__all__ = [
    "RAIL_HEIGHT",
    "PadProperties",
    "Track3D",
    "build_track3d",
    "DEFAULT_INFINITE_BOUNDARIES",
]

log = logging.getLogger(__name__)

#: Height of the rail axis above the sleeper top (m): 10 mm pad + ~81 mm UIC60 neutral axis.
RAIL_HEIGHT = 0.01 + 0.081

#: Faces that carry infinite elements by default.
DEFAULT_INFINITE_BOUNDARIES = (Boundary.LEFT_SIDE, Boundary.RIGHT_SIDE, Boundary.BOTTOM)

#: the rails in the order of :attr:`Track3D.rails` and :attr:`Track3D.pads`, with the
#: name of each one's DOF block
_RAIL_BLOCKS = {Rail.LEFT: "rail_left", Rail.RIGHT: "rail_right"}


_OUTWARD = {
    Boundary.LEFT_SIDE: (0.0, 0.0, -1.0),
    Boundary.RIGHT_SIDE: (0.0, 0.0, 1.0),
    Boundary.BOTTOM: (0.0, -1.0, 0.0),
    Boundary.START_END: (-1.0, 0.0, 0.0),
    Boundary.FINISH_END: (1.0, 0.0, 0.0),
}


@dataclass(frozen=True)
class PadProperties:
    """Railpad springs (SI); see the module docstring for the sources."""

    k_vertical: float
    c_vertical: float
    k_lateral: float
    c_lateral: float
    k_longitudinal: float
    c_longitudinal: float
    k_roll: float

    @classmethod
    def from_params(cls, params: TrackParams, seat_width: float) -> PadProperties:
        kp, cp = params.pad_stiffness, params.pad_damping
        return cls(kp, cp, 0.5 * kp, 0.5 * cp, 0.5 * kp, 0.5 * cp, kp * seat_width**2 / 12.0)


@dataclass(eq=False)
class Track3D:
    """The 3D track's parts on a caller's DOF map (:class:`railvti.track.parts.Track`).

    Attributes
    ----------
    mesh : TrackMesh3D
    dofmap : DofMap
        The caller's DOF map; the track added blocks ``soil``, ``rail_left``,
        ``rail_right`` to it.
    parts : list of GroupMatrices
        Element matrices: the hex8 continuum in one group per Rayleigh pair (the
        ballast and subgrade, tagged ``rayleigh``) and one undamped (the sleepers),
        far-field elements, rails, railpads.
    ties : Ties or None
        Hanging nodes of the mesh (:attr:`TrackMesh3D.hanging`) tied to their
        masters; a coupled model applies them as ``Q^T A Q``, after which a
        hanging DOF is decoupled and carries zero: :meth:`complete` fills it in.
    rails : (TimoshenkoRail, TimoshenkoRail)
        LEFT and RIGHT running rails (vertical DOFs ``uy``, bending rotation ``rz``).
    pads : (Pads, Pads)
        The railpads under each rail (compression = seat minus rail, vertical).
    materials : Materials
    section : RailSection
    rail_x : ndarray, shape (nr,)
        Rail node positions (m) (= ``mesh.x_planes``).
    rail_y : float
        Rail axis height above the sleeper top (m).
    pad_properties : PadProperties
    cell_D : ndarray, shape (E, 6, 6)
        Elasticity matrix of each cell (Pa), for stresses.
    timings : dict
        Wall times of the build steps (s).
    """

    mesh: TrackMesh3D
    dofmap: DofMap
    parts: list = field(repr=False)
    ties: Ties | None
    rails: tuple[TimoshenkoRail, ...]  # left, right
    pads: tuple[Pads, ...]  # under the left rail, the right rail
    materials: Materials
    section: RailSection
    rail_x: np.ndarray
    rail_y: float
    pad_properties: PadProperties
    cell_D: np.ndarray = field(repr=False)
    timings: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Track length (m)."""
        return float(self.mesh.geometry.length)

    @property
    def soil(self) -> Block:
        return self.dofmap["soil"]

    def rail_block(self, rail: Rail) -> Block:
        """DOF block of a rail."""
        return self.dofmap[_RAIL_BLOCKS[Rail(rail)]]

    def rail(self, rail: Rail) -> TimoshenkoRail:
        """The running rail ``rail`` (its interpolation and local flexibility)."""
        return self.rails[_side(rail)]

    def rail_node(self, rail: Rail, x) -> int | np.ndarray:
        """Index of the rail node nearest to ``x`` (m) (int or int array; ``rail`` unused
        apart from validation: both rails share the node positions)."""
        Rail(rail)
        x = np.asarray(x, dtype=float)
        i = np.abs(self.rail_x[None, :] - x.reshape(-1, 1)).argmin(axis=1)
        return int(i[0]) if x.ndim == 0 else i

    def rail_vertical(self, u: np.ndarray, rail: Rail) -> np.ndarray:
        """Vertical displacement of the rail nodes (m) from a global vector ``u``."""
        return u[self.rail_block(rail).all("uy")]

    def complete(self, u: np.ndarray) -> np.ndarray:
        """``u`` with its hanging DOFs interpolated from their masters (shape of ``u``)."""
        return u if self.ties is None else self.ties.complete(u)

    def soil_displacement(self, u: np.ndarray) -> np.ndarray:
        """Mesh node displacements, shape (N, 3) (m), hanging nodes included; complex ``u``
        allowed."""
        return self.complete(u)[self.soil.slice].reshape(-1, 3)

    def cell_stress(self, u: np.ndarray) -> np.ndarray:
        """Stress at the cell centres (Pa), shape (E, 6), Voigt ``(xx, yy, zz, yz, xz, xy)``."""
        X = self.mesh.points[self.mesh.cells]
        ue = self.soil_displacement(u)[self.mesh.cells].reshape(-1, 24)
        return hex8_stress(X, self.cell_D, ue)

    def pad_forces(self, u: np.ndarray, rail: Rail, v: np.ndarray | None = None) -> np.ndarray:
        """Vertical railpad compression forces (N, positive in compression), per sleeper;
        elastic part only unless the velocity ``v`` is given."""
        pads = self.pads[_side(rail)]
        return pads.forces(u, np.zeros_like(u) if v is None else v)

    def frames(self) -> Frames:
        """The solid mesh (material and region ids) and both rails as lines, with
        displacement and velocity at the points and the stress in the cells."""
        m = self.mesh
        N, nr = m.n_nodes, self.rail_x.size
        rail_pts = [
            np.column_stack([self.rail_x, np.full(nr, self.rail_y), np.full(nr, z)])
            for z in np.asarray(m.rail_z, dtype=float)
        ]
        points = np.concatenate([m.points, *rail_pts])
        seg = np.stack([np.arange(nr - 1), np.arange(1, nr)], axis=1)
        lines = np.concatenate([N + seg, N + nr + seg])
        cd = m.cell_data()
        cell_data = {
            k: [np.asarray(v), np.full(len(lines), -1, dtype=np.asarray(v).dtype)]
            for k, v in cd.items()
        }
        rail_dofs = np.concatenate(
            [self.rail_block(r).dofs(np.arange(nr))[:, :3] for r in _RAIL_BLOCKS]
        )

        def point_field(x):
            return np.concatenate([self.soil_displacement(x), x[rail_dofs]])

        def fields(u, v):
            return {"displacement_m": point_field(u), "velocity_m_s": point_field(v)}

        def cell_fields(u):
            return {"stress_Pa": [self.cell_stress(u), np.zeros((len(lines), 6))]}

        return Frames(
            points, [("hexahedron", m.cells), ("line", lines)], cell_data, fields, cell_fields
        )

    def mirror_map(self, z: bool = True, x: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """The track's DOFs under the mirror ``z -> -z`` and/or ``x -> L - x``.

        Mirror ``z -> -z``: ``uz, rx, ry`` change sign (rotations are
        pseudovectors), LEFT and RIGHT rails swap. Mirror ``x -> L - x``:
        ``ux, ry, rz`` change sign.

        Returns
        -------
        image : ndarray of int, shape (n,)
            The DOF each DOF maps to, over :attr:`dofmap` at call time; DOFs of other
            blocks (a vehicle on the same map) map to themselves.
        sign : ndarray, shape (n,)
            Its sign; 0 for the DOFs of other blocks.

        Raises
        ------
        FemError
            If the mesh is not mirror-symmetric.
        """
        p = self.mesh.points
        L = float(self.rail_x[-1] + self.rail_x[0])
        N = p.shape[0]

        def node_map(q):
            # node of p at each mirrored point q (coordinates matched to 0.1 um)
            keys = np.round(np.concatenate([p, q]) * 1e7).astype(np.int64)
            _, cls = np.unique(keys, axis=0, return_inverse=True)
            cls = cls.reshape(-1)
            node_of = np.full(2 * N, -1, dtype=np.int64)
            node_of[cls[:N]] = np.arange(N)
            m = node_of[cls[N:]]
            if np.any(m < 0):
                raise FemError("the mesh is not mirror-symmetric")
            return m

        soil = self.soil
        rl, rr = self.rail_block(Rail.LEFT), self.rail_block(Rail.RIGHT)
        nr = self.rail_x.size
        n = self.dofmap.ndofs
        q = p.copy()
        sg_soil = np.ones(3)
        sg_rail = np.ones(6)
        if z:
            q[:, 2] *= -1
            sg_soil[2] *= -1
            sg_rail[[2, 3, 4]] *= -1
        if x:
            q[:, 0] = L - q[:, 0]
            sg_soil[0] *= -1
            sg_rail[[0, 4, 5]] *= -1
        img = np.arange(n, dtype=np.int64)
        sg = np.zeros(n)
        nm = node_map(q)
        img[soil.dofs(np.arange(self.mesh.n_nodes)).ravel()] = soil.dofs(nm).ravel()
        sg[soil.dofs(np.arange(self.mesh.n_nodes)).ravel()] = np.tile(sg_soil, p.shape[0])
        ri = (
            np.abs(self.rail_x[None, :] - (L - self.rail_x)[:, None]).argmin(axis=1)
            if x
            else np.arange(nr)
        )
        for src, dst in ((rl, rr if z else rl), (rr, rl if z else rr)):
            img[src.dofs(np.arange(nr)).ravel()] = dst.dofs(ri).ravel()
            sg[src.dofs(np.arange(nr)).ravel()] = np.tile(sg_rail, nr)
        return img, sg

    def symmetric_basis(self) -> sp.csc_matrix:
        """Orthonormal basis of the fields symmetric about ``z = 0`` and ``x = L/2``.

        The mesh, materials and rails are mirror-symmetric about the track
        centre line ``z = 0`` and about the mid-length plane ``x = L/2``; a
        load with the same symmetry (an axle at the centre) excites only the
        symmetric subspace, so ``T^T A T`` (about a quarter of the DOFs) gives
        exactly the same response ``u = T (T^T A T)^-1 T^T f``. The mirrors are
        those of :meth:`mirror_map`.

        Tied (hanging) DOFs are left out: they are decoupled and carry zero, and
        :meth:`complete` fills them in from ``T u_s``. The basis spans the DOFs of
        :attr:`dofmap` at call time, i.e. the track's alone in a track-only model.

        Returns
        -------
        T : scipy.sparse.csc_matrix, shape (n, ns)
            Orthonormal columns (``T^T T = I``).

        Raises
        ------
        FemError
            If the mesh is not mirror-symmetric.
        """
        n = self.dofmap.ndofs
        maps, signs = [], []
        for mz in (False, True):
            for mx in (False, True):
                img, sg = self.mirror_map(mz, mx)
                maps.append(img)
                signs.append(sg)
        soil = self.soil
        # projector Pi = 1/4 sum_g P_g; its columns at orbit representatives span the subspace
        rows = np.concatenate(maps)
        cols = np.tile(np.arange(n), 4)
        vals = np.concatenate(signs) * 0.25
        if self.mesh.hanging.size:
            # tied DOFs are decoupled and stay zero: leave them out of the subspace
            tied = np.zeros(n, dtype=bool)
            tied[soil.dofs(self.mesh.hanging).ravel()] = True
            vals[tied[rows]] = 0.0
        Pi = sp.csc_matrix((vals, (rows, cols)), shape=(n, n))
        rep = np.min(np.stack(maps), axis=0) == np.arange(n)  # smallest index of each orbit
        T = Pi[:, np.nonzero(rep)[0]].tocsc()
        T.eliminate_zeros()
        nrm = np.sqrt(np.asarray(T.multiply(T).sum(axis=0))).ravel()
        keep = nrm > 1e-12
        T = (T[:, keep] @ sp.diags(1.0 / nrm[keep])).tocsc()
        return T


def _side(rail: Rail) -> int:
    """Index of ``rail`` in :attr:`Track3D.rails` and :attr:`Track3D.pads`."""
    return list(_RAIL_BLOCKS).index(Rail(rail))


def _tributary(v: np.ndarray) -> np.ndarray:
    """Tributary lengths of points on a line, row-wise: ``v`` shape (S, n) (m).

    Each row holds the coordinates of a tensor grid's nodes along one axis (with
    repeats); a node gets half of each grid interval beside it.
    """
    r = np.round(v, 9)
    s = np.sort(r, axis=1)
    new = np.concatenate([np.ones((s.shape[0], 1), bool), s[:, 1:] > s[:, :-1]], axis=1)
    m = new.sum(axis=1)
    if np.any(m != m[0]):
        raise FemError("rail seats with different grids: the seat weights need one layout")
    u = s[new].reshape(s.shape[0], m[0])  # the grid lines of each row, ascending
    if m[0] == 1:
        return np.ones_like(v)
    h = np.diff(u, axis=1)
    t = np.zeros_like(u)
    t[:, :-1] += 0.5 * h
    t[:, 1:] += 0.5 * h
    # position of every node's line in its row: u rows are sorted, so count lines below it
    idx = (u[:, None, :] < r[:, :, None]).sum(axis=2)
    return np.take_along_axis(t, idx, axis=1)


def _seat_weights(points: np.ndarray, seats: np.ndarray) -> np.ndarray:
    """Tributary-area weights of the seat nodes on their (x, z) tensor grid.

    ``seats`` shape (S, n) node ids, one rail seat per row; returns shape (S, n),
    each row summing to 1.
    """
    p = points[seats]
    w = _tributary(p[..., 0]) * _tributary(p[..., 2])
    return w / w.sum(axis=1, keepdims=True)


def _footprint_nodes(
    points: np.ndarray,
    seats: np.ndarray,
    sleeper_x: np.ndarray,
    rail_z: float,
    footprint: tuple[float, float],
) -> np.ndarray:
    """The seat nodes within ``footprint = (length_x, width_z)`` (m) of each seat centre
    ``(sleeper_x[i], rail_z)``, shape (S, m); the same count on every seat."""
    a, b = (float(v) for v in footprint)
    if not (a >= 0 and b >= 0):
        raise FemError(f"pad_footprint must be two lengths >= 0 (m), got {footprint!r}")
    p = points[seats]
    tol = 1e-9
    inside = (np.abs(p[..., 0] - np.asarray(sleeper_x)[:, None]) <= 0.5 * a + tol) & (
        np.abs(p[..., 2] - rail_z) <= 0.5 * b + tol
    )
    m = inside.sum(axis=1)
    if m.min() < 1 or np.any(m != m[0]):
        raise FemError(
            f"pad_footprint {footprint!r}: no seat node inside, or not the same "
            "number on every seat"
        )
    return seats[inside].reshape(seats.shape[0], m[0])


def build_track3d(
    dofmap: DofMap,
    mesh: TrackMesh3D,
    params: TrackParams | None = None,
    section: RailSection = UIC60,
    *,
    infinite: bool = True,
    boundaries: tuple[Boundary, ...] = DEFAULT_INFINITE_BOUNDARIES,
    rail_height: float = RAIL_HEIGHT,
    materials: Materials | None = None,
    pad_footprint: tuple[float, float] | None = None,
) -> Track3D:
    """Add the 3D track's DOF blocks to ``dofmap`` and build its element matrices.

    Parameters
    ----------
    dofmap : DofMap
        Receives blocks ``soil`` (``ux, uy, uz`` per mesh node), ``rail_left`` and
        ``rail_right`` (``ux, uy, uz, rx, ry, rz`` per rail node).
    mesh : TrackMesh3D
        E.g. ``preset_mesh("coarse")``.
    params : TrackParams, optional
        Table 3 values (pads, moduli, densities); default :class:`TrackParams`.
    section : RailSection
        Rail (UIC60).
    infinite : bool
        Infinite elements (K + LK dashpots) on ``boundaries``; if False only LK
        dashpots, with the BOTTOM nodes held by a penalty spring.
    boundaries : tuple of Boundary
        Faces with far-field elements.
    rail_height : float
        Rail axis height above the sleeper top (m).
    materials : Materials, optional
        Material table of the continuum; default :meth:`Materials.from_params`
        ``(params)`` (Table 3 moduli and densities, the assumed Poisson ratios).
    pad_footprint : (float, float), optional
        Length along x and width along z (m) of the railpad's contact with the
        sleeper top, centred on the rail seat: the vertical, lateral and
        longitudinal pad springs act on the seat nodes inside it (area weights on
        that sub-grid). ``None`` (default): the whole rail seat (sleeper width by
        ``rail_seat_width``); ``(0, 0)``: the seat's centre node alone. The roll
        spring keeps the whole seat. For sensitivity studies
        (``examples/second_peak_sensitivity.py``).

    Returns
    -------
    Track3D
        Its parts, ties, rails and pads; assemble them with
        :func:`railvti.model.assemble` (alone or with a vehicle).
    """
    params = NGUYEN2014_TRACK if params is None else params
    t0 = time.perf_counter()
    materials = Materials.from_params(params) if materials is None else materials
    soil = dofmap.add("soil", mesh.n_nodes, ("ux", "uy", "uz"))
    xr = np.asarray(mesh.x_planes, dtype=float)
    rails = {
        rail: dofmap.add(name, xr.size, ("ux", "uy", "uz", "rx", "ry", "rz"))
        for rail, name in _RAIL_BLOCKS.items()
    }
    parts, cell_D, kmax = _continuum(mesh, materials, soil)
    timings = {"hex8_s": time.perf_counter() - t0}
    parts += _far_field(mesh, materials, soil, boundaries, infinite, kmax)
    rail_z = dict(zip(rails, np.asarray(mesh.rail_z, dtype=float), strict=True))
    parts += _rail_beams(rails, xr, rail_z, section, rail_height)
    pads = PadProperties.from_params(params, mesh.geometry.rail_seat_width)
    pad_parts, pad_lines = _railpads(mesh, soil, rails, xr, rail_z, pads, pad_footprint)
    parts += pad_parts
    ties = _hanging_ties(mesh, soil)
    timings["total_s"] = time.perf_counter() - t0
    log.info(
        "3D track: %d DOFs, element matrices in %.2f s",
        soil.size + 2 * 6 * xr.size,
        timings["total_s"],
    )
    rail_lines = tuple(
        TimoshenkoRail(r.name.lower(), xr, blk.all("uy"), blk.all("rz"), section)
        for r, blk in rails.items()
    )
    return Track3D(
        mesh,
        dofmap,
        parts,
        ties,
        rail_lines,
        pad_lines,
        materials,
        section,
        xr,
        float(rail_height),
        pads,
        cell_D,
        timings,
    )


def _continuum(
    mesh: TrackMesh3D, materials: Materials, soil: Block
) -> tuple[list[GroupMatrices], np.ndarray, float]:
    """The hex8 cells: one group per Rayleigh pair (tagged, so that the step can take
    their share of ``C u`` from ``M u`` and ``K u``, :class:`~railvti.fem.hht.RayleighSplit`)
    and one undamped (the sleepers), each cell's elasticity matrix (Pa, shape (E, 6, 6))
    and the largest diagonal entry of the cells' stiffness (the penalty's scale)."""
    X = mesh.points[mesh.cells]
    # the mesh is extruded along x: compute each distinct (shape, material) once
    rep, inv = unique_elements(X, mesh.material)
    props = materials.per_cell(mesh.material[rep])
    cell_D = isotropic_D(props["E"], props["nu"])
    Ku = hex8_stiffness(X[rep], cell_D, Hex8Formulation.INCOMPATIBLE)
    Mu = hex8_mass(X[rep], props["density"])
    a = props["rayleigh_alpha"][:, None, None]
    b = props["rayleigh_beta"][:, None, None]
    # congruent cells share their matrices: the group keeps the distinct ones and the
    # index, so the E x 24 x 24 arrays exist only one at a time, during assembly
    log.debug("3D track: %d distinct hex8 matrices for %d cells", rep.size, inv.size)
    hex_dofs = soil.dofs(mesh.cells).reshape(-1, 24)
    pairs = np.stack([props["rayleigh_alpha"], props["rayleigh_beta"]], axis=1)[inv]
    Cu = a * Mu + b * Ku
    parts = []
    for ab in np.unique(pairs, axis=0):
        cells = np.flatnonzero(np.all(pairs == ab, axis=1))
        damped = bool(np.any(ab > 0))
        name = f"hex8 Rayleigh ({ab[0]:g}, {ab[1]:g})" if damped else "hex8 undamped"
        parts.append(
            GroupMatrices(
                ElementGroup(hex_dofs[cells], name),
                K=Ku,
                M=Mu,
                index=inv[cells],
                C=Cu if damped else None,
                rayleigh=(float(ab[0]), float(ab[1])) if damped else None,
            )
        )
    return parts, cell_D[inv], float(np.max(np.einsum("eii->ei", Ku)))


def _far_field(
    mesh: TrackMesh3D,
    materials: Materials,
    soil: Block,
    boundaries: tuple[Boundary, ...],
    infinite: bool,
    kmax: float,
) -> list[GroupMatrices]:
    """Infinite elements (or LK dashpots alone, ``infinite=False``, with the BOTTOM
    nodes held by a penalty spring of ``1e6 kmax``) on ``boundaries``."""
    g = mesh.geometry
    parts = []
    for bnd in boundaries:
        bnd = Boundary(bnd)
        faces = np.asarray(mesh.boundary_faces[bnd])
        if faces.size == 0:
            continue
        cells = np.asarray(mesh.boundary_face_cells[bnd])
        dofs = soil.dofs(faces).reshape(-1, 12)
        Xf = mesh.points[faces]
        if bnd in (Boundary.LEFT_SIDE, Boundary.RIGHT_SIDE):
            Ldec = g.half_width
        elif bnd is Boundary.BOTTOM:
            Ldec = -g.bottom_y
        else:
            Ldec = 0.5 * g.length
        Kf = np.zeros((faces.shape[0], 12, 12))
        Cf = np.zeros_like(Kf)
        for mid in np.unique(mesh.material[cells]):
            sel = mesh.material[cells] == mid
            em = materials[mid].solid
            cp, cs = em.wave_speeds
            Cf[sel] = lysmer_damping(Xf[sel], em.density, cp, cs)
            if infinite:
                Kf[sel] = infinite_stiffness(Xf[sel], _OUTWARD[bnd], em.D, Ldec)
        parts.append(GroupMatrices(ElementGroup(dofs, f"far_{bnd.value}"), K=Kf, C=Cf))
    if not infinite:
        nodes = np.unique(np.asarray(mesh.boundary_faces[Boundary.BOTTOM]))
        d = soil.dofs(nodes).reshape(-1, 1)
        kpen = np.full((d.shape[0], 1, 1), 1e6 * kmax)
        parts.append(GroupMatrices(ElementGroup(d, "bottom_penalty"), K=kpen))
    return parts


def _rail_beams(
    rails: dict[Rail, Block],
    xr: np.ndarray,
    rail_z: dict[Rail, float],
    section: RailSection,
    rail_height: float,
) -> list[GroupMatrices]:
    """The two rails as 3D Timoshenko beams, one node at every mesh x-plane ``xr``."""
    s = section
    nr = xr.size
    parts = []
    for rail, blk in rails.items():
        P = np.column_stack([xr, np.full(nr, rail_height), np.full(nr, rail_z[rail])])
        Kb, Mb = timoshenko3d(
            P[:-1],
            P[1:],
            (0.0, 1.0, 0.0),
            s.E,
            s.G,
            s.area,
            s.I_lateral,
            s.I_vertical,
            s.J,
            s.shear_coefficient,
            s.shear_coefficient,
            s.density,
        )
        bd = np.concatenate([blk.dofs(np.arange(nr - 1)), blk.dofs(np.arange(1, nr))], axis=1)
        parts.append(GroupMatrices(ElementGroup(bd, f"beam_{rail.name.lower()}"), K=Kb, M=Mb))
    return parts


def _railpads(
    mesh: TrackMesh3D,
    soil: Block,
    rails: dict[Rail, Block],
    xr: np.ndarray,
    rail_z: dict[Rail, float],
    pads: PadProperties,
    pad_footprint: tuple[float, float] | None,
) -> tuple[list[GroupMatrices], tuple[Pads, ...]]:
    """The railpad springs at every sleeper and rail (vertical, longitudinal, lateral on
    the pad's seat nodes, roll on the whole seat) and each rail's :class:`Pads`."""
    sx = np.asarray(mesh.sleeper_x, dtype=float)
    rail_nodes = np.abs(xr[None, :] - sx[:, None]).argmin(axis=1)
    if np.any(np.abs(xr[rail_nodes] - sx) > 1e-9):
        raise FemError("every sleeper centre must be a mesh x-plane")
    parts = []
    lines = []
    for rail, blk in rails.items():
        seats = mesh.rail_seats(rail)
        w = _seat_weights(mesh.points, seats)
        dz = mesh.points[seats][:, :, 2] - rail_z[rail]
        pseats, pw = seats, w
        if pad_footprint is not None:
            pseats = _footprint_nodes(mesh.points, seats, sx, rail_z[rail], pad_footprint)
            pw = _seat_weights(mesh.points, pseats)
        for comp, k, c in (
            ("uy", pads.k_vertical, pads.c_vertical),
            ("ux", pads.k_longitudinal, pads.c_longitudinal),
            ("uz", pads.k_lateral, pads.c_lateral),
        ):
            dofs = np.concatenate(
                [blk.dof(rail_nodes, comp)[:, None], soil.dof(pseats, comp)], axis=1
            )
            Kp, Cp = distributing_spring(k, c, pw)
            parts.append(
                GroupMatrices(ElementGroup(dofs, f"pad_{comp}_{rail.name.lower()}"), K=Kp, C=Cp)
            )
            if comp == "uy":
                weights = np.concatenate([-np.ones((sx.size, 1)), pw], axis=1)
                lines.append(
                    Pads(rail.name.lower(), sx, dofs, weights, pads.k_vertical, pads.c_vertical)
                )
        # roll: theta_seat = -sum(w dz u_y) / sum(w dz^2); spring on rx - theta_seat
        S = np.sum(w * dz**2, axis=1, keepdims=True)
        B = np.concatenate([np.ones((sx.size, 1)), w * dz / S], axis=1)
        Kr = pads.k_roll * B[:, :, None] * B[:, None, :]
        dofs = np.concatenate([blk.dof(rail_nodes, "rx")[:, None], soil.dof(seats, "uy")], axis=1)
        parts.append(GroupMatrices(ElementGroup(dofs, f"pad_rx_{rail.name.lower()}"), K=Kr))
    return parts, tuple(lines)


def _hanging_ties(mesh: TrackMesh3D, soil: Block) -> Ties | None:
    """The mesh's hanging nodes tied to their masters (:attr:`TrackMesh3D.hanging`), or
    None without any."""
    if not mesh.hanging.size:
        return None
    return Ties(
        soil.dofs(mesh.hanging).ravel(),
        soil.dofs(mesh.hanging_masters).transpose(0, 2, 1).reshape(-1, 2),
        np.repeat(mesh.hanging_weights, 3, axis=0),
    )
