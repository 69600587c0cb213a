"""The form in which a vehicle hands itself to a coupled model.

A vehicle adds its DOF blocks to the caller's :class:`~railvti.fem.dofs.DofMap`
and returns :class:`VehicleParts`: its element matrices (M, C, K per group),
its weight as a load, and, per wheel, the wheel's vertical displacement at the
contact as a linear combination ``y_w = coeffs . u[dofs]``. A 1/8 car gives
``(wheel DOF, 1)``; a rigid wheelset with roll gives ``(y_w, theta_x)`` with
``(1, -/+ l)``. The wheel-rail coupling (:mod:`railvti.contact.wheel_rail`) only
sees these pairs, so any vehicle runs on any track.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from railvti.fem.dofs import DofMap

__all__ = ["VehicleParts", "Vehicle", "BodyBoxes"]


@dataclass(frozen=True)
class BodyBoxes:
    """Rigid bodies drawn as boxes for a VTK series (``vehicle.pvd``).

    Attributes
    ----------
    points : ndarray, shape (P, 3)
        Box corners (m), x from the vehicle's centre, y from the rail top.
    cells : ndarray of int, shape (B, 8)
        One VTK hexahedron per body.
    dofs : ndarray of int, shape (P, 5)
        DOFs of each corner's body (``y, z, rx, ry, rz``; -1 where a body lacks one).
    maps : ndarray, shape (P, 3, 5)
        Corner displacement ``u = maps[p] @ q[dofs[p]]`` (m).
    names : tuple of str
        The bodies, one per cell.
    """

    points: np.ndarray
    cells: np.ndarray
    dofs: np.ndarray
    maps: np.ndarray
    names: tuple[str, ...]

    def displacement(self, u: np.ndarray) -> np.ndarray:
        """Corner displacements (m), shape (P, 3), of the global state ``u``."""
        q = np.where(self.dofs >= 0, u[np.maximum(self.dofs, 0)], 0.0)
        return np.einsum("pdi,pi->pd", self.maps, q)


@dataclass(eq=False)
class VehicleParts:
    """A vehicle on a DOF map.

    Attributes
    ----------
    parts : list of GroupMatrices
        Element matrices (suspensions, masses).
    gravity_dofs : ndarray of int, shape (m,)
    gravity_values : ndarray, shape (m,)
        The weight as nodal loads (N, downward negative).
    wheel_dofs : ndarray of int, shape (nw, k)
    wheel_coeffs : ndarray, shape (nw, k)
        Vertical displacement of each wheel at its contact point (m, upward).
    wheel_x : ndarray, shape (nw,)
        Longitudinal wheel positions relative to the vehicle's centre (m, front positive).
    wheel_rail : ndarray of int, shape (nw,)
        Index of the track rail each wheel runs on.
    wheel_names : tuple of str
        Labels of the wheels in outputs (``"1"`` .. ``"4"``, ``"1_left"``, ...).
    static_wheel_loads : ndarray, shape (nw,)
        Static contact force of each wheel on a level track (N).
    bodies : dict name -> int
        Vertical DOF of the bodies whose motion is reported (e.g. ``"bogie"``).
    rolls : dict name -> int
        Roll DOF (rad, about the track axis) of the bodies whose roll is reported.
    boxes : BodyBoxes or None
        The bodies as boxes for ``vehicle.pvd``.
    """

    parts: list
    gravity_dofs: np.ndarray
    gravity_values: np.ndarray
    wheel_dofs: np.ndarray
    wheel_coeffs: np.ndarray
    wheel_x: np.ndarray
    wheel_rail: np.ndarray
    wheel_names: tuple[str, ...]
    static_wheel_loads: np.ndarray
    bodies: dict = field(default_factory=dict)
    rolls: dict = field(default_factory=dict)
    boxes: BodyBoxes | None = None

    @property
    def n_wheels(self) -> int:
        return self.wheel_dofs.shape[0]

    def gravity(self, ndofs: int) -> np.ndarray:
        """The weight as a global load vector, shape (ndofs,)."""
        return np.bincount(self.gravity_dofs, weights=self.gravity_values, minlength=ndofs)


class Vehicle(Protocol):
    """What a coupled model needs from a vehicle model."""

    def add_to(self, dofmap: DofMap, rails: tuple[str, ...]) -> VehicleParts:
        """Add the vehicle's blocks to ``dofmap``; ``rails`` names the track rails it runs
        on, in track order (one for a 2D track, two for a 3D one); the parts'
        ``wheel_rail`` indexes this tuple."""
        ...
