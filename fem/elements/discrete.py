"""Discrete elements: spring-dashpots, point masses and distributing springs.

All are scalar (one DOF per end) and vectorised over ``E`` elements. Connect
them through an :class:`railvti.fem.assembly.ElementGroup`; a DOF entry ``< 0`` is a
fixed (ground) end whose rows and columns :class:`railvti.fem.assembly.Pattern` drops,
so ``dofs = [[i, -1]]`` is a spring from DOF ``i`` to ground.
"""

from __future__ import annotations

import numpy as np

from ..errors import FemError

__all__ = ["spring_dashpot", "point_mass", "distributing_spring"]

# tolerance on sum(weights) == 1 (relative to 1): round-off of user weights
_WEIGHT_TOL = 1e-10


def _vec(x, name: str) -> np.ndarray:
    a = np.atleast_1d(np.asarray(x, dtype=float))
    if a.ndim != 1:
        raise FemError(f"{name} must be a scalar or an (E,) array, got shape {a.shape}")
    return a


def spring_dashpot(k, c) -> tuple[np.ndarray, np.ndarray]:
    """Two-node spring and parallel dashpot.

    Parameters
    ----------
    k : float or ndarray (E,)
        Stiffness (N/m, or N m/rad for rotational DOFs).
    c : float or ndarray (E,)
        Viscous damping (N s/m).

    Returns
    -------
    K, C : ndarray, shape (E, 2, 2)
        ``k [[1, -1], [-1, 1]]`` and ``c [[1, -1], [-1, 1]]`` for the DOF pair
        ``(u_a, u_b)``.
    """
    k, c = np.broadcast_arrays(_vec(k, "k"), _vec(c, "c"))
    B = np.array([[1.0, -1.0], [-1.0, 1.0]])
    return k[:, None, None] * B, c[:, None, None] * B


def point_mass(m) -> np.ndarray:
    """Point masses on single DOFs.

    Parameters
    ----------
    m : float or ndarray (E,)
        Mass (kg), or rotary inertia (kg m^2) on a rotational DOF.

    Returns
    -------
    ndarray, shape (E, 1, 1)
    """
    return _vec(m, "m")[:, None, None].copy()


def distributing_spring(k, c, weights) -> tuple[np.ndarray, np.ndarray]:
    """Spring-dashpot whose second end is distributed over ``n`` nodes.

    The second end follows the weighted mean of the nodes (a distributing
    coupling): ``u_ref = sum_i w_i u_i`` with ``sum_i w_i = 1``; the spring
    acts on ``u_ref - u_a``. With ``B = [-1, w_1, ..., w_n]`` the matrices are
    ``k B^T B`` and ``c B^T B``: the spring force ``f`` is spread as ``w_i f``
    over the nodes, so force and work are conserved.

    Parameters
    ----------
    k, c : float or ndarray (E,)
        Stiffness (N/m) and damping (N s/m).
    weights : array_like, shape (E, n) or (n,)
        Node weights of each element; each row must sum to 1.

    Returns
    -------
    K, C : ndarray, shape (E, 1 + n, 1 + n)
        Matrices for the DOF order ``(u_a, u_1, ..., u_n)``.
    """
    w = np.atleast_2d(np.asarray(weights, dtype=float))
    if w.ndim != 2:
        raise FemError(f"weights must be (E, n) or (n,), got shape {w.shape}")
    if np.any(np.abs(w.sum(axis=1) - 1.0) > _WEIGHT_TOL):
        raise FemError("distributing_spring: each row of weights must sum to 1")
    k, c = _vec(k, "k"), _vec(c, "c")
    ne = np.broadcast_shapes(k.shape, c.shape, w.shape[:1])[0]
    B = np.concatenate([-np.ones((w.shape[0], 1)), w], axis=1)
    B = np.broadcast_to(B, (ne, B.shape[1]))
    BB = B[:, :, None] * B[:, None, :]
    return (
        np.broadcast_to(k, (ne,))[:, None, None] * BB,
        np.broadcast_to(c, (ne,))[:, None, None] * BB,
    )
