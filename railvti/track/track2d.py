"""The 2D ballasted track of the paper's Fig. 3.

One Timoshenko rail over discrete railpads (spring-dashpot), half sleepers as
point masses, ballast springs and dashpots, an optional ballast vibrating
mass (Eq. 3), and a massless viscoelastic subgrade to ground. Sleepers sit at
``x = (i + 1/2) l_s``; the rail runs from 0 to ``L`` with ``elements_per_bay``
(even, >= 4) elements per sleeper bay, so that the points above the sleepers
and the mid-spans are rail nodes.

DOF blocks: ``rail`` (components ``v``, ``rz``: vertical displacement, upward
positive, and rotation, counter-clockwise), ``sleeper`` (``v``) and ``ballast``
(``v``; massless when ``ballast_mass`` is ``NONE``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from railvti.fem.assembly import ElementGroup, GroupMatrices
from railvti.fem.dofs import Block, DofMap
from railvti.fem.elements.beam2d import (
    timoshenko2d_mass,
    timoshenko2d_stiffness,
    timoshenko_phi,
)
from railvti.fem.elements.discrete import point_mass, spring_dashpot
from railvti.fem.errors import FemError

from .params import RailSection, TrackParams
from .parts import Frames
from .rail import Pads, TimoshenkoRail

__all__ = [
    "BallastMass",
    "DEFAULT_LENGTH",
    "track2d_length",
    "Track2DOptions",
    "Track2D",
    "build_track2d",
    "Track2DPair",
    "build_track2d_pair",
]


class BallastMass(enum.Enum):
    """How the ballast vibrating mass of Eq. 3 enters the 2D model."""

    #: a point mass m_ba between the ballast and the subgrade springs
    DISCRETE = "discrete"
    #: no ballast mass: k_b and k_c act in series through a massless node
    NONE = "none"


#: length (m) of the 2D track where ``TrackParams.length`` is None: the paper's
DEFAULT_LENGTH = 90.0


def track2d_length(params: TrackParams) -> float:
    """The 2D track's length (m): ``params.length``, or :data:`DEFAULT_LENGTH`."""
    return DEFAULT_LENGTH if params.length is None else params.length


@dataclass(frozen=True)
class Track2DOptions:
    """Discretisation options of the 2D track.

    Attributes
    ----------
    elements_per_bay : int
        Rail elements per sleeper bay (even, >= 4).
    ballast_mass : BallastMass
        Ballast mass model. ``NONE`` reproduces the paper's receptance
        (74/290/1065 Hz); ``DISCRETE`` with Table 3's 646 kg gives 47/127/293 Hz.
    """

    elements_per_bay: int = 4
    ballast_mass: BallastMass = BallastMass.NONE

    def __post_init__(self):
        if self.elements_per_bay < 4 or self.elements_per_bay % 2:
            raise FemError(f"elements_per_bay must be even and >= 4, got {self.elements_per_bay}")


@dataclass
class Track2D:
    """The discretised 2D track: geometry, DOF blocks and element matrices.

    Attributes
    ----------
    x : ndarray, shape (n_nodes,)
        Rail node positions (m).
    sleeper_x : ndarray, shape (n_sleepers,)
        Sleeper positions (m).
    sleeper_node : ndarray of int, shape (n_sleepers,)
        Rail node above each sleeper.
    rail, sleeper, ballast : Block
        DOF blocks.
    parts : list of GroupMatrices
        Element matrices to assemble.
    rails : (TimoshenkoRail,)
        The rail (vertical interpolation and local flexibility for the wheels).
    pads : (Pads,)
        The railpads under it (compression ``u_sleeper - u_rail``).
    ties : None
        The 2D track has no tied DOFs (:class:`railvti.track.parts.Track` protocol).
    timings : dict
        Wall times of the build steps (s); the 2D track records only its assembly.
    """

    params: TrackParams
    section: RailSection
    options: Track2DOptions
    x: np.ndarray
    sleeper_x: np.ndarray
    sleeper_node: np.ndarray
    rail: Block
    sleeper: Block
    ballast: Block
    parts: list
    rails: tuple[TimoshenkoRail, ...]
    pads: tuple[Pads, ...]
    ties: None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def length(self) -> float:
        """Track length (m)."""
        return float(self.x[-1] - self.x[0])

    def mirror_map(self, z: bool = True, x: bool = False) -> None:
        """None: a 2D track is factorised whole (:meth:`railvti.track.parts.Track.mirror_map`)."""
        return None

    def frames(self) -> Frames:
        """The rail, pads and ballast drawn as lines in the x-y plane (rail at y = 0,
        sleepers 0.2 m and ballast 0.6 m below), with their vertical displacement."""
        nr, ns = self.x.size, self.sleeper_x.size
        points = np.zeros((nr + 2 * ns, 3))
        points[:nr, 0] = self.x
        points[nr : nr + ns, 0] = self.sleeper_x
        points[nr : nr + ns, 1] = -0.2
        points[nr + ns :, 0] = self.sleeper_x
        points[nr + ns :, 1] = -0.6
        rail = np.stack([np.arange(nr - 1), np.arange(1, nr)], axis=1)
        pads = np.stack([self.sleeper_node, nr + np.arange(ns)], axis=1)
        ballast = np.stack([nr + np.arange(ns), nr + ns + np.arange(ns)], axis=1)
        lines = np.concatenate([rail, pads, ballast])
        part = np.repeat([0, 1, 2], [len(rail), ns, ns])
        vdofs = np.concatenate([self.rail.all("v"), self.sleeper.all("v"), self.ballast.all("v")])

        def fields(u, v):
            d = np.zeros((vdofs.size, 3))
            d[:, 1] = u[vdofs]
            w = np.zeros((vdofs.size, 3))
            w[:, 1] = v[vdofs]
            return {"displacement_m": d, "velocity_m_s": w}

        return Frames(points, [("line", lines)], {"part_id": [part]}, fields)


def build_track2d(
    dofmap: DofMap,
    params: TrackParams,
    section: RailSection,
    options: Track2DOptions = Track2DOptions(),
    *,
    name: str = "rail",
) -> Track2D:
    """Add the 2D track's DOF blocks to ``dofmap`` and build its element matrices.

    Parameters
    ----------
    dofmap : DofMap
        Receives blocks ``rail``, ``sleeper`` and ``ballast`` (prefixed ``<name>_``
        unless ``name`` is ``"rail"``).
    params : TrackParams
        Track data (Table 3).
    section : RailSection
        Rail section (UIC60).
    options : Track2DOptions
        Discretisation.
    name : str
        Name of the rail (``"left"``, ``"right"`` for one track under each rail of
        a 3D vehicle, :func:`build_track2d_pair`).
    """
    ls, length = params.sleeper_spacing, track2d_length(params)
    n_bays = _n_bays(length, ls)
    nb = options.elements_per_bay
    # sleepers at (i + 1/2) ls; rail nodes every ls/nb from 0 to L
    x = np.linspace(0.0, length, n_bays * nb + 1)
    sleeper_x = (np.arange(n_bays) + 0.5) * ls
    sleeper_node = np.arange(n_bays) * nb + nb // 2
    pre = "" if name == "rail" else f"{name}_"
    rail = dofmap.add(f"{pre}rail", x.size, ("v", "rz"))
    sleeper = dofmap.add(f"{pre}sleeper", n_bays, ("v",))
    ballast = dofmap.add(f"{pre}ballast", n_bays, ("v",))
    pad_dofs = np.stack([rail.dof(sleeper_node, "v"), sleeper.all("v")], axis=1)
    parts = [_rail_beam(rail, x, section)]
    parts += _supports(pad_dofs, sleeper, ballast, params, options.ballast_mass)
    rails = (TimoshenkoRail(name, x, rail.all("v"), rail.all("rz"), section),)
    pads = (
        Pads(
            name,
            sleeper_x,
            pad_dofs,
            np.tile([-1.0, 1.0], (n_bays, 1)),
            params.pad_stiffness,
            params.pad_damping,
        ),
    )
    return Track2D(
        params,
        section,
        options,
        x,
        sleeper_x,
        sleeper_node,
        rail,
        sleeper,
        ballast,
        parts,
        rails,
        pads,
    )


def _n_bays(length: float, spacing: float) -> int:
    """The sleeper bays of a track ``length`` (m) long; FemError unless a whole number >= 3."""
    n_bays = int(round(length / spacing))
    if n_bays < 3 or abs(n_bays * spacing - length) > 1e-9 * length:
        raise FemError(
            f"track length {length} m must be a whole number (>= 3) of sleeper spacings {spacing} m"
        )
    return n_bays


def _rail_beam(rail, x: np.ndarray, s: RailSection) -> GroupMatrices:
    """The rail's Timoshenko elements between the nodes ``x`` (m)."""
    ne = x.size - 1
    L = np.diff(x)
    phi = timoshenko_phi(s.E, s.G, s.area, s.I_vertical, s.shear_coefficient, L)
    Kb = timoshenko2d_stiffness(s.E, s.G, s.area, s.I_vertical, s.shear_coefficient, L)
    Mb = timoshenko2d_mass(s.density, s.area, s.I_vertical, L, phi)
    el_nodes = np.stack([np.arange(ne), np.arange(1, ne + 1)], axis=1)
    return GroupMatrices(ElementGroup(rail.dofs(el_nodes).reshape(ne, 4), "rail"), K=Kb, M=Mb)


def _supports(
    pad_dofs: np.ndarray, sleeper, ballast, params: TrackParams, ballast_mass: BallastMass
) -> list[GroupMatrices]:
    """Per sleeper bay (Fig. 3): the railpad, the half sleeper's mass, the ballast spring
    and dashpot (and, :attr:`BallastMass.DISCRETE`, its mass), the subgrade spring and
    dashpot to the ground."""
    n = pad_dofs.shape[0]
    sl, bl = sleeper.all("v"), ballast.all("v")

    def springs(dofs, stiffness, damping, name):
        K, C = spring_dashpot(np.full(n, stiffness), damping)
        return GroupMatrices(ElementGroup(dofs, name), K=K, C=C)

    def masses(dofs, mass, name):
        return GroupMatrices(ElementGroup(dofs[:, None], name), M=point_mass(np.full(n, mass)))

    parts = [
        springs(pad_dofs, params.pad_stiffness, params.pad_damping, "railpad"),
        masses(sl, params.half_sleeper_mass, "sleeper"),
        springs(
            np.stack([sl, bl], axis=1), params.ballast_stiffness, params.ballast_damping, "ballast"
        ),
    ]
    if ballast_mass is BallastMass.DISCRETE:
        parts.append(masses(bl, params.ballast_mass, "ballast_mass"))
    ground = np.stack([bl, np.full(n, -1)], axis=1)
    parts.append(springs(ground, params.subgrade_stiffness, params.subgrade_damping, "subgrade"))
    return parts


@dataclass(eq=False)
class Track2DPair:
    """Two independent 2D tracks, one under each rail of a 3D vehicle
    (:class:`railvti.track.parts.Track`: rails and pads left then right).

    Attributes
    ----------
    left, right : Track2D
    timings : dict
        Wall times of the build steps (s): the assembly.
    """

    left: Track2D
    right: Track2D
    ties: None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def length(self) -> float:
        return self.left.length

    def mirror_map(self, z: bool = True, x: bool = False) -> None:
        """None: the two independent tracks are factorised whole, as one 2D track is
        (:meth:`railvti.track.parts.Track.mirror_map`)."""
        return None

    @property
    def parts(self) -> list:
        return self.left.parts + self.right.parts

    @property
    def rails(self) -> tuple[TimoshenkoRail, ...]:
        return self.left.rails + self.right.rails

    @property
    def pads(self) -> tuple[Pads, ...]:
        return self.left.pads + self.right.pads

    def frames(self) -> Frames:
        """Both tracks' lines, the left at ``z = -0.75`` m and the right at ``+0.75`` m."""
        fl, fr = self.left.frames(), self.right.frames()
        pl, pr = fl.points.copy(), fr.points.copy()
        pl[:, 2], pr[:, 2] = -0.75, 0.75
        (kind, lines_l), (_, lines_r) = fl.cells[0], fr.cells[0]
        cells = [(kind, np.concatenate([lines_l, lines_r + pl.shape[0]]))]
        data = {k: [np.concatenate([fl.cell_data[k][0], fr.cell_data[k][0]])] for k in fl.cell_data}

        def fields(u, v):
            a, b = fl.fields(u, v), fr.fields(u, v)
            return {k: np.concatenate([a[k], b[k]]) for k in a}

        return Frames(np.concatenate([pl, pr]), cells, data, fields)


def build_track2d_pair(
    dofmap: DofMap,
    params: TrackParams,
    section: RailSection,
    options: Track2DOptions = Track2DOptions(),
) -> Track2DPair:
    """One 2D track under each rail (``left``, ``right``), on ``dofmap``."""
    return Track2DPair(
        build_track2d(dofmap, params, section, options, name="left"),
        build_track2d(dofmap, params, section, options, name="right"),
    )
