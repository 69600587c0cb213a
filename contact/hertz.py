"""Normal wheel-rail contact laws: Hertz (Eq. 15) and its linearisation.

Nonlinear Hertz law (Nguyen et al. 2014, Eq. 15)::

    F = C_H delta^1.5   (delta > 0),   F = 0 otherwise (loss of contact),
    C_H = 2 E / (3 (1 - nu^2)) (r_r r_w)^(1/4).

``delta`` (m) is the wheel-rail approach (positive in compression), ``F`` (N)
the compressive contact force. The linearised law about a static load ``F0``
(deflection ``delta0 = (F0/C_H)^(2/3)``) is ``F = F0 + k_H (delta - delta0)``
with ``k_H = 1.5 C_H^(2/3) F0^(1/3)``; it is *always in contact*: it allows
tension (``F < 0`` for ``delta < delta0/3``) because it is meant for small
oscillations about the static load, where a unilateral cut would make it
nonlinear again.

Both laws satisfy the :class:`ContactLaw` protocol: a vectorised
``force(delta) -> (F, dF/ddelta)`` and a ``reference_stiffness`` (N/m), a
constant stiffness used to regularise static solves (for Hertz the tangent
at a nominal load given to the constructor).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike
from railvti.fem.errors import FemError

__all__ = [
    "ContactModel",
    "HertzParams",
    "hertz_coefficient",
    "hertz_tangent_stiffness",
    "ContactLaw",
    "HertzLaw",
    "LinearHertzLaw",
]

#: bounds of the fields (``metadata``: railvti.configio.BOUNDS, checked by check_fields)
_POSITIVE = {"gt": 0.0}
_NON_NEGATIVE = {"ge": 0.0}


class ContactModel(enum.Enum):
    """Normal contact law of the wheel-rail interface."""

    HERTZ = "hertz"
    LINEAR = "linear"


@dataclass(frozen=True)
class HertzParams:
    """Material and radii of the Hertz contact (SI), Eq. 15.

    Attributes
    ----------
    E : float
        Young's modulus of wheel and rail (Pa).
    nu : float
        Poisson's ratio.
    rail_radius : float
        r_r, rail head transverse radius (m).
    wheel_radius : float
        r_w, wheel rolling radius (m).
    """

    E: float = field(default=2.1e11, metadata=_POSITIVE)
    nu: float = field(default=0.3, metadata={"gt": -1.0, "lt": 0.5})
    rail_radius: float = field(default=0.3, metadata=_POSITIVE)
    wheel_radius: float = field(default=0.455, metadata=_POSITIVE)


def hertz_coefficient(p: HertzParams) -> float:
    """Eq. 15: C_H = 2 E / (3 (1 - nu^2)) (r_r r_w)^(1/4) (N/m^1.5)."""
    return 2.0 * p.E / (3.0 * (1.0 - p.nu**2)) * (p.rail_radius * p.wheel_radius) ** 0.25


def hertz_tangent_stiffness(C_H: float, F0: float) -> float:
    """Tangent dF/ddelta of the Hertz law at the load ``F0`` > 0 (N/m).

    k_H = 1.5 C_H delta0^0.5 = 1.5 C_H^(2/3) F0^(1/3).
    """
    if not (C_H > 0 and F0 > 0):
        raise FemError(f"Hertz tangent needs C_H > 0 and F0 > 0, got C_H={C_H}, F0={F0}")
    return 1.5 * C_H ** (2.0 / 3.0) * F0 ** (1.0 / 3.0)


@runtime_checkable
class ContactLaw(Protocol):
    """Interface shared by the normal contact laws."""

    @property
    def reference_stiffness(self) -> float:
        """Constant stiffness (N/m) used to regularise static solves."""
        ...

    def force(self, delta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Contact force F (N) and tangent dF/ddelta (N/m), same shape as ``delta`` (m)."""
        ...


@dataclass(frozen=True)
class HertzLaw:
    """Nonlinear unilateral Hertz law F = C_H max(delta, 0)^1.5.

    Parameters
    ----------
    C_H : float
        Hertz coefficient (N/m^1.5), see :func:`hertz_coefficient`.
    nominal_load : float, optional
        Load F (N) at which :attr:`reference_stiffness` takes the tangent,
        typically the static wheel load. Required only to use
        :attr:`reference_stiffness`.
    """

    C_H: float
    nominal_load: float | None = None

    def __post_init__(self):
        if not self.C_H > 0:
            raise FemError(f"HertzLaw: C_H must be > 0, got {self.C_H}")
        if self.nominal_load is not None and not self.nominal_load > 0:
            raise FemError(f"HertzLaw: nominal_load must be > 0, got {self.nominal_load}")

    @classmethod
    def from_params(cls, p: HertzParams, nominal_load: float | None = None) -> HertzLaw:
        """Law with C_H of Eq. 15 for the parameters ``p``."""
        return cls(hertz_coefficient(p), nominal_load)

    @property
    def reference_stiffness(self) -> float:
        """Hertz tangent at :attr:`nominal_load` (N/m)."""
        if self.nominal_load is None:
            raise FemError("HertzLaw.reference_stiffness needs the constructor's nominal_load")
        return hertz_tangent_stiffness(self.C_H, self.nominal_load)

    def force(self, delta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """F = C_H delta^1.5 and dF/ddelta = 1.5 C_H delta^0.5; both 0 for delta <= 0.

        Parameters
        ----------
        delta : array_like, any shape
            Approach (m), positive in compression.

        Returns
        -------
        F, dF : ndarray, shape of ``delta``
            Force (N) and tangent (N/m).
        """
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        root = np.sqrt(d)
        return self.C_H * d * root, 1.5 * self.C_H * root

    def deflection(self, F: ArrayLike) -> np.ndarray:
        """Inverse law delta = (F / C_H)^(2/3) (m) for F >= 0 (N).

        Raises
        ------
        FemError
            If any ``F`` is negative (the unilateral law carries no tension).
        """
        f = np.asarray(F, dtype=float)
        if np.any(f < 0):
            raise FemError("HertzLaw.deflection: a Hertz contact carries no tension (F < 0)")
        return np.cbrt((f / self.C_H) ** 2)


@dataclass(frozen=True)
class LinearHertzLaw:
    """Linearised Hertz spring F = F0 + k_H (delta - delta0), always in contact.

    Tension is allowed (F < 0 for delta < delta0 - F0/k_H = delta0/3 when
    built with :meth:`about`): the law models small oscillations about the
    static load and never separates.

    Parameters
    ----------
    k_H : float
        Stiffness (N/m).
    F0 : float
        Reference load (N).
    delta0 : float
        Approach at ``F0`` (m).
    """

    k_H: float
    F0: float
    delta0: float

    def __post_init__(self):
        if not self.k_H > 0:
            raise FemError(f"LinearHertzLaw: k_H must be > 0, got {self.k_H}")

    @classmethod
    def about(cls, C_H: float, F0: float) -> LinearHertzLaw:
        """Tangent of the Hertz law ``C_H`` at the static load ``F0`` > 0 (N)."""
        k = hertz_tangent_stiffness(C_H, F0)
        return cls(k_H=k, F0=float(F0), delta0=float(np.cbrt((F0 / C_H) ** 2)))

    @property
    def reference_stiffness(self) -> float:
        """k_H (N/m)."""
        return self.k_H

    def force(self, delta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """F = F0 + k_H (delta - delta0) (N) and dF/ddelta = k_H (N/m), shape of ``delta``."""
        d = np.asarray(delta, dtype=float)
        return self.F0 + self.k_H * (d - self.delta0), np.full_like(d, self.k_H)

    def deflection(self, F: ArrayLike) -> np.ndarray:
        """Inverse law delta = delta0 + (F - F0) / k_H (m)."""
        return self.delta0 + (np.asarray(F, dtype=float) - self.F0) / self.k_H
