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
from dataclasses import dataclass

import numpy as np

from railvti.fem.assembly import ElementGroup, GroupMatrices
from railvti.fem.dofs import Block, DofMap
from railvti.fem.elements.beam2d import (
    timoshenko2d_local_flexibility,
    timoshenko2d_mass,
    timoshenko2d_shape,
    timoshenko2d_stiffness,
    timoshenko_phi,
)
from railvti.fem.elements.discrete import point_mass, spring_dashpot
from railvti.fem.errors import FemError

from .params import RailSection, TrackParams

__all__ = ["BallastMass", "Track2DOptions", "Track2D", "build_track2d"]


class BallastMass(enum.Enum):
    """How the ballast vibrating mass of Eq. 3 enters the 2D model."""

    #: a point mass m_ba between the ballast and the subgrade springs
    DISCRETE = "discrete"
    #: no ballast mass: k_b and k_c act in series through a massless node
    NONE = "none"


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
            raise FemError(
                f"elements_per_bay must be even and >= 4, got {self.elements_per_bay}"
            )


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
    element_dofs : ndarray of int, shape (n_elements, 4)
        Rail element DOFs (v1, rz1, v2, rz2).
    phi : ndarray, shape (n_elements,)
        Shear parameter of each rail element.
    parts : list of GroupMatrices
        Element matrices to assemble.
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
    element_dofs: np.ndarray
    phi: np.ndarray
    parts: list

    @property
    def element_length(self) -> np.ndarray:
        return np.diff(self.x)

    def locate(self, xq) -> tuple[np.ndarray, np.ndarray]:
        """Rail element index and natural coordinate xi in [0, 1] of points ``xq`` (m)."""
        xq = np.asarray(xq, dtype=float)
        if np.any(xq < self.x[0]) or np.any(xq > self.x[-1]):
            raise FemError(
                f"point(s) outside the rail [{self.x[0]}, {self.x[-1]}] m: "
                f"min {xq.min():.3f}, max {xq.max():.3f}"
            )
        e = np.clip(np.searchsorted(self.x, xq, side="right") - 1, 0, len(self.x) - 2)
        xi = (xq - self.x[e]) / (self.x[e + 1] - self.x[e])
        return e, xi

    def rail_interpolation(self, xq) -> tuple[np.ndarray, np.ndarray]:
        """DOFs (m, 4) and coefficients (m, 4) giving the rail's vertical displacement at ``xq``."""
        e, xi = self.locate(np.atleast_1d(xq))
        L = self.x[e + 1] - self.x[e]
        return self.element_dofs[e], timoshenko2d_shape(xi, L, self.phi[e])

    def local_flexibility(self, xq) -> np.ndarray:
        """Rail flexibility under a point load at ``xq`` missed by the nodal interpolation (m/N).

        See :func:`railvti.fem.elements.beam2d.timoshenko2d_local_flexibility`; the
        wheel-rail coupling adds it in series with the Hertz spring.
        """
        e, xi = self.locate(np.atleast_1d(xq))
        s = self.section
        return timoshenko2d_local_flexibility(
            xi, self.x[e + 1] - self.x[e], s.E, s.G, s.area, s.I_vertical, s.shear_coefficient
        )

    def pad_forces(self, u: np.ndarray, v: np.ndarray, sleepers=None) -> np.ndarray:
        """Railpad forces (N, compression positive) under the given sleepers (default all)."""
        s = np.arange(self.sleeper.n) if sleepers is None else np.asarray(sleepers)
        dr = self.rail.dof(self.sleeper_node[s], "v")
        ds = self.sleeper.dof(s, "v")
        p = self.params
        return p.pad_stiffness * (u[..., ds] - u[..., dr]) + p.pad_damping * (
            v[..., ds] - v[..., dr]
        )

    def midspan_x(self, near: float) -> float:
        """Position of the mid-span between the two sleepers around ``near`` (m)."""
        i = int(np.clip(np.searchsorted(self.sleeper_x, near) - 1, 0, len(self.sleeper_x) - 2))
        return 0.5 * (self.sleeper_x[i] + self.sleeper_x[i + 1])

    def nearest_sleeper(self, near: float) -> int:
        return int(np.argmin(np.abs(self.sleeper_x - near)))

    def node_at(self, xq: float) -> int:
        i = int(np.argmin(np.abs(self.x - xq)))
        if abs(self.x[i] - xq) > 1e-9:
            raise FemError(f"no rail node at x = {xq} m (nearest {self.x[i]} m)")
        return i


def build_track2d(
    dofmap: DofMap,
    params: TrackParams,
    section: RailSection,
    options: Track2DOptions = Track2DOptions(),
) -> Track2D:
    """Add the 2D track's DOF blocks to ``dofmap`` and build its element matrices.

    Parameters
    ----------
    dofmap : DofMap
        Receives blocks ``rail``, ``sleeper`` and ``ballast``.
    params : TrackParams
        Track data (Table 3).
    section : RailSection
        Rail section (UIC60).
    options : Track2DOptions
        Discretisation.
    """
    ls = params.sleeper_spacing
    n_bays = int(round(params.length / ls))
    if n_bays < 3 or abs(n_bays * ls - params.length) > 1e-9 * params.length:
        raise FemError(
            f"track length {params.length} m must be a whole number (>= 3) of sleeper "
            f"spacings {ls} m"
        )
    nb = options.elements_per_bay
    # sleepers at (i + 1/2) ls; rail nodes every ls/nb from 0 to L
    x = np.linspace(0.0, params.length, n_bays * nb + 1)
    sleeper_x = (np.arange(n_bays) + 0.5) * ls
    sleeper_node = np.arange(n_bays) * nb + nb // 2
    rail = dofmap.add("rail", x.size, ("v", "rz"))
    sleeper = dofmap.add("sleeper", n_bays, ("v",))
    ballast = dofmap.add("ballast", n_bays, ("v",))

    ne = x.size - 1
    L = np.diff(x)
    s = section
    phi = timoshenko_phi(s.E, s.G, s.area, s.I_vertical, s.shear_coefficient, L)
    Kb = timoshenko2d_stiffness(s.E, s.G, s.area, s.I_vertical, s.shear_coefficient, L)
    Mb = timoshenko2d_mass(s.density, s.area, s.I_vertical, L, phi)
    el_nodes = np.stack([np.arange(ne), np.arange(1, ne + 1)], axis=1)
    element_dofs = rail.dofs(el_nodes).reshape(ne, 4)
    parts = [GroupMatrices(ElementGroup(element_dofs, "rail"), K=Kb, M=Mb)]

    isl = np.arange(n_bays)
    pad_dofs = np.stack([rail.dof(sleeper_node, "v"), sleeper.dof(isl, "v")], axis=1)
    Kp, Cp = spring_dashpot(np.full(n_bays, params.pad_stiffness), params.pad_damping)
    parts.append(GroupMatrices(ElementGroup(pad_dofs, "railpad"), K=Kp, C=Cp))
    parts.append(
        GroupMatrices(
            ElementGroup(sleeper.dof(isl, "v")[:, None], "sleeper"),
            M=point_mass(np.full(n_bays, params.half_sleeper_mass)),
        )
    )
    bal_dofs = np.stack([sleeper.dof(isl, "v"), ballast.dof(isl, "v")], axis=1)
    Kbl, Cbl = spring_dashpot(np.full(n_bays, params.ballast_stiffness), params.ballast_damping)
    parts.append(GroupMatrices(ElementGroup(bal_dofs, "ballast"), K=Kbl, C=Cbl))
    if options.ballast_mass is BallastMass.DISCRETE:
        parts.append(
            GroupMatrices(
                ElementGroup(ballast.dof(isl, "v")[:, None], "ballast_mass"),
                M=point_mass(np.full(n_bays, params.ballast_mass)),
            )
        )
    sub_dofs = np.stack([ballast.dof(isl, "v"), np.full(n_bays, -1)], axis=1)
    Ksg, Csg = spring_dashpot(
        np.full(n_bays, params.subgrade_stiffness), params.subgrade_damping
    )
    parts.append(GroupMatrices(ElementGroup(sub_dofs, "subgrade"), K=Ksg, C=Csg))
    return Track2D(
        params, section, options, x, sleeper_x, sleeper_node, rail, sleeper, ballast,
        element_dofs, phi, parts,
    )
