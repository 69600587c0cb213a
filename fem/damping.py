"""Rayleigh (mass- and stiffness-proportional) damping, C = alpha M + beta K.

The modal damping ratio of a Rayleigh-damped system at circular frequency
omega is ``xi(omega) = alpha / (2 omega) + beta omega / 2``; choosing the
same ratio ``xi`` at ``omega1`` and ``omega2`` gives (Chopra)::

    alpha = xi 2 omega1 omega2 / (omega1 + omega2),   beta = xi 2 / (omega1 + omega2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .errors import FemError

__all__ = ["rayleigh_coefficients", "rayleigh_ratio", "RayleighDamping"]


def rayleigh_coefficients(xi: float, omega1: float, omega2: float) -> tuple[float, float]:
    """Rayleigh coefficients giving damping ratio ``xi`` at ``omega1`` and ``omega2``.

    Parameters
    ----------
    xi : float
        Damping ratio (fraction of critical, >= 0).
    omega1, omega2 : float
        Circular frequencies (rad/s), ``0 < omega1 < omega2``.

    Returns
    -------
    alpha : float
        Mass-proportional coefficient (1/s).
    beta : float
        Stiffness-proportional coefficient (s).
    """
    if not xi >= 0:
        raise FemError(f"rayleigh_coefficients: xi must be >= 0, got {xi}")
    if not 0 < omega1 < omega2:
        raise FemError(f"rayleigh_coefficients: need 0 < omega1 < omega2, got {omega1}, {omega2}")
    s = omega1 + omega2
    return xi * 2.0 * omega1 * omega2 / s, xi * 2.0 / s


def rayleigh_ratio(alpha: float, beta: float, omega: ArrayLike) -> np.ndarray:
    """Modal damping ratio alpha / (2 omega) + beta omega / 2 at ``omega`` (rad/s, > 0)."""
    w = np.asarray(omega, dtype=float)
    if np.any(w <= 0):
        raise FemError("rayleigh_ratio: omega must be > 0")
    return alpha / (2.0 * w) + beta * w / 2.0


@dataclass(frozen=True)
class RayleighDamping:
    """Rayleigh damping of one element group.

    Attributes
    ----------
    alpha : float
        Mass-proportional coefficient (1/s).
    beta : float
        Stiffness-proportional coefficient (s).
    """

    alpha: float = 0.0
    beta: float = 0.0

    def ratio(self, omega: ArrayLike) -> np.ndarray:
        """Modal damping ratio at ``omega`` (rad/s), see :func:`rayleigh_ratio`."""
        return rayleigh_ratio(self.alpha, self.beta, omega)

    def matrix_data(self, M_data: ArrayLike, K_data: ArrayLike) -> np.ndarray:
        """alpha M + beta K, elementwise.

        Parameters
        ----------
        M_data, K_data : array_like, same shape
            Either element matrices ``(E, nd, nd)`` of a group or the ``data``
            arrays of assembled matrices sharing one sparsity pattern.

        Returns
        -------
        ndarray, same shape
            Damping matrices / data (N s/m in consistent units).
        """
        m = np.asarray(M_data, dtype=float)
        k = np.asarray(K_data, dtype=float)
        if m.shape != k.shape:
            raise FemError(f"RayleighDamping.matrix_data: M shape {m.shape} != K shape {k.shape}")
        return self.alpha * m + self.beta * k
