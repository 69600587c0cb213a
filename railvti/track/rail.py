"""What a track offers a vehicle and an output: its rails and its railpads.

Both track models (:mod:`railvti.track.track2d`, :mod:`railvti.track.track3d`)
describe their running rails with :class:`TimoshenkoRail` and their railpads
with :class:`Pads`, on the global DOF numbering of the caller's
:class:`~railvti.fem.dofs.DofMap`:

* a :class:`TimoshenkoRail` interpolates the rail's vertical displacement at
  any point with the element's own interdependent Timoshenko shape functions
  (:func:`railvti.fem.elements.beam2d.timoshenko2d_shape`), and gives the local
  flexibility of the element under a point load that the nodal interpolation
  misses (:func:`railvti.fem.elements.beam2d.timoshenko2d_local_flexibility`);
* a :class:`Pads` maps a state ``(u, v)`` to the compression force of each
  railpad, ``F_s = k (b_s . u[d_s]) + c (b_s . v[d_s])``, positive in compression.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from railvti.fem.elements.beam2d import (
    timoshenko2d_local_flexibility,
    timoshenko2d_shape,
    timoshenko_phi,
)
from railvti.fem.errors import FemError

from .params import RailSection

__all__ = ["TimoshenkoRail", "Pads"]


@dataclass(eq=False)
class TimoshenkoRail:
    """One rail: node positions and the DOFs of its vertical bending.

    Parameters
    ----------
    name : str
        ``"rail"`` (2D) or ``"left"`` / ``"right"`` (3D).
    x : ndarray, shape (nn,)
        Node positions along the track (m), increasing.
    v_dofs, r_dofs : ndarray of int, shape (nn,)
        Global DOFs of the vertical displacement (m, upward) and of the bending
        rotation (rad, counter-clockwise in the x-y plane) of each node.
    section : RailSection
        Rail section and material.
    """

    name: str
    x: np.ndarray
    v_dofs: np.ndarray
    r_dofs: np.ndarray
    section: RailSection
    phi: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        self.x = np.asarray(self.x, dtype=float)
        self.v_dofs = np.asarray(self.v_dofs, dtype=np.int64)
        self.r_dofs = np.asarray(self.r_dofs, dtype=np.int64)
        if not (self.x.ndim == 1 and self.x.size >= 2 and np.all(np.diff(self.x) > 0)):
            raise FemError(f"rail {self.name!r}: node positions must increase")
        if self.v_dofs.shape != self.x.shape or self.r_dofs.shape != self.x.shape:
            raise FemError(f"rail {self.name!r}: one vertical and one rotation DOF per node")
        s = self.section
        self.phi = timoshenko_phi(
            s.E, s.G, s.area, s.I_vertical, s.shear_coefficient, np.diff(self.x)
        )

    @property
    def element_dofs(self) -> np.ndarray:
        """DOFs ``(v_i, r_i, v_i+1, r_i+1)`` of each element, shape (nn - 1, 4)."""
        v, r = self.v_dofs, self.r_dofs
        return np.stack([v[:-1], r[:-1], v[1:], r[1:]], axis=1)

    def locate(self, xq) -> tuple[np.ndarray, np.ndarray]:
        """Element index and natural coordinate ``xi`` in [0, 1] of points ``xq`` (m)."""
        xq = np.atleast_1d(np.asarray(xq, dtype=float))
        x = self.x
        if np.any(xq < x[0]) or np.any(xq > x[-1]):
            raise FemError(
                f"point(s) outside the rail [{x[0]}, {x[-1]}] m: "
                f"min {xq.min():.3f}, max {xq.max():.3f}"
            )
        e = np.clip(np.searchsorted(x, xq, side="right") - 1, 0, x.size - 2)
        return e, (xq - x[e]) / (x[e + 1] - x[e])

    def interpolation(self, xq) -> tuple[np.ndarray, np.ndarray]:
        """Vertical rail displacement at ``xq``: ``w(x_j) = sum_k N[j, k] u[dofs[j, k]]``.

        Returns
        -------
        dofs : ndarray of int, shape (m, 4)
        N : ndarray, shape (m, 4)
            Shape functions of the element containing each point (-, m, -, m).
        """
        return self._shape(*self.locate(xq))

    def under(self, xq) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What a wheel at ``xq`` needs (:class:`railvti.contact.wheel_rail.RunningRail`):
        :meth:`interpolation` and the rail's local flexibility under a point load
        there (m/N, shape (m,), zero at the nodes), which the nodal interpolation
        misses (:func:`railvti.fem.elements.beam2d.timoshenko2d_local_flexibility`)."""
        e, xi = self.locate(xq)
        s = self.section
        f = timoshenko2d_local_flexibility(
            xi, self.x[e + 1] - self.x[e], s.E, s.G, s.area, s.I_vertical, s.shear_coefficient
        )
        return (*self._shape(e, xi), f)

    def _shape(self, e: np.ndarray, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v, r = self.v_dofs, self.r_dofs
        dofs = np.stack([v[e], r[e], v[e + 1], r[e + 1]], axis=1)
        return dofs, timoshenko2d_shape(xi, self.x[e + 1] - self.x[e], self.phi[e])

    def node_at(self, xq: float) -> int:
        """Index of the node at ``xq`` (m); :class:`FemError` if there is none."""
        i = int(np.argmin(np.abs(self.x - xq)))
        if abs(self.x[i] - xq) > 1e-9:
            raise FemError(f"no node of rail {self.name!r} at x = {xq} m (nearest {self.x[i]} m)")
        return i


@dataclass(eq=False)
class Pads:
    """The railpads under one rail, as a linear operator on the state.

    Parameters
    ----------
    rail : str
        Name of the rail above them.
    x : ndarray, shape (S,)
        Sleeper positions (m).
    dofs : ndarray of int, shape (S, k)
        DOFs entering each pad's compression.
    coeffs : ndarray, shape (S, k)
        Their coefficients: compression (m) = ``coeffs[s] . u[dofs[s]]``.
    stiffness, damping : float
        Vertical pad stiffness (N/m) and damping (N s/m).
    """

    rail: str
    x: np.ndarray
    dofs: np.ndarray
    coeffs: np.ndarray
    stiffness: float
    damping: float

    @property
    def n(self) -> int:
        return self.x.size

    def nearest(self, xq: float) -> int:
        """Index of the sleeper nearest ``xq`` (m)."""
        return int(np.argmin(np.abs(self.x - xq)))

    def midspan(self, near: float) -> float:
        """Position of the mid-span between the two sleepers around ``near`` (m)."""
        i = int(np.clip(np.searchsorted(self.x, near) - 1, 0, self.n - 2))
        return float(0.5 * (self.x[i] + self.x[i + 1]))

    def forces(self, u: np.ndarray, v: np.ndarray, sleepers=None) -> np.ndarray:
        """Pad forces (N, compression positive) under ``sleepers`` (default all)."""
        s = np.arange(self.n) if sleepers is None else np.asarray(sleepers)
        d, c = self.dofs[s], self.coeffs[s]
        return self.stiffness * np.einsum("sk,...sk->...s", c, u[..., d]) + self.damping * (
            np.einsum("sk,...sk->...s", c, v[..., d])
        )

    def operators(self, sleepers, ndofs: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """``(Pu, Pv)``, each shape (m, ndofs): pad forces = ``Pu @ u + Pv @ v``."""
        s = np.asarray(sleepers)
        d, c = self.dofs[s], self.coeffs[s]
        rows = np.repeat(np.arange(s.size), d.shape[1])
        B = sp.csr_matrix((c.ravel(), (rows, d.ravel())), shape=(s.size, ndofs))
        return self.stiffness * B, self.damping * B
