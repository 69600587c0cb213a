"""Track models: the 2D (Fig. 3) and 3D (Fig. 4) ballasted tracks, their parameters and materials.

Both are built on a caller's :class:`railvti.fem.dofs.DofMap` and return their
parts in the same form, so that a vehicle joins either on one DOF map.
"""

__all__: list[str] = []
