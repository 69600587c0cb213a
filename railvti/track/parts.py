"""The form in which a track model hands itself to a coupled model.

A track builder adds its DOF blocks to the caller's
:class:`~railvti.fem.dofs.DofMap` and returns an object with

* ``parts``: element matrices per group (:class:`~railvti.fem.assembly.GroupMatrices`),
  not yet assembled, so that a vehicle's blocks can join the same numbering;
* ``ties``: linear ties of hanging DOFs (:class:`Ties`) or ``None``;
* ``rails``: the running rails (:class:`~railvti.track.rail.TimoshenkoRail`);
* ``pads``: the railpads under each rail (:class:`~railvti.track.rail.Pads`);
* ``length`` (m) and :meth:`frames`, what a VTK frame of the track shows (:class:`Frames`);
* :meth:`mirror_map`, its mirror ``z -> -z`` for a factor by halves, or None;
* ``timings``: wall times of its build and assembly (s).

:class:`Track` states this as a protocol; :mod:`railvti.track.track2d` and
:mod:`railvti.track.track3d` implement it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from railvti.fem.assembly import GroupMatrices

from .rail import Pads, TimoshenkoRail

__all__ = ["Ties", "Frames", "Track"]


@dataclass(frozen=True)
class Ties:
    """Hanging DOFs tied to masters: ``u[dofs[t]] = weights[t] . u[masters[t]]``.

    Attributes
    ----------
    dofs : ndarray of int, shape (T,)
    masters : ndarray of int, shape (T, k)
    weights : ndarray, shape (T, k)
    """

    dofs: np.ndarray
    masters: np.ndarray
    weights: np.ndarray

    def complete(self, u: np.ndarray) -> np.ndarray:
        """``u`` (shape (n,), real or complex) with the tied entries filled in."""
        out = np.array(u, copy=True)
        out[self.dofs] = np.einsum("tk,tk->t", self.weights, u[self.masters])
        return out


@dataclass(frozen=True)
class Frames:
    """What one VTK frame of a model part shows.

    Attributes
    ----------
    points : ndarray, shape (P, 3)
        Reference geometry (m).
    cells : list of (meshio cell type, ndarray of int (E_i, k))
    cell_data : mapping name -> list of arrays (one per cell block)
        Constant data (material, region, part ids).
    fields : callable ``(u, v) -> mapping name -> ndarray (P, ...)``
        Point data of a state (displacement ``u`` and velocity ``v``, shape (n,)).
    cell_fields : callable ``u -> mapping name -> list of arrays`` or None
        Cell data of a state (e.g. stresses).
    """

    points: np.ndarray
    cells: list
    cell_data: Mapping[str, list]
    fields: Callable[[np.ndarray, np.ndarray], Mapping[str, np.ndarray]]
    cell_fields: Callable[[np.ndarray], Mapping[str, list]] | None = None


class Track(Protocol):
    """What a coupled model needs from a track model (read-only: frozen dataclasses
    and properties implement it)."""

    @property
    def length(self) -> float:
        """Track length (m)."""
        ...

    @property
    def parts(self) -> list[GroupMatrices]:
        """The unassembled element groups."""
        ...

    @property
    def ties(self) -> Ties | None:
        """Tied DOFs, or None."""
        ...

    @property
    def rails(self) -> tuple[TimoshenkoRail, ...]:
        """The rails, one or two."""
        ...

    @property
    def pads(self) -> tuple[Pads, ...]:
        """The railpads of each rail."""
        ...

    @property
    def timings(self) -> dict[str, float]:
        """Wall times (s) by step: the builder's, and ``assembly_s``
        (:func:`railvti.model.assemble_track`)."""
        ...

    def frames(self) -> Frames:
        """Geometry and fields of the track's VTK frames."""
        ...

    def mirror_map(self, z: bool = True, x: bool = False) -> tuple[np.ndarray, np.ndarray] | None:
        """The track's DOFs under the mirror ``z -> -z`` (``z``) and/or ``x -> L - x`` (``x``).

        Returns
        -------
        (image, sign) or None
            DOF ``i`` maps to ``image[i]`` with sign ``sign[i]``, shape (n,) over the
            caller's DOF map at call time (DOFs of other blocks map to themselves with
            sign 0; :mod:`railvti.fem.mirror`); None for a track that is factorised
            whole (the 2D tracks).
        """
        ...
