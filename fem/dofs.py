"""Degree-of-freedom numbering with named blocks and components.

A model is a union of *blocks* (the rail nodes, the sleepers, a vehicle, ...).
Each block has ``n`` entities carrying the same named components, e.g. the
rail block of a 2D model carries ``("v", "rz")`` per node. Global DOF numbers
are contiguous per block, node-major inside it, so that a block's DOFs form
one slice and band structure along the track is preserved.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import FemError

__all__ = ["Block", "DofMap"]


@dataclass(frozen=True)
class Block:
    """A contiguous range of DOFs: ``n`` entities times ``components``.

    Attributes
    ----------
    name : str
        Block name, unique in its :class:`DofMap`.
    n : int
        Number of entities (nodes, bodies).
    components : tuple of str
        Component names per entity, e.g. ``("ux", "uy", "uz")``.
    offset : int
        Global number of the block's first DOF.
    """

    name: str
    n: int
    components: tuple[str, ...]
    offset: int

    @property
    def size(self) -> int:
        return self.n * len(self.components)

    @property
    def slice(self) -> slice:
        return slice(self.offset, self.offset + self.size)

    def component_index(self, component: str) -> int:
        try:
            return self.components.index(component)
        except ValueError:
            raise FemError(
                f"block {self.name!r} has no component {component!r}; "
                f"expected one of {self.components}"
            ) from None

    def dof(self, entity, component: str) -> np.ndarray:
        """Global DOF numbers of ``component`` at ``entity`` (int or int array)."""
        entity = np.asarray(entity, dtype=np.int64)
        if entity.size and (entity.min() < 0 or entity.max() >= self.n):
            raise FemError(
                f"block {self.name!r}: entity index out of range [0, {self.n}), "
                f"got min {entity.min()} max {entity.max()}"
            )
        return self.offset + entity * len(self.components) + self.component_index(component)

    def dofs(self, entity) -> np.ndarray:
        """All DOFs of the given entities, shape ``entity.shape + (ncomp,)``."""
        entity = np.asarray(entity, dtype=np.int64)
        nc = len(self.components)
        return self.offset + entity[..., None] * nc + np.arange(nc)

    def all(self, component: str | None = None) -> np.ndarray:
        """Every DOF of the block, or of one component, in entity order."""
        if component is None:
            return np.arange(self.offset, self.offset + self.size)
        return self.dof(np.arange(self.n), component)


@dataclass
class DofMap:
    """Registry of DOF blocks; ``ndofs`` grows as blocks are added."""

    blocks: dict[str, Block] = field(default_factory=dict)
    ndofs: int = 0

    def add(self, name: str, n: int, components: tuple[str, ...]) -> Block:
        if name in self.blocks:
            raise FemError(f"DOF block {name!r} already exists")
        if n < 0 or not components:
            raise FemError(f"DOF block {name!r}: need n >= 0 and at least one component")
        block = Block(name, int(n), tuple(components), self.ndofs)
        self.blocks[name] = block
        self.ndofs += block.size
        return block

    def __getitem__(self, name: str) -> Block:
        try:
            return self.blocks[name]
        except KeyError:
            raise FemError(f"no DOF block {name!r}; blocks are {sorted(self.blocks)}") from None
